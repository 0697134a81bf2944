"""Nonlinear entropy test (Rice et al. 2014, Sect. 4): a density step in a Keplerian ring drives a shock.

r in [0.5, 1.5] with uniform spacing; Sigma = 1 for r < r_jump and sigma_out outside; isentropic
P = K Sigma^gamma with K = cs0^2 / gamma (cs0 = adiabatic sound speed where Sigma = 1, so
H/r = 0.05 at r = 1); vr = 0; vphi = sqrt(GM / r). The pressure step launches a shock outward
and a rarefaction inward; the shock raises the entropy of the gas it crosses. Correct shock
heating is the point of the test: too little artificial viscosity (q < 1) under-heats.

Results at tmax:
- ``max_entropy_change``: max over the grid of |s - s0|/s0, s = P/Sigma^gamma (the paper's
  measure; a narrow peak next to the contact discontinuity);
- ``entropy_change_integral``: the integral of |s - s0|/s0 dr;
- ``entropy_change_signed_integral`` and ``min_entropy_change``: the same without the absolute
  value, and its minimum: the |.| measures count entropy that fell (s < s0, which no shock
  does; q = 0 cools the shocked gas) as heating, and an ``entropy_note`` says so when that is
  more than 10 % of the integral;
- ``shock_radius``: the outermost pressure front, where P falls through ``shock_level`` (1/2)
  of its jump over the undisturbed outer pressure (linear interpolation between cells); NaN,
  with a ``shock_note``, when the front does not level off outside ``r_jump`` (a grid too
  coarse to hold the shocked shell: nr <= 60 at the defaults);
- ``entropy_change_at_r<r>``: |s - s0|/s0 interpolated at each of ``probe_radii``, inside the
  shocked shell between the contact and the shock, where it converges cleanly;
  ``probes_resolved`` false, with a ``probe_note``, when a probe lies less than 2 cells
  behind the shock or ahead of it (a weak or slow shock, or a coarse grid).

Measured with the ZEUS solver at nr = 1000 (`python -m gridisc problem=shock q=<q>`):

| q | max_entropy_change | entropy_change_integral | signed integral | entropy_change_at_r1.125 | shock_radius |
| --- | --- | --- | --- | --- | --- |
| 0 | 0.0393 | 0.00161 | -0.00134 | 0.0287 | 1.1356 |
| 0.5 | 0.0770 | 0.00334 | 0.00333 | 0.0246 | 1.1383 |
| 1.41 | 0.206 | 0.0104 | 0.0104 | 0.104 | 1.1420 |
| 2 | 0.233 | 0.0113 | 0.0113 | 0.112 | 1.1423 |

q = 0.5 deposits 3.1 times less entropy than q = 1.41 (the integral), as Rice et al. found;
q = 0 lowers it (its max is a fall, Delta s / s0 = -0.039, and it says so in its
entropy_note). The shock radii are the front's middle (before 2026-12-25, where P crossed
twice the last cell's: 1.1359, 1.1385, 1.1422, 1.1426).
"""
from __future__ import annotations

import dataclasses
import math
import numpy as np

from gridisc.errors import ConfigError
from gridisc.scene import param
from gridisc.analysis.entropy import entropy_change, entropy_measures

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
ANALYSIS_ONLY = ("probe_radii", "shock_level")     # may change on a restart
_ENTROPY_FALL = 0.1   # entropy_note: when this share of the |ds| integral is entropy that fell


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
    shock_level: float = param(0.5, "the shock is where P, outwards, falls through this "
                               "fraction of its jump over the undisturbed outer pressure (0.5: "
                               "the middle of the front)", lo=0.0, hi=1.0, lo_open=True,
                               hi_open=True)


DEFAULTS = {"grid.rmin": 0.5, "grid.rmax": 1.5, "grid.nr": 1000, "grid.spacing": "uniform",
            "run.tmax": 2.2, "eos.gamma": 1.4, "boundary.inner": "reflecting",
            "boundary.outer": "reflecting"}


def validate(cfg):
    p, g = cfg.get("shock"), cfg.grid
    if not g.rmin < p.r_jump < g.rmax:
        raise ConfigError(f"shock: r_jump={p.r_jump:g} is outside the grid ({g.rmin:g}, "
                          f"{g.rmax:g}): there would be no density step to drive a shock")
    off = [rp for rp in p.probe_radii if not g.rmin < rp < g.rmax]
    if off:
        raise ConfigError(f"shock: probe_radii {', '.join(f'{x:g}' for x in off)} outside "
                          f"the grid ({g.rmin:g}, {g.rmax:g}): a probe there would read the "
                          f"edge cell's value")


def initial_state(grid, params, eos, ctx):
    r = grid.r_c
    gm = ctx.gm
    sigma = np.where(r < params.r_jump, 1.0, params.sigma_out)
    k = params.cs0 ** 2 / eos.gamma
    return {"sigma": sigma, "p": k * sigma ** eos.gamma, "vr": np.zeros_like(grid.r_vr),
            "vphi": np.sqrt(gm / r) - grid.omega_frame * r}     # Keplerian, in the frame


def _shock_radius(r: np.ndarray, p: np.ndarray, p_out: float, level: float,
                  r_jump: float = -math.inf) -> float:
    """The shock: the outermost pressure front, where p falls through p_out + ``level``
    (p_peak - p_out) (linear interpolation between cells). p_out is the undisturbed outer
    pressure (the initial state's, not the last cell's, which waves reach later), p_peak the
    post-shock pressure where the front levels off (walking inwards from its foot, the
    outermost cell above p_out by 1e-3, while p rises by more than 1 % of p - p_out a cell).
    The shocked shell lies outside the initial step ``r_jump`` (the contact moves out behind
    the shock), the rarefaction inside: a front that has not levelled off by then has no
    post-shock state on the grid, and the radius is NaN (the shell unresolved: a smeared
    front runs straight into the rarefaction; at nr <= 60 here, where the walk went on to
    0.97 against 1.14 before 2026-12-25). NaN too when no cell is above p_out; the outer
    edge when the front has reached it. Before 2026-12-25 it was first where p crossed
    2 p[-1], which for a jump below 2 (sigma_out >= 0.3, or late times) found the
    rarefaction instead of the shock."""
    above = np.nonzero(p > p_out * (1.0 + 1e-3))[0]
    if above.size == 0:
        return math.nan
    foot = int(above[-1])
    if foot + 1 >= r.size:
        return float(r[-1])
    k = foot
    # up the front while it still rises by more than 1 % of the jump so far a cell: the
    # post-shock state starts where it levels off (a plateau, or a maximum), not at the
    # inner state a monotone profile would lead on to through the rarefaction
    while k > 0 and p[k - 1] - p[k] > 0.01 * (p[k] - p_out):
        if r[k - 1] < r_jump:       # still rising at the initial step: no shocked shell
            return math.nan
        k -= 1
    p_mid = p_out + level * (p[k] - p_out)
    j = k + int(np.nonzero(p[k:foot + 1] > p_mid)[0][-1])
    f = (p[j] - p_mid) / (p[j] - p[j + 1])
    return float(r[j] + f * (r[j + 1] - r[j]))


def analyse(sol, params, memo):
    s0 = params.cs0 ** 2 / sol.gamma
    out = entropy_measures(sol, s0)
    p_out = params.cs0 ** 2 / sol.gamma * params.sigma_out ** sol.gamma
    p_mean = np.mean(sol.p, axis=1)
    out["shock_radius"] = _shock_radius(sol.r, p_mean, p_out, params.shock_level,
                                        params.r_jump)
    if not math.isfinite(out["shock_radius"]) and np.any(p_mean > p_out * (1.0 + 1e-3)):
        out["shock_note"] = (f"the pressure front does not level off outside the initial "
                             f"step (r_jump = {params.r_jump:g}): the shocked shell is not "
                             f"resolved at nr = {sol.r.size}, and shock_radius is NaN "
                             f"(raise nr)")
    ds = entropy_change(sol, s0)
    for rp in params.probe_radii:
        out[f"entropy_change_at_r{rp:g}"] = float(np.interp(rp, sol.r, ds))
    # the signed change: the |s - s0| measures above count a fall in entropy (a scheme
    # without shock capturing, q = 0, cools the shocked gas) as if it were heating
    signed = np.mean(sol.p / sol.sigma ** sol.gamma / s0 - 1.0, axis=1)
    out["entropy_change_signed_integral"] = float(np.sum(signed * sol.dr))
    out["min_entropy_change"] = float(np.min(signed))
    fell = float(np.sum(np.maximum(-signed, 0.0) * sol.dr))
    if fell > _ENTROPY_FALL * out["entropy_change_integral"] and fell > 1e-12:
        out["entropy_note"] = (f"{fell / out['entropy_change_integral']:.0%} of "
                               f"entropy_change_integral is entropy that fell (s < s0, down to "
                               f"{out['min_entropy_change']:.2g}; no shock does that: the "
                               f"scheme's own error, q={sol.config.artificial_viscosity.q:g}), "
                               f"which the |s - s0| measures count as heating; the signed "
                               f"integral is {out['entropy_change_signed_integral']:.3g}")
    # the cell width at the shock (a log grid's cells grow outwards)
    widths = np.diff(sol.r_f)
    r_s = out["shock_radius"]
    dr = float(widths[min(int(np.searchsorted(sol.r_f, r_s)), len(widths)) - 1]) \
        if math.isfinite(r_s) else float(widths[-1])
    ahead = [rp for rp in params.probe_radii if rp > out["shock_radius"] - 2.0 * dr]
    # inside the initial step the gas was never shocked (the rarefaction, or the undisturbed
    # inner disc): before 2026-12-25 such probes read ~1e-15 and were called resolved
    inside = [rp for rp in params.probe_radii if rp <= params.r_jump]
    if inside and math.isfinite(out["shock_radius"]) and not ahead:
        out["probes_resolved"] = False
        out["probe_note"] = (f"the probe(s) at r = {', '.join(f'{x:g}' for x in inside)} lie "
                             f"inside the initial step r_jump = {params.r_jump:g}, in gas the "
                             f"shock never crossed: they measure no shocked gas (move "
                             f"probe_radii between r_jump and the shock)")
    elif ahead or not math.isfinite(out["shock_radius"]):
        out["probes_resolved"] = False
        out["probe_note"] = (f"the probe(s) at r = {', '.join(f'{x:g}' for x in ahead)} lie "
                             f"less than 2 cells behind the shock (at {out['shock_radius']:.4g}, "
                             f"dr = {dr:.3g}) or ahead of it: they measure no shocked gas "
                             f"(raise nr, or move probe_radii)") if ahead else \
            ("no shock was found, or its shell is unresolved (shock_radius is NaN): the "
             "probes measure no shocked gas")
    else:
        out["probes_resolved"] = True
    return out
