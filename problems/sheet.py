"""The local shearing sheet: a 2D patch of a disc in the frame rotating at Omega (Hill's equations).

A Cartesian box, x radial in [-L/2, L/2], y azimuthal in [0, L), shearing-periodic in x and
periodic in y (``boundary=shearing``), with the background flow vy0 = -q Omega x advected by
the orbital advection (FARGO) and Hill's Coriolis and tidal terms (``hill``). The state stores
the deviation vy' = vy + q Omega x in ``vphi`` and vx in ``vr``. Units: Omega = 1, Sigma0 = 1 and
the adiabatic sound speed c_s0 = sqrt(gamma P0 / Sigma0) = 1, so H0 = c_s0 / Omega = 1 and
the box size ``L`` is in H0; ``Q`` = c_s0 kappa / (pi G Sigma0) sets G (used by self-gravity,
when it is on). The kinetic energy and the Reynolds stress are those of the deviation.

``wave`` picks the set-up: ``none`` (uniform, Sigma and e times 1 + noise U(-1, 1) from the
run's seeded generator), ``epicycle`` (uniform vx = amp c_s0: the box's mean velocity turns at
kappa = sqrt(2 (2 - q)) Omega), ``density`` (Sigma = 1 + amp cos(k x), k = 2 pi mode / L, from
rest and isentropic: a standing axisymmetric wave with omega^2 = kappa^2 + c_s0^2 k^2 on the
continuum) and ``blob`` (an isobaric Gaussian of Sigma, width ``width`` H0, centred on the
x boundary at y = L/2: the sheared flow carries it across the shearing boundary; the exact
solution is the initial field at (x, y + q Omega x t)).

``sg=true`` adds the sheet's self-gravity (``sheet_gravity``, G from ``Q``, optional
``softening`` with ``eps`` in H0). ``cooling=true`` adds beta cooling (``beta_cooling``,
t_cool = beta / Omega, ``beta=`` its beta_cooling.beta, default 10) with the heating budget
(``artificial_viscosity.budget``, ``compression_work.budget``), ``run.dt_floor`` = 1e-3
(a collapsing clump ends the run with a final snapshot) and ``beta_cooling.floor`` = 1e-6 (the
voids a collapsing clump empties, where the cooled e would fall to round-off). With
``relax_orbits`` = R > 0 the run starts relaxed: R orbits at ``relax_beta`` (beta_cooling's,
20), then beta, for ``orbits`` more; the verdict's settled interval is the second half of the
time after R, and a fragment bound before R is reported (``relax_fragmented``, a note).

History: the box means ``vx_mean`` and ``vy_mean`` (of vy'), ``mode_amp`` (the cos(k x) part
of Sigma - 1, for ``density``), ``alpha_reyn``, ``sigma_contrast`` (max Sigma / <Sigma>) and
``q_toomre`` (c_s kappa / (pi G <Sigma>), c_s^2 = <Sigma c_s^2> / <Sigma>); with ``sg``,
``alpha_grav`` and ``alpha_grav_2h`` (``sheet_gravity``); with ``cooling``, ``e_av_heat``,
``e_pdv`` and ``e_cooled``. The stresses as alpha, as the fragmentation scene's: alpha =
T / (q <Sigma c_s^2>) (2/3 T / <Sigma c_s^2> at q = 3/2), <Sigma c_s^2> = gamma (gamma-1) <e>
the box's actual mean (not c_s0^2); the Reynolds stress T = <Sigma dvx dvy'>, dv the
deviation from the mass-weighted mean of its x row (the sheet's ring), velocities at the
cell centres; alpha_grav the razor-thin sheet's exact <int g_x g_y dz> / (4 pi G), and
alpha_grav_2h the fragmentation scene's midplane form over 2H.

Results: ``mass_change`` (relative to the mass at t = 0, which the memo keeps through restarts
and regrids; to round-off); for ``blob`` ``l1_sigma_error`` (the mean
|Sigma - exact| over amp) and ``max_sigma``. For ``wave=none`` the gravito-turbulence verdict
of the series sampled ``samples`` times per orbit (and at every snapshot): ``alpha_mean``
(alpha_reyn + alpha_grav over the settled interval, the second half of the run, as the
fragmentation scene's; NaN with fewer than 3 samples), ``alpha_reyn_mean``,
``alpha_grav_mean``, ``alpha_grav_2h_mean``, ``cells_per_h`` (H = c_s / Omega over the
coarser of dx and dy, the fewest over the settled samples, or over every sample when none is
settled), ``resolved`` (cells_per_h >= ``min_cells_per_h``, with a ``resolution_note`` when
not, as the fragmentation scene's), ``box_wavelengths`` (L / (2 pi H) with the sheet's
mean settled H: how many of its most unstable wavelengths the box holds, with a ``box_note``
below 1); the fragmentation scene's fragment keys from the
bound-clump detector and its tracker (``sg`` only: gridisc.analysis.sheet_fragments, its
looks ``detect_per_orbit`` times per orbit and at every snapshot, the thresholds
``clump_*`` and ``bound_orbits``): ``fragmented`` (a clump bound for ``bound_orbits``, or a
collapse with a bound candidate), ``t_fragment``, ``clumps``, ``n_clumps``, ``collapsed``,
``tracking_resolved``, and ``stop_on_fragment`` ends the run at the confirmation; the
contrast criterion apart, ``contrast_fragmented`` and ``t_contrast_fragment`` (max Sigma /
<Sigma> above ``fragment_contrast`` at every sample from then to the last, for
``fragment_orbits`` at least or until a collapse); with ``cooling``
``alpha_gammie`` = 1 / (q^2 gamma (gamma-1) beta) (4 / (9 gamma (gamma-1) beta) at q = 3/2),
the cooling actually done (``cooling_fraction``, ``beta_eff``, ``alpha_cooling``),
``quasi_steady``, ``alpha_over_cooling`` (the fragmentation verdict's functions) and the
settled interval's budget: ``heating`` (artificial viscosity + compression work),
``cooling_done``, ``e_int_change`` and ``heating_over_cooling``. An unseeded gravito-
turbulence run (``noise=0`` with ``sg`` or ``cooling``: an exact equilibrium) warns at the
start and carries ``seed_note``.
"""
from __future__ import annotations

import dataclasses
import functools
import logging
import math

import numpy as np

from gridisc.analysis import fragmentation as _verdict
from gridisc.errors import ConfigError
from gridisc.physics.sheet_gravity import sheet_alpha as _alpha
from gridisc.scene import param

# under "gridisc", whose warnings the run's summary collects (this module is loaded under
# another name, outside the package)
_log = logging.getLogger("gridisc.problem.sheet")

_UNSEEDED_NOTE = ("noise=0: the uniform sheet is an exact equilibrium with no perturbation to "
                  "grow, so the run tests no beta (it neither fragments nor turns turbulent); "
                  "seed it with noise > 0 (the study uses 0.01)")

PHYSICS = ("hill", "forces", "artificial_viscosity", "compression_work", "transport_r",
           "orbital_advection")
OPTIONAL = {"sheet_gravity": "sg=true", "beta_cooling": "cooling=true"}
SOLVERS = ("zeus",)
# the boolean results a sweep's bracket can take as predicate= (docs/sweeps.md)
VERDICTS = ("fragmented", "resolved", "tracking_resolved", "quasi_steady", "collapsed",
            "cooling_limited", "fragment_in_transient", "relax_fragmented",
            "contrast_fragmented", "beta_tested")
# (not the detector's clump_* and bound_orbits: its tracker keeps decisions made with them in
# the memo, and a restart that changed them mixed two detectors in one verdict)
ANALYSIS_ONLY = ("samples", "min_cells_per_h", "fragment_contrast", "fragment_orbits",
                 "stop_on_fragment", "detect_per_orbit")

_WAVES = ("none", "epicycle", "density", "blob")


@dataclasses.dataclass(frozen=True)
class Params:
    """The shearing sheet."""
    L: float = param(16.0, "box size, in y and x", unit="H0", lo=0.0, lo_open=True)
    n: int = param(128, "cells per side (nx, ny set each side apart)", lo=4)
    nx: int = param(0, "cells in x (0: n)", lo=0)
    ny: int = param(0, "cells in y (0: n)", lo=0)
    Q: float = param(1.5, "Toomre Q = c_s0 kappa / (pi G Sigma0) of the uniform state (sets G)",
                     lo=0.0, lo_open=True)
    q_shear: float = param(1.5, "shear parameter q = -dln Omega / dln r (3/2 Keplerian)",
                           lo=0.0, hi=2.0, hi_open=True)
    orbits: float = param(1.0, "run length in orbits (2 pi / Omega)", lo=0.0, lo_open=True)
    wave: str = param("none", "set-up: none (noise), epicycle, density, blob", choices=_WAVES)
    amp: float = param(0.01, "amplitude: of vx / c_s0 (epicycle), of Sigma (density, blob)",
                       lo=0.0)
    mode: int = param(1, "density: wavelengths across the box in x", lo=1)
    width: float = param(1.0, "blob: Gaussian width", unit="H0", lo=0.0, lo_open=True)
    sg: bool = param(False, "the sheet's own self-gravity (G from Q)")
    softening: str = param("none", "sg: thickness softening of the razor-thin kernel: none, "
                           "rational or exponential", choices=("none", "rational",
                                                                "exponential"))
    eps: float = param(0.0, "sg: softening length, in H0 (or, with follow_h, in the current "
                       "H)", unit="H0", lo=0.0)
    follow_h: bool = param(False, "sg: the softening length eps follows the sheet's scale "
                           "height H(t) = sqrt(gamma (gamma-1) <e> / <Sigma>) / Omega "
                           "(sheet_gravity.follow_h; needs a softening)")
    noise: float = param(0.0, "none: relative amplitude of the random Sigma and e "
                         "perturbations (uniform in [-noise, noise], seeded by run.seed)",
                         lo=0.0, hi=0.5)
    cooling: bool = param(False, "beta cooling (beta_cooling; t_cool = beta / Omega, beta= "
                          "sets it) with the heating budget and the cooling verdict")
    relax_orbits: float = param(0.0, "cooling: a relaxed start, this many orbits at "
                                "relax_beta= (beta_cooling.relax_beta, 20) before beta= "
                                "(sets beta_cooling.relax); the verdict judges the time after "
                                "it, and orbits= counts from it", unit="orbits", lo=0.0)
    samples: float = param(4.0, "none: the verdict's diagnostic samples per orbit (and one "
                           "at every snapshot)", lo=0.0, lo_open=True)
    fragment_contrast: float = param(10.0, "none: contrast_fragmented when max Sigma / "
                                     "<Sigma> stays above this to the end of the run, for "
                                     "fragment_orbits at least", lo=1.0, lo_open=True)
    fragment_orbits: float = param(1.0, "none: how long the contrast must stay above "
                                   "fragment_contrast (unless the run collapsed)",
                                   unit="orbits", lo=0.0)
    clump_threshold: float = param(10.0, "sg: fragment candidates are local maxima of Sigma "
                                   "above this times the median of their x row", lo=1.0,
                                   lo_open=True)
    clump_bound_threshold: float = param(5.0, "sg: weaker local maxima, above this times the "
                                         "row median, are kept when bound; at most "
                                         "clump_threshold", lo=1.0, lo_open=True)
    clump_contour: float = param(0.5, "sg: a candidate's region grows down to this fraction "
                                 "of its peak Sigma (or its row median, if higher), and by "
                                 "further factors of it while it holds fewer than "
                                 "clump_min_cells cells", lo=0.0,
                                 lo_open=True, hi=1.0, hi_open=True)
    clump_min_cells: int = param(4, "sg: a bound region of fewer cells is unresolved, not a "
                                 "fragment", lo=1)
    clump_match_radius: float = param(2.0, "sg: the tracker takes a clump at the next look as "
                                      "the same within this many Hill radii (or region "
                                      "sizes, if larger) of its place carried by the shear",
                                      lo=0.0, lo_open=True)
    bound_orbits: float = param(1.0, "sg: a candidate must stay bound this long to be a "
                                "fragment", unit="orbits", lo=0.0)
    stop_on_fragment: bool = param(False, "sg: end the run once a fragment is confirmed")
    min_cells_per_h: float = param(4.0, "none: the verdict is marked unresolved (resolved "
                                   "false, a note) if its cells_per_h, the fewest cells per "
                                   "H over the settled samples, is below this (as the "
                                   "fragmentation scene's)", lo=0.0)
    detect_per_orbit: float = param(40.0, "sg: the fragment detector's looks per orbit (and "
                                    "one at every snapshot; at least samples): the tracker "
                                    "predicts the shear's motion only, and a bound clump's "
                                    "own drift between looks must stay within its reach",
                                    lo=0.0)


# the keys DEFAULTS derives from the scene's keys -> the scene keys to set instead: a file or
# the command line giving one at another value is refused (gridisc.config.derived)
DERIVED = {"grid.nr": ("n", "nx"), "grid.nphi": ("n", "ny"), "grid.rmin": "L", "grid.rmax": "L",
           "grid.ly": "L", "grid.shear_q": "q_shear", "run.tmax": ("orbits", "relax_orbits"),
           "sheet_gravity.g": ("Q", "q_shear"), "sheet_gravity.softening": "softening",
           "sheet_gravity.eps": "eps", "sheet_gravity.follow_h": "follow_h",
           "beta_cooling.relax": "relax_orbits"}


def DEFAULTS(params):
    nx = params.nx or params.n
    ny = params.ny or params.n
    out = {"grid.geometry": "sheet", "grid.spacing": "uniform", "grid.nr": nx,
            "grid.nphi": ny, "grid.rmin": -0.5 * params.L, "grid.rmax": 0.5 * params.L,
            "grid.ly": params.L, "grid.omega_sheet": 1.0, "grid.shear_q": params.q_shear,
            "run.tmax": 2.0 * math.pi * (params.orbits + params.relax_orbits),
            "eos.gamma": 2.0,
            "boundary.inner": "shearing", "boundary.outer": "shearing"}
    if params.sg:
        out.update({"sheet_gravity.g": _gravity_constant(params),
                    "sheet_gravity.softening": params.softening,
                    "sheet_gravity.eps": params.eps,
                    "sheet_gravity.follow_h": params.follow_h})
    if params.cooling:
        # the heating budget of the history and the verdict; a collapsing clump stops the
        # run with a final snapshot (as in the fragmentation scene)
        # run with a final snapshot (as in the fragmentation scene); a temperature floor of a
        # millionth of the initial one, in the voids a collapsing clump empties (there the
        # cooled e falls to round-off and the transport turned it negative: a beta = 1 run at
        # 512^2 failed so); the verdict reports any cooling it withheld
        out.update({"artificial_viscosity.budget": True, "compression_work.budget": True,
                    "run.dt_floor": 1e-3, "beta_cooling.floor": 1e-6})
        if params.relax_orbits > 0:
            out["beta_cooling.relax"] = params.relax_orbits
    return out


# the scene keys only one set-up reads -> (what reads them, whether this configuration does;
# not mode, which the history's mode_amp reads for every wave):
# a value other than the default given for a set-up that does not read it is refused (it did
# nothing before 2026-12-25, and the run recorded it as if it had)
_READ_BY = {
    "amp": ("wave=epicycle, density or blob", lambda p: p.wave != "none"),
    "width": ("wave=blob", lambda p: p.wave == "blob"),
    # the gravito-turbulence verdict's keys, and its detector's (the detector looks only at
    # a wave=none sheet: before 2026-12-25 these were accepted with a wave set, and ignored)
    **{k: ("wave=none (the gravito-turbulence verdict)", lambda p: p.wave == "none")
       for k in ("samples", "fragment_contrast", "fragment_orbits", "min_cells_per_h")},
    **{k: ("sg=true with wave=none (the bound-clump detector)",
           lambda p: p.sg and p.wave == "none")
       for k in ("clump_threshold", "clump_bound_threshold", "clump_contour",
                 "clump_min_cells", "clump_match_radius", "bound_orbits", "stop_on_fragment",
                 "detect_per_orbit")},
}


def _unread_keys(config, p) -> None:
    """Refuse a scene key given (file or command line) at a value other than its default
    for a set-up that does not read it (:data:`_READ_BY`)."""
    for key, (reader, reads) in _READ_BY.items():
        # (a restart's snapshot keeps what its run was given: it continues, as it ran)
        source = config.set_away(f"sheet.{key}")
        if reads(p) or source is None:
            continue
        raise ConfigError(f"sheet.{key}={getattr(p, key)} ({source}) is read only with "
                          f"{reader}, which this run does not set: it would do nothing "
                          f"(leave it out, or set {reader.split(' (')[0]})")


def validate(config):
    p = config.get("sheet")
    g = config.grid
    _unread_keys(config, p)
    if p.clump_bound_threshold > p.clump_threshold:
        raise ConfigError(f"sheet.clump_bound_threshold={p.clump_bound_threshold:g} must not "
                          f"exceed clump_threshold={p.clump_threshold:g}")
    if g.geometry != "sheet":
        raise ConfigError("problem sheet needs grid.geometry=sheet")
    if not p.sg and (p.softening != "none" or p.eps > 0):
        raise ConfigError("sheet.softening and sheet.eps soften the self-gravity: they need "
                          "sg=true (without it they did nothing)")
    if p.sg:
        # the field's own checks (gridisc/gravity/sheet.py), on the scene's keys before
        # anything is built or said (before 2026-12-25 each of a study's runs failed on the
        # softening's pairing, and a one-cell-wide sheet after the start's warnings)
        from gridisc.gravity.sheet import check_args
        check_args(g.nr, g.nphi, p.softening, p.eps, prefix="sheet: sg=true: ",
                   keys=("sheet.softening", "sheet.eps"))
    if 2 * p.mode >= g.nr:
        # (the density wave's cos(2 pi mode x / L) and the history's mode_amp: at
        # mode >= nx / 2 the wave aliases onto a longer one, or onto zero at the cell
        # centres, and wave=density started with no perturbation at all)
        raise ConfigError(f"sheet.mode={p.mode} needs at least 2 cells per wavelength: with "
                          f"nx={g.nr} it must be below {g.nr // 2 + g.nr % 2} (raise n or "
                          f"nx, or lower mode)")
    if p.wave != "none" and p.noise > 0:
        raise ConfigError(f"sheet.noise seeds the wave=none sheet; wave={p.wave} sets its own "
                          f"perturbation (amp=): leave noise out (it did nothing)")
    if "beta_cooling" in config.physics:       # (before any run or sweep starts)
        from gridisc.physics.beta_cooling import check_relax_beta, check_sheet_floor
        check_sheet_floor(config.beta_cooling)
        check_relax_beta(config)
    if p.follow_h and not p.sg:
        raise ConfigError("sheet.follow_h needs sg=true (it is the self-gravity's softening)")
    if p.follow_h and p.softening == "none":
        raise ConfigError("sheet.follow_h needs a softening (sheet.softening=rational or "
                          "exponential, with sheet.eps > 0 in units of H)")
    if p.relax_orbits > 0 and "beta_cooling" not in config.physics:
        raise ConfigError("sheet.relax_orbits needs cooling=true (the relaxed start is a "
                          "beta cooling at relax_beta)")
    if "beta_cooling" in config.physics and abs(config.beta_cooling.relax - p.relax_orbits) > 0:
        raise ConfigError("problem sheet: set the relaxed start with sheet.relax_orbits, not "
                          "beta_cooling.relax")
    if abs(g.shear_q - p.q_shear) > 0 or abs(g.ly - p.L) > 0 or \
            abs(g.rmax - g.rmin - p.L) > 1e-12 * p.L:
        raise ConfigError("problem sheet: set the box with sheet.L and sheet.q_shear, not "
                          "grid.ly, grid.rmin, grid.rmax or grid.shear_q")
    if g.omega_sheet != 1.0:
        # Q's G, kappa, H0 = c_s0 / Omega and the orbits of run.tmax all take Omega = 1
        raise ConfigError(f"problem sheet: grid.omega_sheet={g.omega_sheet:g}: the scene's "
                          f"units are Omega = 1 (Q sets G, orbits set run.tmax, H0 = c_s0 / "
                          f"Omega); leave grid.omega_sheet at 1")


def time_unit(config):
    return "orbits", 2.0 * math.pi / config.grid.omega_sheet


def _kappa(q: float) -> float:
    return math.sqrt(2.0 * (2.0 - q))


def _gravity_constant(params) -> float:
    """G of the sheet's units: Q = c_s0 kappa / (pi G Sigma0) with c_s0 = Sigma0 = Omega = 1."""
    return _kappa(params.q_shear) / (math.pi * params.Q)


def _blob(x, y, t, params, shear):
    """The blob carried by the shear: the doubly periodic initial field (period L in x and y,
    centred on (-L/2, L/2), nearest images) at (x, y + S x t), S = q Omega; it is
    shearing-periodic, f(x + L, y) = f(x, y + S L t)."""
    L = params.L
    dx = (x + 0.5 * L + 0.5 * L) % L - 0.5 * L
    dy = (y + shear * x * t - 0.5 * L + 0.5 * L) % L - 0.5 * L
    return 1.0 + params.amp * np.exp(-(dx ** 2 + dy ** 2) / params.width ** 2)


def initial_state(grid, params, eos, ctx):
    gamma = eos.gamma
    shape = (grid.n, grid.nphi)
    x = grid.r_c[:, None]
    y = grid.phi_c[None, :]
    sigma = np.ones(shape)
    vx = np.zeros(shape)
    p0 = 1.0 / gamma                        # c_s0^2 = gamma P0 / Sigma0 = 1
    p = np.full(shape, p0)
    if params.wave == "epicycle":
        vx[...] = params.amp
    elif params.wave == "density":
        k = 2.0 * math.pi * params.mode / params.L
        sigma = sigma + params.amp * np.cos(k * x) * np.ones(shape)
        p = p0 * sigma ** gamma             # isentropic: c_s^2 = gamma P / Sigma
    elif params.wave == "blob":
        sigma = _blob(x, y, 0.0, params, grid.shear) * np.ones(shape)
    elif params.noise > 0:
        u = ctx.rng.uniform(-1.0, 1.0, size=shape)
        sigma = sigma * (1.0 + params.noise * u)
        p = p * (1.0 + params.noise * u)
    elif _unseeded(params, ctx.config.physics):
        _log.warning("sheet: %s", _UNSEEDED_NOTE)
    return {"sigma": sigma, "p": p, "vr": vx, "vphi": np.zeros(shape)}


def _unseeded(params, physics) -> bool:
    """A gravito-turbulence set-up (wave=none, with self-gravity or cooling) without noise."""
    return (params.wave == "none" and params.noise == 0.0
            and ("sheet_gravity" in physics or "beta_cooling" in physics))


def _reynolds_stress(sigma, vx, vy):
    """<Sigma dvx dvy'> over the box, dv the deviation from the mass-weighted mean of its
    x row (as the fragmentation scene's ring means), cell-centred velocities: per row,
    sum Sigma dvx dvy = sum Sigma vx vy - (sum Sigma vx)(sum Sigma vy) / sum Sigma (row sums
    without temporaries: the history row at 512^2 fell from 7 to 1-3 ms)."""
    s = np.einsum("ij->i", sigma)
    sx = np.einsum("ij,ij->i", sigma, vx)
    sy = np.einsum("ij,ij->i", sigma, vy)
    sxy = np.einsum("ij,ij,ij->i", sigma, vx, vy)
    return float(np.sum(sxy - sx * sy / s)) / sigma.size


def _toomre_q(sigma_mean, e_mean, gamma, params):
    """Q = c_s kappa / (pi G <Sigma>), c_s^2 = gamma (gamma-1) <e> / <Sigma>."""
    cs = math.sqrt(gamma * (gamma - 1.0) * e_mean / sigma_mean)
    return cs * _kappa(params.q_shear) / (math.pi * _gravity_constant(params) * sigma_mean)


def _means(grid, state, eos, params):
    a = grid.active
    s, vx, vy = state["sigma"][a], state["vr"][a], state["vphi"][a]
    vxc = vx + state["vr"][grid.i0 + 1:grid.i1 + 1]             # twice, at the centres
    vxc *= 0.5
    vyc = vy + np.roll(vy, -1, axis=1)
    vyc *= 0.5
    s_mean = float(np.mean(s))
    k = 2.0 * math.pi * params.mode / params.L
    rows = np.einsum("ij->i", s) / s.shape[1] - 1.0
    mode = 2.0 * float(np.mean(rows * np.cos(k * grid.r_c[a])))
    e_mean = float(np.mean(state["e"][a]))
    reyn = _alpha(_reynolds_stress(s, vxc, vyc), e_mean, eos.gamma, params.q_shear)
    return (float(np.mean(vx)), float(np.mean(vy)), mode, reyn, float(np.max(s)) / s_mean,
            _toomre_q(s_mean, e_mean, eos.gamma, params))


HISTORY = {("vx_mean", "vy_mean", "mode_amp", "alpha_reyn", "sigma_contrast",
            "q_toomre"): _means}
HISTORY_UNITS = {
    # the core columns in the sheet's units (Omega = Sigma0 = c_s0 = H0 = 1)
    "t": ("Omega^-1", "time"), "dt": ("Omega^-1", "time step that led to this row"),
    "mass": ("Sigma0 H0^2", "total mass of the box"),
    "e_int": ("Sigma0 c_s0^2 H0^2", "total internal energy"),
    "e_kin": ("Sigma0 c_s0^2 H0^2", "kinetic energy of the deviation from the shear flow"),
    "angular_momentum": ("Sigma0 c_s0 H0^2", "y momentum of the deviation vy'"),
    "mass_out_inner": ("Sigma0 H0^2", "mass out through x = -L/2 since t = 0"),
    "mass_out_outer": ("Sigma0 H0^2", "mass out through x = +L/2 since t = 0"),
    "j_out_inner": ("Sigma0 c_s0 H0^2", "y momentum of vy' out through x = -L/2 since t = 0"),
    "j_out_outer": ("Sigma0 c_s0 H0^2", "y momentum of vy' out through x = +L/2 since t = 0"),
    "e_av_heat": ("Sigma0 c_s0^2 H0^2", "artificial-viscosity heating since t = 0"),
    "e_pdv": ("Sigma0 c_s0^2 H0^2", "compression work since t = 0"),
    "e_cooled": ("Sigma0 c_s0^2 H0^2", "energy removed by cooling since t = 0"),
    "e_floor": ("Sigma0 c_s0^2 H0^2", "cooling the temperature floor withheld since t = 0"),
    "vx_mean": ("c_s0", "box mean of vx"),
                 "vy_mean": ("c_s0", "box mean of the deviation vy'"),
                 "mode_amp": ("Sigma0", "the cos(k x) amplitude of Sigma - 1"),
                 "alpha_reyn": ("1", "Reynolds alpha <Sigma dvx dvy'> / (q <Sigma c_s^2>)"),
                 "sigma_contrast": ("1", "max Sigma / <Sigma> over the box"),
                 "q_toomre": ("1", "Toomre Q of the box means, c_s kappa / (pi G <Sigma>)")}


# -- the gravito-turbulence series and verdict ------------------------------------------------

#: the columns of memo["series"], one row per sample
_SERIES = ("t", "alpha_reyn", "alpha_grav", "alpha_grav_2h", "sigma_contrast", "cells_per_h",
           "e_int", "e_av_heat", "e_pdv", "e_cooled")


@functools.lru_cache(maxsize=2)
def _field(grid_section, sg_params):
    """The sheet's self-gravity field for the diagnostics: the operator's (same grid and
    parameters), built once per run's grid."""
    from gridisc.gravity.sheet import SheetGravity
    from gridisc.physics.sheet_gravity import effort
    g = grid_section
    return SheetGravity(g.nr, g.nphi, g.rmax - g.rmin, g.ly, g.shear_q * g.omega_sheet,
                        g=sg_params.g, softening=sg_params.softening, eps=sg_params.eps,
                        effort=effort(sg_params))


def _sol_field(sol):
    """The field of the snapshot's step: with ``sheet_gravity.follow_h``, the softening length
    the run used then (the snapshot's ``sheet_gravity_eps_now``)."""
    cfg = sol.config
    field = _field(cfg.grid, cfg.sheet_gravity)
    if cfg.sheet_gravity.follow_h:
        eps = (sol.attrs or {}).get("sheet_gravity_eps_now")
        if eps is None:
            raise ConfigError("sheet: a snapshot of a follow_h run without its "
                              "sheet_gravity_eps_now attribute")
        field.set_eps(float(eps))
    return field


def _record(sol, params, memo):
    """One sample of the series (and of the cooling rows that the fragmentation verdict's
    cooling_verdict reads), once per time (a snapshot and an analysis time may coincide)."""
    series = memo.setdefault("series", [])
    if series and series[-1][0] >= sol.t:
        return
    memo["sample_k"] = _sample_index(sol.t, params, sol.config)
    memo["samples"] = params.samples            # the cadence sample_k counts in
    cfg, gamma, q = sol.config, sol.gamma, params.q_shear
    nx, ny = sol.sigma.shape
    area = (params.L / nx) * (params.L / ny)
    e = sol.p / (gamma - 1.0)
    e_mean, s_mean = float(np.mean(e)), float(np.mean(sol.sigma))
    a_reyn = _alpha(_reynolds_stress(sol.sigma, sol.vr, sol.vphi), e_mean, gamma, q)
    a_grav = a_grav_2h = 0.0
    if "sheet_gravity" in cfg.physics:
        from gridisc.physics.sheet_gravity import alpha_grav
        a_grav, a_grav_2h = alpha_grav(_sol_field(sol), sol.sigma, e,
                                       sol.t, gamma, q, cfg.grid.omega_sheet)
    cs = math.sqrt(gamma * (gamma - 1.0) * e_mean / s_mean)
    # over the coarser spacing (nx and ny may differ; over dx alone before 2026-12-25)
    cells_per_h = cs / cfg.grid.omega_sheet / (params.L / min(nx, ny))
    cf = sol.cell_fields

    def total(name):
        return float(np.sum(cf[name])) * area if name in cf else 0.0
    series.append([sol.t, a_reyn, a_grav, a_grav_2h, float(np.max(sol.sigma)) / s_mean,
                   cells_per_h, float(np.sum(e)) * area, total("e_av_heat"), total("e_pdv"),
                   total("e_cooled")])
    if "e_cooled" in cf:
        memo.setdefault("cooling", []).append(
            [sol.t, total("e_cooled"), total("e_floor"), _floor_fraction(sol, e), float(nx)])


def _floor_fraction(sol, e):
    """The box's mass fraction at a beta_cooling floor (0 without one), as the
    fragmentation scene's band fraction."""
    from gridisc.physics.beta_cooling import floor_specific_energy, has_floor
    p = sol.config.beta_cooling
    if not has_floor(p) or sol.initial is None:
        return 0.0
    ini = sol.initial
    spec = floor_specific_energy(p, sol.r, ini.p / (sol.gamma - 1.0), ini.sigma, sol.gamma)
    at = e <= (1.0 + 1e-9) * spec[:, None] * sol.sigma
    return float(np.sum(sol.sigma[at]) / np.sum(sol.sigma))


def _mass(sol) -> float:
    nx, ny = sol.sigma.shape
    return float(np.sum(sol.sigma)) * (sol.config.grid.rmax - sol.config.grid.rmin) / nx * \
        sol.config.grid.ly / ny


def on_output(sol, params, memo):
    # the box's mass at its first output (t = 0), carried by the memo through restarts and
    # regrids: after a regrid the fine grid's own initial state is a fresh draw of the noise
    memo.setdefault("mass0", _mass(sol))
    if params.wave == "none":
        _record(sol, params, memo)
        _look(sol, params, memo)
    return {}


def _looks_per_orbit(params, sg: bool) -> float:
    """The analysis times per orbit: the detector's looks with self-gravity, else the
    samples'."""
    return max(params.samples, params.detect_per_orbit) if sg else params.samples


def analysis_interval(config):
    p = config.get("sheet")
    if p.wave != "none":
        return 0.0
    return 2.0 * math.pi / config.grid.omega_sheet / _looks_per_orbit(
        p, "sheet_gravity" in config.physics)


def on_analysis(sol, params, memo):
    # a sample at the first look of each sample interval (every look when they are the same)
    if memo.get("samples", params.samples) != params.samples:
        # a restart changed the cadence (samples is an analysis key): count the last sample
        # in the new one, else floor(t * new) stays below the old index and no sample comes
        series = memo.get("series") or []
        memo["sample_k"] = _sample_index(series[-1][0], params, sol.config) if series else -1
        memo["samples"] = params.samples
    if _sample_index(sol.t, params, sol.config) > memo.get("sample_k", -1):
        _record(sol, params, memo)
    _look(sol, params, memo)


def _sample_index(t: float, params, cfg) -> int:
    """Which sample interval t is in: floor(t samples Omega / 2 pi) (1e-9: a time on a
    multiple in floating point)."""
    return math.floor(t * params.samples * cfg.grid.omega_sheet / (2.0 * math.pi) + 1e-9)


def _look(sol, params, memo):
    """The bound-clump detector and its tracker (gridisc.analysis.sheet_fragments), with
    self-gravity only (without it nothing is bound)."""
    cfg = sol.config
    if "sheet_gravity" not in cfg.physics:
        return
    from gridisc.analysis import sheet_fragments
    dt_out = float(cfg.io.dt_out) if cfg.io.dt_out > 0 else math.inf
    dt_look = min(dt_out, 2.0 * math.pi / cfg.grid.omega_sheet / _looks_per_orbit(params, True))
    sheet_fragments.look(sol, params, memo, _sol_field(sol), dt_look)


def _fragment_time(t, contrast, threshold, persist, collapsed):
    """When the sheet fragmented, or None: the first sample of the last run of samples with
    max Sigma / <Sigma> above ``threshold`` that reaches the last sample, if that run lasted
    at least ``persist`` (code time; a spiral shock's peak passes in a fraction of an orbit),
    or if the run collapsed (run.dt_floor) with the contrast above it at the end."""
    above = np.asarray(contrast) > threshold
    if not len(above) or not above[-1]:
        return None
    below = np.nonzero(~above)[0]
    t_first = float(t[below[-1] + 1] if len(below) else t[0])
    return t_first if collapsed or t[-1] - t_first >= persist else None


# heating and cooling over the settled interval agree within this in thermal balance (the
# issue's gravito-turbulent test holds a converged beta = 10 box to 10 %; twice that is a
# box still heating or cooling)
_BALANCE_TOL = 0.2


def _turbulence_verdict(sol, params, memo):
    """The fragmentation verdict's keys for the sheet (module docstring)."""
    series = np.array(memo.get("series", []), dtype=float).reshape(-1, len(_SERIES))
    col = {k: series[:, i] for i, k in enumerate(_SERIES)}
    collapsed = "dt_floor" in str(memo.get("stop", ""))
    t_contrast = _fragment_time(col["t"], col["sigma_contrast"], params.fragment_contrast,
                                2.0 * math.pi * params.fragment_orbits, collapsed)
    if "sheet_gravity" in sol.config.physics:
        from gridisc.analysis.sheet_fragments import verdict as fragment_verdict
        frag = fragment_verdict(sol, params, memo, _looks_per_orbit(params, True))
    else:                       # no self-gravity: nothing is bound, the detector never looked
        frag = {"fragmented": False, "t_fragment": None, "t_fragment_orbits": None,
                "clumps": [], "n_clumps": 0, "collapsed": collapsed, "tracking_resolved": None}
    fragmented, t_frag = frag["fragmented"], frag["t_fragment"]
    t_end = sol.t if t_frag is None else min(sol.t, t_frag)
    t_regrid = _verdict.last_regrid(memo)
    # the settled interval: the second half of the run, or of the time after a relaxed start
    t_relax = 2.0 * math.pi * params.relax_orbits
    t_settle = max(t_relax + 0.5 * (sol.t - t_relax),
                   t_regrid if t_regrid is not None else -np.inf)
    sel = (col["t"] >= t_settle) & (col["t"] <= t_end)
    if t_regrid is not None:
        sel &= col["t"] > t_regrid
    alpha = col["alpha_reyn"][sel] + col["alpha_grav"][sel]
    # no settled sample (a fragment in the first half): every sample of the last grid
    # (cells per H of a coarser grid before a regrid are not this grid's)
    last = col["t"] > t_regrid if t_regrid is not None else np.ones(len(col["t"]), bool)
    n_h = col["cells_per_h"][sel] if sel.any() else col["cells_per_h"][last]

    def mean(k):
        return (float(np.mean(col[k][sel])) if sel.sum() >= _verdict.MIN_SETTLED
                else float("nan"))
    if t_relax > 0:
        frag.update(_verdict.relax_verdict(frag["clumps"], t_relax,
                                           sol.config.beta_cooling.relax_beta, sol.t,
                                           f"{params.relax_orbits:g} orbits"))
    frag.update(_verdict.viscosity_note(sol.config))
    if _unseeded(params, sol.config.physics):
        frag["seed_note"] = _UNSEEDED_NOTE
        frag["beta_tested"] = False      # a bracket's point is then inconclusive
    # a fragment first bound before the regrid formed on the coarse grid: its samples from
    # then on are judged for resolution too (not for the box: they are another grid's cells)
    coarse, rnote = _verdict.fragment_before_regrid(col["t"], fragmented, t_frag, t_regrid)
    n_h_res = n_h if coarse is None else np.concatenate([col["cells_per_h"][coarse], n_h])
    frag.update(rnote)
    frag.update(_resolution_verdict(n_h_res, params, fragmented, bool(sel.any())))
    frag.update(_box_verdict(n_h, min(sol.sigma.shape), fragmented, bool(sel.any())))
    out = {**frag, "t_regrid": t_regrid, "contrast_fragmented": t_contrast is not None,
           "t_contrast_fragment": t_contrast, "n_settled_outputs": int(sel.sum()),
           "alpha_reyn_mean": mean("alpha_reyn"), "alpha_grav_mean": mean("alpha_grav"),
           "alpha_grav_2h_mean": mean("alpha_grav_2h"),
           "cells_per_h": float(np.min(n_h)) if len(n_h) else None,
           "sigma_contrast_max": float(np.max(col["sigma_contrast"])) if len(series) else None,
           **_verdict.settled_note(int(sel.sum()), fragmented,
                                   "raise samples (per orbit)")}
    if "beta_cooling" not in sol.config.physics:
        out["alpha_mean"] = (float(np.mean(alpha)) if len(alpha) >= _verdict.MIN_SETTLED
                             else float("nan"))
        return out
    beta, gamma, q = sol.config.beta_cooling.beta, sol.gamma, params.q_shear
    cool = _verdict.cooling_judged(memo, t_settle, t_end, beta, gamma, q, t_relax=t_relax,
                                   t_regrid=t_regrid,
                                   t_ramp=2.0 * math.pi * sol.config.beta_cooling.ramp,
                                   body="sheet")
    alpha_mean, ratio, quasi = _verdict.settled_alpha(alpha, cool["alpha_cooling"],
                                                      fragmented, collapsed)
    out.update({"alpha_mean": alpha_mean, "alpha_gammie": _verdict.gammie_alpha(gamma, beta, q),
                **cool, "alpha_over_cooling": float(ratio), "quasi_steady": quasi})
    # a fragment of the switch-on transient, as the global disc's verdict has it (its series'
    # columns 1 and 2 are the Reynolds and gravitational alphas there too; before 2026-12-25
    # the sheet's verdict had no such key, while the study's caveats read it)
    out.update(_verdict.transient_verdict(series, cool["alpha_cooling"], t_frag, fragmented,
                                           2.0 * math.pi / sol.config.grid.omega_sheet))
    idx = np.nonzero(sel)[0]
    if len(idx) >= 2:
        a, b = idx[0], idx[-1]
        heat = (col["e_av_heat"][b] - col["e_av_heat"][a]) + (col["e_pdv"][b] - col["e_pdv"][a])
        done = col["e_cooled"][b] - col["e_cooled"][a]
        out.update({"heating": float(heat), "cooling_done": float(done),
                    "e_int_change": float(col["e_int"][b] - col["e_int"][a]),
                    "heating_over_cooling": float(heat / done) if done > 0 else float("nan")})
        off = [k for k in ("artificial_viscosity", "compression_work")
               if not getattr(sol.config.get(k), "budget", False)]
        hc = out["heating_over_cooling"]
        if not off and math.isfinite(hc) and abs(hc - 1.0) > _BALANCE_TOL and not fragmented:
            # quasi_steady judges alpha against the cooling; a box still heating (or
            # cooling) in its settled interval is said too (before 2026-12-25 a 32^2 box at
            # heating 1.50 x its cooling read quasi_steady true with no word)
            out["balance_note"] = (f"heating is {hc:.3g} x the cooling done over the settled "
                                   f"interval (e_int changed by {out['e_int_change']:.3g} "
                                   f"against {done:.3g} cooled): not in thermal balance "
                                   f"(within {_BALANCE_TOL:.0%})")
        if off:
            # a budget switched off counts its heating as 0 (before 2026-12-25: heating -49
            # against 333, heating_over_cooling -0.08, with no word)
            out.update({"heating": float("nan"), "heating_over_cooling": float("nan"),
                        "heating_note": f"heating not measured: {', '.join(off)}.budget is "
                                        f"false (the scene sets it true with cooling)"})
    return out


def _resolution_verdict(n_h, params, fragmented, settled: bool) -> dict:
    """``resolved``: whether the fewest cells per H over the settled samples (over every
    sample when the settled interval has none, as after an early fragment) reach
    ``min_cells_per_h`` (None without samples), with a note when not: below it the unstable
    wavelengths (about 2 pi H and shorter) are damped by the scheme and a clump of a few
    cells may be a grid artefact."""
    if not len(n_h):
        return {"resolved": None}
    n = float(np.min(n_h))
    if n >= params.min_cells_per_h:
        return {"resolved": True}
    what = _verdict.unresolved_meaning(fragmented, "sheet")
    where = "over the settled samples" if settled else "over the run (no settled sample)"
    return {"resolved": False,
            "resolution_note": (f"unresolved: H spans only {n:.2g} cells {where} (need >= "
                                f"{params.min_cells_per_h:g}; raise n or lower L): {what}")}


def _box_verdict(n_h, n_min: int, fragmented, settled: bool = True) -> dict:
    """``box_wavelengths``: how many of the settled sheet's marginal wavelengths 2 pi H the
    box holds (the most unstable axisymmetric one, lambda = 2 pi Q H Omega / kappa, at the
    marginal Q = 1 where a gravito-turbulent sheet fragments; the settled mean Q is 2-2.5,
    whose lambda is that much longer, and Gammie 2001's structures are about 64 G Sigma /
    Omega^2, 20 H0 at Q0 = 1: this count is the most lenient of the three), with
    H the mean over the samples of ``n_h`` (cells per H: the settled ones, as cells_per_h;
    the box is ``n_min`` of the coarser cells): L / (2 pi <H>). Below 1 the scales that
    fragment a sheet do not fit in the box, and a note says so, naming the samples
    (``settled``: the settled ones, else the run's; None without samples)."""
    if not len(n_h):
        return {"box_wavelengths": None}
    w = float(n_min / (2.0 * math.pi * float(np.mean(n_h))))
    out = {"box_wavelengths": w}
    if w < 1.0:
        what = ("" if fragmented else ": 'not fragmented' is not evidence that a larger "
                "sheet is stable")
        over = "over the settled samples" if settled else "over the run (no settled sample)"
        out["box_note"] = (f"the box holds {w:.2g} of the sheet's most unstable wavelength "
                           f"2 pi H (H its mean {over}){what}; raise L")
    return out


def analyse(sol, params, memo):
    m0 = memo.get("mass0")
    if m0 is None:                  # a snapshot of a run before mass0 was kept
        ini = sol.initial
        m0 = float(np.sum(ini.sigma)) * _mass(sol) / float(np.sum(sol.sigma))
    out = {"mass_change": _mass(sol) / m0 - 1.0}
    if params.wave == "blob":
        ny = sol.sigma.shape[1]
        dy = params.L / ny
        y = (np.arange(ny) + 0.5) * dy
        exact = _blob(sol.r[:, None], y[None, :], sol.t, params, params.q_shear)
        out["l1_sigma_error"] = float(np.mean(np.abs(sol.sigma - exact)) / params.amp)
        out["max_sigma"] = float(np.max(sol.sigma))
    if params.wave == "none":
        out.update(_turbulence_verdict(sol, params, memo))
    return out
