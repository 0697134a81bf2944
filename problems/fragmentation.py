"""A beta-cooled self-gravitating disc that fragments or settles into gravito-turbulence (Meru & Bate 2012).

The disc of Meru & Bate 2012 (MNRAS 427, 2022): M_star = ``m_star`` = 1, M_disc = ``m_disc``
= 0.1 between ``r_in`` = 0.25 and ``r_out`` = 25 (r0 = 1 is 1 au), Sigma ~ r^-p (p = 1), the
temperature T ~ c_s^2 ~ r^-t_slope (t_slope = 1/2), gamma = 5/3, normalised so that
Q(r_out) = ``q_out`` = 2 with Q = c_s Omega_K / (pi G Sigma): c_s the *adiabatic* sound speed
(c_s^2 = gamma P / Sigma; the isothermal one is smaller by sqrt(gamma)) and kappa = Omega_K.
Q ~ r^-3/4 here, so Q_min is at r_out. M_disc is the mass of the continuous profile,
2 pi Sigma_0 int r^(1-p) dr; the grid holds it to O(du^2).

Physics: point mass, FFT self-gravity, forces, artificial viscosity, compression work,
beta cooling (``beta_cooling.beta``, ``.omega``, ``.ramp``), radial transport and orbital
advection; ``indirect=true`` adds the indirect term, ``damping=true`` wave-damping zones
towards the initial state. Grid: logarithmic (required), ``res`` radial cells and, unless
``grid.nphi`` is given, the 2^k or 3 2^k nearest (in log) to 2 pi / du, du = ln(r_out/r_in)/res
(near-square cells: res = 128 gives 192, 256 -> 384, 512 -> 768); ``grid.nr`` alone keeps
res's nphi (a warning says so). ``self_gravity.h`` is the
disc's mass-weighted aspect ratio int (c_s/v_K) Sigma r dr / int Sigma r dr (0.077 with the
defaults; the Plummer softening is eps_h h r), unless given, and it follows the disc as it
cools: ``self_gravity.adapt_every`` = 20 re-measures it every 20 steps. ``beta_cooling.floor``
= 0.1: cooling stops at a tenth of the initial temperature of each ring, which binds only in
the stable inner disc (without it, at res = 128, that disc cools 500-fold and the run fails;
``floor=0`` gives pure beta cooling).

Initial state: vr = 0, vphi from the *discrete* radial balance of the ZEUS source step (star
+ the disc's own FFT field of the initial axisymmetric Sigma, pressure, curvature;
:func:`gridisc.scene.equilibrium.balanced_vphi`), then Sigma and e multiplied by 1 + noise U(-1, 1)
(``noise`` = 0.01, the run's seeded generator, ``seed=``). A disc whose pressure would exceed
its gravity somewhere (c_s >= v_K, or no real vphi) is refused in one line.

Boundaries: ``open`` at both edges (zero gradient; nothing flows in, the disc may accrete onto
the star and spread): the history columns ``mdot_inner`` and ``mdot_outer`` are the mass
fluxes out of the grid at the two edge faces (sum Sigma_face vr r_f dphi, rates); the
cumulative ``mass_out_*``, ``j_out_*`` (transport_r) and ``j_sg`` (self_gravity: the time
integral of ``torque_sg``, sum m_face r g_sg_phi of each step's field and the Sigma it came
from; the Plummer kernel conserves angular momentum only approximately) close the mass and
angular momentum budgets to round-off: mass + mass_out_inner + mass_out_outer and
angular_momentum + j_out_inner + j_out_outer - j_sg are constant (without ``damping`` and
``indirect``, whose torques no column counts). ``damping=true`` adds relaxation towards the
initial state near both edges.

Time: ``orbits`` outer orbits (2 pi sqrt(r_out^3/GM), 785 code units) with ``outputs`` snapshots
per outer orbit; progress is shown in outer orbits; ``run.dt_floor`` = 1e-3 stops a run whose
time step collapses (a bound clump) with a final snapshot.

History: q_min (min over rings of Q(r)), sigma_contrast (max Sigma/<Sigma>_phi),
alpha_reyn and alpha_grav (mass-weighted over ``band_lo`` <= r <= ``band_hi``; the stresses in
:mod:`gridisc.analysis.disc_diagnostics`), e_av_heat, e_pdv, e_cooled (cumulative heating and
cooling: the budget of an output interval is the difference of two rows), mdot_inner,
mdot_outer; from the operators also e_grav, torque_sg, j_sg (self_gravity), mass_out_*,
j_out_* (transport_r). Each snapshot's ``profiles``: sigma_mean, q, alpha_reyn, alpha_grav.

Results: ``fragmented``, ``t_fragment`` (when the first confirmed fragment was first seen
bound, or the collapse time), ``clumps`` (confirmed fragments: radius, angle, mass, peak
Sigma, energy ratio), ``n_clumps``, ``collapsed`` (stopped by run.dt_floor), ``quasi_steady``,
``alpha_mean`` (mean alpha_reyn + alpha_grav over the outputs of the settled interval, the
second half of the run; NaN with fewer than 3 outputs there), ``alpha_gammie`` = 4 / (9 gamma
(gamma-1) beta), and whether the verdict can be trusted: ``resolved`` (H spans at least
``min_cells_per_h`` cells where Q < ``q_active``) and ``tracking_resolved`` (the bound
candidates were looked at often enough to be followed), each with a note when not. The
detector and tracker run at every snapshot and ``detect_per_orbit`` times per outer orbit
between them. ``stop_on_fragment`` ends the run once a fragment is confirmed. See
docs/fragmentation.md.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import math

import numpy as np

from gridisc.errors import ConfigError
from gridisc.config.params import param

PHYSICS = ("point_mass", "self_gravity", "forces", "artificial_viscosity", "compression_work",
           "beta_cooling", "transport_r", "orbital_advection")
OPTIONAL = {"indirect_term": "indirect=true", "wave_damping": "damping=true"}
SOLVERS = ("zeus",)
ANALYSIS_ONLY = ("band_lo", "band_hi", "clump_threshold", "clump_contour", "clump_min_cells",
                 "clump_match_radius", "bound_orbits", "stop_on_fragment", "min_cells_per_h",
                 "max_track_orbits")
TABLE_COLUMNS = ("fragmented", "resolved", "tracking_resolved", "t_fragment", "n_clumps",
                 "alpha_mean")


@dataclasses.dataclass(frozen=True)
class Params:
    """The Meru & Bate 2012 beta-cooled self-gravitating disc."""
    m_star: float = param(1.0, "stellar mass (sets point_mass.gm)", unit="M_star",
                          lo=0.0, lo_open=True)
    m_disc: float = param(0.1, "disc mass between r_in and r_out", unit="M_star",
                          lo=0.0, lo_open=True)
    r_in: float = param(0.25, "inner edge (sets grid.rmin)", unit="r0", lo=0.0, lo_open=True)
    r_out: float = param(25.0, "outer edge (sets grid.rmax)", unit="r0", lo=0.0, lo_open=True)
    p: float = param(1.0, "Sigma ~ r^-p")
    t_slope: float = param(0.5, "temperature (c_s^2) ~ r^-t_slope")
    q_out: float = param(2.0, "Toomre Q at r_out (adiabatic c_s, kappa = Omega_K)",
                         lo=0.0, lo_open=True)
    res: int = param(128, "radial cells (sets grid.nr, and grid.nphi for near-square cells "
                     "unless grid.nphi is given)",
                     lo=8)
    noise: float = param(0.01, "relative amplitude of the random Sigma (and e) perturbation, "
                         "uniform in [-noise, noise]", lo=0.0, hi=0.5)
    orbits: float = param(5.0, "run length (sets run.tmax)", unit="outer orbits",
                          lo=0.0, lo_open=True)
    outputs: float = param(4.0, "snapshots per outer orbit (sets io.dt_out)",
                           lo=0.0, lo_open=True)
    band_lo: float = param(2.0, "inner radius of the alpha band", unit="r0", lo=0.0)
    band_hi: float = param(20.0, "outer radius of the alpha band", unit="r0", lo=0.0)
    clump_threshold: float = param(10.0, "fragment candidates: Sigma above this times the ring "
                                   "mean", lo=1.0, lo_open=True)
    clump_contour: float = param(0.5, "a candidate's region grows down to this fraction of "
                                 "its peak Sigma (or its ring mean, if higher): the mass "
                                 "reported is the mass inside it", lo=0.0, lo_open=True,
                                 hi=1.0, hi_open=True)
    clump_min_cells: int = param(4, "a bound region of fewer cells is unresolved, not a "
                                 "fragment", lo=1)
    clump_match_radius: float = param(2.0, "the tracker takes a clump at the next look as the "
                                      "same within this many Hill radii (or region sizes, if "
                                      "larger) of its predicted place", lo=0.0, lo_open=True)
    bound_orbits: float = param(1.0, "a candidate must stay bound this many local orbits",
                                unit="orbits", lo=0.0)
    stop_on_fragment: bool = param(False, "end the run once a fragment is confirmed")
    min_cells_per_h: float = param(4.0, "the verdict is marked unresolved if the scale height "
                                   "H = c_s/Omega_K spans fewer radial cells than this where "
                                   "the disc is unstable (Q < q_active)", lo=0.0)
    detect_per_orbit: float = param(40.0, "run the fragment detector and tracker this many "
                                    "times per outer orbit between snapshots (0: at snapshots "
                                    "only); 40 keeps clumps at r >= 5 within the tracker's reach",
                                    lo=0.0)
    max_track_orbits: float = param(0.3, "the tracker can follow a clump between outputs at "
                                    "most this many local orbits apart; bound candidates seen "
                                    "at a coarser cadence mark the verdict", lo=0.0,
                                    lo_open=True)
    q_active: float = param(1.5, "rings with Toomre Q below this count as gravitationally "
                            "active for the resolution check (applied at each output, so it "
                            "is fixed for a run)", lo=0.0, lo_open=True)
    indirect: bool = param(False, "add the indirect term (star-centred frame)")
    damping: bool = param(False, "add wave-damping zones towards the initial state")


def outer_orbit(params) -> float:
    return 2.0 * math.pi * math.sqrt(params.r_out ** 3 / params.m_star)


def auto_nphi(res: int, r_in: float, r_out: float) -> int:
    """The 2^k or 3 2^k nearest in log to 2 pi / du (near-square cells)."""
    target = 2.0 * math.pi * res / math.log(r_out / r_in)
    cands = [m * 2 ** k for k in range(2, 16) for m in (1, 3)]
    return min(cands, key=lambda n: abs(math.log(n / target)))


def sigma0(params) -> float:
    """Sigma at r = 1 from the disc mass of the continuous profile."""
    a, b, k = params.r_in, params.r_out, 2.0 - params.p
    integral = math.log(b / a) if abs(k) < 1e-12 else (b ** k - a ** k) / k
    return params.m_disc / (2.0 * math.pi * integral)


def sound_speed2(params, r):
    """The adiabatic c_s^2(r) normalised to Q(r_out) = q_out."""
    s_out = sigma0(params) * params.r_out ** -params.p
    om_out = math.sqrt(params.m_star / params.r_out ** 3)
    c_out = params.q_out * math.pi * s_out / om_out
    return c_out ** 2 * (np.asarray(r) / params.r_out) ** -params.t_slope


def aspect_ratio(params, r):
    return np.sqrt(sound_speed2(params, r) * r / params.m_star)


def mass_weighted_h(params) -> float:
    r = np.geomspace(params.r_in, params.r_out, 4001)
    w = r ** (1.0 - params.p) * r            # Sigma r dr on a log grid (dr = r du)
    return float(np.sum(aspect_ratio(params, r) * w) / np.sum(w))


def _readable_h(h: float) -> float:
    """h for the resolved config: 6 decimals (at least 5 significant digits for h >= 0.01, the
    value every run so far used), 6 significant digits below, so that a cold disc's h never
    rounds to 0."""
    return round(h, 6) if h >= 0.01 else float(f"{h:.6g}")


def DEFAULTS(params):
    t_out = outer_orbit(params)
    return {"grid.nr": params.res,
            "grid.nphi": auto_nphi(params.res, params.r_in, params.r_out),
            "grid.rmin": params.r_in, "grid.rmax": params.r_out, "grid.spacing": "log",
            "eos.gamma": 5.0 / 3.0, "point_mass.gm": params.m_star,
            "self_gravity.h": _readable_h(mass_weighted_h(params)),
            "boundary.inner": "open", "boundary.outer": "open",
            "run.tmax": params.orbits * t_out, "io.dt_out": t_out / params.outputs,
            "run.dt_floor": 1e-3,
            # the heating budget of the history: the AV and compression counters
            "artificial_viscosity.budget": True, "compression_work.budget": True,
            # the softening follows the cooling disc's aspect ratio (docs/self_gravity.md),
            # and a temperature floor keeps the stable inner disc (Q >> 1) from cooling to
            # nothing (docs/fragmentation.md)
            "self_gravity.adapt_every": 20, "beta_cooling.floor": 0.1}


def validate(cfg):
    p, g = cfg.get("fragmentation"), cfg.grid
    if g.spacing != "log":
        raise ConfigError("problem fragmentation needs grid.spacing=log (FFT self-gravity, "
                          "near-square cells): remove grid.spacing")
    for key, want, name in (("rmin", p.r_in, "r_in"), ("rmax", p.r_out, "r_out")):
        if not math.isclose(getattr(g, key), want, rel_tol=1e-12):
            raise ConfigError(f"problem fragmentation: set fragmentation.{name}="
                              f"{getattr(g, key):g} instead of grid.{key} (the disc's mass "
                              f"and Q are normalised on it)")
    if g.nr != p.res and cfg.sources.get("grid.nphi", "").startswith("problem"):
        logging.getLogger("gridisc").warning(
            "fragmentation: grid.nr=%d keeps the nphi=%d of res=%d (cells not square): set "
            "res=%d instead, or give grid.nphi too", g.nr, g.nphi, p.res, g.nr)
    if not math.isclose(cfg.point_mass.gm, p.m_star, rel_tol=1e-12):
        raise ConfigError("problem fragmentation: set fragmentation.m_star instead of "
                          "point_mass.gm")
    if p.band_hi <= p.band_lo:
        raise ConfigError(f"fragmentation.band_hi={p.band_hi:g} must exceed band_lo="
                          f"{p.band_lo:g}")
    r = np.geomspace(p.r_in, p.r_out, 2001)
    h = aspect_ratio(p, r)
    if np.max(h) >= 1.0:
        i = int(np.argmax(h))
        raise ConfigError(f"problem fragmentation: q_out={p.q_out:g} with m_disc={p.m_disc:g} "
                          f"needs c_s/v_K = {h[i]:.3g} >= 1 at r = {r[i]:.3g} (no thin rotating "
                          f"disc): lower q_out or m_disc")


def time_unit(cfg):
    p = cfg.get("fragmentation")
    return ("outer orbits", outer_orbit(p))


@functools.lru_cache(maxsize=2)
def _sg_field(grid_section, sg_params):
    """The self-gravity field the diagnostics use: the operator's (same grid and parameters),
    built once per run's grid; its h is set to the operator's current one at each output."""
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import SelfGravityField
    return SelfGravityField(Grid.from_config(grid_section), sg_params)


def _field_of(sol):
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


def initial_state(grid, params, eos, ctx):
    from gridisc.scene.equilibrium import balanced_vphi, noisy_rings, self_gravity_of
    from gridisc.physics.point_mass import point_mass_acceleration
    from gridisc.gravity.field import check_seed
    r = grid.r_cells
    gm = ctx.gm
    sigma = sigma0(params) * r ** -params.p
    p = sigma * sound_speed2(params, r) / eos.gamma
    e = eos.energy(p)
    g_sg = self_gravity_of(grid, sigma, ctx)
    gr = point_mass_acceleration(grid.r_vr, gm, ctx.smoothing) + g_sg
    w_target = gm / r - (params.p + params.t_slope) * p / sigma \
        - r * 0.5 * (g_sg + np.append(g_sg[1:], g_sg[-1]))
    with np.errstate(invalid="ignore"):
        vphi = balanced_vphi(grid, sigma, e, gr, eos.gamma, grid.omega_frame, w_target)
    act = vphi[grid.i0:grid.i1]
    if not np.all(np.isfinite(act)):
        i = int(np.argmin(np.isfinite(act)))
        raise ConfigError(f"problem fragmentation: no rotating equilibrium at r = "
                          f"{grid.r_c[grid.i0 + i]:.3g} (pressure exceeds gravity): lower "
                          f"q_out or m_disc")
    check_seed(ctx.config.self_gravity, params.noise)
    sigma2, e2 = noisy_rings(sigma, e, grid.nphi, params.noise, ctx.rng)
    return {"sigma": sigma2, "e": e2, "vr": np.zeros_like(grid.r_vr), "vphi": vphi}


# -- history (f(grid, state, eos, params) -> float, on the full ghost-inclusive state) -------

def _ring_history(grid, state, eos, params):
    """(q_min, sigma_contrast, alpha_reyn, alpha_grav) from one pass over the state
    (:func:`gridisc.kernels.diagnostics.ring_stats`: the ring means of
    :mod:`gridisc.analysis.disc_diagnostics`, whose numpy functions give the same numbers
    from a snapshot). In numpy these took 25 ms of a 512 x 1024 history row."""
    from gridisc.analysis.disc_diagnostics import (alphas_from_means, band_mean_rings,
                                                   toomre_q_means)
    from gridisc.kernels.diagnostics import ring_stats
    out = np.empty((5, grid.n))
    g_phi = state.get("g_sg_phi")          # 0 on a 1D grid (absent without self-gravity)
    has_g = g_phi is not None
    g_r = state["g_sg_r"] if has_g else state["sigma"]
    ring_stats(state["sigma"], state["e"], state["vr"], state["vphi"], g_r,
               g_phi if has_g else state["sigma"], has_g, grid.i0, grid.i1, out)
    s, e_mean, s_max, t_reyn, gg = out[:, grid.i0:grid.i1]
    r, gm = grid.rc, params.m_star
    a_re, a_gr = alphas_from_means(r, s, e_mean, t_reyn, gg, eos.gamma, gm)
    area = grid.vol_c[grid.active] * 2.0 * math.pi
    q = toomre_q_means(r, s, e_mean, eos.gamma, gm)
    return (float(np.min(q)), float(np.max(s_max / s)),
            band_mean_rings(r, area, s, a_re, params.band_lo, params.band_hi),
            band_mean_rings(r, area, s, a_gr, params.band_lo, params.band_hi))


def _mdot(grid, state, face, sign):
    """Mass flux out of the grid through radial face ``face`` (sign: -1 inner, +1 outer)."""
    sf = 0.5 * (state["sigma"][face - 1] + state["sigma"][face])
    return float(sign * np.sum(sf * state["vr"][face]) * grid.r_f[face] * grid.dphi)


HISTORY = {
    ("q_min", "sigma_contrast", "alpha_reyn", "alpha_grav"): _ring_history,
    "mdot_inner": lambda grid, state, eos, params: _mdot(grid, state, grid.i0, -1.0),
    "mdot_outer": lambda grid, state, eos, params: _mdot(grid, state, grid.i1, 1.0),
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

def _detector(params):
    from gridisc.analysis.fragments import DetectorParams
    return DetectorParams(threshold=params.clump_threshold, contour=params.clump_contour,
                          min_cells=params.clump_min_cells, bound_orbits=params.bound_orbits,
                          match_radius=params.clump_match_radius)


def on_output(sol, params, memo):
    """Radial profiles for the snapshot; the band alphas and the fragment tracker in the memo."""
    from gridisc.analysis.disc_diagnostics import (alpha_profiles, band_mean, sigma_contrast,
                                                   toomre_q_rings)
    gamma, gm = sol.gamma, sol.gm
    omega_frame = sol.config.grid.omega_frame
    e = sol.p / (gamma - 1.0)
    g_r = g_phi = None
    field, grid = _field_of(sol)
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
    memo.setdefault("resolution", []).append([sol.t, *_cells_per_h(sol, e, q, params)])
    profiles = {"sigma_mean": sol.sigma.mean(axis=1), "q": q, "alpha_reyn": a_re,
                "alpha_grav": a_gr}
    _track(sol, params, memo, e, eps_hat)
    return profiles


def analysis_interval(cfg):
    """The tracker's cadence between snapshots: detect_per_orbit times per outer orbit."""
    p = cfg.get("fragmentation")
    return outer_orbit(p) / p.detect_per_orbit if p.detect_per_orbit > 0 else 0.0


def on_analysis(sol, params, memo):
    """Between snapshots: the detector and the tracker only (the memo is saved with the next
    snapshot; a restart repeats the same analysis times)."""
    field, _ = _field_of(sol)
    _track(sol, params, memo, sol.p / (sol.gamma - 1.0), getattr(field, "eps_hat", 0.0))


def _cadence(sol, params) -> float:
    """Code time between two looks of the tracker: the snapshot interval, or the analysis
    interval if shorter."""
    dt_out = float(sol.config.io.dt_out)
    if params.detect_per_orbit > 0:
        return min(dt_out, outer_orbit(params) / params.detect_per_orbit)
    return dt_out


def _track(sol, params, memo, e, eps_hat):
    """The detector on this state and the tracker's update, in the memo; asks the run to stop
    once a fragment is confirmed (stop_on_fragment)."""
    try:
        from gridisc.analysis.fragments import FragmentTracker, find_clumps
    except ImportError:                   # no detector installed: no verdict (see analyse)
        memo["detector"] = "unavailable"
        return
    gamma, gm = sol.gamma, sol.gm
    omega_frame = sol.config.grid.omega_frame
    nphi = sol.sigma.shape[1]
    phi_c = (np.arange(nphi) + 0.5) * (2.0 * math.pi / nphi)
    det = _detector(params)
    clumps = find_clumps(sol.r, phi_c, sol.r_f, sol.sigma, sol.vr, sol.vphi, e, gamma, gm,
                         eps_hat, det, omega_frame=omega_frame)
    tracker = FragmentTracker.from_json(memo.get("tracker", {}), det)
    tracker.update(sol.t, clumps, gm, omega_frame=omega_frame)
    memo["tracker"] = tracker.to_json()
    memo["candidates"] = [c.to_dict() for c in clumps]
    # can the tracker follow these candidates? Its interval between looks in local orbits at
    # each bound candidate (it predicts their Keplerian motion from one look to the next)
    dt_look = _cadence(sol, params)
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


def _cells_per_h(sol, e, q, params):
    """(fewest radial cells per H over the active rings (Q < q_active; the ring of lowest Q if
    none), the radius where that is): H = c_s / Omega_K with the ring-mean adiabatic c_s."""
    s = sol.sigma.mean(axis=1)
    cs = np.sqrt(sol.gamma * (sol.gamma - 1.0) * e.mean(axis=1) / s)
    n_h = cs / np.sqrt(sol.gm / sol.r ** 3) / np.diff(sol.r_f)
    active = q < params.q_active
    if not np.any(active):
        active = q == q.min()
    k = int(np.argmin(np.where(active, n_h, np.inf)))
    return float(n_h[k]), float(sol.r[k])


def analyse(sol, params, memo):
    if memo.get("detector") == "unavailable":
        return {"fragmented": None, "note": "gridisc.analysis.fragments is not installed: "
                "no fragment verdict"}
    from gridisc.analysis.fragments import FragmentTracker
    tracker = FragmentTracker.from_json(memo.get("tracker", {}), _detector(params))
    confirmed = list(tracker.confirmed())
    stop = str(memo.get("stop", ""))
    collapsed = "dt_floor" in stop
    bound_now = [c for c in memo.get("candidates", []) if c.get("bound")]
    fragmented = bool(confirmed) or (collapsed and bool(bound_now))
    t_frag = tracker.first_fragment_time
    if t_frag is None and fragmented:
        t_frag = sol.t                     # the collapse that stopped the run
    clumps = confirmed if confirmed else (bound_now if fragmented else [])
    series = np.array(memo.get("series", []), dtype=float).reshape(-1, 5)
    t_end = sol.t
    t_settle = 0.5 * t_end
    if t_frag is not None:
        t_end = min(t_end, t_frag)
    sel = (series[:, 0] >= t_settle) & (series[:, 0] <= t_end) if len(series) else []
    alpha = series[sel, 1] + series[sel, 2] if len(series) else np.array([])
    # fewer than 3 outputs in the settled interval: not enough data for a mean (NaN)
    alpha_mean = float(np.mean(alpha)) if len(alpha) >= 3 else float("nan")
    quasi = bool(not fragmented and not collapsed and len(alpha) >= 3 and alpha_mean > 0
                 and np.std(alpha) < 0.5 * alpha_mean)
    cooling = sol.config.beta_cooling
    beta = cooling.beta
    out = {"fragmented": fragmented, "t_fragment": t_frag,
           "t_fragment_orbits": None if t_frag is None else t_frag / outer_orbit(params),
           "clumps": clumps, "n_clumps": len(clumps), "collapsed": collapsed,
           "quasi_steady": quasi, "alpha_mean": alpha_mean, "n_settled_outputs": int(len(alpha)),
           "alpha_gammie": 4.0 / (9.0 * sol.gamma * (sol.gamma - 1.0) * beta)}
    if cooling.beta_slope != 0.0:
        out["alpha_gammie_note"] = "beta varies with r: alpha_gammie uses beta at r0"
    out.update(_resolution_verdict(memo, params, fragmented))
    out.update(_tracking_verdict(memo, params, fragmented))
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
    if not out["tracking_resolved"] and not fragmented:
        per_orbit = max(params.outputs, params.detect_per_orbit)
        need = math.ceil(per_orbit * x / params.max_track_orbits)
        out["tracking_note"] = (f"bound candidates were seen at {seen['outputs']} looks, but "
                                f"the tracker's interval is {x:.2g} local orbits at r = "
                                f"{r:.3g} (it follows clumps up to "
                                f"{params.max_track_orbits:g}): they could not be followed to "
                                f"a confirmation; rerun with detect_per_orbit >= {need}")
    return out


def _resolution_verdict(memo, params, fragmented):
    """Whether the run resolved the scale on which the disc fragments: the fewest cells per H
    over the outputs, where the disc was unstable. Below min_cells_per_h the unstable
    wavelengths (~2 pi H and shorter) are damped by the scheme's diffusion and smoothed by the
    softening, so "not fragmented" is not evidence of stability, and a clump may be a grid
    artefact: the verdict says so."""
    res = np.array(memo.get("resolution", []), dtype=float).reshape(-1, 3)
    if not len(res):
        return {"resolved": None}
    k = int(np.argmin(res[:, 1]))
    n_h, r_at = float(res[k, 1]), float(res[k, 2])
    out = {"cells_per_h_min": n_h, "cells_per_h_min_at_r": r_at,
           "resolved": bool(n_h >= params.min_cells_per_h)}
    if not out["resolved"]:
        what = ("the clumps may be grid artefacts" if fragmented else
                "'not fragmented' is not evidence that this disc is stable")
        out["resolution_note"] = (f"unresolved: H spans only {n_h:.2g} radial cells at "
                                  f"r = {r_at:.3g}, on the rings with Q < {params.q_active:g} "
                                  f"(or of lowest Q) (need >= {params.min_cells_per_h:g}; raise "
                                  f"res): {what}")
    return out
