"""Column-block kernels of the blocked padded convolution (:class:`gridisc.gravity.convolution.PaddedConvolution`).

Layout: ``head`` is (rows, m) complex, the r2c spectra along the last axis of the data rows
(m = ncols // 2 + 1 azimuthal wavenumbers); a block ``t`` is (B, 2 rows) complex, B
wavenumber columns laid out as contiguous rows of the zero-padded radial axis, so the radial
transforms of a block run on contiguous data that stays in cache. Kernel spectra ``kt`` are
stored transposed and on half the padded axis, (m, rows + 1); the other half follows from the
kernel table's parity in phi. The last block is narrower when B does not divide m.
"""
from __future__ import annotations

from numba import njit, prange

from gridisc.kernels import _compile  # noqa: F401  (numba's cache directory, first)

# nogil: the block loop runs on several Python threads (gridisc.gravity.convolution.PaddedConvolution)
jit = njit(cache=True, error_model="numpy", nogil=True)
jitp = njit(cache=True, error_model="numpy", nogil=True, parallel=True)


@jit
def gather_block(head, c0, t):
    """t[b, k] = head[k, c0 + b] for k < rows, and 0 for rows <= k < 2 rows (the padding);
    the block's width is t's (at most m - c0). Column by column (b outer): t is written
    contiguously, and the block's cache lines of ``head`` are reused from b to b + 1
    (measured faster than k outer)."""
    rows = head.shape[0]
    nb, length = t.shape
    for b in range(nb):
        c = c0 + b
        for k in range(rows):
            t[b, k] = head[k, c]
        for k in range(rows, length):
            t[b, k] = 0.0


@jit
def gather_table_block(z_lo, z_hi, c0, t):
    """t[b, k] = z_lo[k, c0 + b] for k < rows and z_hi[k - rows, c0 + b] for rows <= k < 2
    rows: one block of the columns of a whole (unpadded) table's row spectra, held as its two
    halves of rows (each (rows, m)), laid out as gather_block lays out a padded one."""
    rows = z_lo.shape[0]
    nb = t.shape[0]
    for b in range(nb):
        c = c0 + b
        for k in range(rows):
            t[b, k] = z_lo[k, c]
        for k in range(rows):
            t[b, rows + k] = z_hi[k, c]


@jit
def split_table_block(t, c0, h, kt0, kt1):
    """split_sum_spectrum of one block's column spectra t (B, 2 rows) (t[b] the padded-axis
    transform of wavenumber c0 + b): for 0 <= k <= rows, with -k modulo 2 rows,

        kt0[c0 + b, k] = h (t[b, k] + conj t[b, -k]),   kt1[c0 + b, k] = h (t[b, k] - conj t[b, -k]),

    h = scale / 2, the operations of split_sum_spectrum in its order (the same bits)."""
    nb, length = t.shape
    half = kt0.shape[1]
    for b in range(nb):
        c = c0 + b
        for k in range(half):
            kk = length - k if k > 0 else 0
            a = t[b, k]
            bb = t[b, kk].conjugate()
            kt0[c, k] = h * (a + bb)
            kt1[c, k] = h * (a - bb)


@jit
def block_products(kt0, p0, kt1, p1, c0, ta, tb):
    """The two spectral products of one block: tb = ta K0, then ta = ta K1, with the kernels
    stored on half the padded axis: kt (m, rows + 1) holds K(k, c) for k <= rows, and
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
def scatter_map(t, c0, src, wa, wb, col, out):
    """out[f, c0 + b] = (wa[f] t[b, src[f]] + wb[f] t[b, src[f] + 1]) col[c0 + b] for every
    output row f and the block's columns b < len(t) (at most m - c0): the data rows of the padded inverse, mapped row by row by a
    two-tap combination (a weight, an interpolation between two rows) and column by column
    by a factor (a filter along the periodic axis, applied in its spectrum). The identity map
    (src[f] = f, wa = 1, wb = 0, col = 1) keeps the data rows as they are. Row-major over
    ``out`` (f outer): each f writes B contiguous values (measured faster than tiles of 8
    rows, or a transposing tile buffer). A map with wb = 0 everywhere skips the second tap
    (skipping col = 1 as well measured no faster: the loop is bound by its writes)."""
    nc = t.shape[0]
    two = False
    for f in range(src.shape[0]):
        if wb[f] != 0.0:
            two = True
    for f in range(src.shape[0]):
        k = src[f]
        a = wa[f]
        if two:
            bb = wb[f]
            for b in range(nc):
                out[f, c0 + b] = (a * t[b, k] + bb * t[b, k + 1]) * col[c0 + b]
        else:
            for b in range(nc):
                out[f, c0 + b] = (a * t[b, k]) * col[c0 + b]


@jitp
def split_sum_spectrum(z, scale, kt0, kt1, c0, c1):
    """The half-axis kernel spectra of two tables from the padded spectrum z (2 rows, m) of
    their sum, table 0 even and table 1 odd in the periodic axis (see
    :meth:`gridisc.gravity.convolution.PaddedConvolution.set_kernels_from_sum`), at the
    wavenumbers c0 <= c < c1 (all of them: 0, m; an MPI rank: those of its column blocks):
    for 0 <= k <= rows,

        kt0[c, k] = scale (z[k, c] + conj z[-k, c]) / 2,
        kt1[c, k] = scale (z[k, c] - conj z[-k, c]) / 2,     -k modulo 2 rows.

    In tiles of 8 k (rows of z in parallel), so the transposed writes are 128 bytes long."""
    length = z.shape[0]
    half = kt0.shape[1]
    h = 0.5 * scale
    for t in prange((half + 7) // 8):
        k0 = 8 * t
        k1 = min(k0 + 8, half)
        for c in range(c0, c1):
            for k in range(k0, k1):
                kk = length - k if k > 0 else 0
                a = z[k, c]
                b = z[kk, c].conjugate()
                kt0[c, k] = h * (a + b)
                kt1[c, k] = h * (a - b)
