"""Discrete equilibria shared by the disc scenes: the vphi that balances the ZEUS radial force
exactly, the ring-mean self-gravity of an axisymmetric Sigma, and Toomre's Q.

Used by ``problems/disc.py`` and ``problems/fragmentation.py``.
"""
from __future__ import annotations

import numpy as np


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


def self_gravity_of(grid, sigma, ctx):
    """The azimuthal mean of the self-gravity g_r at the radial faces (ghosts included) of the
    axisymmetric Sigma(r), from the same field the operator computes every step."""
    from gridisc.gravity.field import SelfGravityField
    field = SelfGravityField(grid, ctx.config.self_gravity, ctx.fft)
    s2 = np.repeat(sigma[:, None], grid.nphi, axis=1)
    g = np.zeros_like(s2)
    field.compute(s2, g, None)
    return g.mean(axis=1)


def toomre_q(r, sigma, e, gamma, gm):
    """Q = c_s kappa / (pi G Sigma) with the adiabatic c_s^2 = gamma (gamma-1) e / Sigma and
    kappa = Omega_K (Keplerian epicycles), G = 1."""
    cs = np.sqrt(gamma * (gamma - 1.0) * e / sigma)
    return cs * np.sqrt(gm / r ** 3) / (np.pi * sigma)


def noisy_rings(sigma, e, nphi, noise, rng):
    """(Sigma, e) as (nr, nphi) arrays from ring profiles, both multiplied by the same
    1 + noise U(-1, 1) per cell (drawn from the run's seeded generator ``rng``; noise = 0:
    no draw), so the perturbation keeps e/Sigma (the temperature) and seeds instabilities."""
    sigma2 = np.repeat(sigma[:, None], nphi, axis=1)
    e2 = np.repeat(e[:, None], nphi, axis=1)
    if noise > 0:
        f = 1.0 + noise * rng.uniform(-1.0, 1.0, sigma2.shape)
        sigma2, e2 = sigma2 * f, e2 * f
    return sigma2, e2
