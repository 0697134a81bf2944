"""Nonlinear entropy test (Rice et al. 2014, Sect. 4): a density step in a Keplerian ring drives a shock.

r in [0.5, 1.5] with uniform spacing; Sigma = 1 for r < r_jump and sigma_out outside; isentropic
P = K Sigma^gamma with K = cs0^2 / gamma (cs0 = adiabatic sound speed where Sigma = 1, so
H/r = 0.05 at r = 1); vr = 0; vphi = sqrt(GM / r) (the smoothed star's circular speed with
point_mass.smoothing). The pressure step launches a shock outward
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
  coarse to hold the shocked shell: nr <= 60 at the defaults), and when a wave has reached the
  outer edge (the last cell's pressure 0.1 % off the undisturbed one: the shock at the wall or
  reflected, tmax >~ 10 at the defaults);
- ``contact_radius``: the contact discontinuity, the radius inside which the mass is the mass
  first inside ``r_jump`` (exact while no mass crosses the inner edge; NaN, with a
  ``contact_note``, once the rarefaction reaches an inner edge that lets mass through), and
  ``contact_width``, its smeared zone on the |Delta s| profile (from where |Delta s| falls to
  1 % of the shell's peak inside it, or to the scheme's error there if that is higher, at
  least 3 cells each side; NaN, with a ``contact_note``, when the zone reaches the shock);
- ``entropy_change_at_r<r>``: (s - s0)/s0, signed (negative where the entropy fell),
  interpolated at each of ``probe_radii``, inside the shocked shell between the contact and
  the shock, where it converges cleanly; ``probes_resolved`` false, with a ``probe_note``,
  when a probe lies inside the contact, on its smeared zone, less than 2 cells behind the
  shock or ahead of it (a weak or slow shock, a step moved by ``r_jump``, or a coarse grid),
  or when the shock or the contact is not found;
- ``timestep_note`` (ZEUS at q < 1): the heating is then not converged in the time step.
  The weak viscosity leaves much of it to the scheme's own dissipation, which grows as the
  Courant number falls, so every entropy measure depends on ``run.cfl`` (and on output
  times, which cut a step short).

Measured with the ZEUS solver at nr = 1000 (at the default cfl = 0.5) (`python -m gridisc problem=shock q=<q>`):

| q | max_entropy_change | entropy_change_integral | signed integral | entropy_change_at_r1.125 | shock_radius |
| --- | --- | --- | --- | --- | --- |
| 0 | 0.0393 | 0.00161 | -0.00134 | -0.0287 | 1.1356 |
| 0.5 | 0.0770 | 0.00334 | 0.00333 | 0.0246 | 1.1383 |
| 1.41 | 0.206 | 0.0104 | 0.0104 | 0.104 | 1.1420 |
| 2 | 0.233 | 0.0113 | 0.0113 | 0.112 | 1.1423 |

q = 0.5 deposits 3.1 times less entropy than q = 1.41 (the integral), as Rice et al. found,
at cfl = 0.5; at cfl = 0.05 it is 1.5 times less (nr = 3000: 0.0066 against 0.0102);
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
from gridisc.physics.point_mass import circular_velocity
from gridisc.analysis.entropy import entropy_change, entropy_measures, signed_entropy_change

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
ANALYSIS_ONLY = ("probe_radii", "shock_level")     # may change on a restart


def VERDICTS(params):
    """The boolean results a bracket can take (docs/sweeps.md): every probe's own, by its
    radius, and all of them together."""
    return ("probes_resolved", *(_probe_result(rp) for rp in params.probe_radii))


def _probe_result(rp: float) -> str:
    return f"probe_resolved_at_r{rp:g}"


_ENTROPY_FALL = 0.1   # entropy_note: when this share of the |ds| integral is entropy that fell
# a wave: a pressure this far (relative) from the undisturbed one; the front's foot, and a
# wave at an edge (the undisturbed state holds to ~1e-13 at the defaults, t = 2.2)
_UNDISTURBED = 1e-3
# a weak step's shock foot: 5 % of the initial pressure jump (the shocked shell holds about
# half of it; the scheme's ripples ahead of the front are below 1 % of it at nr = 1000)
_WEAK_FOOT = 0.05
# the shock is taken to have reached the outer wall once the slowest it can be, the outer
# gas's sound speed, brings it this many cells from it
_EDGE_CELLS = 3
_CONTACT_TAIL = 0.01      # the contact's smeared zone ends where |ds| is 1 % of the shell's
_CONTACT_MIN_CELLS = 3    # ... and spans at least this many cells on each side
_FLOOR_GAP = 20           # the error floor from the unshocked cells this far inside it
_SHOCK_CELLS = 2          # a probe at least this many cells behind the shock


@dataclasses.dataclass(frozen=True)
class Params:
    """The density-step shock test."""
    cs0: float = param(0.05, "adiabatic sound speed where Sigma = 1", unit="r0 Omega0",
                       lo=0.0, lo_open=True)
    sigma_out: float = param(0.1, "surface density outside r_jump (1 inside; below 1, so "
                             "that the shock the analysis follows runs outwards)",
                             lo=0.0, lo_open=True, hi=1.0, hi_open=True)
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
    if not g.rmin < g.rmax:         # said as itself, not as r_jump outside the grid
        raise ConfigError(f"grid.rmax={g.rmax:g} must exceed grid.rmin={g.rmin:g}")
    if not g.rmin < p.r_jump < g.rmax:
        raise ConfigError(f"shock: r_jump={p.r_jump:g} is outside the grid ({g.rmin:g}, "
                          f"{g.rmax:g}): there would be no density step to drive a shock")
    keys = [f"entropy_change_at_r{rp:g}" for rp in p.probe_radii]
    if len(set(keys)) < len(keys):
        # each probe's result is named by its radius to 6 figures: two that print alike
        # shared one key, and one value was lost (before 2026-12-25)
        twice = sorted({k for k in keys if keys.count(k) > 1})
        raise ConfigError(f"shock: probe_radii {_xs(p.probe_radii)} name the same result twice "
                          f"({', '.join(twice)}: radii equal to 6 figures): give distinct "
                          f"radii")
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
            "vphi": circular_velocity(r, gm, ctx.smoothing) - grid.omega_frame * r}   # in the frame


def _disturbed(p_in: float, p_out: float) -> float:
    """The relative pressure change that marks gas a wave has reached: 1e-3
    (``_UNDISTURBED``), or 5 % of the initial jump (p_in - p_out) / p_out where that is
    smaller (a weak step, whose whole wave is below 1e-3; the edges' checks used the fixed
    1e-3 before 2026-12-25, and a weak shock reflected off the outer wall at tmax = 12 read
    1.432 with its probes resolved)."""
    if not math.isfinite(p_in):
        return _UNDISTURBED
    return min(_UNDISTURBED, _WEAK_FOOT * (p_in - p_out) / p_out)


def _shock_radius(r: np.ndarray, p: np.ndarray, p_out: float, level: float,
                  r_jump: float = -math.inf, p_in: float = math.inf) -> float:
    """The shock: the outermost pressure front, where p falls through p_out + ``level``
    (p_peak - p_out) (linear interpolation between cells). p_out is the undisturbed outer
    pressure (the initial state's, not the last cell's, which waves reach later), p_peak the
    post-shock pressure where the front levels off (walking inwards from its foot, the
    outermost cell above p_out by 1e-3, while p rises by more than 1 % of p - p_out a cell).
    The shocked shell lies outside the initial step ``r_jump`` (the contact moves out behind
    the shock), the rarefaction inside: a front that has not levelled off by then has no
    post-shock state on the grid, and the radius is NaN (the shell unresolved: a smeared
    front runs straight into the rarefaction; at nr <= 60 here, where the walk went on to
    0.97 against 1.14 before 2026-12-25). NaN too when no cell is above p_out, and when a
    wave has reached the outer edge, |p[-1] - p_out| > 1e-3 p_out (or 5 % of a weak jump,
    :func:`_disturbed`; analyse also when c_out t from r_jump reaches it) (the shock at the wall, or
    reflected off it: the outermost front is then no longer the shock; before 2026-12-25
    the last cell centre, 1.4995, at tmax = 12, and a reflected wave, 1.439, at tmax = 20).
    Before 2026-12-25 it was first where p crossed 2 p[-1], which for a jump below 2
    (sigma_out >= 0.3, or late times) found the rarefaction instead of the shock.
    The foot's threshold is 1e-3 of p_out, or 5 % of the initial jump (p_in - p_out) where
    that is smaller (a weak step: at sigma_out = 0.999 the whole jump is 1.4e-3 of p_out,
    the shocked shell's 0.7e-3, and the 1e-3 foot lay in the rarefaction, inside r_jump:
    0.972 against 1.109 before 2026-12-25); a foot inside r_jump is no shock (NaN)."""
    rel = _disturbed(p_in, p_out)
    if abs(p[-1] - p_out) > rel * p_out:                # a wave at the outer edge
        return math.nan
    above = np.nonzero(p > p_out * (1.0 + rel))[0]
    if above.size == 0:
        return math.nan
    foot = int(above[-1])
    if r[foot] < r_jump:            # the front found is the rarefaction's, not a shock's
        return math.nan
    if foot + 1 >= r.size:          # (the edge check above has caught it)
        return math.nan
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


def _contact_radius(r_f: np.ndarray, vol: np.ndarray, sigma: np.ndarray, m0: float,
                    geometry: str) -> tuple[float, int]:
    """(r_c, k): the radius inside which the mass is m0, and the cell k holding it. With
    V_i the cell volumes per unit azimuth (``Solution.vol``; the factor cancels in the mass
    coordinate), M_j = sum_{i<j} Sigma_i V_i and M_k <= m0 < M_{k+1}, mass spread
    evenly over the cell's volume: r_c = sqrt(r_f[k]^2 + 2 (m0 - M_k) / Sigma_k)
    (cylindrical) or r_f[k] + (m0 - M_k) / Sigma_k (planar). (nan, -1) when m0 is not inside
    the grid's mass."""
    m = np.concatenate(([0.0], np.cumsum(sigma * vol)))
    k = int(np.searchsorted(m, m0, side="right")) - 1
    if not 0 <= k < sigma.size:
        return math.nan, -1
    dm = (m0 - m[k]) / sigma[k]
    rc = math.sqrt(r_f[k] ** 2 + 2.0 * dm) if geometry == "cylindrical" else r_f[k] + dm
    return float(rc), k


def _contact_zone(r: np.ndarray, ds: np.ndarray, rc: float, k: int, r_shock: float,
                  dr: float) -> tuple[float, float]:
    """(lo, hi): the contact's smeared zone, measured on the profile a = |Delta s / s0|.
    Inside the contact the gas was never shocked (a = 0 exactly; the scheme's error there is
    ~2e-4, 0.1 % of the shell's a at the defaults), outside it is the shell's a. With
    a_peak = max a over the shell (rc < r_i < r_shock) and the error floor a_err = twice the
    90th percentile of a over the unshocked cells more than ``_FLOOR_GAP`` cells inside the
    contact (the scheme's own error there): lo = r_j, j the first cell inwards from the
    contact's cell k with a_j <= max(1 % of a_peak, a_err) (``_CONTACT_TAIL``: the smearing's
    tail to 1 % of the jump, or to the error where a weak shell's 1 % is below it: at
    sigma_out = 0.5 the 1 % walk ran deep into the rarefaction, to 0.93, before 2026-12-25
    afternoon); hi = the largest of r_m (m: walking outwards from k while a_{m+1} > a_m, the
    first maximum, where a has climbed to the shell's value), 2 rc - lo (the smearing
    reaches as far out as in) and rc + 3 dr (``_CONTACT_MIN_CELLS``; lo at most rc - 3 dr
    likewise). Measured at nr = 1000, defaults: ZEUS 1.0635 .. 1.0789 about rc = 1.0712,
    HLLC 1.0645 .. 1.0777. A zone that reaches the shock (hi >= r_shock) is the caller's to
    report: the shell then holds no gas clear of the contact."""
    a = np.abs(ds)
    shell = (r > rc) & (r < r_shock)
    peak = float(np.max(a[shell])) if np.any(shell) else 0.0
    inner = a[:max(k - _FLOOR_GAP, 0)]
    err = 2.0 * float(np.percentile(inner, 90)) if inner.size else 0.0
    level = max(_CONTACT_TAIL * peak, err)
    j = k
    while j > 0 and a[j] > level:
        j -= 1
    m = k
    while m + 1 < r.size and r[m + 1] < r_shock and a[m + 1] > a[m]:
        m += 1
    lo = min(float(r[j]), rc - _CONTACT_MIN_CELLS * dr)
    hi = max(float(r[m]), 2.0 * rc - float(r[j]), rc + _CONTACT_MIN_CELLS * dr)
    return lo, hi


def _xs(xs) -> str:
    return ", ".join(f"{x:g}" for x in xs)


def analyse(sol, params, memo):
    s0 = params.cs0 ** 2 / sol.gamma
    out = entropy_measures(sol, s0)
    p_out = s0 * params.sigma_out ** sol.gamma       # the undisturbed outer and inner
    p_in = s0                                        # pressures (Sigma = sigma_out, 1)
    p_mean = np.mean(sol.p, axis=1)
    out["shock_radius"] = _shock_radius(sol.r, p_mean, p_out, params.shock_level,
                                        params.r_jump, p_in)
    level = _disturbed(p_in, p_out)
    # a shock outruns the sound speed of the gas ahead of it (at rest; c^2 = cs0^2
    # sigma_out^(gamma - 1), isentropic): past the time that brings even an acoustic front
    # to the wall, the shock has reached it, whatever the profile left behind (a weak one
    # leaving through an outflow edge at tmax = 12 read 1.494 before 2026-12-25)
    c_out = params.cs0 * params.sigma_out ** (0.5 * (sol.gamma - 1.0))
    wall = sol.r_f[-1] - _EDGE_CELLS * (sol.r_f[-1] - sol.r_f[-2])
    # (on a grid of a few cells no cell lies between the step's cell and the edge cells:
    # there the sound front says nothing, and the pressure's own test and the unresolved
    # shell's note below speak; nr = 5, 6 had read "a wave has reached the outer edge" at
    # 0.99981. The step's cell k holds r_jump, or is the one inside it at a face)
    k_step = int(np.searchsorted(sol.r_f, params.r_jump)) - 1
    clear = sol.r.size - _EDGE_CELLS > k_step + 1
    outer_hit = abs(p_mean[-1] - p_out) > level * p_out or \
        (clear and params.r_jump + c_out * sol.t >= wall)
    if outer_hit:
        out["shock_radius"] = math.nan
        out["shock_note"] = (f"a wave has reached the outer edge (the last cell's pressure is "
                             f"{p_mean[-1] / p_out:.6g} times the undisturbed one at "
                             f"t = {sol.t:g}, and the outer gas's sound speed alone carries "
                             f"a front from r_jump to r = "
                             f"{params.r_jump + c_out * sol.t:.4g}): the shock is at the wall or reflected off it, "
                             f"the outermost front is no longer the shock, and shock_radius "
                             f"is NaN (lower tmax, or widen the grid)")
    elif not math.isfinite(out["shock_radius"]) and np.any(p_mean > p_out * (1.0 + level)):
        out["shock_note"] = (f"the pressure front does not level off outside the initial "
                             f"step (r_jump = {params.r_jump:g}): the shocked shell is not "
                             f"resolved at nr = {sol.r.size}, and shock_radius is NaN "
                             f"(raise nr)")
    # the contact: the Lagrangian surface of the initial step, from the mass inside it
    # (the transport conserves mass, so it is exact while no mass crossed the inner edge)
    inner = sol.config.boundary.inner if sol.config is not None else "reflecting"
    # (the rarefaction's change at the inner edge, against p_in: the same 1e-3, or 5 % of
    # a weak step's jump)
    inner_hit = abs(p_mean[0] - p_in) > min(_UNDISTURBED, _WEAK_FOOT * (p_in - p_out) / p_in) \
        * p_in
    vol = sol.vol
    m0 = float(np.sum(vol[sol.r < params.r_jump]))          # Sigma = 1 inside r_jump
    rc, kc = _contact_radius(sol.r_f, vol, np.mean(sol.sigma, axis=1), m0, sol.geometry)
    if inner_hit and inner != "reflecting":
        rc, kc = math.nan, -1
        out["contact_note"] = (f"the rarefaction has reached the inner edge (the first cell's "
                               f"pressure is {p_mean[0] / p_in:.4g} times the undisturbed "
                               f"one at t = {sol.t:g}) and boundary.inner = {inner} lets mass "
                               f"cross it: the mass inside the contact is not known, and "
                               f"contact_radius is NaN (lower tmax, or a reflecting inner "
                               f"boundary)")
    elif inner_hit:
        out["contact_note"] = (f"the rarefaction has reached the inner edge (the first cell's "
                               f"pressure is {p_mean[0] / p_in:.4g} times the undisturbed "
                               f"one at t = {sol.t:g}) and is reflected there: contact_radius "
                               f"still holds, as no mass crosses the reflecting boundary")
    out["contact_radius"] = rc
    widths = np.diff(sol.r_f)
    r_s = out["shock_radius"]
    if math.isfinite(r_s) and math.isfinite(rc):
        zone = _contact_zone(sol.r, entropy_change(sol, s0), rc, kc, r_s, float(widths[kc]))
        if zone[1] >= r_s:
            out["contact_note"] = (f"the contact's smeared zone (r = {zone[0]:.4g} .. "
                                   f"{zone[1]:.4g} about {rc:.4g}) reaches the shock at "
                                   f"{r_s:.4g}: the shell holds no gas clear of the contact "
                                   f"at nr = {sol.r.size} (a weak shock, or a coarse grid), "
                                   f"and contact_width is NaN (raise nr)")
            zone = (math.nan, math.nan)
    else:
        zone = (math.nan, math.nan)
    out["contact_width"] = zone[1] - zone[0]
    # the signed change: the |s - s0| measures above count a fall in entropy (a scheme
    # without shock capturing, q = 0, cools the shocked gas) as if it were heating
    signed = signed_entropy_change(sol, s0)
    for rp in params.probe_radii:
        out[f"entropy_change_at_r{rp:g}"] = float(np.interp(rp, sol.r, signed))
    out["entropy_change_signed_integral"] = float(np.sum(signed * sol.dr))
    out["min_entropy_change"] = float(np.min(signed))
    fell = float(np.sum(np.maximum(-signed, 0.0) * sol.dr))
    if fell > _ENTROPY_FALL * out["entropy_change_integral"] and fell > 1e-12:
        av = sol.config.get("artificial_viscosity") if sol.config is not None else None
        scheme = (f"q={av.q:g}" if av is not None else       # HLLC has no q (before
                  f"solver={sol.config.run.solver}" if sol.config is not None  # 2026-12-25:
                  else "its solver")                         # an AttributeError)
        out["entropy_note"] = (f"{fell / out['entropy_change_integral']:.0%} of "
                               f"entropy_change_integral is entropy that fell (s < s0, down to "
                               f"{out['min_entropy_change']:.2g}; no shock does that: the "
                               f"scheme's own error, {scheme}), "
                               f"which the |s - s0| measures count as heating; the signed "
                               f"integral is {out['entropy_change_signed_integral']:.3g}")
    out.update(_timestep_note(sol))
    out.update(_probe_verdict(params, r_s, rc, zone, params.r_jump, sol.r_f, outer_hit))
    return out


def _timestep_note(sol) -> dict:
    """The docstring's ``timestep_note``: ZEUS at q below
    :data:`gridisc.analysis.entropy.Q_STEP_CONVERGED`, where the viscosity does not set the
    shock's heating alone: the scheme's own dissipation does much of it, and that grows as
    the Courant number C falls (as an upwind transport's does where its limiter drops to
    donor cell, |v| dr (1 - C) / 2: at q = 0 the shocked gas is cooled at cfl = 0.5 and
    heated at 0.05), so the entropy measures depend on run.cfl, and on an output time that
    cuts a step short."""
    from gridisc.analysis.entropy import Q_STEP_CONVERGED, STEP_DEPENDENCE, step_dependent_q
    q = step_dependent_q(sol.config)
    if q is None:
        return {}
    return {"timestep_note": (f"at q = {q:g} (< {Q_STEP_CONVERGED:g}) the shock's heating is "
                              f"not converged in the time step: the weak viscosity leaves "
                              f"much of it to the scheme's own dissipation, which grows as "
                              f"the Courant number falls, so the entropy measures depend on "
                              f"run.cfl (= {sol.config.run.cfl:g} here) and on output times "
                              f"that cut a step short ({STEP_DEPENDENCE}): give the cfl with "
                              f"them, or compare two")}


def _probe_verdict(params, r_s, rc, zone, r_jump, r_f, outer_hit) -> dict:
    """:func:`_probes_judged`, and each probe's own ``probe_resolved_at_r<rp>`` (one probe
    too near the shock makes ``probes_resolved`` false while the others measure the shell:
    before 2026-12-25 the study's report dropped them all)."""
    out = _probes_judged(params, r_s, rc, zone, r_jump, r_f, outer_hit)
    bad = out.pop("_unresolved", None)
    for rp in params.probe_radii:
        out[_probe_result(rp)] = (out["probes_resolved"] is True or
                                  (bad is not None and rp not in bad))
    return out


def _probes_judged(params, r_s, rc, zone, r_jump, r_f, outer_hit) -> dict:
    """probes_resolved: every probe r_p inside the shocked shell, clear of the contact's
    smeared zone and of the shock, zone_hi < r_p <= r_shock - 2 dr_shock (dr_shock the
    width of the cell holding the shock); otherwise false, with a probe_note naming the
    probes and why (before 2026-12-25 only r_p <= r_jump and r_p ahead of the shock were
    caught, and probes on the smeared contact, or inside it, were called resolved). None
    with no probe (``probe_radii=``: nothing to resolve; it read true before 2026-12-25)."""
    if not params.probe_radii:
        return {"probes_resolved": None}
    if not math.isfinite(r_s):
        why = ("a wave has reached the outer edge (shock_radius is NaN)" if outer_hit else
               "no shock was found, or its shell is unresolved (shock_radius is NaN)")
        return {"probes_resolved": False,
                "probe_note": f"{why}: the probes measure no shocked gas we can place"}
    if not math.isfinite(rc):
        return {"probes_resolved": False,
                "probe_note": "the contact is not known (contact_radius is NaN, see "
                              "contact_note): no probe can be placed in the shocked shell"}
    if not all(math.isfinite(z) for z in zone):
        return {"probes_resolved": False,
                "probe_note": "the contact's smeared zone reaches the shock (contact_width "
                              "is NaN, see contact_note): no probe lies in a shell clear "
                              "of both"}
    widths = np.diff(r_f)
    dr = float(widths[min(int(np.searchsorted(r_f, r_s)), len(widths)) - 1])
    lo, hi = zone
    inside = [rp for rp in params.probe_radii if rp <= lo]
    smeared = [rp for rp in params.probe_radii if lo < rp <= hi]
    ahead = [rp for rp in params.probe_radii if rp > r_s - _SHOCK_CELLS * dr]
    why = []
    if inside:
        # the gas inside the initial step, moved out with the contact: the rarefaction or
        # the undisturbed inner disc (before 2026-12-25 only r_p <= r_jump was caught: at
        # r_jump = 1.07 the default probes read ~2e-4 and were called resolved)
        why.append(f"the probe(s) at r = {_xs(inside)} lie inside the contact discontinuity "
                   f"(at {rc:.4g}: where the gas inside the initial step r_jump = {r_jump:g} "
                   f"has moved to), in gas the shock never crossed")
    if smeared:
        why.append(f"the probe(s) at r = {_xs(smeared)} lie on the contact's smeared zone "
                   f"(r = {lo:.4g} .. {hi:.4g} about the contact at {rc:.4g}), where the "
                   f"shell's entropy is mixed with the unshocked gas's")
    if ahead:
        why.append(f"the probe(s) at r = {_xs(ahead)} lie less than {_SHOCK_CELLS} cells "
                   f"behind the shock (at {r_s:.4g}, dr = {dr:.3g}) or ahead of it")
    if why:
        return {"probes_resolved": False, "_unresolved": set(inside + smeared + ahead),
                "probe_note": "; ".join(why) + f": they do not measure the shocked shell "
                              f"(between {hi:.4g} and {r_s - _SHOCK_CELLS * dr:.4g}; raise nr, "
                              f"or move probe_radii)"}
    return {"probes_resolved": True}
