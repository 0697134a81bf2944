"""transport_r: second-order van Leer upwind radial transport (ZEUS consistent transport).

Continuous: dU/dt + (1/r) d(r U vr)/dr = 0 for U = Sigma, e, the inertial angular momentum
Sigma r (vphi + Omega_frame r), and the radial
momentum Sigma vr. Discrete: see :func:`gridisc.kernels.radial.transport_radial`. Mass, energy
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

from ..kernels.radial import transport_radial, transport_radial_p
from .base import Operator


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
        self.scratch = [np.zeros(shape) for _ in range(7)]
        self.has_vphi = "vphi" in ctx.initial
        self._dummy = np.zeros(shape)
        self.inv_dr_c = 1.0 / grid.dr_c
        self.inv_dr_f = 1.0 / grid.dr_f
        self._kernel = transport_radial if grid.is_1d else transport_radial_p
        self.out = dict.fromkeys(("mass_out_inner", "mass_out_outer", "j_out_inner",
                                  "j_out_outer"), 0.0)

    def apply(self, state, dt):
        g = self.grid
        vphi = state["vphi"] if self.has_vphi else self._dummy
        self._kernel(g.r_c, g.r_f, self.inv_dr_c, self.inv_dr_f, g.area_f, g.vol_c, g.vol_f,
                     self.has_vphi, g.omega_frame, dt, g.i0, g.i1, state["sigma"], state["e"],
                     vphi, state["vr"], *self.scratch)
        fm, fl = self.scratch[1], self.scratch[3]
        out, comm = self.out, self.ctx.comm
        out["mass_out_inner"] -= comm.sum(float(np.sum(fm[g.i0]))) * g.dphi
        out["mass_out_outer"] += comm.sum(float(np.sum(fm[g.i1]))) * g.dphi
        if self.has_vphi:
            out["j_out_inner"] -= comm.sum(float(np.sum(fl[g.i0]))) * g.dphi
            out["j_out_outer"] += comm.sum(float(np.sum(fl[g.i1]))) * g.dphi

    def history(self):
        names = list(self.out) if self.has_vphi else ["mass_out_inner", "mass_out_outer"]
        return {k: (lambda grid, state, eos, params, k=k: self.out[k]) for k in names}

    def run_state(self):
        return dict(self.out)

    def load_run_state(self, values):
        self.out.update({k: float(v) for k, v in values.items() if k in self.out})
