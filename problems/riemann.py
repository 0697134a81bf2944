"""Planar shock tubes on x in [0, 1]: Sod and Toro's tests 1-5, or any left/right states.

``case=sod`` (Sod 1978; t = 0.2) or ``toro1`` ... ``toro5`` (Toro, Riemann Solvers and
Numerical Methods for Fluid Dynamics, Table 4.1: x0 = 0.5, gamma = 1.4, end times 0.25, 0.15,
0.012, 0.035, 0.035), or ``case=custom`` with ``rho_l u_l p_l rho_r u_r p_r`` (and ``x0``,
``eos.gamma``, ``run.tmax``). Boundaries are transmissive (zero gradient). The scene has no
gravity and no rotation.

Results at tmax: ``p_star``, ``u_star`` (the exact star state; ``u_star`` is None and
``vacuum_generated`` true when the states fly apart into a vacuum), ``l1_density``
(sum |rho_i - rho_exact(x_i)| dx, exact solution at cell centres), ``l1_density_avg`` (against
exact cell averages), ``waves_in_domain`` (false, with a ``waves_note``, once the fastest
wave has reached an edge: the exact solution is the infinite domain's) and the
``density_profile`` (x, rho). Under ZEUS with no artificial viscosity (``q=0``) and a shock
in the exact solution (p_star above the pressure ahead of it), a ``shock_note`` says that
nothing captures it: the oscillations behind it are in the errors (since 2026-12-25; the
shock scene's ``entropy_note`` says so of its own q = 0 runs; toro5 at q = 0 read
``l1_density`` 2.48, on densities of about 6, with no word).

ZEUS with the defaults (q = 1.41, cfl = 0.5), `l1_density_avg` at nr = 200 and 800
(`python -m gridisc problem=riemann case=<case> nr=<nr>`; all run stably, tested):

| case | nr = 200 | nr = 800 |
| --- | --- | --- |
| sod | 3.5e-3 | 1.3e-3 |
| toro1 | 3.4e-3 | 1.5e-3 |
| toro2 | 5.5e-3 | 3.0e-3 |
| toro3 | 5.2e-2 | 3.3e-2 |
| toro4 | 5.0e-2 | 2.9e-2 |
| toro5 | 0.31 | 0.23 |

The HLLC reference's errors are in [reference_solvers.md](reference_solvers.md) (e.g. toro3:
3.3e-2 at nr = 400, 1.8e-2 at 800). ZEUS's toro3 and toro5 errors fall slowly because its
post-shock plateau converges to the wrong state: at nr = 3200 the density behind toro3's
strong shock is 6.35 against the exact 6.00 (+5.8 %), toro5's 31.79 against 31.04 (+2.4 %),
flat, not smeared (a review, 2026-12-25): the internal-energy scheme (ZEUS's, not
conservative in total energy) does not give strong shocks their exact jump, a known
property of the method; the error is the scheme's, and it does not shrink with nr.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridisc.errors import ConfigError
from gridisc.scene import param

PHYSICS = ("forces", "artificial_viscosity", "compression_work", "transport_r")
SOLVERS = ("zeus", "hllc", "exact")
VERDICTS = ("vacuum_generated", "waves_in_domain")   # a bracket's predicate= (docs/sweeps.md)

# (rho_l, u_l, p_l, rho_r, u_r, p_r, x0, t_end)
_CASES = {
    "sod": (1.0, 0.0, 1.0, 0.125, 0.0, 0.1, 0.5, 0.2),
    "toro1": (1.0, 0.0, 1.0, 0.125, 0.0, 0.1, 0.5, 0.25),
    "toro2": (1.0, -2.0, 0.4, 1.0, 2.0, 0.4, 0.5, 0.15),
    "toro3": (1.0, 0.0, 1000.0, 1.0, 0.0, 0.01, 0.5, 0.012),
    "toro4": (1.0, 0.0, 0.01, 1.0, 0.0, 100.0, 0.5, 0.035),
    "toro5": (5.99924, 19.5975, 460.894, 5.99242, -6.19633, 46.0950, 0.5, 0.035),
}
_STATE_KEYS = ("rho_l", "u_l", "p_l", "rho_r", "u_r", "p_r")


@dataclasses.dataclass(frozen=True)
class Params:
    """A planar Riemann problem."""
    case: str = param("sod", "which shock tube", choices=tuple(_CASES) + ("custom",))
    rho_l: float | None = param(None, "left density (case=custom)")
    u_l: float | None = param(None, "left velocity (case=custom)")
    p_l: float | None = param(None, "left pressure (case=custom)")
    rho_r: float | None = param(None, "right density (case=custom)")
    u_r: float | None = param(None, "right velocity (case=custom)")
    p_r: float | None = param(None, "right pressure (case=custom)")
    x0: float | None = param(None, "initial discontinuity; default: the case's (0.5)")


def _known_case(params) -> None:
    """A one-line error, with the nearest case, for a case that is not in _CASES (this runs
    before the section's own range check, because DEFAULTS depends on the case)."""
    if params.case != "custom" and params.case not in _CASES:
        from gridisc.config.convert import choice_error
        raise choice_error("riemann.case", params.case, tuple(_CASES) + ("custom",))


def states(params):
    """(left, right, x0) of the chosen case."""
    _known_case(params)
    if params.case == "custom":
        vals = [getattr(params, k) for k in _STATE_KEYS]
        left, right = tuple(vals[:3]), tuple(vals[3:])
        x0 = 0.5 if params.x0 is None else params.x0
    else:
        c = _CASES[params.case]
        left, right = c[0:3], c[3:6]
        x0 = c[6] if params.x0 is None else params.x0
    return left, right, x0


# the keys DEFAULTS derives from the scene's keys (gridisc.config.derived); None: a given value
# wins (run.tmax, the case's end time: tmax= runs a case longer or shorter)
DERIVED = {"run.tmax": None}


def DEFAULTS(params):
    _known_case(params)
    tmax = 0.2 if params.case == "custom" else _CASES[params.case][7]
    return {"grid.geometry": "planar", "grid.rmin": 0.0, "grid.rmax": 1.0, "grid.nr": 400,
            "grid.spacing": "uniform", "run.tmax": tmax, "eos.gamma": 1.4,
            "boundary.inner": "outflow", "boundary.outer": "outflow"}


def validate(cfg):
    p = cfg.get("riemann")
    # (by value, and not from a restart's snapshot: a named case's run restarted, or its own
    # config.toml re-run, was refused before 2026-12-25, for keys never given)
    given = [k for k in _STATE_KEYS if cfg.set_away(f"riemann.{k}")]
    if p.case != "custom" and given:
        raise ConfigError(f"riemann: {', '.join(given)} given with case={p.case}; set "
                          f"case=custom to give the states yourself")
    if p.case == "custom":
        missing = [k for k in _STATE_KEYS if getattr(p, k) is None]
        if missing:
            raise ConfigError(f"riemann case=custom needs {', '.join(missing)}")
        if p.rho_l <= 0 or p.rho_r <= 0 or p.p_l <= 0 or p.p_r <= 0:
            raise ConfigError("riemann: densities and pressures must be > 0")
    if cfg.grid.geometry != "planar":
        raise ConfigError("riemann needs grid.geometry=planar")
    x0 = states(p)[2]
    if not cfg.grid.rmin < x0 < cfg.grid.rmax:
        raise ConfigError(f"riemann: x0={x0:g} is outside the grid ({cfg.grid.rmin:g}, "
                          f"{cfg.grid.rmax:g}): there would be no discontinuity to follow")


def initial_state(grid, params, eos, ctx):
    (rl, ul, pl), (rr, ur, pr), x0 = states(params)
    x = grid.r_c
    xv = grid.r_vr
    return {"sigma": np.where(x < x0, rl, rr), "p": np.where(x < x0, pl, pr),
            # a face exactly on x0 gets the mean velocity, so mirrored problems stay mirrored
            "vr": np.where(xv < x0, ul, np.where(xv > x0, ur, 0.5 * (ul + ur)))}


def analyse(sol, params, memo):
    rho = np.mean(sol.sigma, axis=1)
    out = {"density_profile": {"x": sol.r.tolist(), "rho": rho.tolist()}}
    from gridisc.reference import exact
    left, right, x0 = states(params)
    gamma = sol.gamma
    p_star, u_star = (float(v) for v in exact.star_state(*left, *right, gamma))
    out["p_star"] = p_star
    # a generated vacuum has two fronts and no single star velocity: reported as None
    out["u_star"] = u_star if np.isfinite(u_star) else None
    out["vacuum_generated"] = bool(p_star == 0.0)
    re, _, _ = exact.profile(sol.r, sol.t, x0, left, right, gamma)
    out["l1_density"] = float(np.sum(np.abs(rho - re) * sol.dr))
    ra = exact.cell_averages(sol.r_f, sol.t, x0, left, right, gamma)[0]
    out["l1_density_avg"] = float(np.sum(np.abs(rho - ra) * sol.dr))
    # the exact solution is the infinite domain's: once a wave has reached an edge, the
    # boundary's own waves are in the run and not in it (Sod at tmax = 1: l1 0.19, ok)
    # the exact states at the two edges still the initial ones: no wave of any strength has
    # reached them (a wave of zero strength, equal states across it, changes nothing there)
    out.update(_shock_note(sol, left, right, p_star))
    edges = np.array([sol.r_f[0], sol.r_f[-1]])
    at = np.array(exact.profile(edges, sol.t, x0, left, right, gamma))       # (rho, u, p)
    want = np.array([[left[0], right[0]], [left[1], right[1]], [left[2], right[2]]])
    out["waves_in_domain"] = bool(np.allclose(at, want, rtol=1e-12, atol=1e-14))
    if not out["waves_in_domain"]:
        lo, hi = exact.wave_span(left, right, gamma)
        a, b = x0 + lo * sol.t, x0 + hi * sol.t
        out["waves_note"] = (f"by t = {sol.t:g} the waves span x = {a:.3g} .. {b:.3g}, beyond "
                             f"the grid [{sol.r_f[0]:g}, {sol.r_f[-1]:g}]: the boundaries' own "
                             f"waves are in the run and not in the exact solution, so the l1 "
                             f"errors measure them too (lower tmax or widen the grid)")
    return out


def _shock_note(sol, left, right, p_star) -> dict:
    """The docstring's ``shock_note``: ZEUS without artificial viscosity (q = 0, or the
    operator left out) on a tube whose exact solution has a shock (p_star above the pressure
    of the state it runs into, left's or right's)."""
    cfg = sol.config
    if cfg is None or cfg.run.solver != "zeus" or not p_star > min(left[2], right[2]):
        return {}
    av = cfg.get("artificial_viscosity") if "artificial_viscosity" in cfg.physics else None
    if av is not None and av.q > 0.0:
        return {}
    return {"shock_note": (f"the exact solution has a shock (p* = {p_star:.4g} above "
                           f"p = {min(left[2], right[2]):.4g} ahead of it) and ZEUS runs "
                           f"without artificial viscosity (q=0): nothing captures it, and the "
                           f"oscillations behind it are in the l1 errors; use q >= 1")}
