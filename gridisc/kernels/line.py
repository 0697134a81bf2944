"""The 1D ZEUS step on contiguous radial vectors (a grid of one azimuthal cell).

The kernels of :mod:`gridisc.kernels.radial` are written for rows over phi; with nphi = 1 every
row has one cell, so their loops do not vectorise and every pass is a separate call. Here the
same formulas run on 1D arrays: ``sigma[i]``, ``e[i]`` (cells, centred at ``r_c[i]``), ``vr[i]``
(the inner face ``r_f[i]`` of cell i), ``vphi[i]`` (cells). Each kernel gives bit for bit the
numbers of its radial.py counterpart at nphi = 1: every expression keeps the operands and the
order of operations of the original (numba compiles without fast-math, so nothing is
reassociated or contracted into an FMA), and where a branch of the original would stop a loop
from vectorising, both sides are computed and one is selected (the same value; the discarded
side may be a NaN or an infinity, which is never used).

:func:`step_line` runs the whole ZEUS step of a 1D scene in one call (the boundaries, the
sources forces -> artificial_viscosity -> compression_work, the boundaries, transport_r, the
boundaries: the order of :mod:`gridisc.engine.slots`), so a step costs one numba call instead
of a dozen and the boundaries are no longer per-side Python calls. Which stages run is chosen
per call (the scene's operators, fixed at construction).

Index ranges are those of radial.py: active cells ``i0 <= i < i1``, active faces
``i0 <= i <= i1``; source kernels update the interior faces ``i0 < i < i1`` only.

Loops run over k = 0, 1, ... on views that start at the loop's first index (``x = a[lo - 1:]``
so that a[i - 1] = x[k] and a[i] = x[k + 1] for i = lo + k): with an index i of unknown sign,
numba adds a wrap-around test for negative indices to every access, and LLVM then keeps the
loop scalar (the slope loop: 1.3 against 0.22 ns a cell at nr = 10^4).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from gridisc.kernels._compile import jit

# small helpers are inlined by numba into their callers: a call between two compiled
# functions that LLVM does not inline costs about 50 ns here (the reference counts of its
# array arguments), which made a boundary pass of four fields 0.23 us instead of 0.01 when
# each field was such a call. The stages themselves are called (one call per stage and step;
# inlining them all into step_line made no measurable difference at nr = 100 and took its
# first compilation from 4 to 5.4 s)
inline = njit(cache=True, error_model="numpy", inline="always")

# boundary kinds, in the order of gridisc.mesh.boundaries.KINDS (a test checks it)
REFLECTING, OUTFLOW, OPEN, FIXED = 0, 1, 2, 3

# rows of the packed geometry ``geo`` of step_line (length n + 1 each; see
# gridisc.engine.line_step.line_geometry)
(G_R_C, G_R_F, G_DR_C, G_INV_DR_C, G_INV_DR_F, G_AREA_F, G_VOL_C, G_VOL_F, G_C_M, G_C_P,
 G_XL, G_XR, G_YL, G_YR, G_INV_VOL_C) = range(15)
GEOMETRY_ROWS = 15
# rows of the scratch ``work`` of step_line (length n + 1 each)
(W_SPEC, W_SLOPE_S, W_SLOPE_E, W_FM, W_FE, W_FL, W_G, W_MOM, W_JN, W_SLOPE_V, W_Q) = range(11)
WORK_ROWS = 11


@inline
def column(a):
    """The (n, 1) C-contiguous field ``a`` as a 1D contiguous view of its n values."""
    return a.reshape(a.shape[0])


@inline
def vanleer_select(dl, dr):
    """:func:`gridisc.kernels.radial.vanleer` without a branch: 2 dl dr / (dl + dr) if
    dl dr > 0, else 0 (the quotient is formed either way and then selected)."""
    p = dl * dr
    t = 2.0 * p / (dl + dr)
    return t if p > 0.0 else 0.0


# -- boundaries ------------------------------------------------------------------------------
@inline
def apply_boundaries_line(a, face, odd, inner, outer, ng, i0, i1, lo, hi):
    """The radial boundary conditions of :class:`gridisc.mesh.boundaries.RadialBoundaries` on
    one 1D field, inner side then outer side, with the same assignments: ``face`` (the field
    lives on the inner faces, like vr), ``odd`` (it changes sign under reflection), the kinds
    ``inner``, ``outer`` (REFLECTING, OUTFLOW, OPEN, FIXED), and for FIXED the held values
    ``lo`` (the first ng + face entries) and ``hi`` (the entries from i1 on).

    Cells: reflecting a[i0-1-k] = +-a[i0+k]; outflow and open a[:i0] = a[i0] (outer side
    mirrored). Faces: reflecting a[i0] = 0, a[i0-1-k] = -a[i0+1+k]; outflow a[i0] = a[i0+1],
    open a[i0] = min(a[i0+1], 0) (numpy's minimum: a NaN stays a NaN, and min(-0, 0) = +0),
    then a[:i0] = a[i0]; outer side mirrored with max.
    """
    n = a.shape[0]
    if inner == FIXED:
        for k in range(ng + (1 if face else 0)):
            a[k] = lo[k]
    elif face:
        if inner == REFLECTING:
            a[i0] = 0.0
            for k in range(ng):
                a[i0 - 1 - k] = -a[i0 + 1 + k]
        else:
            x = a[i0 + 1]
            if inner == OPEN:
                x = x if (x < 0.0 or x != x) else 0.0
            a[i0] = x
            for k in range(i0):
                a[k] = x
    else:
        if inner == REFLECTING:
            for k in range(ng):
                a[i0 - 1 - k] = -a[i0 + k] if odd else a[i0 + k]
        else:
            x = a[i0]
            for k in range(i0):
                a[k] = x
    if outer == FIXED:
        for k in range(n - i1):
            a[i1 + k] = hi[k]
    elif face:
        if outer == REFLECTING:
            a[i1] = 0.0
            for k in range(n - i1 - 1):
                a[i1 + 1 + k] = -a[i1 - 1 - k]
        else:
            x = a[i1 - 1]
            if outer == OPEN:
                x = x if (x > 0.0 or x != x) else 0.0
            a[i1] = x
            for k in range(i1 + 1, n):
                a[k] = x
    else:
        if outer == REFLECTING:
            for k in range(n - i1):
                a[i1 + k] = -a[i1 - 1 - k] if odd else a[i1 - 1 - k]
        else:
            x = a[i1 - 1]
            for k in range(i1, n):
                a[k] = x


@jit
def apply_boundaries_fields(sigma, e, vr, vphi, codes, held, ng, i0, i1):
    """:func:`apply_boundaries_line` on the first len(codes) of sigma, e, vr, vphi (3: no
    vphi): ``codes[k]`` = (face, odd, inner kind, outer kind) of field k in that order,
    ``held[k, 0]``/``held[k, 1]`` its FIXED values (lo, hi)."""
    for k in range(codes.shape[0]):
        a = sigma if k == 0 else (e if k == 1 else (vr if k == 2 else vphi))
        c = codes[k]
        apply_boundaries_line(a, c[0] != 0, c[1] != 0, c[2], c[3], ng, i0, i1, held[k, 0],
                              held[k, 1])


# -- sources ---------------------------------------------------------------------------------
@jit
def apply_forces_line(sigma, e, vphi, gr, r_c, c_m, c_p, inv_dr_f, gm1, omega, curvature,
                      gravity, dt, i0, i1, vr):
    """:func:`gridisc.kernels.radial.apply_forces_radial` at nphi = 1, on the interior faces
    i0 < i < i1:

        vr_i += dt [-(gamma-1)(e_i - e_i-1) / (dr_f,i Sigma_f) + c_m,i vm^2 + c_p,i vp^2 + g_i]

    Sigma_f = (Sigma_i-1 + Sigma_i)/2; vm, vp the inertial rotation velocities of the two
    cells (vphi averaged over the cell's two azimuthal faces, which at nphi = 1 are one value:
    (v + v)/2, kept for the bits), curvature only with ``curvature``, g = ``gr`` with
    ``gravity``.
    """
    lo = i0 + 1                 # face i = lo + k; cells i - 1, i at k, k + 1 of the views
    s, ee, w, rc = sigma[lo - 1:], e[lo - 1:], vphi[lo - 1:], r_c[lo - 1:]
    cm, cp, idf, g, v = c_m[lo:], c_p[lo:], inv_dr_f[lo:], gr[lo:], vr[lo:]
    for k in range(i1 - lo):
        sf = 0.5 * (s[k] + s[k + 1])
        a = -gm1 * (ee[k + 1] - ee[k]) * idf[k] / sf
        if curvature:
            vm = 0.5 * (w[k] + w[k]) + omega * rc[k]
            vp = 0.5 * (w[k + 1] + w[k + 1]) + omega * rc[k + 1]
            a += cm[k] * vm * vm + cp[k] * vp * vp
        if gravity:
            a += g[k]
        v[k] += dt * a


@jit
def apply_vnr_line(sigma, q2, dr_c, inv_dr_f, dt, i0, i1, vr, e, qv):
    """:func:`gridisc.kernels.radial.apply_vnr_radial` at nphi = 1 (no budget):

        dv_i = vr_i+1 - vr_i,  Q_i = q^2 Sigma_i dv_i^2 if dv_i < 0 else 0  (into ``qv``),
        e_i -= dt Q_i dv_i / dr_c,i (only where dv_i < 0),
        then vr_i -= dt (Q_i - Q_i-1) / (dr_f,i Sigma_f,i) on the interior faces.
    """
    s, v, ee, dr, q = sigma[i0:], vr[i0:], e[i0:], dr_c[i0:], qv[i0:]   # cell i = i0 + k
    for k in range(i1 - i0):
        dv = v[k + 1] - v[k]
        qq = q2 * s[k] * dv * dv
        old = ee[k]
        heated = old - dt * qq * dv / dr[k]
        comp = dv < 0.0
        q[k] = qq if comp else 0.0
        ee[k] = heated if comp else old
    idf, v1 = inv_dr_f[i0 + 1:], vr[i0 + 1:]            # face i = i0 + 1 + k
    for k in range(i1 - i0 - 1):
        sf = 0.5 * (s[k] + s[k + 1])
        v1[k] -= dt * (q[k + 1] - q[k]) * idf[k] / sf


@jit
def apply_compression_work_line(vr, area_f, vol_c, fac, i0, i1, e):
    """:func:`gridisc.kernels.radial.apply_compression_work_radial` at nphi = 1:
    f = fac (A_i+1 vr_i+1 - A_i vr_i) / V_i, e_i <- e_i (1 - f) / (1 + f),
    fac = dt (gamma-1) / 2."""
    vc, af, v, ee = vol_c[i0:], area_f[i0:], vr[i0:], e[i0:]        # cell i = i0 + k
    for k in range(i1 - i0):
        iv = 1.0 / vc[k]
        f = fac * ((af[k + 1] * v[k + 1] - af[k] * v[k]) * iv)
        ee[k] *= (1.0 - f) / (1.0 + f)


# -- transport -------------------------------------------------------------------------------
@inline
def _cell_slopes(a, inv_dr_f, lo, hi, out):
    """out[c] = van Leer slope of the cell field a at cell c (lo <= c < hi), from its two
    neighbours: vanleer((a_c - a_c-1)/dr_f,c, (a_c+1 - a_c)/dr_f,c+1)."""
    x, idf, o = a[lo - 1:], inv_dr_f[lo:], out[lo:]        # cell c = lo + k
    for k in range(hi - lo):
        o[k] = vanleer_select((x[k + 1] - x[k]) * idf[k], (x[k + 2] - x[k + 1]) * idf[k + 1])


@jit
def transport_line(r_c, r_f, inv_dr_c, inv_dr_f, area_f, vol_c, vol_f, xl, xr, yl, yr,
                   inv_vol_c, has_vphi, omega, dphi, dt, i0, i1, sigma, e, vphi, vr, work,
                   acc):
    """:func:`gridisc.kernels.radial.transport_radial` at nphi = 1, bit for bit, on 1D arrays.

    The upwind value at face i of a cell field a, a*_i = a_c + s_c (r_f,i - r_c,c - v dt/2)
    with c = i - 1 if v > 0 else i, uses the van Leer slope s_c of cell c, which depends on c
    only: the slopes are computed once per cell, both candidates formed and one selected
    (xl_i = r_f,i - r_c,i-1, xr_i = r_f,i - r_c,i: the same differences, precomputed). The
    same for the face field vr at centre c (yl_c = r_c,c - r_f,c, yr_c = r_c,c - r_f,c+1).
    Fluxes (times dt, per unit azimuth), updates and their order are those of
    ``_transport_radial``: F_m = Sigma* v A dt, F_e = F_m (e/Sigma)*, F_l = <F_m> (r vphi)*;
    G_c = <F_m>_c vr*_c; the new Sigma, e, vphi from the flux differences over V_c
    (1/V_c: ``inv_vol_c`` = 1.0 / vol_c, the same division), vr from the new momentum over
    the new face density. The averages over the two azimuthal neighbours (one cell here) are
    kept as (x + x)/2.

    ``work`` rows (:data:`W_SPEC` ...) are scratch. ``acc`` += the boundary fluxes of
    :class:`gridisc.physics.transport_r.TransportR`: acc[0] -= F_m(i0) dphi, acc[1] +=
    F_m(i1) dphi, and with vphi acc[2] -= F_l(i0) dphi, acc[3] += F_l(i1) dphi (each flux
    summed over the one azimuthal cell first, as np.sum does: 0 + F).
    """
    spec, ss, se = work[W_SPEC], work[W_SLOPE_S], work[W_SLOPE_E]
    fm, fe, fl, g = work[W_FM], work[W_FE], work[W_FL], work[W_G]
    mom, jn, sv = work[W_MOM], work[W_JN], work[W_SLOPE_V]
    nc, nf = i1 - i0, i1 - i0 + 1           # active cells, active faces
    # cells i0 - 2 ... i1 + 1: e / Sigma (cell i = i0 - 2 + k)
    e2, s2, p2 = e[i0 - 2:], sigma[i0 - 2:], spec[i0 - 2:]
    for k in range(nc + 4):
        p2[k] = e2[k] / s2[k]
    _cell_slopes(sigma, inv_dr_f, i0 - 1, i1 + 1, ss)
    _cell_slopes(spec, inv_dr_f, i0 - 1, i1 + 1, se)
    # faces i = i0 + k: the cells i - 1, i are k, k + 1 of the views from i0 - 1
    sg, ssg, sp, sep = sigma[i0 - 1:], ss[i0 - 1:], spec[i0 - 1:], se[i0 - 1:]
    v, xlf, xrf, af = vr[i0:], xl[i0:], xr[i0:], area_f[i0:]
    fmf, fef, flf = fm[i0:], fe[i0:], fl[i0:]
    for k in range(nf):
        vk = v[k]
        h = 0.5 * vk * dt
        up = vk > 0.0
        s_l = sg[k] + ssg[k] * (xlf[k] - h)
        s_r = sg[k + 1] + ssg[k + 1] * (xrf[k] - h)
        f = (s_l if up else s_r) * vk * af[k] * dt
        fmf[k] = f
        q_l = sp[k] + sep[k] * (xlf[k] - h)
        q_r = sp[k + 1] + sep[k + 1] * (xrf[k] - h)
        fef[k] = f * (q_l if up else q_r)
    if has_vphi:
        w2, rc2 = vphi[i0 - 2:], r_c[i0 - 2:]
        for k in range(nc + 4):
            p2[k] = rc2[k] * (w2[k] + omega * rc2[k])
        _cell_slopes(spec, inv_dr_f, i0 - 1, i1 + 1, se)
        for k in range(nf):
            vk = 0.5 * (v[k] + v[k])
            h = 0.5 * vk * dt
            q_l = sp[k] + sep[k] * (xlf[k] - h)
            q_r = sp[k + 1] + sep[k + 1] * (xrf[k] - h)
            flf[k] = 0.5 * (fmf[k] + fmf[k]) * (q_l if vk > 0.0 else q_r)
    # radial momentum fluxes at the cell centres, from the van Leer slopes of vr at the
    # faces i0 ... i1 (face i = i0 + k; its neighbours are k, k + 2 of the views from i0 - 1)
    vm1, idc, svf = vr[i0 - 1:], inv_dr_c[i0 - 1:], sv[i0:]
    for k in range(nf):
        svf[k] = vanleer_select((vm1[k + 1] - vm1[k]) * idc[k],
                                (vm1[k + 2] - vm1[k + 1]) * idc[k + 1])
    ylc, yrc, gc = yl[i0:], yr[i0:], g[i0:]            # centre c = i0 + k
    for k in range(nc):
        vb = 0.5 * (v[k] + v[k + 1])
        h = 0.5 * vb * dt
        v_l = v[k] + svf[k] * (ylc[k] - h)
        v_r = v[k + 1] + svf[k + 1] * (yrc[k] - h)
        gc[k] = 0.5 * (fmf[k] + fmf[k + 1]) * (v_l if vb > 0.0 else v_r)
    # interior faces i = i0 + 1 + k: cells (and centres) i - 1, i are k, k + 1 from i0
    s0, v1, vf1, mom1 = sigma[i0:], vr[i0 + 1:], vol_f[i0 + 1:], mom[i0 + 1:]
    for k in range(nc - 1):
        mom1[k] = 0.5 * (s0[k] + s0[k + 1]) * v1[k] * vf1[k] - (gc[k + 1] - gc[k])
    w0, rc0, vc0, jn0 = vphi[i0:], r_c[i0:], vol_c[i0:], jn[i0:]      # cell i = i0 + k
    if has_vphi:
        for k in range(nc):
            mphi = 0.5 * (s0[k] + s0[k]) * vc0[k]
            jn0[k] = mphi * rc0[k] * (w0[k] + omega * rc0[k]) - (flf[k + 1] - flf[k])
    e0, iv0 = e[i0:], inv_vol_c[i0:]
    for k in range(nc):
        iv = iv0[k]
        e0[k] = e0[k] - (fef[k + 1] - fef[k]) * iv
        s0[k] = s0[k] - (fmf[k + 1] - fmf[k]) * iv
    if has_vphi:
        for k in range(nc):
            w0[k] = jn0[k] / (0.5 * (s0[k] + s0[k]) * vc0[k] * rc0[k]) - omega * rc0[k]
    for k in range(nc - 1):
        v1[k] = mom1[k] / (0.5 * (s0[k] + s0[k + 1]) * vf1[k])
    acc[0] -= (0.0 + fm[i0]) * dphi
    acc[1] += (0.0 + fm[i1]) * dphi
    if has_vphi:
        acc[2] -= (0.0 + fl[i0]) * dphi
        acc[3] += (0.0 + fl[i1]) * dphi


# -- the time step ---------------------------------------------------------------------------
@inline
def max_bits(u):
    """max(0, max_j u[j]) for the int64 bit patterns u of a row of doubles: for positive
    doubles the order of the bits is the order of the values, and a negative double (or -0)
    has negative bits, so this is the bits of the largest positive value, or 0 when none is
    positive. A NaN would count as larger than inf: the caller has none. An integer maximum
    vectorises; numba's floating-point max does not, with or without ``fastmath``
    (145 -> 27 us for 512 rows of 512). Shared by the 1D and the 2D time step
    (:func:`gridisc.kernels.radial.ring_rate_2d`)."""
    m = np.int64(0)
    for j in range(u.shape[0]):
        m = max(m, u[j])
    return m


@inline
def first_bits(u, m):
    """The first j with u[j] == m (len(u) if there is none; the callers pass the maximum of
    :func:`max_bits`, which occurs): the least of j where u[j] == m, else len(u), over the
    whole row, an integer minimum of selected indices that vectorises. The scalar search from
    j = 0 stopped at the cell, but cost about nphi / 2 steps a ring when the largest rate sits
    anywhere along it, as on a noisy sheet (512 rings of 512, the maximum at random: the
    search 45 -> 9 us beside the maximum's 21 us; blocks of 32 passed over by one test each
    took 25 us). A row whose first element is the maximum, as on a smooth axisymmetric
    ring where every rate ties, returns at once (the search would cost it the 9 us)."""
    n = u.shape[0]
    if n > 0 and u[0] == m:
        return 0
    j = n
    for k in range(n):
        j = min(j, k if u[k] == m else n)
    return j


@jit
def compute_rate_line(sigma2, e2, vr2, inv_dr_c, gamma, q2, use_adv, use_av, i0, i1, tot):
    """:func:`gridisc.kernels.radial.compute_rate_radial` at nphi = 1, with the same
    (rate, limiter, bad), on the (n, 1) fields: 1/dt^2 of each cell (the formula of
    :func:`gridisc.kernels.radial.cell_rate`, ir = ``inv_dr_c`` = 1.0 / dr_c) into ``tot`` in
    a loop without branches, a count of the unphysical cells (sigma <= 0, e < 0, a NaN face
    velocity) beside it, then the largest term (an integer maximum of the rates' bits, which
    vectorises, unless a rate is NaN) and the first cell that has it (the cell whose
    dominant term the original reports). A bad cell returns (-1, 0, its index).
    """
    sigma, e, vr = column(sigma2)[i0:], column(e2)[i0:], column(vr2)[i0:]
    inv_dr, t_ = inv_dr_c[i0:], tot[i0:]        # cell i = i0 + k, its faces k, k + 1
    gg = gamma * (gamma - 1.0)
    nc = i1 - i0
    nbad = 0
    nnan = 0
    for k in range(nc):
        s = sigma[k]
        ee = e[k]
        v0 = vr[k]
        v1 = vr[k + 1]
        inv = inv_dr[k]
        t = gg * ee / s * inv * inv
        if use_adv:
            va = max(abs(v0), abs(v1)) * inv
            t += va * va
        if use_av:
            dv = v1 - v0
            a = 4.0 * q2 * (-dv) * inv
            t2 = t + a * a
            t = t2 if dv < 0.0 else t
        good = (s > 0.0) and (ee >= 0.0) and v0 == v0 and v1 == v1
        nbad += 0 if good else 1
        nnan += 0 if t == t else 1
        t_[k] = t
    if nbad > 0:
        for k in range(nc):
            s, ee, v0, v1 = sigma[k], e[k], vr[k], vr[k + 1]
            if not (s > 0.0) or not (ee >= 0.0) or v0 != v0 or v1 != v1:
                return -1.0, 0, i0 + k
    best = 0.0
    first = -1
    if nnan == 0:
        # the largest positive rate as the integer maximum of the bits (for positive doubles
        # the order of the bits is the order of the values; a negative one, or -0, has
        # negative bits): a reduction that vectorises, as numba's float max does not
        tb = t_[:nc].view(np.int64)     # the active cells' rates, cell k = i0 + k
        mb = max_bits(tb)
        if mb > 0:
            first = first_bits(tb, mb)
            best = t_[first]
    else:       # a NaN rate (an infinite state): skipped, as the float max skips it
        for k in range(nc):
            best = t_[k] if t_[k] > best else best
        if best > 0.0:
            first = 0
            while t_[first] != best:
                first += 1
    which = 0
    if first >= 0:
        k = first
        which = _dominant(sigma[k], e[k], vr[k], vr[k + 1], inv_dr[k], gg, q2, use_adv, use_av)
    return math.sqrt(best), which, -1


@inline
def _dominant(s, ee, v0, v1, inv, gg, q2, use_adv, use_av):
    """The dominant term (0 sound, 1 advection, 2 artificial viscosity) of one cell, as
    :func:`gridisc.kernels.radial.dominant_term` picks it from ``cell_rate``'s terms."""
    r_cs = gg * ee / s * inv * inv
    r_adv = 0.0
    r_av = 0.0
    if use_adv:
        va = max(abs(v0), abs(v1)) * inv
        r_adv = va * va
    if use_av:
        dv = v1 - v0
        if dv < 0.0:
            a = 4.0 * q2 * (-dv) * inv
            r_av = a * a
    if r_av > r_cs and r_av > r_adv:
        return 2
    if r_adv > r_cs:
        return 1
    return 0


# -- the whole step --------------------------------------------------------------------------
# the scalars of step_line: the float parameters ``par`` and the integers ``opt`` (switches
# and index bounds), packed so that a step is one call with few arguments
P_GM1, P_OMEGA, P_Q2, P_DPHI = range(4)
PAR_SIZE = 4
(O_NG, O_I0, O_I1, O_HAS_VPHI, O_CURVATURE, O_GRAVITY, O_BC0, O_FORCES, O_AV, O_CW, O_BC1,
 O_TRANSPORT, O_BC2) = range(13)
OPT_SIZE = 13


@jit
def step_line(geo, codes, held, par, opt, dt, gr2, sigma2, e2, vr2, vphi2, work, acc):
    """One ZEUS step of a 1D scene, in the order of the generic integrator: boundaries
    (``opt[O_BC0]``), forces, artificial_viscosity, compression_work (each only if its switch
    is set), boundaries (``O_BC1``), transport_r, boundaries (``O_BC2``).

    Inputs: ``geo`` the packed geometry (rows G_*), ``codes``/``held`` the boundary codes
    (:func:`apply_boundaries_fields`), ``par`` (P_*: gamma - 1, the frame's Omega, q^2, dphi),
    ``opt`` (O_*: ng, i0, i1, then 0/1 switches), the time step ``dt`` and the face gravity
    ``gr2``. Updated in place: the state's (n, 1) fields (vphi2 and gr2 (1, 1) dummies when
    unused), the scratch ``work`` (rows W_*) and ``acc``, transport_r's boundary-flux
    accumulators. The compression work's fac = dt (gamma-1)/2 is formed as the operator
    forms it.
    """
    sigma, e, vr = column(sigma2), column(e2), column(vr2)
    vphi = column(vphi2)
    gr = column(gr2)
    gm1, omega, q2, dphi = par[P_GM1], par[P_OMEGA], par[P_Q2], par[P_DPHI]
    ng, i0, i1 = opt[O_NG], opt[O_I0], opt[O_I1]
    has_vphi, curvature, gravity = opt[O_HAS_VPHI] != 0, opt[O_CURVATURE] != 0, \
        opt[O_GRAVITY] != 0
    r_c, r_f = geo[G_R_C], geo[G_R_F]
    inv_dr_f, area_f, vol_c = geo[G_INV_DR_F], geo[G_AREA_F], geo[G_VOL_C]
    if opt[O_BC0]:
        apply_boundaries_fields(sigma, e, vr, vphi, codes, held, ng, i0, i1)
    if opt[O_FORCES]:
        apply_forces_line(sigma, e, vphi, gr, r_c, geo[G_C_M], geo[G_C_P], inv_dr_f, gm1,
                          omega, curvature, gravity, dt, i0, i1, vr)
    if opt[O_AV]:
        apply_vnr_line(sigma, q2, geo[G_DR_C], inv_dr_f, dt, i0, i1, vr, e, work[W_Q])
    if opt[O_CW]:
        apply_compression_work_line(vr, area_f, vol_c, 0.5 * dt * gm1, i0, i1, e)
    if opt[O_BC1]:
        apply_boundaries_fields(sigma, e, vr, vphi, codes, held, ng, i0, i1)
    if opt[O_TRANSPORT]:
        transport_line(r_c, r_f, geo[G_INV_DR_C], inv_dr_f, area_f, vol_c, geo[G_VOL_F],
                       geo[G_XL], geo[G_XR], geo[G_YL], geo[G_YR], geo[G_INV_VOL_C],
                       has_vphi, omega, dphi, dt, i0, i1, sigma, e, vphi, vr, work, acc)
    if opt[O_BC2]:
        apply_boundaries_fields(sigma, e, vr, vphi, codes, held, ng, i0, i1)
