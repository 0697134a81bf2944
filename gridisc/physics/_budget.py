"""An operator's energy budget: the cumulative change of e it makes, per cell.

Used by ``artificial_viscosity`` and ``compression_work`` when their ``budget`` switch is on:
before the operator's kernels, e is copied; after them, e - e_before is added to the operator's
saved, evolved cell field (so it is restored on a restart and on a retried step). The history
column of the same name is its total over the disc, sum field vol_c dphi (through the
communicator). Cost: a copy of e and one pass per step, only when asked.
"""
from __future__ import annotations

import numpy as np

from ..kernels.cooling import add_change, add_change_p
from .base import FieldSpec


def budget_field(name: str, doc: str) -> FieldSpec:
    return FieldSpec(name, centring="cell", units="M_star t0^-2", doc=doc, boundaries=True,
                     save=True, needs_2d=True)


class EnergyBudget:
    """``start(e)`` before the operator's kernels, ``end(state)`` after them."""

    def __init__(self, op, field: str):
        g = op.grid
        self.op, self.field = op, field
        self.on = op.ctx.azimuthal and op.params.budget      # the field exists in 2D only
        self._before = np.zeros((g.n, g.nphi) if self.on else (0, 0))
        self._add = add_change if g.is_1d else add_change_p
        self._vol = g.vol_c[g.active] * g.dphi

    def start(self, e) -> None:
        if self.on:
            np.copyto(self._before, e)

    def end(self, state) -> None:
        if self.on:
            g = self.op.grid
            self._add(state["e"], self._before, g.i0, g.i1, state[self.field])

    def history(self) -> dict:
        if not self.on:
            return {}
        comm, field, vol = self.op.ctx.comm, self.field, self._vol
        return {field: lambda grid, state, eos, params:
                comm.sum(float(np.sum(state[field][grid.active] * vol[:, None])))}
