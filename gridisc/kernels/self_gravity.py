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

from numba import prange

from . import jit, serial_and_parallel


def _fill_reduced_densities(sigma, w_r, w_phi, i0, buf_r, buf_phi):
    """Reduced densities into the (nr, nphi) data rows of the padded transforms.

    buf_r[k, j] = sigma[i0+k, j] w_r[k] and buf_phi[k, j] = sigma[i0+k, j] w_phi[k] for
    k < nr, with w_r[k] = (r_c[i0+k]/r0)^{1/2} and w_phi[k] = (r_c[i0+k]/r0)^{3/2}: S_r and
    S_phi. (The zero padding to 2 nr rows is implicit in the plan, gridisc.fft.PaddedRealFFT.)
    """
    nr = w_r.shape[0]
    nphi = sigma.shape[1]
    for k in prange(nr):
        a = w_r[k]
        b = w_phi[k]
        for j in range(nphi):
            s = sigma[i0 + k, j]
            buf_r[k, j] = s * a
            buf_phi[k, j] = s * b


fill_reduced_densities, fill_reduced_densities_parallel = \
    serial_and_parallel(_fill_reduced_densities)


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
    for k in range(u.shape[0]):
        uk = u[k]
        em = math.exp(-uk)
        sh = math.sinh(0.5 * uk)
        a = eps2 / em + (1.0 + lam2) * 4.0 * sh * sh + chi2
        c = -math.expm1(-uk)
        for j in range(phi.shape[0]):
            s2 = math.sin(0.5 * phi[j])
            d = a + 4.0 * s2 * s2
            q = 1.0 / math.sqrt(d)
            q3 = q * q * q
            kr[k, j] = (eps2 + c + em * 2.0 * s2 * s2) * q3
            kphi[k, j] = math.sin(phi[j]) * q3
            kpot[k, j] = q


def _faces_from_centres(buf_r, buf_phi, w_r, w_phi, r_c, r_f, i0, i1, gr, gphi):
    """Output normalisation and interpolation to the staggered faces.

    ``buf_r``, ``buf_phi``: the convolutions at the centres, rows k < nr. Centre values
    g_r,c[k, j] = buf_r[k, j] w_r[k], g_phi,c[k, j] = buf_phi[k, j] w_phi[k]
    (k = i - i0; w carries -G du dphi (r/r0)^{-1/2 or -3/2}; the 1/N of the inverse FFT is in
    the kernel transform). Radial faces i0 <= i <= i1, linear in r through cells a, a+1 with
    a = min(max(i-1, i0), i1-2) (interpolation inside, linear extrapolation at i0 and i1):

        gr[i, j] = g_a + (r_f[i] - r_c[a]) (g_{a+1} - g_a) / (r_c[a+1] - r_c[a])

    Azimuthal faces, active rows: gphi[i, j] = (g_phi,c[k, j-1] + g_phi,c[k, j]) / 2, periodic
    in j. Ghost rows of gr (i < i0, i > i1) and of gphi (i < i0, i >= i1) are set to 0.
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
            wa = w_r[ka]
            wb = w_r[ka + 1]
            for j in range(nphi):
                ga = buf_r[ka, j] * wa
                gb = buf_r[ka + 1, j] * wb
                gr[i, j] = ga + t * (gb - ga)
        if i < i0 or i >= i1:
            for j in range(nphi):
                gphi[i, j] = 0.0
        else:
            k = i - i0
            w = 0.5 * w_phi[k]
            gphi[i, 0] = w * (buf_phi[k, nphi - 1] + buf_phi[k, 0])
            for j in range(1, nphi):
                gphi[i, j] = w * (buf_phi[k, j - 1] + buf_phi[k, j])


faces_from_centres, faces_from_centres_parallel = serial_and_parallel(_faces_from_centres)


@jit
def radial_faces_from_centres_1d(buf, w_r, r_c, r_f, i0, i1, gr):
    """Axisymmetric mode: as :func:`faces_from_centres` for g_r, with the 1D centre values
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
