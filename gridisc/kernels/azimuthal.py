"""Azimuthal (phi) ZEUS kernels and the 2D time step, on a periodic azimuth.

Centring as in :mod:`gridisc.kernels.radial`: ``vphi[i, j]`` sits on the inner azimuthal face
``phi_f[j]`` of cell (i, j), at radius ``r_c[i]``; ``vr[i, j]`` on the inner radial face at the
azimuthal centre. Index ``j - 1`` of ``j = 0`` is ``nphi - 1`` (periodic). Distances along a
ring are ``r dphi`` (the metric factor ``Grid.h_c`` is passed as ``r_c``: the radius, or 1 on
the shearing sheet, where phi is y in length units); the transport kernels work in Courant
numbers ``nu = w dt / (r dphi)``.
Rows (rings) are independent, so the loops over i are ``prange`` loops: the threaded result is
the serial result bit for bit.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from gridisc.kernels._compile import chunk, huge_page_zeros, jit, jitp
from gridisc.kernels.radial import ring_rate_2d
from gridisc.kernels.radial import vanleer as _vl


RATE_CHUNKS = 32     # chunks of compute_rate_2d's rings, each with its scratch row


@jitp
def compute_rate_2d(sigma, e, vr, vphi, vbar, dr_c, r_c, dphi, gamma, q2, use_adv, use_av,
                    i0, i1, rate_row, which_row, bad_row):
    """Largest inverse time step over the active cells, per ring, and the physical check.

    Per cell, 1/dt^2 = c_s^2 (1/dr^2 + 1/(r dphi)^2)
                     + (max(|vr_i|,|vr_i+1|)/dr)^2 + (max(|w_j|,|w_j+1|)/(r dphi))^2
                     + (4 q^2 |dvr|/dr)^2 + (4 q^2 |dvphi|/(r dphi))^2
    with w = vphi - vbar_i the velocity relative to the ring's shift velocity (0 without
    orbital advection) and the viscous terms only where the cell compresses. Writes, per ring,
    ``rate_row`` (sqrt of the maximum), ``which_row`` (0 sound, 1 advection, 2 artificial
    viscosity, for the dominant term in that ring's limiting cell) and ``bad_row`` (first j with
    sigma <= 0, e < 0 or NaN, else -1): :func:`gridisc.kernels.radial.ring_rate_2d` over each
    ring (the numbers of :func:`gridisc.kernels.radial.ring_rate`, vectorised), with the cell
    rate of :func:`gridisc.kernels.radial.cell_rate_2d`. The rings are split into
    :data:`RATE_CHUNKS` contiguous chunks, shared out among the threads, each with a scratch
    row (numba hoists its allocation out of the loop: one per thread; every ring writes the
    whole row before it reads it); rings are independent, so any number of threads gives the
    same rows.
    """
    nch = max(1, min(RATE_CHUNKS, i1 - i0))
    for c in prange(nch):
        a, b = chunk(c, nch, i0, i1)
        t = np.empty(sigma.shape[1])        # the chunk's scratch row
        for i in range(a, b):
            tot, wh, bad = ring_rate_2d(sigma, e, vr, vphi, vbar[i], i, 1.0 / dr_c[i],
                                        1.0 / (r_c[i] * dphi), gamma, q2, use_adv, use_av, t)
            rate_row[i] = math.sqrt(tot)
            which_row[i] = wh
            bad_row[i] = bad


@jitp
def apply_forces_azimuthal(sigma, e, gphi, r_c, dphi, gm1, gravity, dt, i0, i1, vphi):
    """Azimuthal source step on every face of the active rings:

        vphi_ij += dt [ -(P_ij - P_ij-1) / (Sigma_f r_c dphi) + gphi_ij ],
    Sigma_f = (Sigma_ij-1 + Sigma_ij) / 2, P = (gamma - 1) e.
    """
    nphi = sigma.shape[1]
    for i in prange(i0, i1):
        f = gm1 / (r_c[i] * dphi)
        for j in range(nphi):
            jm = j - 1 if j > 0 else nphi - 1
            a = -f * (e[i, j] - e[i, jm]) / (0.5 * (sigma[i, jm] + sigma[i, j]))
            if gravity:
                a += gphi[i, j]
            vphi[i, j] += dt * a


@jit
def _vnr_cell(q2, dt, ip, sg, dw, j, i, ei, qv, budget, acc):
    """Cell j of ring i in :func:`_vnr_ring`'s first loop (dw = vphi_j+1 - vphi_j)."""
    q = q2 * sg * dw * dw
    q = q if dw < 0.0 else 0.0
    qv[j] = q
    old = ei[j]
    ei[j] = old - dt * q * dw * ip
    if budget:
        acc[i, j] += ei[j] - old


@jit
def _vnr_ring(sigma, q2, r_c, dphi, dt, i, vphi, e, qv, budget, acc):
    """Ring i of :func:`apply_vnr_azimuthal`, with Q in the row qv. Without a branch, as
    :func:`gridisc.kernels.radial._vnr_row`: Q formed in every cell and selected, every cell
    heated by dt Q dw ip (+-0 where Q = 0: the same bits as the branch, with the same
    -0 and NaN/inf caveats; the branch was mispredicted on a noisy ring: 295 -> 214 us for
    512 rings of 512 with the budget), the periodic seam's cell apart so that the loop
    vectorises."""
    nphi = sigma.shape[1]
    ip = 1.0 / (r_c[i] * dphi)
    sg, vp, ei = sigma[i], vphi[i], e[i]
    for j in range(nphi - 1):
        _vnr_cell(q2, dt, ip, sg[j], vp[j + 1] - vp[j], j, i, ei, qv, budget, acc)
    _vnr_cell(q2, dt, ip, sg[nphi - 1], vp[0] - vp[nphi - 1], nphi - 1, i, ei, qv, budget, acc)
    for j in range(nphi):
        jm = j - 1 if j > 0 else nphi - 1
        vp[j] -= dt * (qv[j] - qv[jm]) * ip / (0.5 * (sg[jm] + sg[j]))


@jitp
def apply_vnr_azimuthal(sigma, q2, r_c, dphi, dt, i0, i1, vphi, e, scratch, budget, acc):
    """Von Neumann-Richtmyer viscous pressure along phi, per cell:

        dw_ij = vphi_ij+1 - vphi_ij;  Q_ij = q^2 Sigma_ij dw^2 if dw < 0 else 0
        e_ij -= dt Q_ij dw_ij / (r_c dphi)
        vphi_ij -= dt (Q_ij - Q_ij-1) / (Sigma_f r_c dphi)     (Sigma_f as in the forces).
    With ``budget``: acc += e_new - e_old in the same pass (else acc is not touched).
    Rings are independent: contiguous chunks of rings, one per thread, each with its Q row in
    ``scratch[t, 0]`` ((chunks, rows, nphi), :func:`gridisc.kernels.radial.vnr_rows_scratch`).
    """
    nch = scratch.shape[0]
    for t in prange(nch):
        a, b = chunk(t, nch, i0, i1)
        for i in range(a, b):
            _vnr_ring(sigma, q2, r_c, dphi, dt, i, vphi, e, scratch[t, 0], budget, acc)


@jitp
def apply_compression_work_2d(vr, vphi, area_f, vol_c, r_c, dphi, fac, i0, i1, e, budget, acc):
    """Implicit P dV work with the full divergence

        div = (A_i+1 vr_i+1 - A_i vr_i) / V_i + (vphi_j+1 - vphi_j) / (r_c dphi),
        e <- e (1 - fac div) / (1 + fac div),  fac = dt (gamma - 1) / 2.
    With ``budget``: acc += e_new - e_old in the same pass (else acc is not touched).
    """
    nphi = e.shape[1]
    for i in prange(i0, i1):
        iv = 1.0 / vol_c[i]
        ip = 1.0 / (r_c[i] * dphi)
        for j in range(nphi):
            jp = j + 1 if j + 1 < nphi else 0
            div = (area_f[i + 1] * vr[i + 1, j] - area_f[i] * vr[i, j]) * iv + \
                (vphi[i, jp] - vphi[i, j]) * ip
            f = fac * div
            old = e[i, j]
            e[i, j] = old * ((1.0 - f) / (1.0 + f))
            if budget:
                acc[i, j] += e[i, j] - old


@jit
def _ring_slopes(a, out):
    """out[c] = van Leer slope of the periodic row a at every cell c, from a[c] - a[c-1] and
    a[c+1] - a[c]. The interior loop has no index wrap, so it vectorises and the limiter's
    sign test becomes a select: in a noisy disc the branch mispredicted about half the
    time."""
    nphi = a.shape[0]
    if nphi < 2:
        out[0] = 0.0
        return
    out[0] = _vl(a[0] - a[nphi - 1], a[1] - a[0])
    for c in range(1, nphi - 1):
        out[c] = _vl(a[c] - a[c - 1], a[c + 1] - a[c])
    out[nphi - 1] = _vl(a[nphi - 1] - a[nphi - 2], a[0] - a[nphi - 1])


@jit
def _ring_fluxes(rho, q, nu, fm, fe, s_rho, s_q):
    """Along one ring (or vr row; all arguments are rows of nphi values), at every phi face j
    with Courant number nu_j: the van Leer upwind values rho* and q* (index units:
    a* = a_c + s_c (+-1/2 - nu/2), c = j-1 if nu > 0 else j, periodic), the density flux
    fm = rho* nu and the carried flux fe = fm q*. ``s_rho``, ``s_q``: scratch rows for the
    slopes (:func:`_ring_slopes`). Both upwind candidates are formed and one is selected, so
    the face loop does not branch on the sign of nu; the selected value is the same
    expression, bit for bit, as a branch would give."""
    nphi = rho.shape[0]
    _ring_slopes(rho, s_rho)
    _ring_slopes(q, s_q)
    _face_flux(rho, q, nu, fm, fe, s_rho, s_q, 0, nphi - 1)
    for j in range(1, nphi):        # no index wrap: vectorises
        _face_flux(rho, q, nu, fm, fe, s_rho, s_q, j, j - 1)


@jit
def _face_flux(rho, q, nu, fm, fe, s_rho, s_q, j, cl):
    """Face j of :func:`_ring_fluxes`, cl = its left cell (j - 1, periodic)."""
    v = nu[j]
    xl = 0.5 - 0.5 * v
    xr = -0.5 - 0.5 * v
    rl = rho[cl] + s_rho[cl] * xl
    rr = rho[j] + s_rho[j] * xr
    ql = q[cl] + s_q[cl] * xl
    qr = q[j] + s_q[j] * xr
    up = v > 0.0
    r = rl if up else rr
    qs = ql if up else qr
    fm[j] = r * v
    fe[j] = r * v * qs


SCRATCH_ROWS = 6      # rows of nphi values that one chunk of transport_azimuthal works in


def azimuthal_scratch(nphi, chunks):
    """The scratch of :func:`transport_azimuthal`: (chunks, SCRATCH_ROWS, nphi) float64, one
    set of rows per chunk of rings (``chunks`` = the thread count: each thread works on its
    own rows, 48 kB at nphi = 1024, which stay in L1/L2)."""
    return huge_page_zeros((max(1, int(chunks)), SCRATCH_ROWS, int(nphi)))


@jit
def _store_shifted(src, k, dst):
    """dst[(j + k) mod nphi] = src[j] (rows), as two plain copies between views,
    dst[k:] = src[:nphi - k] and dst[:k] = src[nphi - k:]: with the offset inside the
    index (dst[j + k]) numba cannot tell that the index is never negative, checks it every
    element, and the loop does not vectorise (190 against 64 us for 512 rows of 512)."""
    nphi = src.shape[0]
    k = k % nphi
    a, b = dst[k:], src[:nphi - k]
    for j in range(nphi - k):
        a[j] = b[j]
    c, d = dst[:k], src[nphi - k:]
    for j in range(k):
        c[j] = d[j]


@jit
def _vr_new(spec, vri, fm, fe, sn, j, jp):
    rn = spec[j] - (fm[jp] - fm[j])
    sn[j] = (spec[j] * vri[j] - (fe[jp] - fe[j])) / rn


@jit
def _vr_row(s_v, o_v, n_v, i, sigma, vr, vphi, w):
    """vr row i (the radial face between rings i-1 and i), in the rows w of one chunk: see
    :func:`transport_azimuthal`. The loops that reach across the periodic seam do its one
    wrapped index apart, so that they vectorise (the same expressions)."""
    nphi = sigma.shape[1]
    nu, fm, fe, sn, g, spec = w[0], w[1], w[2], w[3], w[4], w[5]
    sa, sb, va, vb, vri = sigma[i - 1], sigma[i], vphi[i - 1], vphi[i], vr[i]
    for j in range(nphi):
        nu[j] = s_v[i] * 0.5 * (va[j] + vb[j]) + o_v[i]
        spec[j] = 0.5 * (sa[j] + sb[j])
    _ring_fluxes(spec, vri, nu, fm, fe, sn, g)     # sn, g: free rows here
    for j in range(nphi - 1):
        _vr_new(spec, vri, fm, fe, sn, j, j + 1)
    _vr_new(spec, vri, fm, fe, sn, nphi - 1, 0)
    _store_shifted(sn, n_v[i], vri)


@jit
def _centre_flux(vp, nu, fm, sn, g, c, cp):
    """G at centre c (between faces c and cp = c + 1, periodic): vphi* upwinded from face c
    (nb > 0) or cp, with the vphi slopes in sn."""
    nb = 0.5 * (nu[c] + nu[cp])
    vl_ = vp[c] + sn[c] * (0.5 - 0.5 * nb)
    vr_ = vp[cp] + sn[cp] * (-0.5 - 0.5 * nb)
    vs = vl_ if nb > 0.0 else vr_
    g[c] = 0.5 * (fm[c] + fm[cp]) * vs


@jit
def _cell_new(sig, ei, fm, fe, sn, spec, j, jp):
    sn[j] = sig[j] - (fm[jp] - fm[j])
    spec[j] = ei[j] - (fe[jp] - fe[j])       # the new e


@jit
def _vphi_new(sig, vp, g, sn, nu, j, jm):
    mom = 0.5 * (sig[jm] + sig[j]) * vp[j] - (g[j] - g[jm])
    nu[j] = mom / (0.5 * (sn[jm] + sn[j]))    # the new vphi


@jit
def _cell_ring(s_c, o_c, n_c, i, sigma, e, vphi, w):
    """Cell ring i, in the rows w of one chunk: see :func:`transport_azimuthal` (the seam's
    wrapped index apart, as in :func:`_vr_row`)."""
    nphi = sigma.shape[1]
    nu, fm, fe, sn, g, spec = w[0], w[1], w[2], w[3], w[4], w[5]
    sig, ei, vp = sigma[i], e[i], vphi[i]
    for j in range(nphi):
        nu[j] = s_c[i] * vp[j] + o_c[i]
        spec[j] = ei[j] / sig[j]
    _ring_fluxes(sig, spec, nu, fm, fe, sn, g)  # sn, g: free rows here
    # angular momentum flux at the cell centres c (between faces c and c+1), vphi*
    # upwinded from face c (nb > 0) or c+1; sn holds the vphi slopes until sn is written
    _ring_slopes(vp, sn)
    for c in range(nphi - 1):
        _centre_flux(vp, nu, fm, sn, g, c, c + 1)
    _centre_flux(vp, nu, fm, sn, g, nphi - 1, 0)
    for j in range(nphi - 1):
        _cell_new(sig, ei, fm, fe, sn, spec, j, j + 1)
    _cell_new(sig, ei, fm, fe, sn, spec, nphi - 1, 0)
    _vphi_new(sig, vp, g, sn, nu, 0, nphi - 1)
    for j in range(1, nphi):
        _vphi_new(sig, vp, g, sn, nu, j, j - 1)
    k = n_c[i]
    _store_shifted(sn, k, sig)
    _store_shifted(spec, k, ei)
    _store_shifted(nu, k, vp)


@jitp
def transport_azimuthal(s_c, o_c, s_v, o_v, n_c, n_v, i0, i1, sigma, e, vr, vphi, scratch,
                        f0=None):
    """Consistent second-order van Leer transport along phi (periodic), ring by ring.

    Courant numbers on the phi faces: for the cell rings ``nu_ij = s_c[i] vphi_ij + o_c[i]``;
    for the vr rows (radial faces, between rings i-1 and i)
    ``nu_v = s_v[i] (vphi_i-1,j + vphi_ij)/2 + o_v[i]``. With s = dt/(r dphi) and o = 0 this
    is plain transport; orbital advection passes o = -(integer shift of the ring) so that only
    the residual plus the fractional part of the shift is transported here (on the sheet,
    o = s vy0 - N: the background shear flow vy0 is added to the stored deviation vphi).

    Upwind face values (index units): a*_j = a_c + s_c (+-1/2 - nu/2), c = j-1 if nu > 0
    (sign +) else j (sign -), s_c the van Leer slope. Fluxes per unit ring "volume":
    F = Sigma* nu, F_e = F (e/Sigma)*; Sigma -= dF, e -= dF_e. vphi is angular momentum on the
    face-centred control volume: G_c = (F_c + F_c+1)/2 vphi*_c upwinded by (nu_c + nu_c+1)/2,
    (Sigma_f vphi) -= dG, vphi = . / Sigma_f(new). vr rows carry their own density
    rho_v = (Sigma_i-1 + Sigma_i)/2, moved by F_v = rho_v* nu_v, with momentum flux F_v vr*;
    vr = (rho_v vr - d(F_v vr*)) / (rho_v - dF_v). The vr rows are done first, from the old
    Sigma and vphi; then the rings. The vr rows are those of the evolved radial faces,
    f0 <= i < i1 (f0 None: i0 + 1, the interior faces; the sheet passes i0, whose row reads
    the ghost ring i0 - 1 of Sigma and vphi).

    Each new row is stored cyclically shifted by ``n_c[i]`` cells (rings) or ``n_v[i]`` (vr
    rows), new[j + n] = updated[j]: orbital advection's integer shift, done while the row is in
    cache (zeros for plain transport).

    ``scratch`` (:func:`azimuthal_scratch`): the rows are split into len(scratch) contiguous
    chunks, one per thread, and each chunk works in its own six scratch rows, which stay in
    cache; only the state is read and written in memory (whole-grid scratch arrays were
    written back to memory row after row). Rows are independent, so the result does not
    depend on the chunks, bit for bit.
    """
    nch = scratch.shape[0]
    lo = i0 + 1 if f0 is None else f0
    # vr rows (the evolved radial faces)
    for t in prange(nch):
        a, b = chunk(t, nch, lo, i1)
        w = scratch[t]
        for i in range(a, b):
            _vr_row(s_v, o_v, n_v, i, sigma, vr, vphi, w)
    # cell rings
    for t in prange(nch):
        a, b = chunk(t, nch, i0, i1)
        w = scratch[t]
        for i in range(a, b):
            _cell_ring(s_c, o_c, n_c, i, sigma, e, vphi, w)


@njit(cache=True, error_model="numpy", inline="always")
def _abs_max_bits(row):
    """The bits of max_j |row[j]| as an int64, by an integer maximum of the bit patterns with
    the sign cleared (for non-negative doubles the order of the bits is the order of the
    values; a NaN's bits exceed those of inf, so any NaN gives a NaN): a reduction that
    vectorises, where the floating-point max of a chain does not."""
    u = row.view(np.int64)
    m = np.int64(0)
    for j in range(u.shape[0]):
        m = max(m, u[j] & np.int64(0x7FFFFFFFFFFFFFFF))
    return m


@njit(cache=True, error_model="numpy", inline="always")
def bits_value(b):
    """The double whose IEEE-754 bits are the int64 b >= 0 (a non-negative double, inf or a
    NaN), by exact arithmetic: the mantissa as an integer (< 2^53, exact as a double) times a
    power of two (``ldexp``, exact for a normal or a subnormal result). No array view of the
    bits is needed: numba's alias analysis does not know that a view aliases its base."""
    e = b >> 52
    f = b & np.int64(0xFFFFFFFFFFFFF)
    if e == 2047:
        return math.inf if f == 0 else math.nan
    if e == 0:
        return math.ldexp(float(f), -1074)
    return math.ldexp(float(f | np.int64(0x10000000000000)), int(e) - 1075)


@jitp
def ring_means(v, i0, i1, out):
    """Per-ring mean of v, summed exactly in fixed point so that it does not depend on the
    order of the cells (a ring rotated by k cells has bit-for-bit the same mean).

    Each value is rounded to a multiple of 2^-b, with b chosen per ring from max |v| so that
    the int64 sum cannot overflow; the mean is accurate to ~1e-16 of max |v| (for max |v|
    below about 1e-290, where 2^b overflows, the mean comes out 0: off by less than 1e-290,
    as before 2026-12-24). max |v| comes
    from :func:`_abs_max_bits` and :func:`bits_value` (310 -> about 90 us at 512 x 1024 on
    one thread, the same means bit for bit). A ring with a NaN or an infinite value has a NaN
    mean (before 2026-12-24 the float max skipped a NaN and gave an arbitrary number, and an
    infinity gave an arbitrary one too), which the time step refuses as an unphysical state.
    """
    nphi = v.shape[1]
    for i in prange(i0, i1):
        m = bits_value(_abs_max_bits(v[i]))
        if m == 0.0 or not (m < math.inf):
            out[i] = 0.0 if m == 0.0 else math.nan
            continue
        b = 61 - int(math.ceil(math.log2(m * nphi)))
        scale = 2.0 ** b
        acc = 0
        for j in range(nphi):
            acc += int(math.floor(v[i, j] * scale + 0.5))
        out[i] = acc / scale / nphi


@jit
def integer_shifts(vbar, s_c, s_v, i0, i1, n_c, o_c, n_v, o_v, f0=None):
    """Orbital-advection shifts: for each ring, N = floor(vbar s_c + 1/2) cells
    (s = dt / (r dphi)); for each vr row between rings i-1 and i (faces f0 <= i < i1, f0 None:
    i0 + 1) the same with (vbar_i-1 + vbar_i)/2 and s_v. The transport offsets are o = -N."""
    for i in range(i0, i1):
        k = int(math.floor(vbar[i] * s_c[i] + 0.5))
        n_c[i] = k
        o_c[i] = -k
    lo = i0 + 1 if f0 is None else f0
    for i in range(lo, i1):
        k = int(math.floor(0.5 * (vbar[i - 1] + vbar[i]) * s_v[i] + 0.5))
        n_v[i] = k
        o_v[i] = -k


@jit
def integer_shifts_sheared(vbar, vy0_c, vy0_f, s_c, s_v, i0, i1, f0, n_c, o_c, n_v, o_v):
    """Orbital-advection shifts on the shearing sheet, where ``vphi`` stores the deviation
    vy' from the background flow vy0 = -S x and the shift follows the total velocity:

        ring i (cells):  N = floor((vbar_i + vy0_c,i) s_c,i + 1/2),  o_c = s_c,i vy0_c,i - N
        vr row i (face): N = floor(((vbar_i-1 + vbar_i)/2 + vy0_f,i) s_v,i + 1/2),
                         o_v = s_v,i vy0_f,i - N                      (f0 <= i < i1)

    (s = dt/dy, vbar the ring means of vy'). With these offsets the Courant number of
    :func:`transport_azimuthal` is nu = s (vy' + vy0) - N = (vy' + vy0 - N dy/dt) dt/dy, the
    total velocity less the shift. The vr rows transport with (vy'_i-1 + vy'_i)/2, the face
    average of the two rings, and add the background at the face itself, vy0_f = -S x_f
    (on the uniform sheet grid the mean of the two rings' vy0_c to round-off). ``vbar`` is
    read on the rings f0 - 1 ... i1 - 1."""
    for i in range(i0, i1):
        k = int(math.floor((vbar[i] + vy0_c[i]) * s_c[i] + 0.5))
        n_c[i] = k
        o_c[i] = s_c[i] * vy0_c[i] - k
    for i in range(f0, i1):
        k = int(math.floor((0.5 * (vbar[i - 1] + vbar[i]) + vy0_f[i]) * s_v[i] + 0.5))
        n_v[i] = k
        o_v[i] = s_v[i] * vy0_f[i] - k


@jitp
def indirect_sums(sigma, wx, wy, i0, i1, out_x, out_y):
    """Per-row sums of Sigma w over the active rings, for the star's acceleration by the disc
    (the rows are then added in a fixed order, so the total does not depend on the threads)."""
    nphi = sigma.shape[1]
    for i in prange(i0, i1):
        ax = 0.0
        ay = 0.0
        for j in range(nphi):
            ax += sigma[i, j] * wx[i - i0, j]
            ay += sigma[i, j] * wy[i - i0, j]
        out_x[i] = ax
        out_y[i] = ay
