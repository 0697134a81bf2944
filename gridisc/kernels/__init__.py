"""numba kernels: plain functions over arrays and scalars (no gridisc imports).

Conventions: ``@njit(cache=True, error_model='numpy')``; arguments are inputs, then scalars,
then index bounds, then outputs and scratch; kernels mutate in place and return nothing
(reductions return scalars). Arrays are ``[i_r, j_phi]``.
"""
import types

import numpy as np
from numba import njit

jit = njit(cache=True, error_model="numpy")
jitp = njit(cache=True, error_model="numpy", parallel=True)


def serial_and_parallel(fn):
    """(serial, parallel) compilations of one kernel written with ``prange``.

    numba's on-disk cache is keyed by the function's qualified name and line, not by the
    compile options, so two dispatchers of the *same* function would overwrite each other's
    cache entries (and a later process could load the serial code for the parallel
    dispatcher). The parallel one is therefore compiled from a renamed copy of the function.
    """
    clone = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__ + "_parallel",
                               fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__ + "_parallel"
    clone.__doc__ = fn.__doc__
    return jit(fn), jitp(clone)


@jit
def chunk(t, nch, lo, hi):
    """Rows [a, b) of chunk t when [lo, hi) is split into nch contiguous chunks (one per
    thread; sizes differ by at most one, and a chunk may be empty when nch > hi - lo)."""
    n = hi - lo
    return lo + (t * n) // nch, lo + ((t + 1) * n) // nch


_HUGE_PAGE = 2 << 20        # x86-64
_MADVISE_MIN = 4 << 20      # numpy asks for transparent huge pages from this size on


def huge_page_zeros(shape, dtype=np.float64) -> np.ndarray:
    """A zeroed C-contiguous array that starts on a 2 MB boundary inside an allocation of at
    least 4 MB: numpy asks Linux for transparent huge pages on allocations that large
    (madvise), so a kernel's scratch rows sit in one or two TLB entries instead of one per
    4 kB page. For the per-thread scratch of the streamed kernels, whose rows (8 kB at
    nphi = 1024) each fell on pages of their own: the radial transport 6.2 -> 5.7 ms, the
    azimuthal 6.4 -> 6.0 ms at 512 x 1024 (medians of 36, alternating). Elsewhere, or without
    huge pages, it is a plain zeroed array."""
    dtype = np.dtype(dtype)
    n = int(np.prod(shape)) * dtype.itemsize
    raw = np.zeros(max(n, _MADVISE_MIN) + _HUGE_PAGE, np.uint8)
    off = (-raw.ctypes.data) % _HUGE_PAGE
    return raw[off:off + n].view(dtype).reshape(shape)
