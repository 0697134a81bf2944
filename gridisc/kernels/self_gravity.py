"""Self-gravity kernels for the FFT convolution on a logarithmic polar grid.

Notation: u = ln(r / r0) with r0 = r_c[i0] (the innermost active centre), du = ln(rmax/rmin)/nr,
dphi = 2 pi / nphi. Cell k = i - i0 (0 <= k < nr) has its centre at u_k = k du. The convolution
is zero-padded to 2 nr rows; the buffers here hold the nr data rows (k < nr) only, except the
1D buffer of the axisymmetric mode, which holds all 2 nr. ``sigma`` is at the cell centres
(r_c, phi_c); ``gr`` at the inner radial faces (r_f[i], phi_c[j]); ``gphi`` at
(r_c[i], phi_f[j]), the inner azimuthal face. See ``docs/self_gravity.md`` for the derivation.
"""
from __future__ import annotations

import math

import numpy as np

from numba import prange

from . import jit, serial_and_parallel


def _fill_reduced_density(sigma, w, i0, buf):
    """A reduced density into the (nr, nphi) data rows of the padded transform.

    buf[k, j] = sigma[i0+k, j] w[k] for k < nr: S_r with w[k] = (r_c[i0+k]/r0)^{1/2}, S_phi
    with w[k] = (r_c[i0+k]/r0)^{3/2}. (The zero padding to 2 nr rows is implicit in the plan,
    gridisc.fft.PaddedRealFFT.)
    """
    nr = w.shape[0]
    nphi = sigma.shape[1]
    for k in prange(nr):
        a = w[k]
        for j in range(nphi):
            buf[k, j] = sigma[i0 + k, j] * a


fill_reduced_density, fill_reduced_density_parallel = serial_and_parallel(_fill_reduced_density)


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
    n = phi.shape[0]
    sin_half = np.empty(n)          # the sines once per column, not once per table entry
    sin_full = np.empty(n)
    for j in range(n):
        sin_half[j] = math.sin(0.5 * phi[j])
        sin_full[j] = math.sin(phi[j])
    for k in range(u.shape[0]):
        uk = u[k]
        em = math.exp(-uk)
        sh = math.sinh(0.5 * uk)
        a = eps2 / em + (1.0 + lam2) * 4.0 * sh * sh + chi2
        c = -math.expm1(-uk)
        for j in range(n):
            s2 = sin_half[j]
            d = a + 4.0 * s2 * s2
            q = 1.0 / math.sqrt(d)
            q3 = q * q * q
            kr[k, j] = (eps2 + c + em * 2.0 * s2 * s2) * q3
            kphi[k, j] = sin_full[j] * q3
            kpot[k, j] = q


# what the face kernels do with the accumulator ``acc``: nothing, acc += g, acc = base + g
# with a 2D base, or acc = base[i] + g with a base constant along each ring (1D, length n)
STORE, ADD, ASSIGN, ASSIGN_RING = 0, 1, 2, 3


@jit
def _accumulate_row(g, i, mode, base, base_ring, acc):
    """Row i of the summed-gravity accumulator from the row of face values just written into
    ``g`` (still in cache): STORE nothing, ADD acc += g, ASSIGN acc = base + g, ASSIGN_RING
    acc = base_ring[i] + g. Ghost rows hold g = 0, so ASSIGN gives acc = base there."""
    nphi = g.shape[1]
    if mode == ADD:
        for j in range(nphi):
            acc[i, j] += g[i, j]
    elif mode == ASSIGN:
        for j in range(nphi):
            acc[i, j] = base[i, j] + g[i, j]
    elif mode == ASSIGN_RING:
        b0 = base_ring[i]
        for j in range(nphi):
            acc[i, j] = b0 + g[i, j]


def _radial_faces(buf, w, r_c, r_f, i0, i1, mode, base, base_ring, gr, acc):
    """Output normalisation and interpolation of g_r to the radial (vr) faces.

    ``buf``: the convolution at the centres, rows k = i - i0 < nr; centre values
    g_c[k, j] = buf[k, j] w[k] (w carries -G du dphi (r/r0)^{-1/2}; the 1/N of the inverse FFT
    is in the kernel transform). Faces i0 <= i <= i1, linear in r through cells a, a+1 with
    a = min(max(i-1, i0), i1-2) (interpolation inside, linear extrapolation at i0 and i1):

        gr[i, j] = g_a + (r_f[i] - r_c[a]) (g_{a+1} - g_a) / (r_c[a+1] - r_c[a])

    Ghost faces (i < i0, i > i1) are set to 0. The summed-gravity accumulator ``acc``, row by
    row in the same pass (:func:`_accumulate_row`): ``mode`` STORE leaves it alone (pass any
    arrays), ADD does acc += gr, ASSIGN writes acc = base + gr on every face (ghosts: acc =
    base), which replaces a reset of acc to ``base`` followed by ADD, bit for bit;
    ASSIGN_RING the same with base[i, j] = base_ring[i] (a static part constant along rings,
    as the point mass's: 4 MB less to read).
    """
    n = gr.shape[0]
    nphi = gr.shape[1]
    for i in prange(n):
        if i < i0 or i > i1:
            for j in range(nphi):
                gr[i, j] = 0.0
        else:
            a = min(max(i - 1, i0), i1 - 2)
            ka = a - i0
            t = (r_f[i] - r_c[a]) / (r_c[a + 1] - r_c[a])
            wa = w[ka]
            wb = w[ka + 1]
            for j in range(nphi):
                ga = buf[ka, j] * wa
                gb = buf[ka + 1, j] * wb
                gr[i, j] = ga + t * (gb - ga)
        _accumulate_row(gr, i, mode, base, base_ring, acc)


radial_faces, radial_faces_parallel = serial_and_parallel(_radial_faces)


def _azimuthal_faces(buf, w, i0, i1, mode, base, base_ring, gphi, acc):
    """Output normalisation and the mean of two cells at the azimuthal (vphi) faces.

    Centre values g_c[k, j] = buf[k, j] w[k] (w carries the output weight of the g_phi
    convolution); active rows gphi[i, j] = (g_c[k, j-1] + g_c[k, j]) / 2 with k = i - i0,
    periodic in j; ghost rows (i < i0, i >= i1) are set to 0. ``mode``, ``base``, ``acc``
    as in :func:`_radial_faces`.
    """
    n = gphi.shape[0]
    nphi = gphi.shape[1]
    for i in prange(n):
        if i < i0 or i >= i1:
            for j in range(nphi):
                gphi[i, j] = 0.0
        else:
            k = i - i0
            h = 0.5 * w[k]
            gphi[i, 0] = h * (buf[k, nphi - 1] + buf[k, 0])
            for j in range(1, nphi):
                gphi[i, j] = h * (buf[k, j - 1] + buf[k, j])
        _accumulate_row(gphi, i, mode, base, base_ring, acc)


azimuthal_faces, azimuthal_faces_parallel = serial_and_parallel(_azimuthal_faces)


@jit
def radial_faces_from_centres_1d(buf, w_r, r_c, r_f, i0, i1, gr):
    """Axisymmetric mode: as :func:`radial_faces`, with the 1D centre values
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
