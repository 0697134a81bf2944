"""point_mass: gravity of the central star, GM = 1 in code units.

Continuous: g = -GM r / (r^2 + eps^2)^{3/2} (radial; eps = smoothing length, 0 by default).
Discrete: evaluated exactly at the radial faces r_f where vr lives, once, as the static part
of the face-centred gravity accumulator ``gr`` (which every gravity operator adds to, and
``forces`` applies). No per-step work.

Time-step limit: Omega_K dt <= ``omega_dt`` (0.5 by default) with Omega_K = sqrt(GM / r^3) at
the inner edge, the fastest orbit on the grid. The sound-speed CFL alone lets a cold or
coarsely resolved disc take Omega dt of order unity or more (h0 = 0.002 at 128 x 256 gives
Omega dt ~ 3.6), and the explicit gravity and curvature update then amplifies round-off until
the equilibrium is lost (|dSigma|/Sigma = 0.5 after 10 orbits), while the run looks fine.
Measured on that disc: omega_dt = 1 and 0.5 both keep it to round-off (5e-12, 8e-12); 0.5
leaves a factor 2 of margin. A normal disc (h0 = 0.05) has Omega dt ~ 0.14 and never meets it.
"""
from __future__ import annotations

import dataclasses


from gridisc.errors import ConfigError
from gridisc.config.params import param
from gridisc.physics.base import Operator


@dataclasses.dataclass(frozen=True)
class Params:
    """Point-mass gravity of the central star."""
    gm: float = param(1.0, "G M of the star", unit="G M_star", lo=0.0, lo_open=True)
    smoothing: float = param(0.0, "gravitational smoothing length eps", unit="r0", lo=0.0)
    omega_dt: float = param(0.5, "largest Omega_K dt a step may take (Omega_K at the inner "
                            "edge): the orbital time-step limit", lo=0.0, hi=1.0,
                            lo_open=True)


def point_mass_acceleration(r, gm: float, smoothing: float):
    """g(r) = -GM r / (r^2 + eps^2)^{3/2}, as applied at the radial faces."""
    return -gm * r / (r * r + smoothing ** 2) ** 1.5


def circular_velocity(r, gm: float, smoothing: float):
    """The rotation that balances the star's gravity alone at r: v = sqrt(-r g(r)) =
    sqrt(GM r^2 / (r^2 + eps^2)^{3/2}); sqrt(GM / r) itself (the same bits as before) for
    eps = 0. The scenes' pressureless Keplerian starts use it, so that a smoothing length
    does not start them out of balance (before 2026-12-25 they ignored it)."""
    import numpy as np
    if smoothing == 0.0:
        return np.sqrt(gm / r)
    return np.sqrt(gm * r * r / (r * r + smoothing ** 2) ** 1.5)


class PointMass(Operator):
    name = "point_mass"
    slot = "point_mass"
    Params = Params
    fields = ("gr",)
    writes = ("gr",)
    gravity = True
    per_step = False
    scalar_dt_term = True

    def __init__(self, ctx):
        super().__init__(ctx)
        if self.grid.geometry != "cylindrical":
            raise ConfigError("point_mass needs grid.geometry=cylindrical")
        r = self.grid.rmin
        omega = (self.params.gm / (r * r + self.params.smoothing ** 2) ** 1.5) ** 0.5
        self._max_dt = self.params.omega_dt / omega

    def static_gravity(self, gr, gphi):
        g = point_mass_acceleration(self.grid.r_f[:-1], self.params.gm, self.params.smoothing)
        gr += g[:, None]

    def max_dt(self, state):
        return self._max_dt

    def apply(self, state, dt):
        pass
