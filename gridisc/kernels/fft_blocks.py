"""Column-block kernels of the blocked padded convolution (:class:`gridisc.fft.PaddedConvolution`).

Layout: ``head`` is (rows, m) complex, the r2c spectra along the last axis of the data rows
(m = ncols // 2 + 1 azimuthal wavenumbers); a block ``t`` is (B, 2 rows) complex, B
wavenumber columns laid out as contiguous rows of the zero-padded radial axis, so the radial
transforms of a block run on contiguous data that stays in cache. Kernel spectra ``kt`` are
stored transposed and on half the padded axis, (m_pad, rows + 1) with m_pad = B ceil(m / B)
(zero beyond m); the other half follows from the kernel table's parity in phi.
"""
from __future__ import annotations

from numba import njit

# nogil: the block loop runs on several Python threads (gridisc.fft.PaddedConvolution)
jit = njit(cache=True, error_model="numpy", nogil=True)


@jit
def gather_block(head, c0, t):
    """t[b, k] = head[k, c0 + b] for k < rows, and 0 for rows <= k < 2 rows (the padding) and
    for columns c0 + b >= m. Column by column (b outer): t is written contiguously, and the
    block's cache lines of ``head`` are reused from b to b + 1 (measured faster than k outer)."""
    rows, m = head.shape
    nb, length = t.shape
    for b in range(nb):
        c = c0 + b
        if c < m:
            for k in range(rows):
                t[b, k] = head[k, c]
        else:
            for k in range(rows):
                t[b, k] = 0.0
        for k in range(rows, length):
            t[b, k] = 0.0


@jit
def block_products(kt0, p0, kt1, p1, c0, ta, tb):
    """The two spectral products of one block: tb = ta K0, then ta = ta K1, with the kernels
    stored on half the padded axis: kt (m_pad, rows + 1) holds K(k, c) for k <= rows, and
    K(2 rows - k, c) = p conj(K(k, c)) (p = +1 for a kernel table even in phi, -1 odd)."""
    nb, length = ta.shape
    half = kt0.shape[1]
    for b in range(nb):
        c = c0 + b
        for k in range(half):
            x = ta[b, k]
            tb[b, k] = x * kt0[c, k]
            ta[b, k] = x * kt1[c, k]
        for k in range(half, length):
            x = ta[b, k]
            kk = length - k
            tb[b, k] = x * (p0 * kt0[c, kk].conjugate())
            ta[b, k] = x * (p1 * kt1[c, kk].conjugate())


@jit
def scatter_block(t, c0, head):
    """head[k, c0 + b] = t[b, k] for k < rows and c0 + b < m: only the data rows of the padded
    inverse are kept. Row-major over ``head`` (k outer): each k writes B contiguous values."""
    rows, m = head.shape
    nc = min(t.shape[0], m - c0)
    for k in range(rows):
        for b in range(nc):
            head[k, c0 + b] = t[b, k]
