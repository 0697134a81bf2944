"""A smooth power-law disc in exact discrete equilibrium (2D, adiabatic, orbital advection).

Sigma = sigma0 (r/r0)^-p, adiabatic sound speed c_s = h0 (r/r0)^-s (h0 = H/r at r0 for s =
1/2), P = Sigma c_s^2 / gamma, vr = 0, and vphi from the *discrete* radial force balance of the
ZEUS source step (pressure gradient, curvature and gravity at every radial face), so the disc
stays in equilibrium to round-off. The balance leaves one free constant (the innermost
vphi); it is chosen, by least squares, to keep vphi closest to the continuous balance
vphi^2 = GM/r - (p + 2 s) P / Sigma.

``transport`` picks orbital_advection (default) or transport_phi; ``damping`` adds wave-damping
zones; ``indirect`` adds the indirect term; ``sg=true`` adds the disc's own FFT self-gravity
(``self_gravity``, on the log grid; its aspect ratio ``self_gravity.h`` defaults to ``h0``),
whose field of the initial Sigma enters the discrete balance, so a smooth self-gravitating
disc starts in equilibrium too. ``noise`` multiplies Sigma and e (the same temperature) by
1 + noise U(-1, 1), drawn from the run's seeded generator (``seed=``): a reproducible seed for
instabilities; the balance is that of the smooth disc. Results: ``max_rel_sigma_change``
(max |Sigma - Sigma_0| / Sigma_0), ``max_vr_over_vk`` (max |vr| / v_K), and ``q_min`` (the
smallest Toomre Q = c_s kappa / (pi G Sigma) of the initial rings, adiabatic c_s, kappa =
Omega_K) with self-gravity.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridisc.scene.equilibrium import balanced_vphi, noisy_rings, self_gravity_of, toomre_q  # noqa: F401
from gridisc.scene import param

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
VERDICTS = ()      # no boolean result: a bracket has no predicate here (docs/sweeps.md)
# (the HLLC reference is not balanced against the disc's gravity and rotation: its 1D disc
# drifted by 1.14 in Sigma over t = 1 at nr = 32, with status ok, before 2026-12-25)
SOLVERS = ("zeus",)
OPTIONAL = {"indirect_term": "indirect=true", "wave_damping": "damping=true",
            "self_gravity": "sg=true",
            "orbital_advection": "transport=orbital_advection",
            "transport_phi": "transport=transport_phi"}


@dataclasses.dataclass(frozen=True)
class Params:
    """The power-law equilibrium disc."""
    sigma0: float = param(1e-3, "surface density at r0", lo=0.0, lo_open=True)
    p: float = param(1.0, "Sigma ~ r^-p")
    h0: float = param(0.05, "c_s / v_K at r0 (the aspect ratio H/r)", lo=0.0, lo_open=True)
    s: float = param(0.5, "c_s ~ r^-s (0.5: constant aspect ratio)")
    transport: str = param("orbital_advection", "azimuthal transport",
                           choices=("orbital_advection", "transport_phi"))
    damping: bool = param(False, "add wave-damping zones at the radial edges")
    indirect: bool = param(False, "add the indirect term")
    sg: bool = param(False, "add the disc's self-gravity (FFT, log grid)")
    noise: float = param(0.0, "relative amplitude of random Sigma perturbations (uniform in "
                         "[-noise, noise], from the run's seeded generator)", lo=0.0, hi=0.5)


_DEFAULTS = {"grid.nr": 128, "grid.nphi": 256, "grid.rmin": 0.4, "grid.rmax": 2.5,
             "grid.spacing": "log", "run.tmax": 2 * np.pi * 10, "eos.gamma": 1.4,
             "boundary.inner": "reflecting", "boundary.outer": "reflecting"}


# the keys DEFAULTS derives from the scene's keys (gridisc.config.derived); None: a given value
# wins (self_gravity.h: docs/self_gravity.md, "a user may override it")
DERIVED = {"self_gravity.h": None}


def DEFAULTS(params):
    out = dict(_DEFAULTS)
    if params.sg:
        out["self_gravity.h"] = params.h0      # the reference aspect ratio, at r0
    return out


def initial_state(grid, params, eos, ctx):
    from gridisc.physics.point_mass import point_mass_acceleration
    from gridisc.gravity.field import check_seed
    r = grid.r_c
    gm = ctx.gm
    sigma = params.sigma0 * r ** -params.p
    cs = params.h0 * np.sqrt(gm) * r ** -params.s
    p = sigma * cs ** 2 / eos.gamma
    e = eos.energy(p)
    gr = point_mass_acceleration(grid.r_vr, gm, ctx.smoothing)
    w_target = gm / r - (params.p + 2 * params.s) * p / sigma
    if params.sg:
        g_sg = self_gravity_of(grid, sigma, ctx)
        gr = gr + g_sg
        w_target = w_target - r * 0.5 * (g_sg + np.append(g_sg[1:], g_sg[-1]))
    vphi = balanced_vphi(grid, sigma, e, gr, eos.gamma, grid.omega_frame, w_target)
    if params.sg:
        check_seed(ctx.config.self_gravity, params.noise)
        _say_adapted_h(grid, sigma, cs, gm, ctx.smoothing, ctx.config.self_gravity,
                       ctx.config.run.restart)
    sigma2, e2 = noisy_rings(sigma, e, grid.nphi, params.noise, ctx.rng)
    return {"sigma": sigma2, "e": e2, "vr": np.zeros_like(grid.r_vr), "vphi": vphi}


def _say_adapted_h(grid, sigma, cs, gm, ctx_smoothing, sg, restart) -> None:
    """With self_gravity.adapt_every, the field's h is re-measured (the mass-weighted
    c_s / v_K, from the noise-free state here) at its first adapt, and moved where it is off
    by more than adapt_tol; the equilibrium is built with self_gravity.h (h0 at r0 by
    default). Where the two differ (s != 0.5: c_s / v_K = h0 r^(1/2 - s)) the first adapt
    moves the field and the disc leaves its equilibrium: said, with the h to give
    (before 2026-12-25 nothing was: p = 1.5, s = 0.25 went from 1.8e-13 to 3.2e-3 in
    max_rel_sigma_change over ten orbits)."""
    if sg.adapt_every <= 0 or restart:     # (a restart carries the h its adapts reached)
        return
    a = grid.active
    m = sigma[a] * grid.vol_c[a]
    from gridisc.physics.point_mass import circular_velocity
    vk = circular_velocity(grid.r_c[a], gm, ctx_smoothing)      # as disc_h's v_K
    h = float(np.sum(m * cs[a] / vk) / np.sum(m))
    if abs(h / sg.h - 1.0) > sg.adapt_tol:         # as the adapt itself decides
        import logging
        logging.getLogger("gridisc").warning(
            "disc: self_gravity.adapt_every=%d re-measures h = %.6g (the mass-weighted "
            "c_s/v_K) at its first adapt, against the self_gravity.h = %.6g the equilibrium is "
            "built with: the disc leaves its equilibrium there; give self_gravity.h=%.6g to "
            "start from the measured value", sg.adapt_every, h, sg.h, h)


def analyse(sol, params, memo):
    s0 = sol.initial.sigma
    vk = np.sqrt(sol.gm / sol.r)[:, None]
    out = {"max_rel_sigma_change": float(np.max(np.abs(sol.sigma - s0) / s0)),
           "max_vr_over_vk": float(np.max(np.abs(sol.vr_faces) / vk))}
    if params.sg:
        ini = sol.initial
        e0 = ini.p / (ini.gamma - 1.0)
        out["q_min"] = float(np.min(toomre_q(ini.r[:, None], ini.sigma, e0, ini.gamma,
                                             sol.gm)))
    if memo.get("regrids"):
        # a regridded run's initial state is the scene's drawn afresh on the fine grid: with
        # noise another pattern of it than the run began with, and in any case not the
        # prolonged coarse state, whose edge rings are flat (before 2026-12-25 unsaid;
        # max_rel_sigma_change read 0.05 on a regridded equilibrium at nr 32 -> 64)
        diff = ("another pattern of the noise than the run began with: max_rel_sigma_change "
                "includes their difference, of order noise" if params.noise > 0 else
                "not the coarse state prolonged onto it: max_rel_sigma_change includes the "
                "prolongation's error, largest at the two edge rings (flat there: their "
                "slopes have one neighbour), of order the coarse grid's du")
        out["regrid_note"] = ("after the regrid the initial state (max_rel_sigma_change's "
                              "reference, and the damping zones' targets) is the scene's "
                              f"drawn on the fine grid, {diff}")
    return out
