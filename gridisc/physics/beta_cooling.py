"""beta_cooling: the internal energy relaxes to zero on the cooling time tau = beta / Omega.

Continuous: de/dt = -e / tau, tau(r) = beta(r) / Omega, beta(r) = beta (r/r0)^-beta_slope
(r0 = 1; beta_slope = 0, the default, is a constant beta as in Gammie 2001 and Meru & Bate
2012; the form is Dusty FARGO-ADSG's BetaCoolingSlope).

Discrete: the exact solution of the split source over the step, per active cell (centred):

    e_ij <- e_ij exp(-dt f Omega_ij / beta_i),    de_ij = -e_ij expm1(-dt f Omega_ij / beta_i)

which is exact for any dt and unconditionally stable (no time-step term). ``omega`` picks
Omega_ij:

- ``keplerian`` (default): Omega_K(r_c,i) = sqrt(GM / r_c^3) of the star (needs point_mass);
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

Bookkeeping: the field ``e_cooled`` (cell, saved, restored on a restart) is the cumulative
energy per area removed in each cell, and the history column ``e_cooled`` its total over the
disc, sum e_cooled vol_c dphi; the time since the start (the ramp's clock) is the operator's
run state, saved in every snapshot, so the ramp restarts exactly. Kernel: :func:`gridisc.kernels.cooling.beta_cool`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from gridisc.errors import ConfigError
from gridisc.io.history import U_ENERGY
from gridisc.kernels.cooling import KEPLERIAN, LOCAL, MEAN, beta_cool, beta_cool_p
from gridisc.config.params import param
from gridisc.mesh.fields import FieldSpec
from gridisc.physics.base import Operator

OMEGAS = {"keplerian": KEPLERIAN, "mean": MEAN, "local": LOCAL}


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
    floor: float = param(0.0, "temperature floor: cooling stops where e/Sigma would fall below "
                         "floor x its initial ring-mean value at that radius (0: none)",
                         lo=0.0, hi=1.0)


def ramp_factor(t: float, t_ramp: float) -> float:
    """f(t) = sin^2(pi t / (2 t_ramp)) for 0 <= t < t_ramp, else 1."""
    if t_ramp <= 0.0 or t >= t_ramp:
        return 1.0
    return math.sin(0.5 * math.pi * max(t, 0.0) / t_ramp) ** 2


class BetaCooling(Operator):
    name = "beta_cooling"
    slot = "beta_cooling"
    Params = Params
    fields = ("sigma", "e", "vphi",
              FieldSpec("e_cooled", centring="cell", units="M_star t0^-2",
                        doc="cumulative internal energy per area removed by beta cooling",
                        boundaries=True, save=True))
    reads = ("sigma", "e", "vphi", "e_cooled")
    writes = ("e", "e_cooled")

    def __init__(self, ctx):
        super().__init__(ctx)
        p, g = self.params, self.grid
        if p.omega not in OMEGAS:
            raise ConfigError(f"beta_cooling.omega={p.omega!r} is not one of "
                              f"{', '.join(OMEGAS)}")
        if not p.beta > 0:
            raise ConfigError(f"beta_cooling.beta={p.beta} must be > 0")
        if g.geometry != "cylindrical":
            raise ConfigError("beta_cooling needs grid.geometry=cylindrical (Omega is a rotation)")
        self.mode = OMEGAS[p.omega]
        if self.mode == KEPLERIAN and ctx.gm is None:
            raise ConfigError("beta_cooling.omega=keplerian needs point_mass; set "
                              "beta_cooling.omega=mean or local")
        gm = ctx.gm if ctx.gm is not None else 0.0
        self.omega_k = np.sqrt(gm / g.r_c ** 3)
        self.inv_beta = 1.0 / (p.beta * g.r_c ** -p.beta_slope)
        self.t_ramp = 2.0 * math.pi * p.ramp
        self._kernel = beta_cool if g.is_1d else beta_cool_p
        self._vphi = None if "vphi" in ctx.initial else np.zeros((g.n, g.nphi))
        self.clock = 0.0        # time since the cooling started (drives the ramp; run state)
        self.spec_floor = np.zeros(g.n)
        if p.floor > 0:
            ini = ctx.initial
            self.spec_floor = p.floor * np.mean(ini["e"] / ini["sigma"], axis=1)

    def apply(self, state, dt):
        g = self.grid
        t = self.clock
        f = ramp_factor(t + 0.5 * dt, self.t_ramp)
        vphi = state["vphi"] if self._vphi is None else self._vphi
        self._kernel(vphi, state["sigma"], g.r_c, self.omega_k, self.inv_beta, self.spec_floor,
                     g.vol_c, g.dphi, g.omega_frame, self.mode, f, dt, g.i0, g.i1, state["e"],
                     state["e_cooled"])
        if self.t_ramp > 0.0 and t < self.t_ramp:
            self.clock = t + dt           # only while ramping: after it the clock is unused

    def run_state(self):
        return {"clock": self.clock}

    def load_run_state(self, values):
        self.clock = float(values.get("clock", self.clock))

    history_units = {"e_cooled": (U_ENERGY, "energy removed by the cooling since t = 0")}

    def history(self):
        """e_cooled: the total energy removed since t = 0."""
        a = self.grid.active
        vol = self.grid.vol_c[a, None] * self.grid.dphi
        return {"e_cooled": lambda grid, state, eos, params:
                self.ctx.comm.sum(float(np.sum(state["e_cooled"][a] * vol)))}
