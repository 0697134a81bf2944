"""A beta-cooled self-gravitating disc that fragments or settles into gravito-turbulence (Meru & Bate 2012).

The disc of Meru & Bate 2012 (MNRAS 427, 2022): M_star = ``m_star`` = 1, M_disc = ``m_disc``
= 0.1 between ``r_in`` = 0.25 and ``r_out`` = 25 (r0 = 1 is 1 au), Sigma ~ r^-p (p = 1), the
temperature T ~ c_s^2 ~ r^-t_slope (t_slope = 1/2), gamma = 5/3, normalised so that
Q(r_out) = ``q_out`` = 2 with Q = c_s Omega_K / (pi G Sigma): c_s the *adiabatic* sound speed
(c_s^2 = gamma P / Sigma; the isothermal one is smaller by sqrt(gamma)) and kappa = Omega_K.
Q ~ r^-3/4 here, so Q_min is at r_out. M_disc is the mass of the continuous profile,
2 pi Sigma_0 int r^(1-p) dr; the grid holds it to round-off for p = 1 (Sigma at the ring's
mid-point times its exact area), to O(du^2) for other p.

Physics: point mass, FFT self-gravity, forces, artificial viscosity, compression work,
beta cooling (``beta_cooling.beta``, ``.omega``, ``.ramp``), radial transport and orbital
advection; ``indirect=true`` adds the indirect term, ``damping=true`` wave-damping zones
towards the initial state. Grid: logarithmic (required), ``res`` radial cells and, unless
``grid.nphi`` is given, the 2^k or 3 2^k nearest (in log) to 2 pi / du, du = ln(r_out/r_in)/res
(near-square cells: res = 128 gives 192, 256 -> 384, 512 -> 768); ``grid.nr`` alone keeps
res's nphi (a warning says so). ``self_gravity.h`` is the
disc's mass-weighted aspect ratio int (c_s/v_K) Sigma r dr / int Sigma r dr (0.081 with the
defaults; the Plummer softening is eps_h h r), unless given, and it follows the disc as it
cools: ``self_gravity.adapt_every`` = 20 re-measures it every 20 steps. Cooling is pure beta
cooling in the alpha band, as in MB12; ``beta_cooling.floor`` = 0.1 with ``floor_rmax`` =
``band_lo`` stops it at a tenth of the initial temperature inside r = 2 only (the stable
inner disc, Q >= 4.2 there even at the floor; without it that disc cools until H is far
below a cell and the run fails), and ``floor_outer`` = 1e-6 at a millionth beyond (the voids
a collapsing clump empties, where round-off would turn e negative). docs/fragmentation.md
lists every default that is not MB12's.

Initial state: vr = 0, vphi from the *discrete* radial balance of the ZEUS source step (star
+ the disc's own FFT field of the initial axisymmetric Sigma, pressure, curvature;
:func:`gridisc.scene.equilibrium.balanced_vphi`), then Sigma and e multiplied by 1 + noise U(-1, 1)
(``noise`` = 0.01, the run's seeded generator, ``seed=``; with ``noise=0`` the disc is an
axisymmetric equilibrium whose only seed is round-off: the run warns at the start and its
results carry ``seed_note``). A disc whose pressure would exceed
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
(gamma-1) beta), the cooling actually done in the band (``cooling_fraction``, ``beta_eff``,
``alpha_cooling``, ``floor_mass_fraction``; ``cooling_limited`` and a note when a floor
withheld more than 3 %), when the disc became gravito-turbulent (``t_turbulent``) and whether
the first fragment formed before that (``fragment_in_transient``), and whether the verdict
can be trusted: ``resolved`` (H spans at least
``min_cells_per_h`` cells where Q < ``q_active``) and ``tracking_resolved`` (the bound
candidates were looked at often enough to be followed), each with a note when not. The
detector and tracker run at every snapshot and ``detect_per_orbit`` times per outer orbit
between them. ``stop_on_fragment`` ends the run once a fragment is confirmed. See
docs/fragmentation.md.
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from gridisc.analysis import fragmentation as _diagnostics
from gridisc.errors import ConfigError
from gridisc.scene import param

PHYSICS = ("point_mass", "self_gravity", "forces", "artificial_viscosity", "compression_work",
           "beta_cooling", "transport_r", "orbital_advection")
OPTIONAL = {"indirect_term": "indirect=true", "wave_damping": "damping=true"}
SOLVERS = ("zeus",)
# (keys the verdict reads only at the end; not the detector's clump_* and bound_orbits, whose
# tracker keeps decisions made with them in the memo, nor band_lo/band_hi, over which the
# memo's rows sum and which set floor_rmax at the start: a restart that changed those mixed
# two analyses in one verdict until 2026-12-25)
ANALYSIS_ONLY = ("stop_on_fragment", "min_cells_per_h", "max_track_orbits")
DEPARTURES = {
    "beta_cooling.floor": "cooling stops at this fraction of the initial temperature inside "
                          "floor_rmax (MB12: pure beta cooling everywhere); at Q >= 4.2 there, "
                          "that disc is stable either way",
    "beta_cooling.floor_rmax": "the floor acts only inside the alpha band's inner edge: the band "
                               "cools by pure beta cooling (cooling_fraction reports it)",
    "beta_cooling.floor_outer": "beyond floor_rmax cooling stops at this fraction only: the "
                                "voids a collapsing clump empties, where round-off would turn e "
                                "negative",
    "grid.nr": "a log grid of res cells (MB12: SPH particles); `resolved` says where H spans too "
               "few cells",
    "self_gravity.eps_h": "Plummer softening eps_h h r, h following the disc (SPH: adaptive)",
    "artificial_viscosity.q": "von Neumann-Richtmyer viscosity (SPH: alpha/beta viscosity)",
    "boundary.inner": "open edges (MB12: an accretion radius)",
    "run.dt_floor": "a collapsing clump ends the run with a final snapshot",
}
TABLE_COLUMNS = ("fragmented", "resolved", "tracking_resolved", "t_fragment", "n_clumps",
                 "alpha_mean")
# the boolean results a sweep's bracket can take as predicate= (docs/sweeps.md)
VERDICTS = ("fragmented", "resolved", "tracking_resolved", "quasi_steady", "collapsed",
            "cooling_limited", "fragment_in_transient", "relax_fragmented")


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
    clump_threshold: float = param(10.0, "fragment candidates: local maxima of Sigma above "
                                   "this times their ring's azimuthal median", lo=1.0,
                                   lo_open=True)
    clump_bound_threshold: float = param(5.0, "weaker local maxima, above this times the "
                                         "ring median, are kept when bound (an extended cold "
                                         "clump); at most clump_threshold", lo=1.0,
                                         lo_open=True)
    clump_contour: float = param(0.5, "a candidate's region grows down to this fraction of "
                                 "its peak Sigma (or its ring median, if higher), and by "
                                 "further factors of it while it holds fewer than "
                                 "clump_min_cells cells: the mass reported is the mass "
                                 "inside it", lo=0.0, lo_open=True,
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
                                   "H = c_s/Omega_K spans fewer cells (of the coarser side, "
                                   "max(dr, r dphi)) than this where the disc is unstable "
                                   "(Q < q_active)", lo=0.0)
    detect_per_orbit: float = param(150.0, "run the fragment detector and tracker this many "
                                    "times per outer orbit between snapshots (0: at snapshots "
                                    "only); 150 keeps clumps at r >= 2 (the alpha band) within "
                                    "the tracker's reach", lo=0.0)
    max_track_orbits: float = param(0.3, "the tracker can follow a clump between outputs at "
                                    "most this many local orbits apart; bound candidates seen "
                                    "at a coarser cadence mark the verdict", lo=0.0,
                                    lo_open=True)
    q_active: float = param(1.5, "rings with Toomre Q below this count as gravitationally "
                            "active for the resolution check (applied at each output, so it "
                            "is fixed for a run)", lo=0.0, lo_open=True)
    indirect: bool = param(False, "add the indirect term (star-centred frame)")
    damping: bool = param(False, "add wave-damping zones towards the initial state")

    def __post_init__(self):
        # checked here, before DEFAULTS derives the grid from the radii
        if not self.r_out > self.r_in:
            raise ConfigError(f"fragmentation.r_in={self.r_in:g} must be below "
                              f"r_out={self.r_out:g}")


def _outer_orbit(params) -> float:
    return 2.0 * math.pi * math.sqrt(params.r_out ** 3 / params.m_star)


def _auto_nphi(res: int, r_in: float, r_out: float) -> int:
    """The 2^k or 3 2^k nearest in log to 2 pi / du (near-square cells)."""
    target = 2.0 * math.pi * res / math.log(r_out / r_in)
    cands = [m * 2 ** k for k in range(2, 16) for m in (1, 3)]
    return min(cands, key=lambda n: abs(math.log(n / target)))


def _sigma0(params) -> float:
    """Sigma at r = 1 from the disc mass of the continuous profile."""
    a, b, k = params.r_in, params.r_out, 2.0 - params.p
    integral = math.log(b / a) if abs(k) < 1e-12 else (b ** k - a ** k) / k
    return params.m_disc / (2.0 * math.pi * integral)


def _sound_speed2(params, r):
    """The adiabatic c_s^2(r) normalised to Q(r_out) = q_out."""
    s_out = _sigma0(params) * params.r_out ** -params.p
    om_out = math.sqrt(params.m_star / params.r_out ** 3)
    c_out = params.q_out * math.pi * s_out / om_out
    return c_out ** 2 * (np.asarray(r) / params.r_out) ** -params.t_slope


def _aspect_ratio(params, r):
    return np.sqrt(_sound_speed2(params, r) * r / params.m_star)


def _mass_weighted_h(params) -> float:
    r = np.geomspace(params.r_in, params.r_out, 4001)
    w = r ** (1.0 - params.p) * r            # Sigma r dr on a log grid (dr = r du)
    return float(np.sum(_aspect_ratio(params, r) * w) / np.sum(w))


def _readable_h(h: float) -> float:
    """h for the resolved config: 6 decimals (at least 5 significant digits for h >= 0.01, the
    value every run so far used), 6 significant digits below, so that a cold disc's h never
    rounds to 0."""
    return round(h, 6) if h >= 0.01 else float(f"{h:.6g}")


# the keys DEFAULTS derives from the scene's keys -> the scene keys to set instead: a file or
# the command line giving one at another value is refused (gridisc.config.derived); None: a
# given value wins, as documented (grid.nr and grid.nphi, self_gravity.h with adapt_every=0,
# beta_cooling.floor_rmax=0: docs/fragmentation.md)
DERIVED = {"grid.rmin": "r_in", "grid.rmax": "r_out", "point_mass.gm": "m_star",
           "run.tmax": "orbits", "io.dt_out": "outputs", "grid.nr": None, "grid.nphi": None,
           "self_gravity.h": None, "beta_cooling.floor_rmax": None}


def DEFAULTS(params):
    t_out = _outer_orbit(params)
    return {"grid.nr": params.res,
            "grid.nphi": _auto_nphi(params.res, params.r_in, params.r_out),
            "grid.rmin": params.r_in, "grid.rmax": params.r_out, "grid.spacing": "log",
            "eos.gamma": 5.0 / 3.0, "point_mass.gm": params.m_star,
            "self_gravity.h": _readable_h(_mass_weighted_h(params)),
            "boundary.inner": "open", "boundary.outer": "open",
            "run.tmax": params.orbits * t_out, "io.dt_out": t_out / params.outputs,
            "run.dt_floor": 1e-3,
            # the heating budget of the history: the AV and compression counters
            "artificial_viscosity.budget": True, "compression_work.budget": True,
            # the softening follows the cooling disc's aspect ratio (docs/self_gravity.md);
            # a temperature floor keeps the stable inner disc, inside the alpha band, from
            # cooling to nothing; beyond it the disc cools by pure beta cooling, as in MB12,
            # down to 1e-6 of its initial temperature (round-off protection in the voids a
            # collapsing clump empties, where e would otherwise turn negative; docs/
            # fragmentation.md measures what it withholds)
            "self_gravity.adapt_every": 20, "self_gravity.centred_field": True,
            "beta_cooling.floor": 0.1,
            "beta_cooling.floor_rmax": params.band_lo, "beta_cooling.floor_outer": 1e-6}


def validate(cfg):
    p, g = cfg.get("fragmentation"), cfg.grid
    from gridisc.physics.beta_cooling import check_relax_beta
    check_relax_beta(cfg)
    if not cfg.self_gravity.centred_field:
        raise ConfigError("problem fragmentation: its history's alpha_grav needs the field at "
                          "the cell centres: remove self_gravity.centred_field=false")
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
    if p.clump_bound_threshold > p.clump_threshold:
        raise ConfigError(f"fragmentation.clump_bound_threshold={p.clump_bound_threshold:g} "
                          f"must not exceed clump_threshold={p.clump_threshold:g}")
    if p.band_hi <= p.band_lo:
        raise ConfigError(f"fragmentation.band_hi={p.band_hi:g} must exceed band_lo="
                          f"{p.band_lo:g}")
    src = cfg.sources.get("self_gravity.h", "")
    if (src == "command line" or src.startswith(("config", "file"))) and \
            cfg.sources.get("self_gravity.adapt_every", "").startswith("problem") and \
            cfg.self_gravity.adapt_every > 0:
        # the scene's adaptive softening would replace the h given after its first 20 steps
        raise ConfigError(f"problem fragmentation: self_gravity.h={cfg.self_gravity.h:g} is "
                          f"replaced by the adaptive softening after "
                          f"{cfg.self_gravity.adapt_every} steps (the scene's "
                          f"self_gravity.adapt_every): add self_gravity.adapt_every=0 to keep "
                          f"it fixed")
    if not 0.0 < p.band_lo < p.r_out:
        # (band_lo is also the temperature floor's floor_rmax: 0 would floor it everywhere;
        # a band with no ring centre is refused below)
        raise ConfigError(f"fragmentation.band_lo={p.band_lo:g} must lie in (0, r_out) = (0, "
                          f"{p.r_out:g}): the alpha band's inner edge, inside which the "
                          f"temperature floor acts (0 would floor it everywhere), in the disc")
    if p.band_hi > p.r_out and cfg.set_away("fragmentation.band_hi"):
        # the band's rings end at the disc's edge: a band_hi given beyond it was cut there
        # without a word, and the run recorded the band as given (before 2026-12-25); the
        # default (20) ends at the edge of a smaller disc, as docs/fragmentation.md says
        raise ConfigError(f"fragmentation.band_hi={p.band_hi:g} lies beyond r_out={p.r_out:g}, "
                          f"the disc's outer edge, where the alpha band ends: give band_hi <= "
                          f"r_out")
    from gridisc.mesh.grid import Grid
    grid = Grid(g.nr, g.rmin, g.rmax, spacing="log")
    r_c = grid.r_c[grid.i0:grid.i1]                  # the active rings (not the ghosts)
    inside = int(np.count_nonzero((r_c >= p.band_lo) & (r_c <= p.band_hi)))
    if inside == 0:
        # the band's alphas are ring means over the centres in it: none, and every alpha,
        # the cooling balance and t_turbulent would be NaN under status ok (before
        # 2026-12-25 they were)
        raise ConfigError(f"fragmentation: the alpha band [{p.band_lo:g}, {p.band_hi:g}] holds "
                          f"no ring centre of the grid (grid.nr={g.nr} over [{g.rmin:g}, "
                          f"{g.rmax:g}]): widen band_lo, band_hi")
    r = np.geomspace(p.r_in, p.r_out, 2001)
    h = _aspect_ratio(p, r)
    if np.max(h) >= 1.0:
        i = int(np.argmax(h))
        raise ConfigError(f"problem fragmentation: q_out={p.q_out:g} with m_disc={p.m_disc:g} "
                          f"needs c_s/v_K = {h[i]:.3g} >= 1 at r = {r[i]:.3g} (no thin rotating "
                          f"disc): lower q_out or m_disc")


def time_unit(cfg):
    p = cfg.get("fragmentation")
    return ("outer orbits", _outer_orbit(p))


def initial_state(grid, params, eos, ctx):
    from gridisc.scene.equilibrium import balanced_vphi, noisy_rings, self_gravity_of
    from gridisc.physics.point_mass import point_mass_acceleration
    from gridisc.gravity.field import check_seed
    r = grid.r_c
    gm = ctx.gm
    sigma = _sigma0(params) * r ** -params.p
    p = sigma * _sound_speed2(params, r) / eos.gamma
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
    if params.noise == 0.0:
        logging.getLogger("gridisc.problem.fragmentation").warning(
            "fragmentation: %s", _diagnostics.UNSEEDED_NOTE)
    sigma2, e2 = noisy_rings(sigma, e, grid.nphi, params.noise, ctx.rng)
    return {"sigma": sigma2, "e": e2, "vr": np.zeros_like(grid.r_vr), "vphi": vphi}


# -- history, outputs and the verdict: gridisc.analysis.fragmentation ------------------------

HISTORY = _diagnostics.HISTORY
HISTORY_UNITS = _diagnostics.HISTORY_UNITS


def on_output(sol, params, memo):
    """Radial profiles for the snapshot; the band alphas and the fragment tracker in the memo."""
    return _diagnostics.output_diagnostics(sol, params, memo, _outer_orbit(params))


def analysis_interval(cfg):
    """The tracker's cadence between snapshots: detect_per_orbit times per outer orbit."""
    p = cfg.get("fragmentation")
    return _outer_orbit(p) / p.detect_per_orbit if p.detect_per_orbit > 0 else 0.0


def on_analysis(sol, params, memo):
    """Between snapshots: the detector and the tracker only."""
    _diagnostics.track_between_outputs(sol, params, memo, _outer_orbit(params))


def analyse(sol, params, memo):
    return _diagnostics.verdict(sol, params, memo, _outer_orbit(params))
