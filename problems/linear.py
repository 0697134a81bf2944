"""Linear entropy test (Rice et al. 2014, Sect. 4): a small radial-velocity pulse in a uniform Keplerian ring.

r in [0.5, 1.5] with uniform spacing; Sigma = 1, P = K = cs0^2/gamma everywhere; vphi =
sqrt(GM/r) (the smoothed star's circular speed with point_mass.smoothing); vr = amp
exp(-(r - 1)^2 / width). The pulse splits into two sound waves; the flow is
smooth, so any entropy change is numerical. amp = 0 is an exact discrete equilibrium of the ZEUS
scheme (uniform pressure, Keplerian rotation balanced to round-off).

Results at tmax: ``max_entropy_change`` (max |s - s0|/s0 with s = P/Sigma^gamma),
``entropy_change_integral`` (its integral over r) and ``max_abs_vr``.

The premise has two limits, and a note says when a run is past one (since 2026-12-25; before,
``amp=1``, Mach 20, read ``max_entropy_change`` 21 as the scheme's error under ok):

- ``linear_note``: each of the pulse's two waves carries vr/2 at or above the sound speed
  (amp >= 2 cs0: no small perturbation), or they steepen into shocks before the run's end:
  in a simple wave the speed u + c grows with u at the rate (gamma + 1)/2, so
  the steepest slope (amp/2) sqrt(2/w) e^(-1/2) of the Gaussian breaks at about
  t_break = 2 / ((gamma + 1) (amp/2) sqrt(2/w) e^(-1/2)) (planar; the ring's curvature and
  rotation change it a little). The defaults give t_break = 6.1 against tmax = 2.2. Past it
  the entropy change includes real shock heating.
- ``pulse_note``: the pulse's width sqrt(w) spans fewer than ``_MIN_PULSE_CELLS`` cells, so the
  grid does not hold it (the convergence below starts at 3.2 cells, nr = 100).

Measured: amp = 0 keeps max |s - s0|/s0 ~ 7e-15 and max |vr| ~ 1e-15 at t = 2.2, nr = 1000.
With q = 0 the error falls about as dr: max |s - s0|/s0 = 1.6e-3, 6.0e-4, 1.8e-4, 6.1e-5
at nr = 100, 300, 1000, 3000.
"""
from __future__ import annotations

import dataclasses
import math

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


#: the pulse_note's limit: sqrt(width) over the cell width (the measured convergence, in
#: the docstring, holds from 3.2 cells; below 2 the pulse is a grid-scale spike)
_MIN_PULSE_CELLS = 2.0


def _breaking_time(amp: float, width: float, gamma: float) -> float:
    """About when the pulse's waves steepen into shocks (the docstring's t_break; inf for
    amp = 0)."""
    slope = 0.5 * abs(amp) * math.sqrt(2.0 / width) * math.exp(-0.5)
    return math.inf if slope == 0.0 else 2.0 / ((gamma + 1.0) * slope)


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
    t_break = _breaking_time(params.amp, params.width, sol.gamma)
    mach = 0.5 * abs(params.amp) / params.cs0
    if mach >= 1.0:
        out["linear_note"] = (f"not linear: each of the pulse's two waves carries vr/2 = "
                              f"{mach:.2g} x the sound speed (amp={params.amp:g}, "
                              f"cs0={params.cs0:g}), no small perturbation: the entropy change "
                              f"includes real shock heating, not only the scheme's error; "
                              f"lower amp")
    elif sol.t > t_break:
        out["linear_note"] = (f"not linear: the pulse (amp={params.amp:g}, {mach:.2g} of the "
                              f"sound speed in each wave) steepens into shocks at about t = "
                              f"{t_break:.3g}, before t = {sol.t:g}: the entropy change "
                              f"includes real shock heating, not only the scheme's error; "
                              f"lower amp (or tmax), or widen the pulse")
    cells = math.sqrt(params.width) / float(np.max(sol.dr))
    if cells < _MIN_PULSE_CELLS:
        out["pulse_note"] = (f"the pulse's width sqrt(w) spans {cells:.2g} cells (fewer than "
                             f"{_MIN_PULSE_CELLS:g}): the grid does not resolve it; raise nr or "
                             f"width")
    return out
