"""Linear entropy test (Rice et al. 2014, Sect. 4): a small radial-velocity pulse in a uniform Keplerian ring.

r in [0.5, 1.5] with uniform spacing; Sigma = 1, P = K = cs0^2/gamma everywhere; vphi =
sqrt(GM/r) (the smoothed star's circular speed with point_mass.smoothing); vr = amp
exp(-(r - 1)^2 / width). The pulse splits into two sound waves; the flow is
smooth, so any entropy change is numerical. amp = 0 is an exact discrete equilibrium of the ZEUS
scheme (uniform pressure, Keplerian rotation balanced to round-off).

Results at tmax: ``max_entropy_change`` (max |s - s0|/s0 with s = P/Sigma^gamma),
``entropy_change_integral`` (its integral over r) and ``max_abs_vr``.

Measured: amp = 0 keeps max |s - s0|/s0 ~ 7e-15 and max |vr| ~ 1e-15 at t = 2.2, nr = 1000.
With q = 0 the error falls about as dr: max |s - s0|/s0 = 1.6e-3, 6.0e-4, 1.8e-4, 6.1e-5
at nr = 100, 300, 1000, 3000.
"""
from __future__ import annotations

import dataclasses
import numpy as np

from gridisc.scene import param
from gridisc.physics.point_mass import circular_velocity
from gridisc.analysis.entropy import entropy_measures

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
VERDICTS = ()      # no boolean result: a bracket has no predicate here (docs/sweeps.md)


@dataclasses.dataclass(frozen=True)
class Params:
    """The linear sound-pulse test."""
    amp: float = param(0.01, "amplitude of the radial-velocity pulse (0: equilibrium)",
                       unit="r0 Omega0")
    width: float = param(0.001, "w in vr = amp exp(-(r-1)^2 / w)", unit="r0^2",
                         lo=0.0, lo_open=True)
    cs0: float = param(0.05, "adiabatic sound speed", unit="r0 Omega0", lo=0.0, lo_open=True)


DEFAULTS = {"grid.rmin": 0.5, "grid.rmax": 1.5, "grid.nr": 1000, "grid.spacing": "uniform",
            "run.tmax": 2.2, "eos.gamma": 1.4, "boundary.inner": "reflecting",
            "boundary.outer": "reflecting"}


def initial_state(grid, params, eos, ctx):
    r = grid.r_c
    k = params.cs0 ** 2 / eos.gamma
    rv = grid.r_vr
    return {"sigma": np.ones_like(r), "p": np.full_like(r, k),
            "vr": params.amp * np.exp(-(rv - 1.0) ** 2 / params.width),
            "vphi": circular_velocity(r, ctx.gm, ctx.smoothing)
            - grid.omega_frame * r}     # Keplerian (smoothed), in the frame


def analyse(sol, params, memo):
    out = entropy_measures(sol, params.cs0 ** 2 / sol.gamma)
    out["max_abs_vr"] = float(np.max(np.abs(sol.vr)))
    return out
