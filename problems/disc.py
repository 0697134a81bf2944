"""A smooth power-law disc in exact discrete equilibrium (2D, adiabatic, orbital advection).

Sigma = sigma0 (r/r0)^-p, adiabatic sound speed c_s = h0 (r/r0)^-s (h0 = H/r at r0 for s =
1/2), P = Sigma c_s^2 / gamma, vr = 0, and vphi from the *discrete* radial force balance of the
ZEUS source step (pressure gradient, curvature and gravity at every radial face), so the disc
stays in equilibrium to round-off. The balance leaves one free constant (the innermost
vphi); it is chosen, by least squares, to keep vphi closest to the continuous balance
vphi^2 = GM/r - (p + 2 s) P / Sigma.

``transport`` picks orbital_advection (default) or transport_phi; ``damping`` adds wave-damping
zones; ``indirect`` adds the indirect term. Results: ``max_rel_sigma_change`` (max
|Sigma - Sigma_0| / Sigma_0), ``max_vr_over_vk`` (max |vr| / v_K).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridisc.params import param

PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
OPTIONAL = {"indirect_term": "indirect=true", "wave_damping": "damping=true",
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


DEFAULTS = {"grid.nr": 128, "grid.nphi": 256, "grid.rmin": 0.4, "grid.rmax": 2.5,
            "grid.spacing": "log", "run.tmax": 2 * np.pi * 10, "eos.gamma": 1.4,
            "boundary.inner": "reflecting", "boundary.outer": "reflecting"}


def balanced_vphi(grid, sigma, e, gr, gamma, omega_frame, w_target):
    """vphi (per ring, ghosts included) that zeroes the discrete radial force at every face.

    At face i the ZEUS source step (gridisc.kernels.radial.apply_forces_radial) computes
        -(gamma-1)(e_i - e_i-1)/(Sigma_f dr_f) + c_m w_i-1 + c_p w_i + g_i,
    with w = (vphi + Omega_f r_c)^2. Setting it to zero gives w_i from w_i-1; the solution is
    w = a + w_0 b, and w_0 is chosen by least squares against ``w_target``.
    """
    from gridisc.physics.forces import curvature_coefficients
    c_m, c_p = curvature_coefficients(grid)
    n = grid.n
    inv = 1.0 / grid.dr_f
    rhs = np.zeros(n)
    sf = 0.5 * (sigma[1:] + sigma[:-1])
    rhs[1:] = (gamma - 1.0) * (e[1:] - e[:-1]) * inv[1:] / sf - gr[1:]
    a = np.zeros(n)
    b = np.zeros(n)
    b[0] = 1.0
    for i in range(1, n):
        a[i] = (rhs[i] - c_m[i] * a[i - 1]) / c_p[i]
        b[i] = -c_m[i] * b[i - 1] / c_p[i]
    w0 = np.sum(b * (w_target - a)) / np.sum(b * b)
    w = a + w0 * b
    return np.sqrt(w) - omega_frame * grid.r_c


def initial_state(grid, params, eos, ctx):
    from gridisc.physics.point_mass import point_mass_acceleration
    r = grid.r_cells
    gm = ctx.gm
    sigma = params.sigma0 * r ** -params.p
    cs = params.h0 * np.sqrt(gm) * r ** -params.s
    p = sigma * cs ** 2 / eos.gamma
    e = eos.energy(p)
    gr = point_mass_acceleration(grid.r_vr, gm, ctx.smoothing)
    w_target = gm / r - (params.p + 2 * params.s) * p / sigma
    vphi = balanced_vphi(grid, sigma, e, gr, eos.gamma, grid.omega_frame, w_target)
    return {"sigma": sigma, "p": p, "vr": np.zeros_like(grid.r_vr), "vphi": vphi}


def analyse(sol, params):
    s0 = sol.initial.sigma
    vk = np.sqrt(sol.gm / sol.r)[:, None]
    return {"max_rel_sigma_change": float(np.max(np.abs(sol.sigma - s0) / s0)),
            "max_vr_over_vk": float(np.max(np.abs(sol.vr_faces) / vk))}
