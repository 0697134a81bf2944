"""The fragmentation scene's diagnostics and verdict: its history quantities, what each
snapshot records (radial profiles, the band alphas, the resolution, the fragment tracker),
and the verdict of :func:`verdict` (fragmented, quasi-steady, resolved). The scene
(``problems/fragmentation.py``) declares the disc; this module judges it.
"""
from __future__ import annotations

import functools
import math

import numpy as np

# noise=0: the results' seed_note (and the scene's warning at the start)
UNSEEDED_NOTE = ("noise=0: the disc is an axisymmetric equilibrium whose only seed is "
                 "round-off, so whether and when it fragments is set by the round-off's "
                 "growth, not by beta alone; seed it with noise > 0 (the default is 0.01)")


@functools.lru_cache(maxsize=2)
def _sg_field(grid_section, sg_params):
    """The self-gravity field the diagnostics use: the operator's (same grid and parameters),
    built once per run's grid; its h is set to the operator's current one at each output."""
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import SelfGravityField
    return SelfGravityField(Grid.from_config(grid_section), sg_params)


def diagnostic_field(sol):
    """(field, grid) with the softening the operator uses now (it follows h with adapt_every),
    or (None, None) without self-gravity."""
    cfg = sol.config
    if cfg is None or "self_gravity" not in cfg.physics:
        return None, None
    sg = cfg.self_gravity
    field = _sg_field(cfg.grid, sg)        # the run's grid and parameters (h as configured)
    h = sol.attrs.get("self_gravity_h", sg.h)
    if field.h != h:
        field.set_h(h)
    return field, field.grid



# -- history (f(grid, state, eos, params) -> float, on the full ghost-inclusive state) -------

def ring_history(grid, state, eos, params):
    """(q_min, sigma_contrast, alpha_reyn, alpha_grav) from one pass over the state
    (:func:`gridisc.kernels.diagnostics.ring_stats`: the ring means of
    :mod:`gridisc.analysis.disc_diagnostics`, whose numpy functions give the same numbers
    from a snapshot). In numpy these took 25 ms of a 512 x 1024 history row."""
    from gridisc.analysis.disc_diagnostics import (alphas_from_means, band_mean_rings,
                                                   toomre_q_means)
    from gridisc.kernels.diagnostics import ring_stats
    out = np.empty((5, grid.n))
    g_phi = state.get("g_sg_phi_c")        # 0 on a 1D grid (absent without self-gravity)
    has_g = g_phi is not None
    g_r = state["g_sg_r_c"] if has_g else state["sigma"]
    ring_stats(state["sigma"], state["e"], state["vr"], state["vphi"], g_r,
               g_phi if has_g else state["sigma"], has_g, grid.i0, grid.i1, out)
    s, e_mean, s_max, t_reyn, gg = out[:, grid.i0:grid.i1]
    r, gm = grid.r_c_active, params.m_star
    a_re, a_gr = alphas_from_means(r, s, e_mean, t_reyn, gg, eos.gamma, gm)
    area = grid.vol_c[grid.active] * 2.0 * math.pi
    q = toomre_q_means(r, s, e_mean, eos.gamma, gm)
    return (float(np.min(q)), float(np.max(s_max / s)),
            band_mean_rings(r, area, s, a_re, params.band_lo, params.band_hi),
            band_mean_rings(r, area, s, a_gr, params.band_lo, params.band_hi))


def mdot(grid, state, face, sign):
    """Mass flux out of the grid through radial face ``face`` (sign: -1 inner, +1 outer)."""
    sf = 0.5 * (state["sigma"][face - 1] + state["sigma"][face])
    return float(sign * np.sum(sf * state["vr"][face]) * grid.r_f[face] * grid.dphi)


HISTORY = {
    ("q_min", "sigma_contrast", "alpha_reyn", "alpha_grav"): ring_history,
    "mdot_inner": lambda grid, state, eos, params: mdot(grid, state, grid.i0, -1.0),
    "mdot_outer": lambda grid, state, eos, params: mdot(grid, state, grid.i1, 1.0),
}

HISTORY_UNITS = {
    "q_min": ("1", "minimum over rings of the Toomre Q of the ring means"),
    "sigma_contrast": ("1", "max over the disc of Sigma / <Sigma>_phi"),
    "alpha_reyn": ("1", "Reynolds alpha, mass-weighted over the band"),
    "alpha_grav": ("1", "gravitational alpha, mass-weighted over the band"),
    "mdot_inner": ("M_star t0^-1", "mass outflow rate through the inner edge"),
    "mdot_outer": ("M_star t0^-1", "mass outflow rate through the outer edge"),
}

# -- outputs and the verdict ----------------------------------------------------------------

def detector_params(params):
    from gridisc.analysis.fragments import DetectorParams
    return DetectorParams(threshold=params.clump_threshold,
                          bound_threshold=params.clump_bound_threshold,
                          contour=params.clump_contour, min_cells=params.clump_min_cells,
                          bound_orbits=params.bound_orbits,
                          match_radius=params.clump_match_radius)


def output_diagnostics(sol, params, memo, t_orbit):
    """At a snapshot: the radial profiles it saves; the band alphas, the resolution and the
    fragment tracker in the memo. ``t_orbit``: the outer orbit (code time)."""
    from gridisc.analysis.disc_diagnostics import (alpha_profiles, band_mean, sigma_contrast,
                                                   toomre_q_rings)
    gamma, gm = sol.gamma, sol.gm
    e = sol.p / (gamma - 1.0)
    g_r = g_phi = None
    field, grid = diagnostic_field(sol)
    eps_hat = getattr(field, "eps_hat", 0.0)
    if field is not None:
        full = np.zeros((grid.n, grid.nphi))
        full[grid.active] = sol.sigma
        g_r, g_phi = field.compute_centres(full)
    a_re, a_gr = alpha_profiles(sol.r, sol.sigma, e, sol.vr, sol.vphi, g_r, g_phi, gamma, gm)
    q = toomre_q_rings(sol.r, sol.sigma, e, gamma, gm)
    area = 0.5 * (sol.r_f[1:] ** 2 - sol.r_f[:-1] ** 2) * 2.0 * math.pi
    row = [sol.t, band_mean(sol.r, area, sol.sigma, a_re, params.band_lo, params.band_hi),
           band_mean(sol.r, area, sol.sigma, a_gr, params.band_lo, params.band_hi),
           float(np.min(q)), sigma_contrast(sol.sigma)]
    memo.setdefault("series", []).append(row)
    n_h = _ring_cells_per_h(sol, e)
    memo.setdefault("resolution", []).append([sol.t, *_cells_per_h(n_h, q, sol.r, params)])
    memo.setdefault("frozen", []).append(
        [sol.t, frozen_share(sol.r, area, sol.sigma.mean(axis=1), a_re + a_gr,
                             (n_h < FROZEN_CELLS_PER_H) & (q < params.q_active),
                             params.band_lo, params.band_hi)])
    cooling = _cooling_row(sol, e, params)
    if cooling is not None:
        memo.setdefault("cooling", []).append(cooling)
    profiles = {"sigma_mean": sol.sigma.mean(axis=1), "q": q, "alpha_reyn": a_re,
                "alpha_grav": a_gr}
    _track(sol, params, memo, e, eps_hat, t_orbit)
    return profiles


def _cooling_row(sol, e, params):
    """[t, cooled, withheld, floor mass fraction, nr] of the alpha band at this output: the band
    totals of beta_cooling's cell counters e_cooled and e_floor (energy, sum x vol dphi) and
    the fraction of the band's mass in cells at a temperature floor (e <= the floor's e/Sigma
    times Sigma, to 1e-9), and the grid's ring count (a regrid splits the counters over
    finer cells, so the band's totals may jump where the band edge cuts a coarse cell: the
    verdict takes differences only between rows of one grid); None without beta cooling."""
    from gridisc.physics.beta_cooling import floor_specific_energy, has_floor
    cf = sol.cell_fields
    if "e_cooled" not in cf:
        return None
    nphi = sol.sigma.shape[1]
    vol = 0.5 * (sol.r_f[1:] ** 2 - sol.r_f[:-1] ** 2) * (2.0 * math.pi / nphi)
    band = (sol.r >= params.band_lo) & (sol.r <= params.band_hi)
    cooled = float(np.sum(cf["e_cooled"][band] * vol[band, None]))
    held = float(np.sum(cf["e_floor"][band] * vol[band, None])) if "e_floor" in cf else 0.0
    p = sol.config.beta_cooling
    frac = 0.0
    if has_floor(p) and sol.initial is not None:
        ini = sol.initial
        spec = floor_specific_energy(p, sol.r, ini.p / (sol.gamma - 1.0), ini.sigma, sol.gamma)
        at = e[band] <= (1.0 + 1e-9) * spec[band, None] * sol.sigma[band]
        m = sol.sigma[band] * vol[band, None]
        frac = float(np.sum(m[at]) / np.sum(m))
    return [sol.t, cooled, held, frac, float(sol.sigma.shape[0])]


#: the cooling done may fall short of the nominal beta cooling by this much before the
#: verdict says so: the floors are the only limiter, and 3 % is within the settled alpha's
#: own scatter (a shortfall above it changes which beta the run measures)
COOLING_SHORTFALL = 0.03
#: quasi-steady needs alpha_mean within this factor of the alpha the cooling done implies:
#: Gammie's balance holds for the resolved stress; at 2-4 cells per H the stresses measured
#: were 0.5-0.9 of it (docs/fragmentation.md), a run further off is not in thermal balance
QUASI_STEADY_ALPHA_FACTOR = 2.0


def gammie_alpha(gamma, beta, q_shear=1.5):
    """Gammie's (2001) thermal balance: the stress T = q alpha Sigma c_s^2 heats at q Omega T
    and beta cooling removes Sigma c_s^2 Omega / (gamma (gamma-1) beta), so alpha =
    1 / (q^2 gamma (gamma-1) beta), 4 / (9 gamma (gamma-1) beta) for the Keplerian q = 3/2
    (written so, times (9/4) / q^2, which is exactly 1 there). Without shear (q = 0) the
    stress heats nothing and no alpha balances the cooling: infinite."""
    if q_shear == 0:
        return math.inf
    return 4.0 / (9.0 * gamma * (gamma - 1.0) * beta) * (2.25 / q_shear ** 2)


#: where the cooling is judged, as the notes say it: (the region, the flow), by scene
REGION = {"disc": ("the alpha band", "beta-cooled disc"), "sheet": ("the box", "beta-cooled sheet")}


def cooling_verdict(memo, t_settle, t_end, beta, gamma, q_shear=1.5, body="disc"):
    """The cooling actually done in the alpha band (the sheet's box: ``body``) over the
    settled interval, against the nominal beta cooling (done + what a floor withheld): its
    fraction, the effective beta (beta / fraction), Gammie's alpha for that cooling
    (alpha_cooling; shear parameter ``q_shear``) and the mean mass fraction of the band at a
    floor. Empty without cooling rows."""
    rows = [r + [0.0] * (5 - len(r)) for r in memo.get("cooling", [])]   # 4 columns before
    rows = np.array(rows, dtype=float).reshape(-1, 5)
    sel = (rows[:, 0] >= t_settle) & (rows[:, 0] <= t_end) if len(rows) else []
    rows = rows[sel] if len(rows) else rows
    unjudged = {"alpha_cooling": gammie_alpha(gamma, beta, q_shear),
                "beta_eff": None, "cooling_fraction": None, "floor_mass_fraction": None,
                "cooling_limited": None}         # not judged (before 2026-12-25: no key)
    same = rows[1:, 4] == rows[:-1, 4] if len(rows) > 1 else np.zeros(0, bool)
    if not same.any():
        return unjudged
    done = float(np.sum(np.diff(rows[:, 1])[same]))
    nominal = done + float(np.sum(np.diff(rows[:, 2])[same]))
    if not nominal > 0:                     # no cooling to judge in the interval
        return {**unjudged, "floor_mass_fraction": float(np.mean(rows[:, 3]))}
    fraction = done / nominal
    out = {**_effective(fraction, beta, gamma, q_shear),
           "floor_mass_fraction": float(np.mean(rows[:, 3]))}
    region, flow = REGION[body]
    return _shortfall(out, lambda: (
        f"a temperature floor withheld {1.0 - fraction:.0%} of the nominal beta cooling in "
        f"{region} (effective beta {out['beta_eff']:.3g} for beta = {beta:g}; "
        f"{out['floor_mass_fraction']:.0%} of its mass at the floor): this is not the pure "
        f"{flow}, and alpha is judged against alpha_cooling"))


def _shortfall(out: dict, note) -> dict:
    """``out`` with ``cooling_limited``: whether its cooling_fraction is short of the nominal
    beta cooling by more than COOLING_SHORTFALL, and then ``cooling_note`` = note() (a
    callable: the note is formed only when it is given)."""
    out["cooling_limited"] = out["cooling_fraction"] < 1.0 - COOLING_SHORTFALL
    if out["cooling_limited"]:
        out["cooling_note"] = note()
    return out


def _effective(fraction: float, beta: float, gamma: float, q_shear: float) -> dict:
    """The cooling done as a fraction of the nominal beta cooling, and what it makes of beta:
    beta_eff = beta / fraction (infinite for none) and Gammie's alpha for it."""
    beta_eff = beta / fraction if fraction > 0 else float("inf")
    return {"cooling_fraction": float(fraction), "beta_eff": float(beta_eff),
            "alpha_cooling": gammie_alpha(gamma, beta_eff, q_shear)}


def cooling_judged(memo, t_settle, t_end, beta, gamma, q_shear=1.5, t_relax=0.0,
                   t_regrid=None, t_ramp=0.0, body="disc"):
    """:func:`cooling_verdict` over the settled interval [t_settle, t_end]; when that has no
    cooling to judge (a fragment in the run's first half ends it before it starts), over
    [t_first, t_end] instead, the whole run on its last grid (after ``t_regrid``) after any
    relaxed start (``t_relax``), with ``cooling_interval`` saying so. Before 2026-12-25 such
    a run had no cooling_limited key at all, however much a floor had withheld. A cooling
    ramp (``t_ramp``) still on in the interval is counted as :func:`_ramped` says."""
    t_first = max(t_relax, t_regrid if t_regrid is not None else 0.0)
    cool = cooling_verdict(memo, t_settle, t_end, beta, gamma, q_shear, body)
    t0 = t_settle
    if cool["cooling_fraction"] is None and t_first < t_settle:
        early = cooling_verdict(memo, t_first, t_end, beta, gamma, q_shear, body)
        if early["cooling_fraction"] is not None:
            cool, t0 = {**early, "cooling_interval": "the whole run (no settled interval)"}, \
                t_first
    return _ramped(cool, t_ramp, t0, t_end, beta, gamma, q_shear)


def _ramped(cool: dict, t_ramp: float, t0: float, t_end: float, beta, gamma, q_shear):
    """:func:`cooling_verdict`'s result when ``beta_cooling.ramp`` (t_ramp = 2 pi ramp) was
    still switching the cooling on in the judged interval [t0, t_end]: the cooling there was
    the ramp's f(t) = sin^2(pi t / (2 t_ramp)) times beta's, which the floor's bookkeeping
    does not count (its nominal cooling is e_cooled + e_floor, both ramped). The fraction is
    then the floor's times the time mean of f over the interval (e taken as steady over it,
    an estimate, which the note says), beta_eff and alpha_cooling follow it, and the cooling
    is ``cooling_limited`` with a note. Before 2026-12-25 a ramp of 100 orbits in a 4-orbit
    run was reported as full beta cooling (cooling_fraction 1)."""
    if not (t_ramp > t0 and t_end > t0) or cool.get("cooling_fraction") is None:
        return cool
    from gridisc.physics.beta_cooling import ramp_integral
    f_mean = (ramp_integral(t_end, t_ramp) - ramp_integral(t0, t_ramp)) / (t_end - t0)
    fraction = cool["cooling_fraction"] * f_mean
    out = {**cool, "ramp_fraction": f_mean, **_effective(fraction, beta, gamma, q_shear)}
    # (not limited here means the floor's own fraction was not either: it is at least this)
    return _shortfall(out, lambda: (
        f"the cooling ramp (beta_cooling.ramp, {t_ramp / (2 * math.pi):g} orbits) was still "
        f"switching the cooling on in the judged interval (its mean factor {f_mean:.3g}; "
        f"cooling fraction {fraction:.3g} with the floor's, effective beta about "
        f"{out['beta_eff']:.3g} for beta = {beta:g}): this is not the beta under test; run "
        f"longer than the ramp" + (f"; {cool['cooling_note']}" if cool.get("cooling_note")
                                   else "")))


#: outputs of the settled interval that alpha_mean and quasi_steady need (fewer: NaN, not
#: quasi-steady, and a settled_note)
MIN_SETTLED = 3


def settled_note(n_settled: int, fragmented: bool, more: str = "raise outputs") -> dict:
    """A ``settled_note`` for a run that did not fragment and has fewer than
    :data:`MIN_SETTLED` outputs in its settled interval: alpha_mean and quasi_steady are not
    measured, and a "not fragmented" over so short a run says little (before 2026-12-25 a
    sheet of 0.2 orbits, 27 steps, read "not fragmented, resolved" with no word). The global
    disc's verdict and the sheet's share it; ``more`` is the scene's way to more outputs
    (the disc's ``outputs``, the sheet's ``samples``)."""
    if fragmented or n_settled >= MIN_SETTLED:
        return {}
    return {"settled_note": (f"only {n_settled} output(s) in the settled interval (the second "
                             f"half of the run, after any relaxed start; {MIN_SETTLED} "
                             f"needed): alpha_mean and "
                             f"quasi_steady are not measured, and 'not fragmented' over so "
                             f"short a run says little; run longer, or {more}")}


def settled_alpha(alpha, alpha_cooling, fragmented, collapsed):
    """(alpha_mean, alpha_mean / alpha_cooling, quasi_steady) of the alphas at the outputs of
    the settled interval: the mean (NaN with fewer than 3 outputs: not enough data), and
    quasi-steady when not fragmented, not collapsed, at least 3 outputs, alpha_mean > 0,
    their standard deviation below half the mean and alpha_mean within
    QUASI_STEADY_ALPHA_FACTOR of alpha_cooling (a disc in thermal balance)."""
    alpha = np.asarray(alpha, dtype=float)
    alpha_mean = float(np.mean(alpha)) if len(alpha) >= MIN_SETTLED else float("nan")
    ratio = alpha_mean / alpha_cooling if alpha_cooling > 0 else float("nan")
    quasi = bool(not fragmented and not collapsed and len(alpha) >= MIN_SETTLED
                 and alpha_mean > 0
                 and np.std(alpha) < 0.5 * alpha_mean
                 and 1.0 / QUASI_STEADY_ALPHA_FACTOR <= ratio <= QUASI_STEADY_ALPHA_FACTOR)
    return alpha_mean, ratio, quasi


def transient_verdict(series, alpha_cooling, t_frag, fragmented, t_orbit):
    """When the disc first became gravito-turbulent, t_turbulent: the first output at which
    the band's alpha (Reynolds + gravitational) reached alpha_cooling /
    QUASI_STEADY_ALPHA_FACTOR, the stress the cooling calls for (None: never). A fragment
    confirmed before then formed in the laminar-to-turbulent switch-on, whose sharp front can
    seed fragments that a disc already in gravito-turbulence would not form (Paardekooper,
    Baruteau & Meru 2011): ``fragment_in_transient`` says so, with a note."""
    alpha = series[:, 1] + series[:, 2] if len(series) else np.array([])
    hot = np.nonzero(alpha >= alpha_cooling / QUASI_STEADY_ALPHA_FACTOR)[0]
    t_turb = float(series[hot[0], 0]) if len(hot) else None
    out = {"t_turbulent": t_turb,
           "t_turbulent_orbits": None if t_turb is None else t_turb / t_orbit,
           "fragment_in_transient": None}
    if fragmented and t_frag is not None:
        early = t_turb is None or t_frag < t_turb
        out["fragment_in_transient"] = bool(early)
        if early:
            out["transient_note"] = ("the first fragment formed before the disc became "
                                     "gravito-turbulent (the switch-on transient): restart a "
                                     "relaxed turbulent state, or ramp the cooling "
                                     "(beta_cooling.ramp), before counting it")
    return out


def track_between_outputs(sol, params, memo, t_orbit):
    """Between snapshots: the detector and the tracker only (the memo is saved with the next
    snapshot; a restart repeats the same analysis times)."""
    field, _ = diagnostic_field(sol)
    _track(sol, params, memo, sol.p / (sol.gamma - 1.0), getattr(field, "eps_hat", 0.0), t_orbit)


def _cadence(sol, params, t_orbit) -> float:
    """Code time between two looks of the tracker: the snapshot interval, or the analysis
    interval if shorter."""
    dt_out = float(sol.config.io.dt_out)
    if params.detect_per_orbit > 0:
        return min(dt_out, t_orbit / params.detect_per_orbit)
    return dt_out


#: what a tracking note adds: a look comes at most once a step, so a finer cadence than the
#: steps gives no more looks (look_interval)
STEP_LIMIT = (" (looks come at most once a step: where the steps are longer than that "
              "cadence, lower run.cfl too)")


def tracking_note(looks, gap: str, need: int, fragmented: bool) -> str:
    """The ``tracking_note`` of a run whose bound candidates (seen at ``looks`` looks) were
    too far apart between looks (``gap`` says how far) for the tracker: "not fragmented" says
    nothing, or a fragment may join different knots; ``need`` the detect_per_orbit that
    would do. The global disc's verdict and the sheet's share it."""
    if not fragmented:
        return (f"bound candidates were seen at {looks} looks, but {gap}: they could not be "
                f"followed to a confirmation; rerun with detect_per_orbit >= {need}"
                f"{STEP_LIMIT}")
    # (before 2026-12-25 a fragment confirmed so carried no note)
    return (f"the fragment was confirmed across looks too far apart ({gap}): they may have "
            f"joined different knots into one track; rerun with detect_per_orbit >= {need} "
            f"to confirm it{STEP_LIMIT}")


def look_interval(memo, t: float, nominal: float) -> float:
    """The code time the tracker had to bridge to this look: the nominal cadence, or the
    time since the last look where that was longer (looks come at most once a step, and a
    step may be longer than the cadence asks: a sheet's at detect_per_orbit = 400 took up
    to 14 of its intervals, and the tracking check then understated the drift). Keeps this
    look's time in the memo (``last_look_t``; a restart goes on from it)."""
    last = memo.get("last_look_t")
    memo["last_look_t"] = float(t)
    return max(nominal, t - last) if last is not None and t > last else nominal


def _track(sol, params, memo, e, eps_hat, t_orbit):
    """The detector on this state and the tracker's update, in the memo; asks the run to stop
    once a fragment is confirmed (stop_on_fragment)."""
    from gridisc.analysis.fragments import FragmentTracker, find_clumps
    gamma, gm = sol.gamma, sol.gm
    omega_frame = sol.config.grid.omega_frame
    nphi = sol.sigma.shape[1]
    phi_c = (np.arange(nphi) + 0.5) * (2.0 * math.pi / nphi)
    det = detector_params(params)
    clumps = find_clumps(sol.r, phi_c, sol.r_f, sol.sigma, sol.vr, sol.vphi, e, gamma, gm,
                         eps_hat, det, omega_frame=omega_frame,
                         smoothing=sol.config.point_mass.smoothing)
    tracker = FragmentTracker.from_json(memo.get("tracker", {}), det)
    tracker.update(sol.t, clumps, gm, omega_frame=omega_frame)
    memo["tracker"] = tracker.to_json()
    memo["candidates"] = [c.to_dict() for c in clumps]
    # can the tracker follow these candidates? Its interval between looks in local orbits at
    # each bound candidate (it predicts their Keplerian motion from one look to the next)
    dt_look = look_interval(memo, sol.t, _cadence(sol, params, t_orbit))
    ratios = [(dt_look * math.sqrt(gm / c.r ** 3) / (2.0 * math.pi), c.r) for c in clumps
              if c.bound]
    if ratios:
        worst = max(ratios)
        seen = memo.setdefault("bound_seen", {"outputs": 0, "orbits_per_output": 0.0, "r": 0.0})
        seen["outputs"] += 1
        if worst[0] > seen["orbits_per_output"]:
            seen["orbits_per_output"], seen["r"] = worst
    if params.stop_on_fragment and tracker.confirmed() and "stop" not in memo:
        memo["stop"] = f"a fragment was confirmed at t={sol.t:.6g} (stop_on_fragment=true)"


def _ring_cells_per_h(sol, e):
    """Cells per H of each active ring: H = c_s / Omega_K with the ring-mean adiabatic c_s,
    over the coarser of the cell's sides, max(dr, r dphi) (over dr alone before 2026-12-25:
    a grid of few azimuthal cells, grid.nphi set by hand, passed with H half a cell wide in
    phi)."""
    s = sol.sigma.mean(axis=1)
    cs = np.sqrt(sol.gamma * (sol.gamma - 1.0) * e.mean(axis=1) / s)
    side = np.maximum(np.diff(sol.r_f), sol.r * (2.0 * math.pi / sol.sigma.shape[1]))
    return cs / np.sqrt(sol.gm / sol.r ** 3) / side


def _cells_per_h(n_h, q, r, params):
    """(fewest cells per H (``n_h``, :func:`_ring_cells_per_h`) over the active rings (Q <
    q_active; the ring of lowest Q if none), the radius where that is)."""
    active = q < params.q_active
    if not np.any(active):
        active = q == q.min()
    k = int(np.argmin(np.where(active, n_h, np.inf)))
    return float(n_h[k]), float(r[k])


#: a band ring unstable (Q < q_active) whose H spans fewer cells than this is frozen: the
#: grid cannot hold its instability, so it cools on without turning turbulent (the
#: unresolved inner band of a res-32 disc reached H of 1e-3 cells and Q of 0.03), and its
#: alpha, a stress over that vanishing pressure, is grid-scale motion over round-off, not a
#: turbulent stress (ring values of 4-37 seen). A stable ring under a cell (a hot res-16
#: disc, H of 0.3 cells at Q 2.2) keeps its pressure, and is not frozen.
FROZEN_CELLS_PER_H = 1.0

#: the band's alpha at an output is judged "frozen-ring" when the frozen rings carry more
#: than this share of it (the mass-weighted sum of |alpha|): most of the number is theirs
FROZEN_SHARE = 0.5


def frozen_share(r, ring_area, s, alpha, frozen, r_lo, r_hi) -> float:
    """The share of the band's mass-weighted sum of |alpha| (the band mean's terms,
    :func:`gridisc.analysis.disc_diagnostics.band_mean_rings`) carried by the ``frozen``
    rings (a mask: Q < q_active and H under :data:`FROZEN_CELLS_PER_H` cells; 0 where the
    band has no alpha)."""
    sel = (r >= r_lo) & (r <= r_hi)
    w = np.abs(alpha[sel]) * s[sel] * ring_area[sel]
    total = float(np.sum(w))
    if not total > 0.0:
        return 0.0
    return float(np.sum(w[frozen[sel]]) / total)


def frozen_verdict(memo, out: dict, settled_t, fragmented: bool) -> None:
    """The band alphas' trust, in ``out`` (docs/fragmentation.md, "The verdict"):
    ``alpha_frozen_share``, the largest share of the band's alpha that frozen rings
    (:func:`frozen_share`) carried at a settled output (None where a settled output has no
    record: a run begun, or continued from a snapshot made, before 2026-12-25; 0.0 for a
    run with no settled output). Where they carried more than :data:`FROZEN_SHARE` of it at the output
    that set ``t_turbulent``, that time is a frozen ring's, not the turbulence's: t_turbulent
    and ``fragment_in_transient`` are not judged (None); where they did at a settled output,
    ``quasi_steady`` is not judged either (None, a ``quasi_note``); an ``alpha_note`` says
    which. Before 2026-12-25 a res-32 disc read t_turbulent = 0.5 orbits from a ring of H =
    1e-3 cells, with alpha_grav of the band negative."""
    share = {float(t): float(f) for t, f in memo.get("frozen") or ()}
    settled = [share.get(t) for t in map(float, settled_t)]
    # a run continued from a snapshot made before the record has it from the restart on
    # only: a settled output without it is not judged (None), as a run without any
    worst = None if not share or None in settled else max(settled, default=0.0)
    out["alpha_frozen_share"] = worst
    said = []
    t_turb = out.get("t_turbulent")
    if t_turb is not None and share.get(float(t_turb), 0.0) > FROZEN_SHARE:
        said.append(f"at t_turbulent (t = {t_turb:.6g}) frozen rings carried "
                    f"{share[float(t_turb)]:.0%} of the band's alpha: t_turbulent and "
                    f"fragment_in_transient are not judged")
        out.update({"t_turbulent": None, "t_turbulent_orbits": None,
                    "fragment_in_transient": None})
        out.pop("transient_note", None)
    if worst is not None and worst > FROZEN_SHARE:
        mean = ("alpha_mean is theirs" if math.isfinite(out.get("alpha_mean", math.nan))
                else "alpha_mean, were it measured, would be theirs")
        # (a fragmented run is not quasi-steady whatever its alpha: nothing to unjudge)
        said.append(f"at a settled output they carried {worst:.0%} of it: {mean}"
                    + ("" if fragmented else ", and quasi_steady is not judged"))
        if out.get("quasi_steady") is not None and not fragmented:
            out["quasi_steady"] = None
            out["quasi_note"] = ("quasi_steady not judged: frozen rings carried most of the "
                                 "band's alpha (alpha_note)")
    if said:
        out["alpha_note"] = (f"frozen rings (unstable with H under {FROZEN_CELLS_PER_H:g} "
                             f"cell: the grid cannot hold their instability) in the alpha "
                             f"band: "
                             f"their alpha is a stress over a vanishing pressure; "
                             + "; ".join(said)
                             + " (raise res, or set the band past them with band_lo)")


def active_verdict(series, params, fragmented: bool) -> dict:
    """``q_min_run``, the lowest Toomre Q of the ring means over the outputs, and an
    ``inactive_note`` when it never fell below ``q_active`` in a run that did not fragment:
    the disc was never gravitationally unstable (it had not cooled that far by its end), so
    its "not fragmented" does not test beta (a bracket takes it as inconclusive). Before
    2026-12-25 a res-256 run of 0.1 orbits read "not fragmented, resolved" with Q_min 2."""
    if not len(series):
        return {"q_min_run": None}
    q_min = float(np.min(series[:, 3]))
    out = {"q_min_run": q_min}
    if not fragmented and not q_min < params.q_active:
        out["inactive_note"] = (f"the disc never became gravitationally active: Q_min stayed "
                                f">= q_active = {params.q_active:g} at every output (lowest "
                                f"{q_min:.3g}), so it had not cooled to instability by its "
                                f"end and 'not fragmented' does not test beta; run longer")
    return out


def verdict(sol, params, memo, t_orbit):
    """The run's results: fragmented or not (and when, and which clumps), quasi-steady or not
    (alpha against Gammie's), and whether the verdict can be trusted (resolution, tracking).
    ``t_orbit``: the outer orbit (code time)."""
    from gridisc.analysis.fragments import FragmentTracker
    tracker = FragmentTracker.from_json(memo.get("tracker", {}), detector_params(params))
    fragmented, t_frag, clumps, collapsed = fragment_outcome(tracker, memo, sol.t)
    series = np.array(memo.get("series", []), dtype=float).reshape(-1, 5)
    t_end = sol.t
    t_regrid = last_regrid(memo)
    cooling = sol.config.beta_cooling
    t_relax = 2.0 * math.pi * cooling.relax          # a relaxed start (0: none)
    # the settled interval: the second half of the run (of the time after a relaxed start,
    # which cools at relax_beta, not at beta), and only on the last grid (after a regrid the
    # coarse outputs say nothing of the fine grid's alpha, cooling or resolution)
    t_settle = max(0.5 * t_end, t_relax + 0.5 * (t_end - t_relax),
                   t_regrid if t_regrid is not None else -np.inf)
    if t_frag is not None:
        t_end = min(t_end, t_frag)
    sel = (series[:, 0] >= t_settle) & (series[:, 0] <= t_end) if len(series) else []
    if t_regrid is not None and len(series):
        sel &= series[:, 0] > t_regrid
    alpha = series[sel, 1] + series[sel, 2] if len(series) else np.array([])
    beta = cooling.beta
    cool = cooling_judged(memo, t_settle, t_end, beta, sol.gamma, t_relax=t_relax,
                          t_regrid=t_regrid, t_ramp=2.0 * math.pi * cooling.ramp)
    alpha_mean, ratio, quasi = settled_alpha(alpha, cool["alpha_cooling"], fragmented,
                                             collapsed)
    out = {"fragmented": fragmented, "t_fragment": t_frag,
           "t_fragment_orbits": None if t_frag is None else t_frag / t_orbit,
           "clumps": clumps, "n_clumps": len(clumps), "collapsed": collapsed,
           "quasi_steady": quasi, "alpha_mean": alpha_mean, "n_settled_outputs": int(len(alpha)),
           "alpha_gammie": gammie_alpha(sol.gamma, beta),
           **cool, "alpha_over_cooling": float(ratio), "t_regrid": t_regrid}
    out.update(track_verdict(tracker, fragmented, collapsed, sol.t, sol.gm))
    out.update(transient_verdict(series, cool["alpha_cooling"], t_frag, fragmented, t_orbit))
    frozen_verdict(memo, out, series[sel, 0] if len(series) else [], fragmented)
    out.update(settled_note(len(alpha), fragmented))
    out.update(active_verdict(series, params, fragmented))
    if t_relax > 0:
        out.update(relax_verdict(clumps, t_relax, cooling.relax_beta, sol.t,
                                 f"{cooling.relax:g} orbits at r0"))
    out.update(viscosity_note(sol.config))
    if params.noise == 0.0:
        out["seed_note"] = UNSEEDED_NOTE
    elif t_regrid is not None and params.damping:
        # the damping zones relax towards the initial state, which after a regrid is the
        # scene's drawn on the fine grid (as problems/disc.py says; before 2026-12-25 unsaid)
        out["regrid_note"] = ("after the regrid the damping zones' targets are the initial "
                              "state drawn on the fine grid, with another pattern of the "
                              "noise than the run began with: the edges relax towards that")
    if cooling.beta_slope != 0.0:
        # Gammie's balance at beta(r0) is no yardstick for a band where beta varies (with
        # beta_slope = 1 it runs over a factor 10 in the band): quasi_steady and t_turbulent,
        # which are judged against it, are not judged (before 2026-12-25 they were)
        out["alpha_gammie_note"] = "beta varies with r: alpha_gammie uses beta at r0"
        if out["quasi_steady"] is not None and not fragmented:
            out["quasi_note"] = (f"quasi_steady not judged: beta varies with r (beta_slope="
                                 f"{cooling.beta_slope:g}), and alpha_cooling, its yardstick, "
                                 f"is Gammie's alpha at beta(r0)")
        out.update({"quasi_steady": None, "t_turbulent": None, "t_turbulent_orbits": None,
                    "fragment_in_transient": None})
        out.pop("transient_note", None)
    out.update(_resolution_verdict(memo, params, fragmented, t_regrid, t_frag))
    out.update(_tracking_verdict(memo, params, fragmented))
    return out


def viscosity_note(config) -> dict:
    """A ``viscosity_note`` for a ZEUS run whose q is below
    :data:`gridisc.analysis.entropy.Q_STEP_CONVERGED`: such a viscosity under-heats shocks,
    by an amount that depends on the time step (the 1D shock test's ``timestep_note``), so a
    fragmentation verdict at that q depends on run.cfl too, which no test here has measured
    in 2D (since 2026-12-25). The global disc's verdict and the sheet's share it."""
    from gridisc.analysis.entropy import Q_STEP_CONVERGED, STEP_DEPENDENCE, step_dependent_q
    if config is None or "artificial_viscosity" not in config.physics:
        return {}
    q = step_dependent_q(config)
    if q is None:
        return {}
    return {"viscosity_note": (f"q = {q:g} (< {Q_STEP_CONVERGED:g}) under-heats shocks, by an "
                               f"amount that depends on the time step ({STEP_DEPENDENCE}): "
                               f"this verdict may depend on q and on run.cfl "
                               f"(= {config.run.cfl:g} here); compare with q >= 1")}


def relax_verdict(clumps, t_relax: float, relax_beta: float, t: float, span: str) -> dict:
    """``relax_fragmented``: whether a fragment bound during the relaxed start (t <
    ``t_relax``, cooled at relax_beta, not at the beta under test), with a note when one did:
    such a run does not test its beta. ``span``: the relaxed start's length as the note says
    it. The global disc's verdict and the sheet's share it."""
    early = [c for c in clumps if (c.get("t_first_bound") or t) < t_relax]
    out = {"relax_fragmented": bool(early)}
    if early:
        out["relax_note"] = (f"{len(early)} fragment(s) bound during the relaxed start (t < "
                             f"{span}, relax_beta={relax_beta:g}): the run does not test "
                             f"beta; raise relax_beta")
    return out


def _tracking_verdict(memo, params, fragmented):
    """Whether the outputs were close enough in time for the tracker to follow the bound
    candidates that were seen: it predicts each clump's Keplerian motion from one output to
    the next and matches within match_radius Hill radii, which holds for outputs up to about
    ``max_track_orbits`` local orbits apart. A run that saw bound candidates at a coarser
    cadence cannot confirm them, and "not fragmented" then says nothing: the verdict says so
    and how many outputs per outer orbit would do."""
    seen = memo.get("bound_seen")
    if not seen:
        return {"tracking_resolved": None}
    x, r = float(seen["orbits_per_output"]), float(seen["r"])
    out = {"bound_candidate_outputs": int(seen["outputs"]),
           "orbits_per_output_at_candidates": x,
           "tracking_resolved": bool(x <= params.max_track_orbits)}
    if not out["tracking_resolved"]:
        per_orbit = max(params.outputs, params.detect_per_orbit)
        need = math.ceil(per_orbit * x / params.max_track_orbits)
        gap = (f"the tracker's interval is {x:.2g} local orbits at r = {r:.3g} (it follows "
               f"clumps up to {params.max_track_orbits:g})")
        out["tracking_note"] = tracking_note(seen["outputs"], gap, need, fragmented)
    return out


def fragment_outcome(tracker, memo, t: float):
    """(fragmented, t_fragment, clumps, collapsed) from a tracker and the run's memo:
    fragmented on a confirmed fragment, or on a collapse (run.dt_floor) with a bound
    candidate at the last look; t_fragment the earliest confirmed fragment's t_first_bound,
    or the collapse's time t; clumps the confirmed fragments, or the bound candidates of the
    collapse. The global disc's verdict and the sheet's share it."""
    confirmed = list(tracker.confirmed())
    collapsed = "dt_floor" in str(memo.get("stop", ""))
    bound_now = [c for c in memo.get("candidates", []) if c.get("bound")]
    fragmented = bool(confirmed) or (collapsed and bool(bound_now))
    t_frag = tracker.first_fragment_time
    if t_frag is None and fragmented:
        t_frag = t                          # the collapse that stopped the run
    clumps = confirmed if confirmed else (bound_now if fragmented else [])
    return fragmented, t_frag, clumps, collapsed


#: a clump bound at the end for at least this share of bound_orbits is a pending_note: in a
#: gravito-turbulent disc some knot is bound at almost every look, briefly (a res-128,
#: beta = 1 disc ended with 3 bound for 0.10, after 532 looks with bound candidates), and a
#: note on every "not fragmented" would say nothing; half the persistence test is a clump
#: that has outlived most arm knots (they shear out within about an orbit)
PENDING_NOTE_FRACTION = 0.5


def track_verdict(tracker, fragmented: bool, collapsed: bool, t: float, gm: float = 1.0
                  ) -> dict:
    """What the tracker holds at the end beyond the confirmed fragments (the global disc's
    verdict and the sheet's share it; docs/fragmentation.md, "The verdict"):

    - ``fragments_alive``: of the confirmed fragments, how many were still followed at the
      last look (None when nothing was confirmed), with a ``fragment_lost_note`` when none
      was: a clump bound for ``bound_orbits`` that later sheared out, merged or left the
      tracker's reach still counts as a fragment (the definition), and the note says so;
    - ``pending_clumps``: the tracks bound at the last look and not yet confirmed (bound
      for less than ``bound_orbits``), and ``pending_bound_fraction``, the largest share of
      bound_orbits any of them had reached (None when there is none), with a
      ``pending_note`` when the run is not fragmented and one of them has been bound for
      at least :data:`PENDING_NOTE_FRACTION` of bound_orbits: a fragment may be forming at
      the end, and "not fragmented" does not see it;
    - ``collapse_note`` for a collapse (run.dt_floor) with no bound candidate at the last
      look: the run stopped before its end, as a fragment's collapse stops it, and its
      "not fragmented" is no evidence (a bracket takes it as inconclusive).

    Before 2026-12-25 the verdict read the confirmed tracks only."""
    out: dict = {"fragments_alive": None, "pending_clumps": 0,
                 "pending_bound_fraction": None}
    confirmed = tracker.confirmed()
    if confirmed:
        alive = sum(bool(tr.get("alive")) for tr in confirmed)
        out["fragments_alive"] = alive
        if not alive:
            out["fragment_lost_note"] = (f"none of the {len(confirmed)} confirmed "
                                         f"fragment(s) was still followed at the last look "
                                         f"(t = {t:.6g}): each was bound for bound_orbits, "
                                         f"then sheared out, merged or was lost by the "
                                         f"tracker")
    pending = [tr for tr in tracker.tracks if tr.get("alive") and not tr.get("confirmed")
               and tr.get("t_first_bound") is not None]
    if pending:
        need = tracker.params.bound_orbits
        frac = [((tr["t_last"] - tr["t_first_bound"]) / (need * tracker._orbit(tr, gm)))
                if need > 0 else 1.0 for tr in pending]
        out["pending_clumps"] = len(pending)
        out["pending_bound_fraction"] = float(max(frac))
        if not fragmented and max(frac) >= PENDING_NOTE_FRACTION:
            out["pending_note"] = (f"{len(pending)} clump(s) bound at the last look (t = "
                                   f"{t:.6g}) and not yet confirmed, the longest bound for "
                                   f"{max(frac):.2f} of bound_orbits: a fragment may be "
                                   f"forming at the end; a longer run would tell")
    if collapsed and not fragmented:
        out["collapse_note"] = (f"the run collapsed (run.dt_floor) at t = {t:.6g} with no "
                                f"bound candidate at its last look: it stopped before its "
                                f"end, as a collapsing fragment stops it, so 'not "
                                f"fragmented' is no evidence")
    return out


def last_regrid(memo) -> float | None:
    """When the run was last continued on a finer grid (restart regrid=k), or None."""
    regrids = memo.get("regrids") or []
    return float(regrids[-1][0]) if regrids else None


def fragment_before_regrid(t, fragmented: bool, t_frag, t_regrid):
    """(mask, note) for a run whose first confirmed fragment was first bound (``t_frag``)
    before its last regrid (``t_regrid``): the fragment formed on the coarser grid and was
    confirmed on the finer one, so its resolution is that of both. ``mask`` selects the
    samples of ``t`` (the coarse grid's) from the last one at or before ``t_frag`` up to
    ``t_regrid``, which the resolution verdict judges besides the fine grid's, and ``note``
    is a ``regrid_fragment_note``. Otherwise (None, {}). Before 2026-12-25 a sheet whose
    clump was bound at 0.7 cells per H on its coarse grid read "fragmented, resolved" once
    continued with regrid=2."""
    if not fragmented or t_frag is None or t_regrid is None or t_frag > t_regrid:
        return None, {}
    t = np.asarray(t, dtype=float)
    before = t[t <= t_frag]
    t0 = float(before.max()) if len(before) else float(t_frag)
    note = (f"the first fragment was bound at t = {t_frag:.6g}, before the regrid at t = "
            f"{t_regrid:.6g}: it formed on the coarser grid, whose samples from then on are "
            f"judged for resolution too")
    return (t >= t0) & (t <= t_regrid), {"regrid_fragment_note": note}


def unresolved_meaning(fragmented: bool, what: str) -> str:
    """What an unresolved verdict means, for its note (the disc's and the sheet's)."""
    return ("the clumps may be grid artefacts" if fragmented else
            f"'not fragmented' is not evidence that this {what} is stable")


def _resolution_verdict(memo, params, fragmented, t_regrid=None, t_frag=None):
    """Whether the run resolved the scale on which the disc fragments: the fewest cells per H
    over the outputs, where the disc was unstable. Below min_cells_per_h the unstable
    wavelengths (~2 pi H and shorter) are damped by the scheme's diffusion and smoothed by the
    softening, so "not fragmented" is not evidence of stability, and a clump may be a grid
    artefact: the verdict says so."""
    res = np.array(memo.get("resolution", []), dtype=float).reshape(-1, 3)
    note = {}
    if t_regrid is not None and len(res):
        # the last grid's outputs only, and the coarse grid's where the first fragment was
        # bound before the regrid (fragment_before_regrid)
        keep = res[:, 0] > t_regrid
        coarse, note = fragment_before_regrid(res[:, 0], fragmented, t_frag, t_regrid)
        if coarse is not None:
            keep |= coarse
        res = res[keep]
    if not len(res):
        return {"resolved": None, **note}
    k = int(np.argmin(res[:, 1]))
    n_h, r_at = float(res[k, 1]), float(res[k, 2])
    out = {"cells_per_h_min": n_h, "cells_per_h_min_at_r": r_at,
           "resolved": bool(n_h >= params.min_cells_per_h), **note}
    if not out["resolved"]:
        what = unresolved_meaning(fragmented, "disc")
        out["resolution_note"] = (f"unresolved: H spans only {n_h:.2g} cells at "
                                  f"r = {r_at:.3g}, on the rings with Q < {params.q_active:g} "
                                  f"(or of lowest Q) (need >= {params.min_cells_per_h:g}; raise "
                                  f"res): {what}")
    return out
