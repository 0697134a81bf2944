"""The State: named float64 arrays ``[i_r, j_phi]`` with radial ghost cells.

Only the fields the active operators and the scene need are allocated. :data:`FIELDS` holds the
core fields as :class:`~gridisc.physics.base.FieldSpec` (centring, parity under a radial
reflection, doc, unit (code units: G = M_star = r0 = 1, t0 = 1/Omega(r0)), whether the
boundaries apply and whether snapshots save them); an
operator that creates a field declares its own spec, and :func:`field_registry` joins them.
"""
from __future__ import annotations

import numpy as np

from gridisc.physics.base import FieldSpec

_U_V = "r0 t0^-1"
FIELDS: dict[str, FieldSpec] = {f.name: f for f in (
    FieldSpec("sigma", "cell", "surface density", units="M_star r0^-2", boundaries=True,
              save=True),
    FieldSpec("e", "cell", "internal energy per unit area", units="M_star t0^-2",
              boundaries=True, save=True),
    FieldSpec("vr", "r_face", "radial velocity, on the inner radial face of the cell",
              parity=-1, units=_U_V, boundaries=True, save=True),
    FieldSpec("vphi", "phi_face", "azimuthal velocity (in the frame), on the inner azimuthal "
              "face of the cell", units=_U_V, boundaries=True, save=True),
    FieldSpec("gr", "r_face", "radial gravitational acceleration at the radial faces (the sum "
              "of every gravity operator)", units="r0 t0^-2"),
    FieldSpec("gphi", "phi_face", "azimuthal gravitational acceleration at the azimuthal faces "
              "(the sum of every gravity operator)", units="r0 t0^-2", needs_2d=True),
)}


def field_registry(operator_classes, params=None) -> dict[str, FieldSpec]:
    """The core fields plus those the given operators create (a name declared twice with
    different specs is an error); ``params``: operator name -> its parameters."""
    from gridisc.physics.base import field_specs
    out = dict(FIELDS)
    for cls in operator_classes:
        for spec in field_specs(cls, (params or {}).get(cls.name)):
            if spec.name in out and out[spec.name] != spec:
                raise ValueError(f"field {spec.name} is declared twice, differently "
                                 f"({cls.name})")
            out[spec.name] = spec
    return out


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
