"""Radial ZEUS kernels on the staggered mesh (Stone & Norman 1992).

Centring: ``sigma``, ``e`` (internal energy per unit area) at cell centres ``r_c[i]``;
``vr[i, j]`` on the inner radial face ``r_f[i]``; ``vphi[i, j]`` at ``r_c[i]`` radially and on
the inner azimuthal face ``phi_f[j]``. Active cells ``i0 <= i < i1``; active faces
``i0 <= i <= i1``. The kernels that update faces evolve ``f0 <= i < i1``, ``f0`` an optional
trailing argument (``Grid.face0``; the transports take ``h_c`` after it): ``i0 + 1`` by
default (None), where both boundary faces belong
to the boundary conditions, and ``i0`` on the shearing sheet, whose face i0 (x = -Lx/2) is a
real face and face i1 its image (a ghost the boundaries fill). What a face kernel reads at
``f0 = i0`` (the ghost row i0 - 1 for the forces and the viscosity, three ghost rows for the
transport) is in each docstring.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from gridisc.kernels._compile import chunk, huge_page_zeros, jit, jitp, serial_and_parallel
from gridisc.kernels.line import first_bits, max_bits


@jit
def vanleer(dl, dr):
    """Van Leer harmonic slope: 2 dl dr / (dl + dr) if dl dr > 0, else 0."""
    p = dl * dr
    if p > 0.0:
        return 2.0 * p / (dl + dr)
    return 0.0


# -- the time step: one check-and-argmax loop, radial (1D) or 2D cell rates ------------------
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
def cell_rate_2d(s, ee, v0, v1, w0, w1, ir, ip, g2, gamma, q2, use_adv, use_av):
    """One cell's (1/dt^2, sound, advection, viscosity terms) for
    :func:`gridisc.kernels.azimuthal.compute_rate_2d`: c_s^2 g2 + (max(|v0|, |v1|) ir)^2 +
    (max(|w0|, |w1|) ip)^2 (if ``use_adv``) + (4 q^2 min(dv, 0) ir)^2 + (4 q^2 min(dw, 0) ip)^2
    (if ``use_av``), with ir = 1/dr, ip = 1/(r dphi), g2 = ir^2 + ip^2, w the azimuthal face
    velocities relative to the ring's shift velocity."""
    r_cs = gamma * (gamma - 1.0) * ee / s * g2
    r_adv = 0.0
    r_av = 0.0
    if use_adv:
        a = max(abs(v0), abs(v1)) * ir
        b = max(abs(w0), abs(w1)) * ip
        r_adv = a * a + b * b
    if use_av:      # min(., 0): only compression counts, without a branch that a
        # noisy disc mispredicts (an expansion adds exactly +0, so bitwise the same)
        a = 4.0 * q2 * min(v1 - v0, 0.0) * ir
        r_av += a * a
        a = 4.0 * q2 * min(w1 - w0, 0.0) * ip
        r_av += a * a
    return r_cs + r_adv + r_av, r_cs, r_adv, r_av


@njit(cache=True, error_model="numpy", inline="always")
def ring_rate(sigma, e, vr, vphi, vb, i, ir, ip, gamma, q2, use_adv, use_av, best, wh):
    """The check-and-argmax loop of the rate kernels, over ring i, continuing a running
    maximum: (the largest of ``best`` and the 1/dt^2 of the ring's physical cells, the dominant
    term (:func:`dominant_term`) of the first cell that exceeded ``best`` with it, else ``wh``;
    the first j with sigma <= 0, e < 0 or a NaN velocity, else -1). A bad cell is skipped.

    ``vphi`` None: the radial rate of :func:`cell_rate` with ir = 1/dr (``vb``, ``ip`` unused);
    else the 2D rate of :func:`cell_rate_2d` with w = vphi - vb and ip = 1/(r dphi). numba
    compiles one version for each (the branches on a None argument go at compile time), and
    inlines it into each kernel (``inline="always"``: called, one call per ring, the 1D
    kernel took about three times as long).
    """
    nphi = sigma.shape[1]
    g2 = ir * ir + ip * ip
    bad = -1
    for j in range(nphi):
        s = sigma[i, j]
        ee = e[i, j]
        v0 = vr[i, j]
        v1 = vr[i + 1, j]
        if vphi is None:
            w0 = w1 = 0.0
        else:
            jp = j + 1 if j + 1 < nphi else 0
            w0 = vphi[i, j] - vb
            w1 = vphi[i, jp] - vb
        if not (s > 0.0) or not (ee >= 0.0) or v0 != v0 or v1 != v1 or w0 != w0:
            if bad < 0:
                bad = j
            continue
        if vphi is None:
            tot, r_cs, r_adv, r_av = cell_rate(s, ee, v0, v1, ir, gamma, q2, use_adv, use_av)
        else:
            tot, r_cs, r_adv, r_av = cell_rate_2d(s, ee, v0, v1, w0, w1, ir, ip, g2, gamma, q2,
                                                  use_adv, use_av)
        if tot > best:
            best = tot
            wh = dominant_term(r_cs, r_adv, r_av)
    return best, wh, bad


@njit(cache=True, error_model="numpy", inline="always")
def _cell_rate_counted(s, ee, v0, v1, w0, w1, ir, ip, g2, gamma, q2, use_adv, use_av):
    """(the 1/dt^2 of :func:`cell_rate_2d`, 1 if :func:`ring_rate` would skip the cell or the
    rate is NaN else 0), without a branch."""
    tot = cell_rate_2d(s, ee, v0, v1, w0, w1, ir, ip, g2, gamma, q2, use_adv, use_av)[0]
    bad = ((not (s > 0.0)) | (not (ee >= 0.0)) | (v0 != v0) | (v1 != v1) | (w0 != w0)
           | (tot != tot))
    return tot, bad


@njit(cache=True, error_model="numpy", inline="always")
def _ring_rates_2d(sigma, e, vr, vphi, vb, i, ir, ip, g2, gamma, q2, use_adv, use_av, t):
    """t[j] = the 1/dt^2 of cell (i, j) by :func:`cell_rate_2d` (w = vphi - vb), for every
    cell of ring i, and the number of cells that :func:`ring_rate` would skip or whose rate
    is NaN (sigma <= 0, e < 0, a NaN velocity, or a NaN sum). No branch: the loop
    vectorises, the periodic seam's cell apart."""
    nphi = sigma.shape[1]
    s_, e_, a_, b_, p_ = sigma[i], e[i], vr[i], vr[i + 1], vphi[i]
    nbad = 0
    for j in range(nphi - 1):
        t[j], bad = _cell_rate_counted(s_[j], e_[j], a_[j], b_[j], p_[j] - vb, p_[j + 1] - vb,
                                       ir, ip, g2, gamma, q2, use_adv, use_av)
        nbad += bad
    j = nphi - 1
    t[j], bad = _cell_rate_counted(s_[j], e_[j], a_[j], b_[j], p_[j] - vb, p_[0] - vb, ir, ip,
                                   g2, gamma, q2, use_adv, use_av)
    return nbad + bad


@njit(cache=True, error_model="numpy", inline="always")
def ring_rate_2d(sigma, e, vr, vphi, vb, i, ir, ip, gamma, q2, use_adv, use_av, t):
    """:func:`ring_rate` of the 2D rate over ring i from best = 0 (the same three results, bit
    for bit), in passes that vectorise: every cell's rate into the scratch row ``t``
    (:func:`_ring_rates_2d`), their largest positive value as an integer maximum of the bits
    (:func:`gridisc.kernels.line.max_bits`), then the first cell with those bits, whose rate
    and dominant term are
    the ring's (a cell that ties it later does not displace it, as in :func:`ring_rate`). A
    ring with a cell that :func:`ring_rate` skips (or with a NaN rate) is done by
    :func:`ring_rate` itself."""
    nphi = sigma.shape[1]
    g2 = ir * ir + ip * ip
    if _ring_rates_2d(sigma, e, vr, vphi, vb, i, ir, ip, g2, gamma, q2, use_adv, use_av, t):
        return ring_rate(sigma, e, vr, vphi, vb, i, ir, ip, gamma, q2, use_adv, use_av,
                         0.0, 0)
    tb = t.view(np.int64)
    mb = max_bits(tb)
    if mb == 0:                 # no positive rate: ring_rate's best stays 0, its term 0
        return 0.0, 0, -1
    j = first_bits(tb, mb)
    jp = j + 1 if j + 1 < nphi else 0
    tot, r_cs, r_adv, r_av = cell_rate_2d(sigma[i, j], e[i, j], vr[i, j], vr[i + 1, j],
                                          vphi[i, j] - vb, vphi[i, jp] - vb, ir, ip, g2,
                                          gamma, q2, use_adv, use_av)
    return t[j], dominant_term(r_cs, r_adv, r_av), -1


@jit
def compute_rate_radial(sigma, e, vr, dr_c, gamma, q2, use_adv, use_av, i0, i1):
    """Largest inverse time step over the active cells, and the physical-state check.

    Per cell, 1/dt^2 = (c_s/dr)^2 + (v/dr)^2 + (4 q^2 |dv| / dr)^2 with
    c_s^2 = gamma (gamma-1) e / sigma, v = max(|vr_i|, |vr_i+1|) (if ``use_adv``) and
    dv = vr_i+1 - vr_i the compression across the cell (only dv < 0, if ``use_av``)
    (:func:`cell_rate`, over each ring by :func:`ring_rate`).

    Returns (rate, limiter, bad): ``rate`` = max sqrt(1/dt^2); ``limiter`` 0 = sound,
    1 = advection, 2 = artificial viscosity for the dominant term in the limiting cell;
    ``bad`` = flat index i * nphi + j of the first cell with sigma <= 0, e < 0 or a NaN
    (then rate = -1), else -1.
    """
    nphi = sigma.shape[1]
    best = 0.0
    which = 0
    for i in range(i0, i1):
        best, which, bad = ring_rate(sigma, e, vr, None, 0.0, i, 1.0 / dr_c[i], 0.0, gamma,
                                     q2, use_adv, use_av, best, which)
        if bad >= 0:
            return -1.0, 0, i * nphi + bad
    return math.sqrt(best), which, -1


@jit
def compute_rate_radial_rows(sigma, e, vr, dr_c, gamma, q2, use_adv, use_av, i0, i1,
                             rate_row, which_row, bad_row):
    """Per ring, the terms of :func:`compute_rate_radial`: ``rate_row[i]`` = max over j of
    sqrt(1/dt^2) of cell (i, j) (:func:`cell_rate`), ``which_row[i]`` its dominant term
    (0 sound, 1 advection, 2 artificial viscosity) and ``bad_row[i]`` the first unphysical j
    (sigma <= 0, e < 0 or NaN), else -1. Used when an operator adds a per-ring time-step term.
    """
    for i in range(i0, i1):
        tot, wh, bad = ring_rate(sigma, e, vr, None, 0.0, i, 1.0 / dr_c[i], 0.0, gamma, q2,
                                 use_adv, use_av, 0.0, 0)
        rate_row[i] = math.sqrt(tot)
        which_row[i] = wh
        bad_row[i] = bad


def _apply_forces_radial(sigma, e, vphi, gr, r_c, c_m, c_p, inv_dr_f, gm1, omega, curvature,
                        gravity, dt, i0, i1, vr, f0=None):
    """Radial source step on the faces f0 <= i < i1 (f0 None: i0 + 1, the interior faces):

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
    Face i reads the cells i - 1 and i: at f0 = i0 the ghost row i0 - 1.
    """
    nphi = sigma.shape[1]
    lo = i0 + 1 if f0 is None else f0
    for i in prange(lo, i1):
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


def _apply_vnr_radial(sigma, q2, dr_c, inv_dr_f, dt, i0, i1, vr, e, qv, budget, acc, f0=None):
    """Von Neumann-Richtmyer artificial viscous pressure, radial direction.

    Per active cell, with dv_i = vr_i+1 - vr_i (outer minus inner face):
        Q_i = q^2 Sigma_i dv_i^2 if dv_i < 0 else 0        (cell-centred, stored in ``qv``)
        e_i -= dt Q_i dv_i / dr_c,i                        (heating, >= 0)
    then on the faces f0 <= i < i1 (f0 None: i0 + 1, the interior faces)
        vr_i -= dt (Q_i - Q_i-1) / (Sigma_f,i dr_f,i).
    The heating uses the velocities before the update. With ``budget``, the change of e is
    also added to ``acc`` (acc += e_new - e_old, the energy budget; else acc is not touched).
    At f0 = i0 the face i0 needs Q of the ghost cell i0 - 1 (from the ghost face i0 - 1, the
    face i0 and the ghost Sigma): it goes into ``qv[i0 - 1]``, and the ghost cell is not
    heated (its e, and acc, are the boundaries' and the image cell's).
    """
    nphi = sigma.shape[1]
    lo = i0 + 1 if f0 is None else f0
    if lo < i0 + 1:
        _vnr_ghost_q(sigma, q2, i0 - 1, vr, qv[i0 - 1])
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
    for i in prange(lo, i1):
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
                      i0, i1, sigma, e, vphi, vr, spec, fm, fe, fl, g, mom, jn, f0=None,
                      h_c=None):
    """Consistent second-order van Leer radial transport (Stone & Norman 1992, Sect. 4).

    Face values are upwinded with time-centred van Leer slopes; at face i, velocity v = vr_i:
        a*_i = a_c + s_c (r_f,i - r_c,c - v dt/2),  c = i-1 if v > 0 else i.
    Fluxes through the active faces (per unit azimuth, times dt):
        F_m = Sigma* v A dt,  F_e = F_m (e/Sigma)*,  F_l = <F_m>_phi (h vphi)*
    (<>_phi: mean of the two cells sharing the azimuthal face where vphi lives; h is the
    azimuthal metric factor ``h_c``, the lever arm (None: r_c, the radius; 1 on the sheet,
    where F_l is the y momentum flux); h vphi is the inertial h (vphi + omega h) in a frame
    rotating at ``omega``). ``r_c``, ``r_f`` are the positions (the upwind offsets). Updates:
        Sigma V -= dF_m,   e V -= dF_e,   (Sigma h vphi) V -= dF_l   (angular momentum exactly)
    Radial momentum S = Sigma_f vr on the face control volumes V_f, with the flux at the cell
    centre c: G_c = (F_m,c + F_m,c+1)/2 * vr*_c, vr*_c upwinded (van Leer on the face field)
    by (vr_c + vr_c+1)/2: S V_f -= G_c - G_c-1 on the faces f0 <= i < i1 (f0 None: i0 + 1,
    the interior faces); vr = S / Sigma_f(new).
    Scratch: ``spec`` (cells: e/Sigma, then h vphi), ``fm, fe, fl`` (faces), ``g`` (centres),
    ``mom`` (faces), ``jn`` (cells).

    At f0 = i0 the face i0 needs G at the ghost centre i0 - 1, hence F_m through the ghost
    face i0 - 1 (upwinded from the cell i0 - 2 with its slope: the rows i0 - 3 ... i0) and the
    new Sigma of the ghost cell i0 - 1 (into ``spec[i0 - 1]``; the state's ghost rows are not
    written): three ghost rows, so grid.ng >= 3.
    """
    n, nphi = sigma.shape
    lo = i0 + 1 if f0 is None else f0
    hc = r_c if h_c is None else h_c
    # specific energy
    for i in prange(lo - 3, i1 + 2):
        for j in range(nphi):
            spec[i, j] = e[i, j] / sigma[i, j]
    for i in prange(lo - 1, i1 + 1):
        for j in range(nphi):
            v = vr[i, j]
            sig = _upwind_cell(sigma, i, j, v, dt, r_c, r_f, inv_dr_f)
            fm[i, j] = sig * v * area_f[i] * dt
            fe[i, j] = fm[i, j] * _upwind_cell(spec, i, j, v, dt, r_c, r_f, inv_dr_f)
    if has_vphi:
        for i in prange(i0 - 2, i1 + 2):
            for j in range(nphi):
                spec[i, j] = hc[i] * (vphi[i, j] + omega * hc[i])
        for i in prange(i0, i1 + 1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                v = 0.5 * (vr[i, j] + vr[i, jm])
                fl[i, j] = 0.5 * (fm[i, j] + fm[i, jm]) * _upwind_cell(spec, i, j, v, dt, r_c,
                                                                      r_f, inv_dr_f)
    if lo < i0 + 1:     # the new Sigma of the ghost cell i0 - 1 (spec is free now)
        iv = 1.0 / vol_c[i0 - 1]
        for j in range(nphi):
            spec[i0 - 1, j] = sigma[i0 - 1, j] - (fm[i0, j] - fm[i0 - 1, j]) * iv
    # radial momentum fluxes at the cell centres
    for c in prange(lo - 1, i1):
        for j in range(nphi):
            vb = 0.5 * (vr[c, j] + vr[c + 1, j])
            k = c if vb > 0.0 else c + 1
            s = vanleer((vr[k, j] - vr[k - 1, j]) * inv_dr_c[k - 1],
                        (vr[k + 1, j] - vr[k, j]) * inv_dr_c[k])
            vs = vr[k, j] + s * (r_c[c] - r_f[k] - 0.5 * vb * dt)
            g[c, j] = 0.5 * (fm[c, j] + fm[c + 1, j]) * vs
    for i in prange(lo, i1):
        for j in range(nphi):
            mom[i, j] = 0.5 * (sigma[i - 1, j] + sigma[i, j]) * vr[i, j] * vol_f[i] \
                - (g[i, j] - g[i - 1, j])
    if has_vphi:
        for i in prange(i0, i1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                mphi = 0.5 * (sigma[i, j] + sigma[i, jm]) * vol_c[i]
                jn[i, j] = mphi * hc[i] * (vphi[i, j] + omega * hc[i]) - (fl[i + 1, j] - fl[i, j])
    for i in prange(i0, i1):
        iv = 1.0 / vol_c[i]
        for j in range(nphi):
            e[i, j] = e[i, j] - (fe[i + 1, j] - fe[i, j]) * iv
            sigma[i, j] = sigma[i, j] - (fm[i + 1, j] - fm[i, j]) * iv
    if has_vphi:
        for i in prange(i0, i1):
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                vphi[i, j] = jn[i, j] / (0.5 * (sigma[i, j] + sigma[i, jm]) * vol_c[i] * hc[i]) \
                    - omega * hc[i]
    if lo < i0 + 1:
        for j in range(nphi):
            vr[i0, j] = mom[i0, j] / (0.5 * (spec[i0 - 1, j] + sigma[i0, j]) * vol_f[i0])
    for i in prange(i0 + 1, i1):
        for j in range(nphi):
            vr[i, j] = mom[i, j] / (0.5 * (sigma[i - 1, j] + sigma[i, j]) * vol_f[i])


# serial versions for 1D rows, parallel (prange over radial rows) for 2D grids
apply_forces_radial, apply_forces_radial_p = serial_and_parallel(_apply_forces_radial)
# 1D rows, and the plain reference of apply_vnr_radial_rows (which 2D grids use)
apply_vnr_radial = jit(_apply_vnr_radial)
apply_compression_work_radial = jit(_apply_compression_work_radial)
# 1D rows, and the plain reference of transport_radial_rows (which 2D grids use)
transport_radial = jit(_transport_radial)


# -- the same transport, streamed row by row (2D grids) --------------------------------------
# Window fields of one chunk: rows of nphi values, row r in slot r & 7 (8 slots: a step needs
# rows r - 3 ... r + 2 of the cells and r - 1 ... r + 1 of the faces).
_S, _E, _P, _V, _SE, _SL, _FM, _FE, _FL, _G, _SN, _TAIL = range(12)
RADIAL_WINDOW_FIELDS = 12


@jit
def _w_upwind_row(a, f, v, dt, r_c, r_f, inv_dr_f, out):
    """out[j] = the van Leer upwind value at face f of the window field a (a[r & 7] is the row of cell r) for the face velocities v: the value
    :func:`_upwind_cell` gives, bit for bit. Both candidates (c = f - 1 for v > 0, c = f
    otherwise) are formed and one selected, so the loop has no branch and vectorises."""
    a0, a1, a2, a3 = a[(f - 2) & 7], a[(f - 1) & 7], a[f & 7], a[(f + 1) & 7]
    il0, il1, ir1 = inv_dr_f[f - 1], inv_dr_f[f], inv_dr_f[f + 1]
    xl, xr = r_f[f] - r_c[f - 1], r_f[f] - r_c[f]
    for j in range(a.shape[1]):
        vj = v[j]
        h = 0.5 * vj * dt
        ul = a1[j] + vanleer((a1[j] - a0[j]) * il0, (a2[j] - a1[j]) * il1) * (xl - h)
        ur = a2[j] + vanleer((a2[j] - a1[j]) * il1, (a3[j] - a2[j]) * ir1) * (xr - h)
        out[j] = ul if vj > 0.0 else ur


@jit
def _copy_rows(s0, s1, s2, s3, d0, d1, d2, d3):
    """d_k[:] = s_k[:] for four rows of one length."""
    for j in range(s0.shape[0]):
        d0[j] = s0[j]
        d1[j] = s1[j]
        d2[j] = s2[j]
        d3[j] = s3[j]


@jit
def _w_to_slot(w, r, a0, a1, a2, a3):
    """Rows a0..a3 (Sigma, e, vphi, vr) into the window slot of row r."""
    s = r & 7
    _copy_rows(a0, a1, a2, a3, w[_S, s], w[_E, s], w[_P, s], w[_V, s])


@jit
def _w_load(w, r, sigma, e, vphi, vr, src, k, has_vphi, omega, h_c):
    """Old row r of the four fields into the window (from the state, or from the chunk's tail
    copy at row k of each field when src is True), with e/Sigma and h (vphi + omega h)."""
    if src:
        t = w[_TAIL]
        _w_to_slot(w, r, t[2 * _S + k], t[2 * _E + k], t[2 * _P + k], t[2 * _V + k])
    else:
        _w_to_slot(w, r, sigma[r], e[r], vphi[r], vr[r])
    _w_spec(w, r, has_vphi, omega, h_c)


@jit
def _w_spec(w, r, has_vphi, omega, h_c):
    s = r & 7
    for j in range(w.shape[2]):
        w[_SE, s, j] = w[_E, s, j] / w[_S, s, j]
    if has_vphi:
        for j in range(w.shape[2]):
            w[_SL, s, j] = h_c[r] * (w[_P, s, j] + omega * h_c[r])


@jit
def _w_face(w, f, full, has_vphi, dt, r_c, r_f, inv_dr_f, area_f):
    """The fluxes through face f (F_m; with ``full`` also F_e and F_l) from the window, with
    the formulas of :func:`_transport_radial`; the slot of the G row (free until
    :func:`_w_centre`) holds the upwind values on the way."""
    nphi = w.shape[2]
    sf = f & 7
    v, fm, fe, fl, tmp = w[_V, sf], w[_FM, sf], w[_FE, sf], w[_FL, sf], w[_G, sf]
    _w_upwind_row(w[_S], f, v, dt, r_c, r_f, inv_dr_f, tmp)
    for j in range(nphi):
        fm[j] = tmp[j] * v[j] * area_f[f] * dt
    if full:
        _w_upwind_row(w[_SE], f, v, dt, r_c, r_f, inv_dr_f, tmp)
        for j in range(nphi):
            fe[j] = fm[j] * tmp[j]
        if has_vphi:
            vm = w[_SN, sf]         # free until the new Sigma of row f: the mean velocities
            vm[0] = 0.5 * (v[0] + v[nphi - 1])
            for j in range(1, nphi):
                vm[j] = 0.5 * (v[j] + v[j - 1])
            _w_upwind_row(w[_SL], f, vm, dt, r_c, r_f, inv_dr_f, tmp)
            fl[0] = 0.5 * (fm[0] + fm[nphi - 1]) * tmp[0]
            for j in range(1, nphi):
                fl[j] = 0.5 * (fm[j] + fm[j - 1]) * tmp[j]


@jit
def _w_centre(w, c, dt, r_c, r_f, inv_dr_c):
    """The radial momentum flux G at centre c from the window (faces c - 1 ... c + 2), the
    upwind face chosen without a branch (as in :func:`_w_upwind_row`)."""
    V = w[_V]
    v0, v1, v2, v3 = V[(c - 1) & 7], V[c & 7], V[(c + 1) & 7], V[(c + 2) & 7]
    fa, fb, g = w[_FM, c & 7], w[_FM, (c + 1) & 7], w[_G, c & 7]
    i0_, i1_, i2_ = inv_dr_c[c - 1], inv_dr_c[c], inv_dr_c[c + 1]
    xl, xr = r_c[c] - r_f[c], r_c[c] - r_f[c + 1]
    for j in range(w.shape[2]):
        vb = 0.5 * (v1[j] + v2[j])
        h = 0.5 * vb * dt
        sl = v1[j] + vanleer((v1[j] - v0[j]) * i0_, (v2[j] - v1[j]) * i1_) * (xl - h)
        sr = v2[j] + vanleer((v2[j] - v1[j]) * i1_, (v3[j] - v2[j]) * i2_) * (xr - h)
        vs = sl if vb > 0.0 else sr
        g[j] = 0.5 * (fa[j] + fb[j]) * vs


@jit
def _w_new_sigma(w, i, vol_c):
    si, sp = i & 7, (i + 1) & 7
    iv = 1.0 / vol_c[i]
    for j in range(w.shape[2]):
        w[_SN, si, j] = w[_S, si, j] - (w[_FM, sp, j] - w[_FM, si, j]) * iv


@jit
def _w_chunk(w, a, b, r_c, r_f, h_c, inv_dr_c, inv_dr_f, area_f, vol_c, vol_f, has_vphi,
             omega, dt, i0, i1, f0, sigma, e, vphi, vr, edges):
    """Steps a ... b - 1 of :func:`transport_radial_rows` (one chunk; its halo rows are in the
    window and the tail copy already). A chunk whose first face a is evolved (a >= f0) also
    computes, from its halo, the face a - 1, the centre a - 1 and the new Sigma of cell a - 1."""
    nphi = sigma.shape[1]
    lo = a - 3 if a >= f0 else a - 2
    for r in range(lo, a):
        _w_spec(w, r, has_vphi, omega, h_c)
    for r in range(a, a + 2):
        _w_load(w, r, sigma, e, vphi, vr, r >= b, r - b, has_vphi, omega, h_c)
    _w_face(w, a, True, has_vphi, dt, r_c, r_f, inv_dr_f, area_f)
    if a >= f0:
        _w_face(w, a - 1, False, has_vphi, dt, r_c, r_f, inv_dr_f, area_f)
        _w_centre(w, a - 1, dt, r_c, r_f, inv_dr_c)
        _w_new_sigma(w, a - 1, vol_c)
    S, E, P, V = w[_S], w[_E], w[_P], w[_V]
    FM, FE, FL, G, SN = w[_FM], w[_FE], w[_FL], w[_G], w[_SN]
    for i in range(a, b):
        _w_load(w, i + 2, sigma, e, vphi, vr, i + 2 >= b, i + 2 - b, has_vphi, omega, h_c)
        _w_face(w, i + 1, True, has_vphi, dt, r_c, r_f, inv_dr_f, area_f)
        _w_centre(w, i, dt, r_c, r_f, inv_dr_c)
        si, sp, sm = i & 7, (i + 1) & 7, (i - 1) & 7
        if i == i0:
            for j in range(nphi):
                edges[0, j] = FM[si, j]
                edges[2, j] = FL[si, j] if has_vphi else 0.0
        if i + 1 == i1:
            for j in range(nphi):
                edges[1, j] = FM[sp, j]
                edges[3, j] = FL[sp, j] if has_vphi else 0.0
        iv = 1.0 / vol_c[i]
        s_o, s_n, fm0, fm1 = S[si], SN[si], FM[si], FM[sp]
        e_o, fe0, fe1, e_i, sig_i = E[si], FE[si], FE[sp], e[i], sigma[i]
        for j in range(nphi):
            e_i[j] = e_o[j] - (fe1[j] - fe0[j]) * iv
            s_n[j] = s_o[j] - (fm1[j] - fm0[j]) * iv
            sig_i[j] = s_n[j]
        if has_vphi:
            p_o, fl0, fl1, vp_i = P[si], FL[si], FL[sp], vphi[i]
            rc, vc = h_c[i], vol_c[i]
            for j in range(nphi):
                jm = j - 1 if j > 0 else nphi - 1
                mphi = 0.5 * (s_o[j] + s_o[jm]) * vc
                jn = mphi * rc * (p_o[j] + omega * rc) - (fl1[j] - fl0[j])
                vp_i[j] = jn / (0.5 * (s_n[j] + s_n[jm]) * vc * rc) - omega * rc
        if i >= f0:
            s_m, sn_m, v_o, g0, g1, vr_i = S[sm], SN[sm], V[si], G[sm], G[si], vr[i]
            vf = vol_f[i]
            for j in range(nphi):
                mom = 0.5 * (s_m[j] + s_o[j]) * v_o[j] * vf - (g1[j] - g0[j])
                vr_i[j] = mom / (0.5 * (sn_m[j] + s_n[j]) * vf)


@jitp
def transport_radial_rows(r_c, r_f, inv_dr_c, inv_dr_f, area_f, vol_c, vol_f, has_vphi, omega,
                          dt, i0, i1, sigma, e, vphi, vr, scratch, edges, f0=None, h_c=None):
    """:func:`_transport_radial`, the same numbers bit for bit, streamed: one sweep over the
    rows that reads each old row of Sigma, e, vphi, vr once into a window of eight rows (in
    cache) and writes each new row once, instead of ten whole-grid passes through seven
    whole-grid scratch arrays (about 30 reads and 20 writes of a grid, against 4 and 4).

    Step i computes the fluxes through face i + 1 (F_m, F_e, F_l: cells i - 1 ... i + 2), G at
    centre i (faces i - 1 ... i + 2), then the new cell i (Sigma, e, vphi) and the new
    face i (vr, for i >= f0), each with the formula and the order of operations of
    :func:`_transport_radial` (``f0``, ``h_c`` as there: the first evolved face, None for
    i0 + 1; the lever arm, None for r_c). Old rows stay in the window until no later step
    reads them, so the state can be written behind the sweep.

    Threads: the steps i0 ... i1 - 1 are split into len(scratch) contiguous chunks, one per
    thread. A chunk reads old rows outside its own (three below, two above), which the
    neighbouring chunks overwrite, so a first parallel pass copies those halo rows into the
    chunk's window and tail copy, and then every chunk sweeps; each chunk recomputes the
    fluxes at the face and the centre below it. ``scratch``: (chunks, RADIAL_WINDOW_FIELDS,
    8, nphi) float64 (:func:`radial_window`). ``edges`` (4, nphi): F_m at i0 and i1, then F_l
    at i0 and i1 (the boundary fluxes; F_l zero without vphi). At f0 = i0 the first chunk
    reads three ghost rows below i0, as :func:`_transport_radial` (grid.ng >= 3).
    """
    nch = scratch.shape[0]
    lo = i0 + 1 if f0 is None else f0
    hc = r_c if h_c is None else h_c
    for t in prange(nch):               # halo rows, before any chunk writes
        a, b = chunk(t, nch, i0, i1)
        if a == b:
            continue
        w = scratch[t]
        for r in range(a - 3 if a >= lo else a - 2, a):
            _w_to_slot(w, r, sigma[r], e[r], vphi[r], vr[r])
        tl = w[_TAIL]
        for k in range(2):
            _copy_rows(sigma[b + k], e[b + k], vphi[b + k], vr[b + k], tl[2 * _S + k],
                       tl[2 * _E + k], tl[2 * _P + k], tl[2 * _V + k])
    for t in prange(nch):
        a, b = chunk(t, nch, i0, i1)
        if a < b:
            _w_chunk(scratch[t], a, b, r_c, r_f, hc, inv_dr_c, inv_dr_f, area_f, vol_c, vol_f,
                     has_vphi, omega, dt, i0, i1, lo, sigma, e, vphi, vr, edges)


def radial_window(nphi, chunks):
    """The scratch of :func:`transport_radial_rows`: one window per chunk (thread), about
    0.75 MB per chunk at nphi = 1024."""
    return huge_page_zeros((max(1, int(chunks)), RADIAL_WINDOW_FIELDS, 8, int(nphi)))


@jit
def _vnr_row(sigma, q2, dr_c, dt, i, vr, e, q, budget, acc):
    """Row i of the first loop of :func:`_apply_vnr_radial` (Q into the row q, heating into
    e), with the same expressions and without its branch: Q is formed in every cell and
    selected (0 where dv >= 0), and every cell is heated by dt Q dv / dr_c, which is +-0 where
    Q = 0, so e and acc keep their bits there: e - (+-0) = e for every e but -0 (with dv = -0
    it becomes +0; no operator is known to leave e at -0: its updates are differences,
    which round to +0, and positive factors of e), and acc never holds
    -0 (it starts at +0 and takes increments >= +0). The same numbers as the branch, 35 %
    faster on a noisy or a waving row (the branch was mispredicted: 245 -> 159 us for 512
    rows of 512 with the budget, 161 -> 107 without). A NaN or infinite dv now makes e NaN
    (0 x inf), which the time step's check refuses, as it refuses the velocity."""
    for j in range(sigma.shape[1]):
        dv = vr[i + 1, j] - vr[i, j]
        qq = q2 * sigma[i, j] * dv * dv
        qq = qq if dv < 0.0 else 0.0
        q[j] = qq
        old = e[i, j]
        e[i, j] = old - dt * qq * dv / dr_c[i]
        if budget:
            acc[i, j] += e[i, j] - old


@jit
def _vnr_ghost_q(sigma, q2, i, vr, q):
    """Q of row i (the ghost row i0 - 1) into the row q, with the expressions of
    :func:`_vnr_row`, without heating the cell."""
    for j in range(sigma.shape[1]):
        dv = vr[i + 1, j] - vr[i, j]
        q[j] = q2 * sigma[i, j] * dv * dv if dv < 0.0 else 0.0


@jit
def _vnr_face(sigma, inv_dr_f, dt, i, vr, qm, q):
    """Face i of the second loop of :func:`_apply_vnr_radial`, from the Q rows i - 1 and i
    (a helper, not a loop in the prange body: numba optimises those worse)."""
    sm, sp, v = sigma[i - 1], sigma[i], vr[i]
    for j in range(sigma.shape[1]):
        sf = 0.5 * (sm[j] + sp[j])
        v[j] -= dt * (q[j] - qm[j]) * inv_dr_f[i] / sf


@jitp
def apply_vnr_radial_rows(sigma, q2, dr_c, inv_dr_f, dt, i0, i1, vr, e, scratch, budget, acc,
                          f0=None):
    """:func:`_apply_vnr_radial`, the same numbers bit for bit, in one sweep over the rows
    with Q in two rows per thread instead of a whole-grid array (2D grids).

    Step i: Q_i (from the old vr_i, vr_i+1) and the heating of cell i, then vr_i from Q_i-1
    and Q_i (faces i >= f0; f0 None: i0 + 1). Threads take contiguous chunks of cells [a, b);
    a chunk's last Q (row b - 1) reads vr_b, which the next chunk updates, so a first
    parallel pass computes Q and the heating of each row a - 1 (a > i0) into that chunk's
    halo row; the chunk below takes it from there. At f0 = i0 the first chunk's halo row is
    Q of the ghost cell i0 - 1, not heated (as in :func:`_apply_vnr_radial`).
    ``scratch``: (chunks, 3, nphi) float64 (:func:`vnr_rows_scratch`).
    """
    nch = scratch.shape[0]
    lo = i0 + 1 if f0 is None else f0
    for t in prange(nch):
        a, b = chunk(t, nch, i0, i1)
        if i0 < a < b:
            _vnr_row(sigma, q2, dr_c, dt, a - 1, vr, e, scratch[t, 0], budget, acc)
        elif a == i0 and a < b and lo < i0 + 1:
            _vnr_ghost_q(sigma, q2, i0 - 1, vr, scratch[t, 0])
    for t in prange(nch):
        a, b = chunk(t, nch, i0, i1)
        if a == b:
            continue
        # the halo row of the next non-empty chunk, which holds Q of row b - 1
        nxt = -1
        for u in range(t + 1, nch):
            au, bu = chunk(u, nch, i0, i1)
            if au < bu:
                nxt = u
                break
        for i in range(a, b):
            q = scratch[t, 1 + (i & 1)]
            if i == b - 1 and nxt >= 0:
                q = scratch[nxt, 0]
            else:
                _vnr_row(sigma, q2, dr_c, dt, i, vr, e, q, budget, acc)
            if i >= lo:
                qm = scratch[t, 0] if i == a else scratch[t, 1 + ((i - 1) & 1)]
                _vnr_face(sigma, inv_dr_f, dt, i, vr, qm, q)


def vnr_rows_scratch(nphi, chunks):
    """The scratch of :func:`apply_vnr_radial_rows` (and the Q row of
    :func:`gridisc.kernels.azimuthal.apply_vnr_azimuthal`): (chunks, 3, nphi)."""
    return huge_page_zeros((max(1, int(chunks)), 3, int(nphi)))
