"""The STREAM triad, a[i] = b[i] + s c[i], over all threads: the memory-bandwidth yardstick
``bench`` reports each step against (24 bytes an element, STREAM's count)."""
from numba import njit, prange

from gridisc.kernels import _compile  # noqa: F401  (numba's cache directory, first)


@njit(cache=True, parallel=True)
def triad(a, b, c, s):
    """a[i] <- b[i] + s c[i] for every i (1D float64 arrays of one length)."""
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]
