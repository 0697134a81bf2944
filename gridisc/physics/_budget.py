"""An operator's energy budget: the cumulative change of e it makes, per cell.

Used by ``artificial_viscosity`` and ``compression_work`` when their ``budget`` switch is on:
their kernels add each cell's change of e, e_new - e_old, to the operator's saved, evolved cell
field in the pass that makes it (so it is restored on a restart and on a retried step, and
costs no copy and no extra pass). An operator with two passes (the viscosity: radial, then
azimuthal) adds each pass's change, so a cell heated by both gets two roundings where a single
e_final - e_initial would have one (an ulp each; the field stays a diagnostic). The history
column of the same name is its total over the disc, sum field vol_c dphi (through the
communicator).
"""
from __future__ import annotations

import numpy as np

from gridisc.mesh.fields import FieldSpec


def budget_field(name: str, doc: str) -> FieldSpec:
    return FieldSpec(name, centring="cell", units="M_star t0^-2", doc=doc, boundaries=True,
                     save=True, needs_2d=True)


class EnergyBudget:
    """The budget field of one operator: ``kernel_args(state)`` for its kernels, ``history``."""

    def __init__(self, op, field: str):
        g = op.grid
        self.op, self.field = op, field
        self.on = op.ctx.azimuthal and op.params.budget      # the field exists in 2D only
        self._dummy = np.zeros((0, 0))
        # the rings' volumes of the whole grid (gathered in ring order on many ranks)
        self._vol = op.ctx.comm.gather_rows(g.vol_c[g.active] * g.dphi)

    def kernel_args(self, state) -> tuple:
        """(budget, acc) for a kernel that does acc += e_new - e_old itself: the field when
        the budget is on, else a dummy it never touches."""
        if self.on:
            return True, state[self.field]
        return False, self._dummy

    def history(self) -> dict:
        if not self.on:
            return {}
        comm, field, vol = self.op.ctx.comm, self.field, self._vol
        # ring sums (gathered in ring order), then weighted by the ring's cell volume: no
        # whole-grid temporary
        return {field: lambda grid, state, eos, params:
                float(vol @ comm.gather_rows(state[field][grid.active].sum(axis=1)))}
