"""Radial ZEUS kernels on the staggered mesh (Stone & Norman 1992).

Centring: ``sigma``, ``e`` (internal energy per unit area) at cell centres ``r_c[i]``;
``vr[i, j]`` on the inner radial face ``r_f[i]``; ``vphi[i, j]`` at ``r_c[i]`` radially and on
the inner azimuthal face ``phi_f[j]``. Active cells ``i0 <= i < i1``; active faces
``i0 <= i <= i1``; the boundary faces ``i0`` and ``i1`` belong to the boundary conditions, so
source kernels update the interior faces ``i0 < i < i1`` only.
"""
from __future__ import annotations

import math

from numba import prange

from . import jit, serial_and_parallel


@jit
def vanleer(dl, dr):
    """Van Leer harmonic slope: 2 dl dr / (dl + dr) if dl dr > 0, else 0."""
    p = dl * dr
    if p > 0.0:
        return 2.0 * p / (dl + dr)
    return 0.0


@jit
def dominant_term(r_cs, r_adv, r_av):
    """Which time-step term is largest: 0 sound, 1 advection, 2 artificial viscosity."""
    if r_av > r_cs and r_av > r_adv:
        return 2
    if r_adv > r_cs:
        return 1
    return 0


@jit
def cell_rate(s, ee, v0, v1, inv, gamma, q2, use_adv, use_av):
    """One cell's (1/dt^2, sound, advection, viscosity terms) for the radial rate kernels:
    (c_s/dr)^2 + (max(|v0|, |v1|)/dr)^2 (if ``use_adv``) + (4 q^2 |dv|/dr)^2 (dv = v1 - v0 < 0,
    if ``use_av``), c_s^2 = gamma (gamma-1) e / sigma, inv = 1/dr."""
    r_cs = gamma * (gamma - 1.0) * ee / s * inv * inv
    tot = r_cs
    r_adv = 0.0
    r_av = 0.0
    if use_adv:
        va = max(abs(v0), abs(v1)) * inv
        r_adv = va * va
        tot += r_adv
    if use_av:
        dv = v1 - v0
        if dv < 0.0:
            a = 4.0 * q2 * (-dv) * inv
            r_av = a * a
            tot += r_av
    return tot, r_cs, r_adv, r_av


@jit
def compute_rate_radial(sigma, e, vr, dr_c, gamma, q2, use_adv, use_av, i0, i1):
    """Largest inverse time step over the active cells, and the physical-state check.

    Per cell, 1/dt^2 = (c_s/dr)^2 + (v/dr)^2 + (4 q^2 |dv| / dr)^2 with
    c_s^2 = gamma (gamma-1) e / sigma, v = max(|vr_i|, |vr_i+1|) (if ``use_adv``) and
    dv = vr_i+1 - vr_i the compression across the cell (only dv < 0, if ``use_av``)
    (:func:`cell_rate`).

    Returns (rate, limiter, bad): ``rate`` = max sqrt(1/dt^2); ``limiter`` 0 = sound,
    1 = advection, 2 = artificial viscosity for the dominant term in the limiting cell;
    ``bad`` = flat index i * nphi + j of the first cell with sigma <= 0, e < 0 or a NaN
    (then rate = -1), else -1.
    """
    nphi = sigma.shape[1]
    best = 0.0
    which = 0
    for i in range(i0, i1):
        inv = 1.0 / dr_c[i]
        for j in range(nphi):
            s = sigma[i, j]
            ee = e[i, j]
            v0 = vr[i, j]
            v1 = vr[i + 1, j]
            if not (s > 0.0) or not (ee >= 0.0) or v0 != v0 or v1 != v1:
                return -1.0, 0, i * nphi + j
            tot, r_cs, r_adv, r_av = cell_rate(s, ee, v0, v1, inv, gamma, q2, use_adv, use_av)
            if tot > best:
                best = tot
                which = dominant_term(r_cs, r_adv, r_av)
    return math.sqrt(best), which, -1


@jit
def compute_rate_radial_rows(sigma, e, vr, dr_c, gamma, q2, use_adv, use_av, i0, i1,
                             rate_row, which_row, bad_row):
    """Per ring, the terms of :func:`compute_rate_radial`: ``rate_row[i]`` = max over j of
    sqrt(1/dt^2) of cell (i, j) (:func:`cell_rate`), ``which_row[i]`` its dominant term
    (0 sound, 1 advection, 2 artificial viscosity) and ``bad_row[i]`` the first unphysical j
    (sigma <= 0, e < 0 or NaN), else -1. Used when an operator adds a per-ring time-step term.
    """
    nphi = sigma.shape[1]
    for i in range(i0, i1):
        inv = 1.0 / dr_c[i]
        best = 0.0
        wh = 0
        bad = -1
        for j in range(nphi):
            s = sigma[i, j]
            ee = e[i, j]
            v0 = vr[i, j]
            v1 = vr[i + 1, j]
            if not (s > 0.0) or not (ee >= 0.0) or v0 != v0 or v1 != v1:
                if bad < 0:
                    bad = j
                continue
            tot, r_cs, r_adv, r_av = cell_rate(s, ee, v0, v1, inv, gamma, q2, use_adv, use_av)
            if tot > best:
                best = tot
                wh = dominant_term(r_cs, r_adv, r_av)
        rate_row[i] = math.sqrt(best)
        which_row[i] = wh
        bad_row[i] = bad


def _apply_forces_radial(sigma, e, vphi, gr, r_c, c_m, c_p, inv_dr_f, gm1, omega, curvature,
                        gravity, dt, i0, i1, vr):
    """Radial source step on the interior faces i0 < i < i1:

        vr_i += dt * [ -(P_i - P_i-1) / (Sigma_f dr_f,i) + curvature_i + g_i ]

    with P = (gamma-1) e, Sigma_f = (Sigma_i-1 + Sigma_i)/2, dr_f,i = r_c,i - r_c,i-1.
    Curvature (cylindrical only): l^2 / r^3 at the face, with l^2 = (r_c vphi)^2 interpolated
    linearly in r between the two cell centres and vphi averaged over the two azimuthal faces
    of each cell: curvature = c_m,i <vphi^2>_i-1 + c_p,i <vphi^2>_i, where
    c_m = w r_c,i-1^2 / r_f^3, c_p = (1-w) r_c,i^2 / r_f^3, w = (r_c,i - r_f,i)/dr_f,i.
    A Keplerian l^2 = GM r is interpolated exactly, so it balances g = -GM/r_f^2 to round-off.
    In a frame rotating at ``omega``, l is the inertial r (vphi + omega r), which brings the
    Coriolis and frame centrifugal terms.
    ``gr`` is the gravitational acceleration at the r-faces (accumulated by the potential slot).
    """
    nphi = sigma.shape[1]
    for i in prange(i0 + 1, i1):
        for j in range(nphi):
            jp = j + 1 if j + 1 < nphi else 0
            sf = 0.5 * (sigma[i - 1, j] + sigma[i, j])
            a = -gm1 * (e[i, j] - e[i - 1, j]) * inv_dr_f[i] / sf
            if curvature:
                vm = 0.5 * (vphi[i - 1, j] + vphi[i - 1, jp]) + omega * r_c[i - 1]
                vp = 0.5 * (vphi[i, j] + vphi[i, jp]) + omega * r_c[i]
                a += c_m[i] * vm * vm + c_p[i] * vp * vp
            if gravity:
                a += gr[i, j]
            vr[i, j] += dt * a


def _apply_vnr_radial(sigma, q2, dr_c, inv_dr_f, dt, i0, i1, vr, e, qv, budget, acc):
    """Von Neumann-Richtmyer artificial viscous pressure, radial direction.

    Per active cell, with dv_i = vr_i+1 - vr_i (outer minus inner face):
        Q_i = q^2 Sigma_i dv_i^2 if dv_i < 0 else 0        (cell-centred, stored in ``qv``)
        e_i -= dt Q_i dv_i / dr_c,i                        (heating, >= 0)
    then on the interior faces
        vr_i -= dt (Q_i - Q_i-1) / (Sigma_f,i dr_f,i).
    The heating uses the velocities before the update. With ``budget``, the change of e is
    also added to ``acc`` (acc += e_new - e_old, the energy budget; else acc is not touched).
    """
    nphi = sigma.shape[1]
    for i in prange(i0, i1):
        for j in range(nphi):
            dv = vr[i + 1, j] - vr[i, j]
            if dv < 0.0:
                q = q2 * sigma[i, j] * dv * dv
                qv[i, j] = q
                old = e[i, j]
                e[i, j] = old - dt * q * dv / dr_c[i]
                if budget:
                    acc[i, j] += e[i, j] - old
            else:
                qv[i, j] = 0.0
    for i in prange(i0 + 1, i1):
        for j in range(nphi):
            sf = 0.5 * (sigma[i - 1, j] + sigma[i, j])
            vr[i, j] -= dt * (qv[i, j] - qv[i - 1, j]) * inv_dr_f[i] / sf


def _apply_compression_work_radial(vr, area_f, vol_c, fac, i0, i1, e):
    """Implicit compression (P dV) work with the radial divergence only:

        div_i = (A_i+1 vr_i+1 - A_i vr_i) / V_i,    f = fac div_i,   fac = dt (gamma-1) / 2
        e_i <- e_i (1 - f) / (1 + f).
    """
    nphi = e.shape[1]
    for i in prange(i0, i1):
        iv = 1.0 / vol_c[i]
        for j in range(nphi):
            f = fac * ((area_f[i + 1] * vr[i + 1, j] - area_f[i] * vr[i, j]) * iv)
            e[i, j] *= (1.0 - f) / (1.0 + f)


@jit
def _upwind_cell(a, i, j, v, dt, r_c, r_f, inv_dr_f):
    """Van Leer upwind value of the cell-centred field ``a`` at face i for velocity v."""
    c = i - 1 if v > 0.0 else i
    s = vanleer((a[c, j] - a[c - 1, j]) * inv_dr_f[c], (a[c + 1, j] - a[c, j]) * inv_dr_f[c + 1])
    return a[c, j] + s * (r_f[i] - r_c[c] - 0.5 * v * dt)


def _transport_radial(r_c, r_f, inv_dr_c, inv_dr_f, area_f, vol_c, vol_f, has_vphi, omega, dt,
                     i0, i1, sigma, e, vphi, vr, spec, fm, fe, fl, g, mom, jn):
    """Consistent second-order van Leer radial transport (Stone & Norman 1992, Sect. 4).

    Face values are upwinded with time-centred van Leer slopes; at face i, velocity v = vr_i:
        a*_i = a_c + s_c (r_f,i - r_c,c - v dt/2),  c = i-1 if v > 0 else i.
    Fluxes through the active faces (per unit azimuth, times dt):
        F_m = Sigma* v A dt,  F_e = F_m (e/Sigma)*,  F_l = <F_m>_phi (r vphi)*
    (<>_phi: mean of the two cells sharing the azimuthal face where vphi lives; r vphi is the
    inertial r (vphi + omega r) in a frame rotating at ``omega``). Updates:
        Sigma V -= dF_m,   e V -= dF_e,   (Sigma r vphi) V -= dF_l   (angular momentum exactly)
    Radial momentum S = Sigma_f vr on the face control volumes V_f, with the flux at the cell
    centre c: G_c = (F_m,c + F_m,c+1)/2 * vr*_c, vr*_c upwinded (van Leer on the face field)
    by (vr_c + vr_c+1)/2: S V_f -= G_c - G_c-1 on the interior faces; vr = S / Sigma_f(new).
    Scratch: ``spec`` (cells: e/Sigma, then r vphi), ``fm, fe, fl`` (faces), ``g`` (centres),
    ``mom`` (faces), ``jn`` (cells).
    """
    n, nphi = sigma.shape
    # specific energy
    for i in prange(i0 - 2, i1 + 2):
        for j in range(nphi):
            spec[i, j] = e[i, j] / sigma[i, j]
    for i in prange(i0, i1 + 1):
        for j in range(nphi):
            v = vr[i, j]
            sig = _upwind_cell(sigma, i, j, v, dt, r_c, r_f, inv_dr_f)
            fm[i, j] = sig * v * area_f[i] * dt
            fe[i, j] = fm[i, j] * _upwind_cell(spec, i, j, v, dt, r_c, r_f, inv_dr_f)
    if has_vphi:
        for i in prange(i0 - 2, i1 + 2):
            for j in range(nphi):
                spec[i, j] = r_c[i] * (vphi[i, j] + omega * r_c[i])
        for i in prange(i0, i1 + 1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                v = 0.5 * (vr[i, j] + vr[i, jm])
                fl[i, j] = 0.5 * (fm[i, j] + fm[i, jm]) * _upwind_cell(spec, i, j, v, dt, r_c,
                                                                      r_f, inv_dr_f)
    # radial momentum fluxes at the cell centres
    for c in prange(i0, i1):
        for j in range(nphi):
            vb = 0.5 * (vr[c, j] + vr[c + 1, j])
            k = c if vb > 0.0 else c + 1
            s = vanleer((vr[k, j] - vr[k - 1, j]) * inv_dr_c[k - 1],
                        (vr[k + 1, j] - vr[k, j]) * inv_dr_c[k])
            vs = vr[k, j] + s * (r_c[c] - r_f[k] - 0.5 * vb * dt)
            g[c, j] = 0.5 * (fm[c, j] + fm[c + 1, j]) * vs
    for i in prange(i0 + 1, i1):
        for j in range(nphi):
            mom[i, j] = 0.5 * (sigma[i - 1, j] + sigma[i, j]) * vr[i, j] * vol_f[i] \
                - (g[i, j] - g[i - 1, j])
    if has_vphi:
        for i in prange(i0, i1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                mphi = 0.5 * (sigma[i, j] + sigma[i, jm]) * vol_c[i]
                jn[i, j] = mphi * r_c[i] * (vphi[i, j] + omega * r_c[i]) - (fl[i + 1, j] - fl[i, j])
    for i in prange(i0, i1):
        iv = 1.0 / vol_c[i]
        for j in range(nphi):
            e[i, j] = e[i, j] - (fe[i + 1, j] - fe[i, j]) * iv
            sigma[i, j] = sigma[i, j] - (fm[i + 1, j] - fm[i, j]) * iv
    if has_vphi:
        for i in prange(i0, i1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                vphi[i, j] = jn[i, j] / (0.5 * (sigma[i, j] + sigma[i, jm]) * vol_c[i] * r_c[i]) \
                    - omega * r_c[i]
    for i in prange(i0 + 1, i1):
        for j in range(nphi):
            vr[i, j] = mom[i, j] / (0.5 * (sigma[i - 1, j] + sigma[i, j]) * vol_f[i])


# serial versions for 1D rows, parallel (prange over radial rows) for 2D grids
apply_forces_radial, apply_forces_radial_p = serial_and_parallel(_apply_forces_radial)
apply_vnr_radial, apply_vnr_radial_p = serial_and_parallel(_apply_vnr_radial)
apply_compression_work_radial = jit(_apply_compression_work_radial)
transport_radial, transport_radial_p = serial_and_parallel(_transport_radial)
