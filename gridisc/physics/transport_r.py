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
"""
from __future__ import annotations

import numpy as np

from gridisc.io.history import U_ANGMOM
from gridisc.kernels.radial import radial_window, transport_radial, transport_radial_rows
from gridisc.physics.base import Operator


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
            self.scratch = [radial_window(grid.nphi, ctx.threads), np.zeros((4, grid.nphi))]
        else:               # whole-array scratch: spec, fm, fe, fl, g, mom, jn
            self.scratch = [np.zeros(shape) for _ in range(7)]
            self._zero_row = np.zeros(grid.nphi)
        self.out = dict.fromkeys(("mass_out_inner", "mass_out_outer", "j_out_inner",
                                  "j_out_outer"), 0.0)

    def apply(self, state, dt):
        g = self.grid
        vphi = state["vphi"] if self.has_vphi else self._dummy
        kernel = transport_radial_rows if self._rows else transport_radial
        kernel(g.r_c, g.r_f, self.inv_dr_c, self.inv_dr_f, g.area_f, g.vol_c, g.vol_f,
               self.has_vphi, g.omega_frame, dt, g.i0, g.i1, state["sigma"], state["e"],
               vphi, state["vr"], *self.scratch)
        fm_in, fm_out, fl_in, fl_out = self.edge_fluxes()
        out, comm = self.out, self.ctx.comm
        out["mass_out_inner"] -= comm.sum(float(np.sum(fm_in))) * g.dphi
        out["mass_out_outer"] += comm.sum(float(np.sum(fm_out))) * g.dphi
        if self.has_vphi:
            out["j_out_inner"] -= comm.sum(float(np.sum(fl_in))) * g.dphi
            out["j_out_outer"] += comm.sum(float(np.sum(fl_out))) * g.dphi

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
        names = list(self.out) if self.has_vphi else ["mass_out_inner", "mass_out_outer"]
        return {k: (lambda grid, state, eos, params, k=k: self.out[k]) for k in names}

    def run_state(self):
        return dict(self.out)

    def load_run_state(self, values):
        self.out.update({k: float(v) for k, v in values.items() if k in self.out})
