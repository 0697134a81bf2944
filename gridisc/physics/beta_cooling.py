"""beta_cooling: the internal energy relaxes to zero on the cooling time tau = beta / Omega.

Continuous: de/dt = -e / tau, tau(r) = beta(r) / Omega, beta(r) = beta (r/r0)^-beta_slope
(r0 = 1; beta_slope = 0, the default, is a constant beta as in Gammie 2001 and Meru & Bate
2012; the form is Dusty FARGO-ADSG's BetaCoolingSlope).

Discrete: the exact solution of the split source over the step, per active cell (centred):

    e_ij <- e_ij exp(-dt f Omega_ij / beta_i),    de_ij = -e_ij expm1(-dt f Omega_ij / beta_i)

which is exact for any dt and unconditionally stable (no time-step term). ``omega`` picks
Omega_ij:

- ``keplerian`` (default): Omega_K(r_c,i) = sqrt(GM / r_c^3) of the star (needs point_mass);
  on the shearing sheet, the sheet's own Omega (``grid.omega_sheet``) everywhere;
- ``mean``: the ring's mean gas rotation |<vphi>_phi + Omega_frame r_c| / r_c, with vphi on the
  azimuthal faces of the ring (as Dusty FARGO-ADSG); it includes pressure and disc support;
- ``local``: the cell's own rotation |(vphi_j + vphi_j+1)/2 + Omega_frame r_c| / r_c, from its
  two azimuthal faces (as Fosite).

The three agree in a smooth Keplerian disc and differ inside a collapsing clump (there the
gas no longer follows the ring; ``local`` sees the clump's own shear and spin, ``mean`` a
ring average the clump may dominate). ``|.|``: a counter-rotating cell still cools.

``ramp`` (in orbits at r0, t_r = 2 pi ramp) switches the cooling on smoothly:
f(t) = sin^2(pi t / (2 t_r)) for t < t_r, then 1, evaluated at the step's mid-time
(second order in dt for the time-dependent rate). The default 0 is f = 1 from the start.
A sudden switch-on of fast cooling in a smooth disc drives every radius to Q ~ 1 at once;
Paardekooper, Baruteau & Meru 2011 show this transient (a sharp laminar/turbulent edge) can
seed fragmentation that a disc already in gravito-turbulence would not show, so a user
measuring beta_crit may want a ramp of a few orbits.

``relax`` (orbits at r0, t_x = 2 pi relax) is a relaxed start: beta = ``relax_beta`` for the
steps whose mid-time t + dt/2 is before t_x, then ``beta`` (both times r^-beta_slope): a run
that reaches gravito-turbulence at a slow cooling first and then meets the beta under test,
instead of the switch-on transient of its initial state (the solver's clock decides, so a
restart continues exactly).

Bookkeeping: the field ``e_cooled`` (cell, saved, restored on a restart) is the cumulative
energy per area removed in each cell, and the history column ``e_cooled`` its total over the
disc, sum e_cooled vol_c dphi.

Floors (none by default): ``floor`` keeps e/Sigma above a fraction of its initial ring mean,
at every radius or only at r <= ``floor_rmax``; ``cs_irr`` keeps the temperature above an
irradiation profile T_irr(r) ~ r^-irr_slope (:func:`floor_specific_energy`; the larger of the
two acts). Where a floor binds, the cell cools to the floor and no further (cooling never
heats), and the field ``e_floor`` (declared only when a floor is set) counts the cooling it
withheld, so e_cooled + e_floor is the nominal beta cooling cell by cell: the
fragmentation verdict reports the fraction of the nominal cooling actually done.

The time since the start (the ramp's clock) is the operator's
run state, saved in every snapshot, so the ramp restarts exactly. Kernel:
:func:`gridisc.kernels.cooling.beta_cool`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from gridisc.errors import ConfigError
from gridisc.io.history import U_ENERGY
from gridisc.config.params import param
from gridisc.mesh.fields import FieldSpec
from gridisc.physics.base import Operator

#: the choices of beta_cooling.omega (the kernel's mode codes by name: see __init__)
OMEGAS = ("keplerian", "mean", "local")


@dataclasses.dataclass(frozen=True)
class Params:
    """beta cooling: de/dt = -e Omega / beta."""
    beta: float = param(10.0, "cooling time in units of 1/Omega at r0: tau = beta / Omega",
                        lo=0.0, lo_open=True)
    beta_slope: float = param(0.0, "beta(r) = beta (r/r0)^-beta_slope (0: constant beta)")
    omega: str = param("keplerian", "which Omega in tau = beta/Omega: keplerian (the star's, "
                       "at the cell centre), mean (the ring's mean gas rotation) or local "
                       "(the cell's own rotation)", choices=tuple(OMEGAS))
    ramp: float = param(0.0, "switch the cooling on smoothly over this many orbits at r0 "
                        "(sin^2 ramp); 0: on from the start", unit="orbits", lo=0.0)
    relax: float = param(0.0, "a relaxed start: cool with relax_beta for this many orbits at "
                         "r0, then with beta (0: beta from the start)", unit="orbits", lo=0.0)
    relax_beta: float = param(20.0, "the relaxed start's beta (with relax > 0)", lo=0.0,
                              lo_open=True)
    floor: float = param(0.0, "temperature floor: cooling stops where e/Sigma would fall below "
                         "floor x its initial ring-mean value at that radius (0: none)",
                         lo=0.0, hi=1.0)
    floor_rmax: float = param(0.0, "the floor (floor=) acts only at r <= floor_rmax, e.g. in "
                              "a stable inner disc (0: at every radius)", unit="r0", lo=0.0)
    floor_outer: float = param(0.0, "the floor's fraction beyond floor_rmax (0: none there)",
                               lo=0.0, hi=1.0)
    cs_irr: float = param(0.0, "irradiation floor: cooling stops where the isothermal sound "
                          "speed would fall below cs_irr (r/r0)^(-irr_slope/2), the "
                          "temperature T_irr(r) ~ r^-irr_slope a star's irradiation keeps "
                          "(0: none)", unit="r0 Omega0", lo=0.0)
    irr_slope: float = param(0.5, "T_irr(r) ~ r^-irr_slope of the irradiation floor (1/2: a "
                             "flared disc irradiated by its star)")


def check_relax(p, run) -> None:
    """A new run (``run``: its run section) whose relaxed start lasts to its end or beyond
    is refused: the whole run would cool at relax_beta, and its verdict would be a clean one
    for a beta never applied (before 2026-12-25 it ran, and said nothing of it). A restart
    is not checked: it may continue a run in pieces that end inside the relaxed start.
    Called for every scene with this operator when its configuration resolves, before any
    run or sweep starts (:meth:`BetaCooling.check_physics`)."""
    t_relax = 2.0 * math.pi * p.relax
    tmax = getattr(run, "tmax", None)
    if t_relax > 0.0 and tmax is not None and not getattr(run, "restart", "") and \
            tmax <= t_relax:
        raise ConfigError(f"beta_cooling.relax={p.relax:g} orbits (t = {t_relax:.6g}) lasts "
                          f"the whole run (run.tmax = {tmax:.6g}): beta={p.beta:g} would never "
                          f"act; shorten the relaxed start or lengthen the run")


def check_relax_beta(cfg) -> None:
    """``beta_cooling.relax_beta`` given away from its default without a relaxed start
    (relax = 0; the sheet's sheet.relax_orbits) does nothing: refused in one line, as the
    scenes refuse their own unread keys (before 2026-12-25 it was recorded as given)."""
    # (by value: a run's own config.toml writes every key, relax_beta = 20 at its default)
    src = cfg.set_away("beta_cooling.relax_beta")
    if cfg.beta_cooling.relax == 0.0 and src is not None:
        raise ConfigError(f"beta_cooling.relax_beta={cfg.beta_cooling.relax_beta:g} ({src}) is "
                          f"the relaxed start's beta, and this run has none: it would do "
                          f"nothing (leave it out, or set the start's length: "
                          f"beta_cooling.relax, or the sheet's relax_orbits)")


def check_sheet_floor(p) -> None:
    """On the sheet, r is the signed x: a floor over the radius (floor_rmax, floor_outer, an
    irradiation profile r^-irr_slope, NaN at x < 0) does not apply; refused in one line.
    Called by the operator's build and, before any run starts, by the sheet scene."""
    if p.floor_rmax > 0 or p.floor_outer > 0 or (p.cs_irr > 0 and p.irr_slope != 0.0):
        raise ConfigError("beta_cooling on the sheet: x is no radius, so floor_rmax, "
                          "floor_outer and an irradiation profile (cs_irr with irr_slope "
                          "!= 0) do not apply; a uniform floor is floor=, or cs_irr= with "
                          "beta_cooling.irr_slope=0")


def floor_specific_energy(p: Params, r_c, initial_e, initial_sigma, gamma: float):
    """The floor of e/Sigma per ring (length n; 0 where no floor acts): the larger of the
    fraction floor, floor x <e/Sigma>_phi of the initial state at r_c <= floor_rmax (every
    radius if floor_rmax = 0) and floor_outer x the same beyond it, and the irradiation floor
    c_irr(r)^2 / (gamma - 1) with the isothermal c_irr(r)^2 = cs_irr^2 (r/r0)^-irr_slope."""
    r_c = np.asarray(r_c, dtype=np.float64)
    spec = np.zeros(r_c.shape)
    if p.floor > 0 or p.floor_outer > 0:
        t0 = np.mean(initial_e / initial_sigma, axis=1)
        inside = r_c <= p.floor_rmax if p.floor_rmax > 0 else np.ones(r_c.shape, bool)
        spec = np.where(inside, p.floor, p.floor_outer) * t0
    if p.cs_irr > 0:
        spec = np.maximum(spec, p.cs_irr ** 2 * r_c ** -p.irr_slope / (gamma - 1.0))
    return spec


def has_floor(p: Params) -> bool:
    return p.floor > 0 or p.floor_outer > 0 or p.cs_irr > 0


def ramp_factor(t: float, t_ramp: float) -> float:
    """f(t) = sin^2(pi t / (2 t_ramp)) for 0 <= t < t_ramp, else 1."""
    if t_ramp <= 0.0 or t >= t_ramp:
        return 1.0
    return math.sin(0.5 * math.pi * max(t, 0.0) / t_ramp) ** 2


def ramp_integral(t: float, t_ramp: float) -> float:
    """The integral of :func:`ramp_factor` from 0 to t >= 0 (t_ramp > 0):
    u/2 - t_ramp sin(pi u / t_ramp) / (2 pi) with u = min(t, t_ramp), plus t - t_ramp after
    the ramp (where f = 1)."""
    u = min(t, t_ramp)
    return 0.5 * u - t_ramp * math.sin(math.pi * u / t_ramp) / (2.0 * math.pi) + \
        max(t - t_ramp, 0.0)


class BetaCooling(Operator):
    name = "beta_cooling"
    slot = "beta_cooling"
    Params = Params
    #: the cooling a floor withheld, so e_cooled + e_floor is the nominal (the last of
    #: ``fields``; declared only where a floor is set)
    FLOOR_FIELD = FieldSpec("e_floor", centring="cell", units="M_star t0^-2",
                            doc="cumulative internal energy per area that a temperature floor "
                            "kept from being cooled (e_cooled + e_floor: the nominal beta "
                            "cooling)", boundaries=True, save=True, restart_default=0.0)
    fields = ("sigma", "e", "vphi",
              FieldSpec("e_cooled", centring="cell", units="M_star t0^-2",
                        doc="cumulative internal energy per area removed by beta cooling",
                        boundaries=True, save=True),
              FLOOR_FIELD)
    reads = ("sigma", "e", "vphi", "e_cooled", "e_floor")
    writes = ("e", "e_cooled", "e_floor")

    @classmethod
    def check_physics(cls, physics, sections, scene):
        super().check_physics(physics, sections, scene)
        if "beta_cooling" in sections:
            check_relax(sections["beta_cooling"], sections.get("run"))

    @classmethod
    def fields_for(cls, params):
        """The floor's counter only where a floor is set."""
        return cls.fields if params is not None and has_floor(params) else cls.fields[:-1]

    def __init__(self, ctx):
        super().__init__(ctx)
        p, g = self.params, self.grid
        if p.omega not in OMEGAS:
            raise ConfigError(f"beta_cooling.omega={p.omega!r} is not one of "
                              f"{', '.join(OMEGAS)}")
        if not p.beta > 0:
            raise ConfigError(f"beta_cooling.beta={p.beta} must be > 0")
        sheet = g.geometry == "sheet"
        if g.geometry != "cylindrical" and not sheet:
            raise ConfigError("beta_cooling needs grid.geometry=cylindrical or sheet (Omega is "
                              "a rotation)")
        if sheet and (p.omega != "keplerian" or p.beta_slope != 0.0):
            raise ConfigError("beta_cooling on the sheet: t_cool = beta / Omega with the "
                              "sheet's Omega (grid.omega_sheet); keep beta_cooling.omega="
                              "keplerian and beta_slope=0")
        if sheet:
            check_sheet_floor(p)
        from gridisc.kernels import cooling     # the kernels load when a run builds it
        self.mode = {"keplerian": cooling.KEPLERIAN, "mean": cooling.MEAN,
                     "local": cooling.LOCAL}[p.omega]
        if p.omega == "keplerian" and ctx.gm is None and not sheet:
            raise ConfigError("beta_cooling.omega=keplerian needs point_mass; set "
                              "beta_cooling.omega=mean or local")
        gm = ctx.gm if ctx.gm is not None else 0.0
        self.omega_k = np.full(g.n, g.omega_sheet) if sheet else np.sqrt(gm / g.r_c ** 3)
        self.inv_beta = 1.0 / (p.beta * g.r_c ** -p.beta_slope)
        self.t_relax = 2.0 * math.pi * p.relax
        self.inv_beta_relax = 1.0 / (p.relax_beta * g.r_c ** -p.beta_slope)
        self.t_ramp = 2.0 * math.pi * p.ramp
        self._kernel = cooling.beta_cool if g.is_1d else cooling.beta_cool_p
        self._vphi = None if "vphi" in ctx.initial else np.zeros((g.n, g.nphi))
        self.clock = 0.0        # time since the cooling started (drives the ramp; run state)
        self.spec_floor = np.zeros(g.n)
        self._no_floor = np.zeros((1, 1))     # never indexed: nothing binds without a floor
        if has_floor(p):
            ini = ctx.initial
            self.spec_floor = floor_specific_energy(p, g.r_c, ini["e"], ini["sigma"],
                                                    ctx.eos.gamma)

    def apply(self, state, dt):
        g = self.grid
        t = self.clock
        f = ramp_factor(t + 0.5 * dt, self.t_ramp)
        vphi = state["vphi"] if self._vphi is None else self._vphi
        held = state["e_floor"] if "e_floor" in state else self._no_floor
        inv_beta = self.inv_beta
        if self.t_relax > 0.0 and self.ctx.clock.t + 0.5 * dt < self.t_relax:
            inv_beta = self.inv_beta_relax
        self._kernel(vphi, state["sigma"], g.r_c, self.omega_k, inv_beta, self.spec_floor,
                     g.vol_c, g.dphi, g.omega_frame, self.mode, f, dt, g.i0, g.i1, state["e"],
                     state["e_cooled"], held)
        if self.t_ramp > 0.0 and t < self.t_ramp:
            self.clock = t + dt           # only while ramping: after it the clock is unused

    def run_state(self):
        return {"clock": self.clock}

    def load_run_state(self, values):
        self.clock = float(values.get("clock", self.clock))

    history_units = {"e_cooled": (U_ENERGY, "energy removed by the cooling since t = 0"),
                     "e_floor": (U_ENERGY, "cooling a temperature floor withheld since t = 0")}

    def history(self):
        """e_cooled: the total energy removed since t = 0; with a floor, e_floor: the total
        it kept from being cooled (e_cooled + e_floor: the nominal beta cooling)."""
        a = self.grid.active
        vol = self.grid.vol_c[a, None] * self.grid.dphi
        rows = self.ctx.comm.gather_rows     # on many ranks: the whole grid, in ring order
        out = {"e_cooled": lambda grid, state, eos, params:
               float(np.sum(rows(state["e_cooled"][a] * vol)))}
        if has_floor(self.params):
            out["e_floor"] = lambda grid, state, eos, params: \
                float(np.sum(rows(state["e_floor"][a] * vol)))
        return out
