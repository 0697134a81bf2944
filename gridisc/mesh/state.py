"""The State: named float64 arrays ``[i_r, j_phi]`` with radial ghost cells.

Only the fields the active operators and the scene need are allocated. :data:`FIELDS` holds the
core fields as :class:`~gridisc.mesh.fields.FieldSpec` (centring, parity under a radial
reflection, doc, unit (code units: G = M_star = r0 = 1, t0 = 1/Omega(r0)), whether the
boundaries apply and whether snapshots save them); an
operator that creates a field declares its own spec, and :func:`field_registry` joins them.
"""
from __future__ import annotations

import numpy as np

from gridisc.mesh.fields import FIELDS, FieldSpec


class State(dict):
    """A dict of field name -> array of shape (grid.n, grid.nphi)."""

    def __init__(self, grid, names, specs: dict[str, FieldSpec] | None = None):
        super().__init__()
        self.grid = grid
        self.specs = specs if specs is not None else FIELDS
        for name in names:
            if name not in self.specs:
                raise KeyError(f"unknown field {name!r}")
            self[name] = np.zeros((grid.n, grid.nphi))

    @property
    def evolved(self) -> dict[str, np.ndarray]:
        """The fields the boundary conditions apply to (the evolved ones), in a fixed order."""
        return {k: v for k, v in self.items() if self.specs[k].boundaries}

    @property
    def saved(self) -> dict[str, np.ndarray]:
        return {k: v for k, v in self.items() if self.specs[k].save}

    def active(self, name: str) -> np.ndarray:
        return self[name][self.grid.active]

    def copy_evolved(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.evolved.items()}

    def restore(self, saved: dict[str, np.ndarray]) -> None:
        for k, v in saved.items():
            self[k][...] = v
