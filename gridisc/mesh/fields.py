"""Field specs and centrings: where each field lives on the staggered mesh, its parity,
unit and doc, and the core fields every scene has (:data:`FIELDS`)."""
from __future__ import annotations

import dataclasses

CENTRINGS = ("cell", "r_face", "phi_face")
"""Where a field lives: ``cell`` (r_c, phi_c); ``r_face`` (the inner radial face r_f, phi_c:
vr, gr); ``phi_face`` (r_c, the inner azimuthal face phi_f: vphi, gphi). The one vocabulary of
the boundaries (radially a ``r_face`` field is face-centred, the others cell-centred) and the
snapshots."""


@dataclasses.dataclass(frozen=True)
class FieldSpec:
    """A field of the State: its centring, parity under a radial reflection, doc, unit, whether
    the boundary conditions apply to it (it is evolved), whether snapshots save it, and whether
    it exists only in 2D scenes."""
    name: str
    centring: str
    doc: str
    parity: int = +1
    units: str = ""
    boundaries: bool = False
    save: bool = False
    needs_2d: bool = False          # allocated only in a 2D scene (an azimuthal transport)
    # a cumulative counter a snapshot made before the field existed lacks: a restart starts
    # it at this value (None: the snapshot must hold the field)
    restart_default: float | None = None

    def __post_init__(self):
        if self.centring not in CENTRINGS:
            raise ValueError(f"field {self.name}: centring {self.centring!r} is not one of "
                             f"{', '.join(CENTRINGS)}")
        if self.parity not in (-1, 1):
            raise ValueError(f"field {self.name}: parity must be +1 or -1")

    @property
    def radial_centring(self) -> str:
        """``face`` for fields on the radial faces, else ``cell`` (for the boundaries)."""
        return "face" if self.centring == "r_face" else "cell"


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


def field_specs(cls, params=None) -> list[FieldSpec]:
    """The fields an operator class creates (with these parameters): the FieldSpecs of its
    ``fields_for``."""
    return [f for f in cls.fields_for(params) if isinstance(f, FieldSpec)]


def field_registry(operator_classes, params=None) -> dict[str, FieldSpec]:
    """The core fields plus those the given operators create (a name declared twice with
    different specs is an error); ``params``: operator name -> its parameters."""
    out = dict(FIELDS)
    for cls in operator_classes:
        for spec in field_specs(cls, (params or {}).get(cls.name)):
            if spec.name in out and out[spec.name] != spec:
                raise ValueError(f"field {spec.name} is declared twice, differently "
                                 f"({cls.name})")
            out[spec.name] = spec
    return out
