"""Self-gravity kernels for the FFT convolution on a logarithmic polar grid.

Notation: u = ln(r / r0) with r0 = r_c[i0] (the innermost active centre), du = ln(rmax/rmin)/nr,
dphi = 2 pi / nphi. Cell k = i - i0 (0 <= k < nr) has its centre at u_k = k du. The convolution
is zero-padded to 2 nr rows (implicitly: the full mode's kernels fill and read row blocks of
the data rows, gridisc.gravity.convolution.PaddedConvolution); the 1D buffer of the axisymmetric mode holds
all 2 nr. ``sigma`` is at the cell centres
(r_c, phi_c); ``gr`` at the inner radial faces (r_f[i], phi_c[j]); ``gphi`` at
(r_c[i], phi_f[j]), the inner azimuthal face. See ``docs/self_gravity.md`` for the derivation.
"""
from __future__ import annotations

import math

import numpy as np

from numba import njit, prange

from gridisc.kernels._compile import jit, jitp

# nogil: the row blocks run on the FFT's worker threads (gridisc.gravity.convolution.PaddedConvolution)
nogil = njit(cache=True, error_model="numpy", nogil=True)


@nogil
def fill_rows(sigma, w, i0, r0, buf):
    """Rows r0 ... r0 + len(buf) - 1 of a reduced density, into a row block of the padded
    convolution (gridisc.gravity.convolution.PaddedConvolution.forward; the zero padding is implicit):

        buf[f, j] = sigma[i0 + r0 + f, j] w[r0 + f]

    S_r with w[k] = (r_c[i0+k]/r0)^{1/2}, S_phi with w[k] = (r_c[i0+k]/r0)^{3/2}.
    """
    nphi = sigma.shape[1]
    for f in range(buf.shape[0]):
        a = w[r0 + f]
        for j in range(nphi):
            buf[f, j] = sigma[i0 + r0 + f, j] * a


@jit
def fill_reduced_density_mean(sigma, w_r, i0, buf):
    """Axisymmetric mode, 1D buffer of 2 nr: buf[k] = w_r[k] (1/nphi) sum_j sigma[i0+k, j]
    for k < nr, and 0 in the padding nr <= k < 2 nr."""
    nr = w_r.shape[0]
    nphi = sigma.shape[1]
    for k in range(nr):
        s = 0.0
        for j in range(nphi):
            s += sigma[i0 + k, j]
        buf[k] = w_r[k] * (s / nphi)
    for k in range(nr, 2 * nr):
        buf[k] = 0.0


@jit
def fill_kernel_tables(u, phi, eps2, lam2, chi2, kr, kphi, kpot):
    """Kernel tables K(u[k], phi[j]) for the field-minus-source offsets (u, phi).

    With d(u, phi) = eps2 e^u + (1 + lam2) 4 sinh^2(u/2) + 4 sin^2(phi/2) + chi2
    (= [r^2 + r'^2 - 2 r r' cos(phi) + eps^2] / (r r') for r/r' = e^u):

        kr[k, j]   = (eps2 + 1 - e^{-u} cos phi) d^{-3/2}
        kphi[k, j] = sin(phi) d^{-3/2}
        kpot[k, j] = d^{-1/2}

    Plummer softening eps = eps_hat r (field point): eps2 = eps_hat^2, lam2 = chi2 = 0; the
    eps2 in kr is the d(eps^2)/dr part of -dPot/dr. Symmetric (Moldenhauer) softening
    eps^2 = lam^2 (r - r')^2 + chi^2 r r': eps2 = 0, lam2 = lam^2, chi2 = chi^2 (a force law,
    not a gradient). The forms 4 sinh^2, 4 sin^2 and 1 - e^{-u} cos phi =
    -expm1(-u) + e^{-u} 2 sin^2(phi/2) avoid cancellation near (0, 0).
    """
    sin_half, sin_full = _sines(phi)
    for k in range(u.shape[0]):
        em, a, c = _row_terms(u[k], eps2, lam2, chi2)
        for j in range(phi.shape[0]):
            kr[k, j], kphi[k, j], kpot[k, j] = _kernels(em, a, c, eps2, sin_half[j],
                                                        sin_full[j])


@jit
def _sines(phi):
    """sin(phi/2) and sin(phi) of the columns (once per column, not once per table entry)."""
    n = phi.shape[0]
    sin_half = np.empty(n)
    sin_full = np.empty(n)
    for j in range(n):
        sin_half[j] = math.sin(0.5 * phi[j])
        sin_full[j] = math.sin(phi[j])
    return sin_half, sin_full


@jit
def _row_terms(uk, eps2, lam2, chi2):
    """(e^{-u}, the u part of d, -expm1(-u)) of a table row (:func:`fill_kernel_tables`)."""
    em = math.exp(-uk)
    sh = math.sinh(0.5 * uk)
    return em, eps2 / em + (1.0 + lam2) * 4.0 * sh * sh + chi2, -math.expm1(-uk)


@jit
def _kernels(em, a, c, eps2, s2, sf):
    """(K_r, K_phi, K_pot) of one table entry, from its row's terms and its column's sines."""
    d = a + 4.0 * s2 * s2
    q = 1.0 / math.sqrt(d)
    q3 = q * q * q
    return (eps2 + c + em * 2.0 * s2 * s2) * q3, sf * q3, q


@jitp
def fill_kernel_sum(u, phi, eps2, lam2, chi2, emu, z, kpot):
    """The tables of :func:`fill_kernel_tables` as full 2D self-gravity uses them, in one
    pass (rows in parallel): z[k, j] = kr[k, j] + kphi[k, j] emu[k], with emu = e^{-u} (so
    the second term is K'_phi, the kernel that gives g_phi from S_r), and kpot[k, j].
    K_r is even in phi and K'_phi odd, so one transform of their sum gives both spectra
    (:meth:`gridisc.gravity.convolution.PaddedConvolution.set_kernels_from_sum`)."""
    sin_half, sin_full = _sines(phi)
    for k in prange(u.shape[0]):
        em, a, c = _row_terms(u[k], eps2, lam2, chi2)
        f = emu[k]
        for j in range(phi.shape[0]):
            kr, kphi, kpot[k, j] = _kernels(em, a, c, eps2, sin_half[j], sin_full[j])
            z[k, j] = kr + kphi * f


# what the face kernels do with the accumulator ``acc``: nothing, acc += g, acc = base + g
# with a 2D base, or acc = base[i] + g with a base constant along each ring (1D, length n)
STORE, ADD, ASSIGN, ASSIGN_RING = 0, 1, 2, 3


@jit
def _accumulate_row(v, f, i, mode, base, base_ring, acc):
    """Row i of the summed-gravity accumulator from the face values v[f] (a row still in
    cache): STORE nothing, ADD acc += v, ASSIGN acc = base + v, ASSIGN_RING
    acc = base_ring[i] + v."""
    nphi = v.shape[1]
    if mode == ADD:
        for j in range(nphi):
            acc[i, j] += v[f, j]
    elif mode == ASSIGN:
        for j in range(nphi):
            acc[i, j] = base[i, j] + v[f, j]
    elif mode == ASSIGN_RING:
        b0 = base_ring[i]
        for j in range(nphi):
            acc[i, j] = b0 + v[f, j]


@nogil
def store_rows(buf, i_first, keep, mode, base, base_ring, g, acc):
    """Face rows i_first ... i_first + len(buf) - 1 from a block of the convolution's output
    (already face values, gridisc.gravity.convolution.PaddedConvolution.inverse_rows): g[i] = buf[i - i_first]
    if ``keep``, and the summed-gravity accumulator row by row in the same pass
    (:func:`_accumulate_row`): ``mode`` STORE leaves it alone (pass any arrays), ADD does
    acc += g, ASSIGN writes acc = base + g, which replaces a reset of acc to ``base``
    followed by ADD, bit for bit; ASSIGN_RING the same with base[i, j] = base_ring[i] (a
    static part constant along rings, as the point mass's: 4 MB less to read)."""
    nphi = g.shape[1]
    for f in range(buf.shape[0]):
        i = i_first + f
        if keep:
            for j in range(nphi):
                g[i, j] = buf[f, j]
        _accumulate_row(buf, f, i, mode, base, base_ring, acc)


# reassociation lets LLVM vectorise the one reduction below (its sum order is then the
# vector's, fixed for a build: runs stay reproducible, and the torque feeds no dynamics)
_reduce = njit(cache=True, error_model="numpy", nogil=True, fastmath={"reassoc", "nsz"})


@_reduce
def ring_torques(buf, i_first, sigma, w, out):
    """The self-gravity torque on the rings i_first ... i_first + len(buf) - 1 from a block of
    g_phi face rows (the convolution's output 1, as :func:`store_rows` gets it):

        out[i] = w[i] sum_j (sigma[i, j-1] + sigma[i, j]) / 2 buf[i - i_first, j],
        w[i] = r_c[i] vol_c[i] dphi,   j - 1 periodic,

    the mass on the vphi face j times r times g_phi: the torque the step that uses this field
    applies to vphi. With ``sigma`` the density the field was computed from (the state
    before the step), so field and mass belong together. Vectorised (fastmath reassociation):
    0.23 ms at 512 x 1024 with the rows in cache, against 0.44 ms for four interleaved
    partial sums and more for one running sum, a chain of dependent adds."""
    nphi = buf.shape[1]
    for f in range(buf.shape[0]):
        i = i_first + f
        row = sigma[i]
        b = buf[f]
        t = (row[nphi - 1] + row[0]) * b[0]
        for j in range(1, nphi):
            t += (row[j - 1] + row[j]) * b[j]
        out[i] = 0.5 * w[i] * t


@nogil
def ghost_rows(lo, hi, zero, keep, mode, base, base_ring, g, acc):
    """Rows lo <= i < hi hold no face of the field: :func:`store_rows` of ``zero`` (a (1, nphi)
    row of zeros, owned by the caller) into each, so g[i] = 0 (if ``keep``) and the
    accumulator as for a zero field (ASSIGN gives acc = base)."""
    for i in range(lo, hi):
        store_rows(zero, i, keep, mode, base, base_ring, g, acc)


@jit
def radial_faces_from_centres_1d(buf, w_r, r_c, r_f, i0, i1, gr):
    """Axisymmetric mode: the radial faces of gridisc.physics.self_gravity.face_maps, in real
    space, with the 1D centre values
    g_c[k] = buf[k] w_r[k] copied to every column j; ghost faces 0."""
    n = gr.shape[0]
    nphi = gr.shape[1]
    for i in range(n):
        v = 0.0
        if i0 <= i <= i1:
            a = min(max(i - 1, i0), i1 - 2)
            ka = a - i0
            t = (r_f[i] - r_c[a]) / (r_c[a + 1] - r_c[a])
            ga = buf[ka] * w_r[ka]
            gb = buf[ka + 1] * w_r[ka + 1]
            v = ga + t * (gb - ga)
        for j in range(nphi):
            gr[i, j] = v


@jit
def weighted_power(spec, w):
    """sum_k w_k |spec_k|^2 over a 2D spectrum, row by row (the Parseval sum of
    :meth:`gridisc.gravity.field.SelfGravityField.energy`)."""
    total = 0.0
    for k in range(spec.shape[0]):
        row = 0.0
        for m in range(spec.shape[1]):
            z = spec[k, m]
            row += w[k, m] * (z.real * z.real + z.imag * z.imag)
        total += row
    return total


@jit
def disc_h_rings(sigma, e, i0, area, vk, c, out):
    """Per active ring i of [i0, i0 + nr) (nr = out.shape[0]), the two sums of the disc's
    mass-weighted aspect ratio over its cells, in azimuthal order:

        out[i, 0] = sum_j m_ij sqrt(c e_ij / sigma_ij) / v_K,i,   out[i, 1] = sum_j m_ij,

    m_ij = sigma_ij area_i, c = gamma (gamma - 1) (``SelfGravity.disc_h``: the rings' partials
    are summed in ring order, the same on any number of ranks). One pass, no temporaries."""
    nr = out.shape[0]
    nphi = sigma.shape[1]
    for i in range(nr):
        a, v = area[i], vk[i]
        sw = 0.0
        sm = 0.0
        for j in range(nphi):
            s = sigma[i0 + i, j]
            m = s * a
            sw += m * math.sqrt(c * e[i0 + i, j] / s) / v
            sm += m
        out[i, 0] = sw
        out[i, 1] = sm
