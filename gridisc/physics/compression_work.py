"""compression_work: the P dV term of the internal energy equation, done implicitly.

Continuous: de/dt = -P div v = -(gamma-1) e div v.
Discrete (time-centred, Stone & Norman 1992 eq. 43):
    e <- e (1 - dt (gamma-1) div v / 2) / (1 + dt (gamma-1) div v / 2),
with the cell-centred div v = (A_i+1 vr_i+1 - A_i vr_i) / V_i (+ (vphi_j+1 - vphi_j)/(r dphi)
in a 2D scene) from the face velocities after the force and viscosity updates. No time-step limit.

History: ``e_pdv``, the energy compression has added (negative for expansion) since this
process started the run (a restart counts from 0 again): the change of sum e vol_c dphi over
the step, two reductions of e per step.
"""
from __future__ import annotations

from ..kernels.azimuthal import apply_compression_work_2d
from ..kernels.radial import apply_compression_work_radial
from ..kernels.cooling import energy_total, energy_total_serial
from .base import Operator


class CompressionWork(Operator):
    name = "compression_work"
    slot = "compression_work"
    fields = ("e", "vr")
    reads = ("e", "vr", "vphi")
    writes = ("e",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self.work = 0.0
        self._vol = self.grid.vol_c[self.grid.active] * self.grid.dphi
        self._etot = energy_total_serial if self.grid.is_1d else energy_total

    def apply(self, state, dt):
        g = self.grid
        before = self._etot(state["e"], self._vol, g.i0, g.i1)
        fac = 0.5 * dt * (self.eos.gamma - 1.0)
        if not self.ctx.azimuthal:
            apply_compression_work_radial(state["vr"], g.area_f, g.vol_c, fac, g.i0, g.i1,
                                          state["e"])
        else:
            apply_compression_work_2d(state["vr"], state["vphi"], g.area_f, g.vol_c, g.r_c,
                                      g.dphi, fac, g.i0, g.i1, state["e"])
        self.work += self._etot(state["e"], self._vol, g.i0, g.i1) - before

    def history(self):
        """e_pdv: the cumulative compression work (see the module doc)."""
        return {"e_pdv": lambda grid, state, eos, params: self.ctx.comm.sum(self.work)}
