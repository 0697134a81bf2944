"""Nonlinear entropy test (Rice et al. 2014, Sect. 4): a density step in a Keplerian ring drives a shock.

r in [0.5, 1.5] with uniform spacing; Sigma = 1 for r < r_jump and sigma_out outside; isentropic
P = K Sigma^gamma with K = cs0^2 / gamma (cs0 = adiabatic sound speed where Sigma = 1, so
H/r = 0.05 at r = 1); vr = 0; vphi = sqrt(GM / r). The pressure step launches a shock outward
and a rarefaction inward; the shock raises the entropy of the gas it crosses. Correct shock
heating is the point of the test: too little artificial viscosity (q < 1) under-heats.

Results at tmax:
- ``max_entropy_change``: max over the grid of |s - s0|/s0, s = P/Sigma^gamma (the paper's
  measure; dominated by a spike at the contact discontinuity);
- ``entropy_change_integral``: the integral of |s - s0|/s0 dr;
- ``shock_radius``: the outermost radius where P reaches ``shock_threshold`` times the
  undisturbed outer pressure (linear interpolation between cells);
- ``entropy_change_at_r<r>``: |s - s0|/s0 interpolated at each of ``probe_radii``, inside the
  shocked shell between the contact and the shock, where it converges cleanly.

Measured with the ZEUS solver at nr = 1000 (`python -m gridisc problem=shock q=<q>`):

| q | max_entropy_change | entropy_change_integral | entropy_change_at_r1.125 | shock_radius |
| --- | --- | --- | --- | --- |
| 0 | 0.0393 | 0.00161 | 0.0287 | 1.1359 |
| 0.5 | 0.0770 | 0.00334 | 0.0246 | 1.1385 |
| 1.41 | 0.206 | 0.0104 | 0.104 | 1.1422 |
| 2 | 0.233 | 0.0113 | 0.112 | 1.1426 |

q = 0.5 deposits 3.1 times less entropy than q = 1.41 (the integral), as Rice et al. found.
"""
from __future__ import annotations

import dataclasses
import math
import numpy as np

from gridisc.errors import ConfigError
from gridisc.scene import param
from gridisc.analysis.entropy import entropy_change, entropy_measures

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
ANALYSIS_ONLY = ("probe_radii", "shock_threshold")     # may change on a restart


@dataclasses.dataclass(frozen=True)
class Params:
    """The density-step shock test."""
    cs0: float = param(0.05, "adiabatic sound speed where Sigma = 1", unit="r0 Omega0",
                       lo=0.0, lo_open=True)
    sigma_out: float = param(0.1, "surface density outside r_jump (1 inside)",
                             lo=0.0, lo_open=True)
    r_jump: float = param(1.0, "radius of the density step", unit="r0")
    probe_radii: tuple[float, ...] = param((1.115, 1.125, 1.135),
                                           "radii behind the shock where the entropy change "
                                           "is reported", unit="r0")
    shock_threshold: float = param(2.0, "the shock is where P first exceeds this many times "
                                   "the undisturbed outer pressure", lo=1.0, lo_open=True)


DEFAULTS = {"grid.rmin": 0.5, "grid.rmax": 1.5, "grid.nr": 1000, "grid.spacing": "uniform",
            "run.tmax": 2.2, "eos.gamma": 1.4, "boundary.inner": "reflecting",
            "boundary.outer": "reflecting"}


def validate(cfg):
    p, g = cfg.get("shock"), cfg.grid
    if not g.rmin < p.r_jump < g.rmax:
        raise ConfigError(f"shock: r_jump={p.r_jump:g} is outside the grid ({g.rmin:g}, "
                          f"{g.rmax:g}): there would be no density step to drive a shock")


def initial_state(grid, params, eos, ctx):
    r = grid.r_c
    gm = ctx.gm
    sigma = np.where(r < params.r_jump, 1.0, params.sigma_out)
    k = params.cs0 ** 2 / eos.gamma
    return {"sigma": sigma, "p": k * sigma ** eos.gamma, "vr": np.zeros_like(grid.r_vr),
            "vphi": np.sqrt(gm / r) - grid.omega_frame * r}     # Keplerian, in the frame


def _shock_radius(r: np.ndarray, p: np.ndarray, threshold: float) -> float:
    """Outermost r where p crosses ``threshold`` * p[-1], scanning inwards; NaN if none."""
    p_thr = threshold * p[-1]
    above = np.nonzero(p > p_thr)[0]
    if above.size == 0:
        return math.nan
    i = above[-1]
    if i + 1 >= r.size:
        return float(r[-1])
    f = (p[i] - p_thr) / (p[i] - p[i + 1])
    return float(r[i] + f * (r[i + 1] - r[i]))


def analyse(sol, params, memo):
    s0 = params.cs0 ** 2 / sol.gamma
    out = entropy_measures(sol, s0)
    out["shock_radius"] = _shock_radius(sol.r, np.mean(sol.p, axis=1), params.shock_threshold)
    ds = entropy_change(sol, s0)
    for rp in params.probe_radii:
        out[f"entropy_change_at_r{rp:g}"] = float(np.interp(rp, sol.r, ds))
    return out
