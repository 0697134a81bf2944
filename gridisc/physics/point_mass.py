"""point_mass: gravity of the central star, GM = 1 in code units.

Continuous: g = -GM r / (r^2 + eps^2)^{3/2} (radial; eps = smoothing length, 0 by default).
Discrete: evaluated exactly at the radial faces r_f where vr lives, once, as the static part
of the face-centred gravity accumulator ``gr`` (which every gravity operator adds to, and
``forces`` applies). No per-step work, no time-step limit.
"""
from __future__ import annotations

import dataclasses


from ..errors import ConfigError
from ..params import param
from .base import Operator


@dataclasses.dataclass(frozen=True)
class Params:
    """Point-mass gravity of the central star."""
    gm: float = param(1.0, "G M of the star", unit="G M_star", lo=0.0, lo_open=True)
    smoothing: float = param(0.0, "gravitational smoothing length eps", unit="r0", lo=0.0)


def point_mass_acceleration(r, gm: float, smoothing: float):
    """g(r) = -GM r / (r^2 + eps^2)^{3/2}, as applied at the radial faces."""
    return -gm * r / (r * r + smoothing ** 2) ** 1.5


class PointMass(Operator):
    name = "point_mass"
    slot = "point_mass"
    Params = Params
    fields = ("gr",)
    writes = ("gr",)
    gravity = True
    per_step = False

    def __init__(self, ctx):
        super().__init__(ctx)
        if self.grid.geometry != "cylindrical":
            raise ConfigError("point_mass needs grid.geometry=cylindrical")

    def static_gravity(self, gr, gphi):
        g = point_mass_acceleration(self.grid.r_f[:-1], self.params.gm, self.params.smoothing)
        gr += g[:, None]

    def apply(self, state, dt):
        pass
