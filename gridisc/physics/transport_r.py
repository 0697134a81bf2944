"""transport_r: second-order van Leer upwind radial transport (ZEUS consistent transport).

Continuous: dU/dt + (1/r) d(r U vr)/dr = 0 for U = Sigma, e, the inertial angular momentum
Sigma r (vphi + Omega_frame r), and the radial
momentum Sigma vr. Discrete: see :func:`gridisc.kernels.radial.transport_radial` (1D rows; on
2D grids the same numbers, bit for bit, from
:func:`gridisc.kernels.radial.transport_radial_rows`, which streams the rows). Mass, energy
and angular momentum are transported as fluxes of the mass flux times the upwinded specific
quantity, so total mass and angular momentum change only through the boundary faces.
Time-step term: max(|vr_i|, |vr_i+1|) / dr over each cell.

Boundary fluxes: what leaves the grid through the two edge faces is accumulated over the run
(``run_state``, exact across restarts and retried steps) and recorded in the history:
``mass_out_inner`` = -sum_j F_m(i0, j) dphi, ``mass_out_outer`` = sum_j F_m(i1, j) dphi, and
the same of F_l for ``j_out_inner``, ``j_out_outer`` (inertial angular momentum), so that
mass + mass_out_inner + mass_out_outer and J + j_out_inner + j_out_outer are constant to
round-off whatever the boundaries.

The kernels take the positions ``grid.r_c``, ``grid.r_f`` (the upwind offsets) and the
azimuthal metric factor ``grid.h_c`` (the lever arm of the transported angular momentum:
r_c itself on polar and planar grids, 1 on the sheet, where it is the y momentum Sigma vy'),
and update vr on the faces ``grid.face0`` ... i1 - 1.

Shearing sheet (``grid.geometry=sheet``). The face at x = -Lx/2 (i0) is a real face: its vx
is transported, which reads three ghost rows below it (the sheet's grid has ng = 3). The
face at +Lx/2 (i1) is the image of face
i0, so the mass flux through it must be the remapped flux through i0,
F(i1)(y) = F(i0)(y + D) with D = S Lx t
(:func:`gridisc.mesh.shearing.boundary_shift` at ``ctx.clock.t_shift``, the time the state's y
positions stand at: the step's start, or its end once the orbital advection has run). The
kernel's own F(i1), upwinded from the ghost rows, differs from that by the remap's error;
after the kernel the cells of the last row are corrected to the remapped flux,

    F_c = shift_row(F(i0), -D/dy),   Sigma_i1-1 += (F(i1) - F_c) / V_i1-1,

with e scaled by the same factor (the specific energy kept) and F_c recorded as the flux
out through i1. Since ``shift_row`` conserves the row sum, this makes the box's mass exact
(to round-off); energy and momentum are not corrected (vx, vy' and e/Sigma of the last row
are kept, so their totals carry the kernel's boundary mismatch).
"""
from __future__ import annotations

import logging

import numpy as np

from gridisc.io.history import U_ANGMOM
from gridisc.kernels import LazyKernel
from gridisc.physics.base import Operator


log = logging.getLogger(__name__)

OUT = ("mass_out_inner", "mass_out_outer", "j_out_inner", "j_out_outer")


class TransportR(Operator):
    name = "transport_r"
    slot = "transport_r"
    fields = ("sigma", "e", "vr")
    reads = ("sigma", "e", "vphi", "vr")
    writes = ("sigma", "e", "vphi", "vr")
    rate_terms = ("advection_r",)

    def __init__(self, ctx):
        super().__init__(ctx)
        grid = self.grid
        shape = (grid.n, grid.nphi)
        self.has_vphi = "vphi" in ctx.initial
        self._dummy = np.zeros(shape)
        self.inv_dr_c = 1.0 / grid.dr_c
        self.inv_dr_f = 1.0 / grid.dr_f
        self._rows = not grid.is_1d
        if self._rows:      # one window per thread; F_m and F_l at the two edge faces
            from gridisc.kernels.radial import radial_window, transport_radial_rows
            self._kernel = transport_radial_rows
            self.scratch = [radial_window(grid.nphi, ctx.threads), np.zeros((4, grid.nphi))]
        else:               # whole-array scratch: spec, fm, fe, fl, g, mom, jn
            self.scratch = [np.zeros(shape) for _ in range(7)]
            # imported on the first step: the 1D fast path usually replaces it
            self._kernel = LazyKernel("radial", "transport_radial")
            self._zero_row = np.zeros(grid.nphi)
        # the accumulated boundary fluxes, in the order of OUT (an array, so the 1D fast
        # path's kernel adds to them in place)
        self._acc = np.zeros(len(OUT))
        self.sheet = grid.geometry == "sheet"
        # the first face whose vr is transported: grid.face0, unless face i0 is evolved (the
        # sheet) on a grid with fewer than the three ghost rows its momentum flux reads
        self.face0 = grid.face0
        if grid.face0 < grid.i0 + 1 and grid.ng < 3:        # the sheet's Grid has ng = 3
            raise ValueError(f"transport_r: evolving face i0 needs 3 ghost rows, the grid has "
                             f"{grid.ng}")
        if self.sheet:      # the remapped mass flux through x = +Lx/2, and a row of scratch
            from gridisc.mesh.shearing import boundary_shift, shift_row_into
            self._boundary_shift, self._shift_row = boundary_shift, shift_row_into
            self._f_image = np.zeros(grid.nphi)
            self._row = np.zeros(grid.nphi)
            self._flux = np.zeros(grid.nphi + 1)        # the remap's scratch row

    def apply(self, state, dt):
        g = self.grid
        vphi = state["vphi"] if self.has_vphi else self._dummy
        self._kernel(g.r_c, g.r_f, self.inv_dr_c, self.inv_dr_f, g.area_f, g.vol_c, g.vol_f,
                     self.has_vphi, g.omega_frame, dt, g.i0, g.i1, state["sigma"], state["e"],
                     vphi, state["vr"], *self.scratch, self.face0, g.h_c)
        if self.sheet:
            self._close_shearing_flux(state)
        fm_in, fm_out, fl_in, fl_out = self.edge_fluxes()
        # each edge's flux is the one rank's that holds the edge (the first: the inner edge,
        # the last: the outer; one process holds both); read them through self.out
        acc, comm = self._acc, self.ctx.comm
        if comm.first:
            acc[0] -= float(np.sum(fm_in)) * g.dphi
        if comm.last:
            acc[1] += float(np.sum(fm_out)) * g.dphi
        if self.has_vphi:
            if comm.first:
                acc[2] -= float(np.sum(fl_in)) * g.dphi
            if comm.last:
                acc[3] += float(np.sum(fl_out)) * g.dphi

    def _close_shearing_flux(self, state) -> None:
        """The sheet's mass flux through face i1 made the remap of the one through face i0
        (see the module docstring): the last row of Sigma and e corrected, and the edge row of
        F_m(i1) replaced by the remapped flux."""
        g = self.grid
        fm_in, fm_out = self.edge_fluxes()[:2]
        # on MPI ranks face i0 is the first rank's and face i1 the last's
        fm_in = self.ctx.comm.from_first(fm_in)
        if not self.ctx.comm.last:
            return
        d = self._boundary_shift(g.shear, g.lx, g.ly, self.ctx.clock.t_shift)
        f_image, row = self._f_image, self._row
        self._shift_row(fm_in, -d / g.dphi, 0.0, f_image, self._flux)  # F(i1)(y) = F(i0)(y + D)
        i = g.i1 - 1
        sig, e = state["sigma"][i], state["e"][i]
        np.subtract(fm_out, f_image, out=row)
        row *= 1.0 / g.vol_c[i]
        row += sig                       # the corrected Sigma
        e *= row                         # the same factor: e/Sigma kept
        e /= sig
        sig[...] = row
        fm_out[...] = f_image

    @property
    def out(self) -> dict[str, float]:
        """The accumulated boundary fluxes by name (a copy; on many ranks, the inner edge's
        from the first rank and the outer's from the last)."""
        acc = self._acc.tolist()
        inner, outer = self.ctx.comm.edge_values(acc[0::2], acc[1::2])
        return dict(zip(OUT, (inner[0], outer[0], inner[1], outer[1])))

    def line_args(self):
        """The transport stage of the 1D fast path: it adds the boundary fluxes to the same
        accumulators (none on a grid whose face i0 is evolved, the sheet: the fused kernel
        does not evolve it)."""
        if self._rows or self.face0 != self.grid.i0 + 1 or self.sheet:
            return None
        return {"has_vphi": self.has_vphi, "acc": self._acc}

    def edge_fluxes(self):
        """The last step's F_m and F_l (times dt, per unit azimuth) through the faces i0 and
        i1, as rows over phi: (F_m(i0), F_m(i1), F_l(i0), F_l(i1)); F_l is 0 without vphi."""
        g = self.grid
        if self._rows:
            return tuple(self.scratch[1])
        fm, fl = self.scratch[1], self.scratch[3]
        if not self.has_vphi:
            return fm[g.i0], fm[g.i1], self._zero_row, self._zero_row
        return fm[g.i0], fm[g.i1], fl[g.i0], fl[g.i1]

    history_units = {
        "mass_out_inner": ("M_star", "mass out through the inner edge since t = 0"),
        "mass_out_outer": ("M_star", "mass out through the outer edge since t = 0"),
        "j_out_inner": (U_ANGMOM, "angular momentum out through the inner edge since t = 0"),
        "j_out_outer": (U_ANGMOM, "angular momentum out through the outer edge since t = 0")}

    def history(self):
        names = OUT if self.has_vphi else OUT[:2]
        if self.ctx.comm.size > 1:
            return {k: (lambda grid, state, eos, params, k=k: float(self.out[k])) for k in names}
        return {k: (lambda grid, state, eos, params, i=i: float(self._acc[i]))
                for i, k in enumerate(names)}

    def run_state(self):
        return self.out

    def load_run_state(self, values):
        for i, k in enumerate(OUT):
            if k in values:
                self._acc[i] = float(values[k])
