"""compression_work: the P dV term of the internal energy equation, done implicitly.

Continuous: de/dt = -P div v = -(gamma-1) e div v.
Discrete (time-centred, Stone & Norman 1992 eq. 43):
    e <- e (1 - dt (gamma-1) div v / 2) / (1 + dt (gamma-1) div v / 2),
with the cell-centred div v = (A_i+1 vr_i+1 - A_i vr_i) / V_i (+ (vphi_j+1 - vphi_j)/(r dphi)
in a 2D scene) from the face velocities after the force and viscosity updates. No time-step limit.

History (2D scenes): ``e_pdv``, the total energy compression has added (negative for expansion) since
t = 0: the sum of the cell field ``e_pdv`` (cumulative change of e per step, per area; saved,
restored on a restart and a retried step) times vol_c dphi. Cost: a copy of e and one pass.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..kernels.azimuthal import apply_compression_work_2d
from ..kernels.radial import apply_compression_work_radial
from ..kernels.cooling import add_change, add_change_p
from ..params import param
from .base import FieldSpec, Operator


@dataclasses.dataclass(frozen=True)
class Params:
    """Compression (P dV) work."""
    budget: bool = param(False, "accumulate the energy it adds, per cell (field e_pdv, history "
                         "e_pdv; 2D scenes; costs a copy and a pass of e per step)")


class CompressionWork(Operator):
    name = "compression_work"
    slot = "compression_work"
    Params = Params
    fields = ("e", "vr",
              FieldSpec("e_pdv", centring="cell", units="M_star t0^-2",
                        doc="cumulative internal energy per area added by compression work "
                        "(negative: expansion)", boundaries=True, save=True, needs_2d=True))

    @classmethod
    def fields_for(cls, params):
        return cls.fields if params is not None and params.budget else cls.fields[:2]
    reads = ("e", "vr", "vphi")
    writes = ("e",)

    def __init__(self, ctx):
        super().__init__(ctx)
        self._vol = self.grid.vol_c[self.grid.active] * self.grid.dphi
        self._add = add_change if self.grid.is_1d else add_change_p
        self._count = self.ctx.azimuthal and self.params.budget    # 2D, when asked
        g = self.grid
        self._before = np.zeros((g.n, g.nphi) if self._count else (0, 0))

    def apply(self, state, dt):
        g = self.grid
        if self._count:
            np.copyto(self._before, state["e"])
        fac = 0.5 * dt * (self.eos.gamma - 1.0)
        if not self.ctx.azimuthal:
            apply_compression_work_radial(state["vr"], g.area_f, g.vol_c, fac, g.i0, g.i1,
                                          state["e"])
        else:
            apply_compression_work_2d(state["vr"], state["vphi"], g.area_f, g.vol_c, g.r_c,
                                      g.dphi, fac, g.i0, g.i1, state["e"])
        if self._count:
            self._add(state["e"], self._before, g.i0, g.i1, state["e_pdv"])

    def history(self):
        """e_pdv: the cumulative compression work (see the module doc)."""
        if not self._count:
            return {}
        return {"e_pdv": lambda grid, state, eos, params:
                self.ctx.comm.sum(float(np.sum(state["e_pdv"][grid.active]
                                               * self._vol[:, None])))}
