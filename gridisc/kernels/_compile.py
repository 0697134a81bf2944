"""The numba compilation settings of every kernel, and helpers the kernels share.

:data:`jit` is ``@njit(cache=True, error_model='numpy')`` (PERFORMANCE.md: the numpy error
model is the largest single win), :data:`jitp` the same with ``parallel=True``. Imported by
the kernel modules only, so that numba loads when a run needs a kernel (``gridisc.kernels``
itself imports nothing heavy; its names are loaded from here on first use).

**Where numba caches the compiled kernels.** numba keys a cached function by its own source
file only: a kernel that calls (or inlines) a jitted helper from another file keeps the
helper's old code after the helper's file changes (an edit, or a ``git pull`` into an editable
install), with no warning. So the cache goes to a directory named by a hash of the sources
of every gridisc module that holds numba code (:func:`kernel_source_stamp`):
``<base>/gridisc-<stamp>``, ``<base>`` being ``NUMBA_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/gridisc/numba`` (``~/.cache/gridisc/numba``). Any change to those sources
gives a new directory, so every kernel is compiled afresh once; the four most recently used
directories are kept, older ones removed. If the base cannot be written, numba's default
(``__pycache__`` beside the sources, with the hazard above) is left in place. Every module
that compiles with ``cache=True`` imports this one before its first kernel.
"""
import hashlib
import os
import shutil
import types
from pathlib import Path

import numpy as np
from numba import config as _numba_config
from numba import njit

KEEP_CACHES = 4         # stamped cache directories kept in the base


def kernel_source_stamp(root: str | os.PathLike | None = None) -> str:
    """A hash (16 hex digits) of the path and text of every ``.py`` file under ``root`` (the
    gridisc package by default) whose text mentions ``jit`` or ``numba``: the files whose
    code numba compiles into the kernels (about 6 ms for gridisc)."""
    root = Path(root) if root is not None else Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for p in sorted(root.rglob("*.py")):
        b = p.read_bytes()
        if b"jit" in b or b"numba" in b:
            h.update(p.relative_to(root).as_posix().encode())
            h.update(b"\0")
            h.update(b)
            h.update(b"\0")
    return h.hexdigest()[:16]


def stamped_cache_dir(base: str | os.PathLike | None = None, stamp: str | None = None,
                      keep: int = KEEP_CACHES) -> str | None:
    """Create (or touch) ``<base>/gridisc-<stamp>`` and return it, after removing the base's
    other ``gridisc-*`` directories beyond the ``keep`` most recently used; None if the base
    cannot be written. ``base`` None: ``NUMBA_CACHE_DIR``, else the user cache directory."""
    if base is None:
        base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
            os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
            "gridisc", "numba")
    stamp = stamp or kernel_source_stamp()
    path = Path(base) / f"gridisc-{stamp}"
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)                      # most recently used
        probe = path / f".probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return None
    try:
        others = sorted((d for d in Path(base).glob("gridisc-*") if d.is_dir() and d != path),
                        key=lambda d: d.stat().st_mtime, reverse=True)
    except OSError:
        others = []
    for d in others[max(0, keep - 1):]:
        shutil.rmtree(d, ignore_errors=True)
    return str(path)


_CACHE_DIR = stamped_cache_dir()
if _CACHE_DIR is not None:
    _numba_config.CACHE_DIR = _CACHE_DIR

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
