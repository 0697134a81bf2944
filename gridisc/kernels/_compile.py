"""The numba compilation settings of every kernel, and helpers the kernels share.

:data:`jit` is ``@njit(cache=True, error_model='numpy')`` (PERFORMANCE.md: the numpy error
model is the largest single win), :data:`jitp` the same with ``parallel=True``. Imported by
the kernel modules only, so that numba loads when a run needs a kernel (``gridisc.kernels``
itself imports nothing heavy; its names are loaded from here on first use).

**Where numba caches the compiled kernels.** numba keys a cached function by its own source
file only: a kernel that calls (or inlines) a jitted helper from another file keeps the
helper's old code after the helper's file changes (an edit, or a ``git pull`` into an editable
install), with no warning. So the cache goes to a directory named by a hash of the sources
of every gridisc module that imports numba (:func:`kernel_source_stamp`):
``<base>/gridisc-<stamp>``, ``<base>`` being ``NUMBA_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/gridisc/numba`` (``~/.cache/gridisc/numba``). Any change to those sources
gives a new directory, so every kernel is compiled afresh once; the four most recently used
directories are kept, older ones removed. The directory is also put in ``NUMBA_CACHE_DIR``
(numba re-reads its settings from the environment, and child processes inherit it). If
the base cannot be written, numba's default (``__pycache__`` beside the sources, with the
hazard above) is left in place. Every module that compiles with ``cache=True`` imports this
one before its first kernel. Inside that directory a kernel's cache is named by its file's
place in the package, not by its absolute path (:class:`_PackageCacheLocator`, with numba >=
0.68), so a fresh clone of the same sources loads the kernels compiled from another copy.
"""
import gc
import hashlib
import os
import re
import shutil
import tempfile
import types
from pathlib import Path

import numpy as np
from numba import config as _numba_config
from numba import njit
from numba.core import caching as _caching

KEEP_CACHES = 4         # stamped cache directories kept in the base
_STAMPED = re.compile(r"gridisc-[0-9a-f]{16}")      # the names of ours, and only ours
# a file whose code numba may compile into a kernel imports numba or this module
_USES_NUMBA = re.compile(rb"^\s*(from numba\b|import numba\b|from gridisc\.kernels(\._compile)? "
                         rb"import .*\b_compile\b|from gridisc\.kernels\._compile import)",
                         re.MULTILINE)


def kernel_source_stamp(root: str | os.PathLike | None = None) -> str:
    """A hash (16 hex digits) of the path and text of every ``.py`` file under ``root`` (the
    gridisc package by default) that imports numba or this module on a line of its own: the
    files whose code numba compiles into the kernels (a mention in a docstring does not
    count). A few ms; the garbage collector is paused meanwhile (a full pass over numba's
    objects cost more than the hashing)."""
    root = os.fspath(root) if root is not None else str(Path(__file__).resolve().parents[1])
    h = hashlib.sha256()
    paused = gc.isenabled()
    gc.disable()
    try:
        files = []
        for d, dirs, names in os.walk(root):
            dirs[:] = [x for x in dirs if x != "__pycache__"]
            files.extend(os.path.join(d, n) for n in names if n.endswith(".py"))
        for f in sorted(files):
            with open(f, "rb") as fh:
                b = fh.read()
            if (b"numba" in b or b"_compile" in b) and _USES_NUMBA.search(b):
                h.update(os.path.relpath(f, root).replace(os.sep, "/").encode())
                h.update(b"\0")
                h.update(b)
                h.update(b"\0")
    finally:
        if paused:
            gc.enable()
    return h.hexdigest()[:16]


def _default_base() -> str | None:
    """``NUMBA_CACHE_DIR`` (the parent, when it is already a stamped directory: a process
    started by one that set it), else ``$XDG_CACHE_HOME/gridisc/numba`` or
    ``~/.cache/gridisc/numba``; None without an absolute home to put it in."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return os.path.dirname(env) if _STAMPED.fullmatch(os.path.basename(env)) else env
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(home, "gridisc", "numba") if os.path.isabs(home) else None


def stamped_cache_dir(base: str | os.PathLike | None = None, stamp: str | None = None,
                      keep: int = KEEP_CACHES) -> str | None:
    """Create (or touch) ``<base>/gridisc-<stamp>`` and return it, after removing the base's
    other stamped directories (``gridisc-`` and 16 hex digits, nothing else) beyond the
    ``keep`` most recently used; None if the base cannot be written. ``base`` None:
    :func:`_default_base`."""
    if base is None:
        base = _default_base()
        if base is None:
            return None
    stamp = stamp or kernel_source_stamp()
    path = Path(base) / f"gridisc-{stamp}"
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)                      # most recently used
        with tempfile.TemporaryFile(dir=path):      # writable (a unique name per process)
            pass
    except OSError:
        return None
    try:
        others = sorted((d for d in Path(base).iterdir()
                         if _STAMPED.fullmatch(d.name) and d.is_dir() and d != path),
                        key=lambda d: d.stat().st_mtime, reverse=True)
    except OSError:
        others = []
    for d in others[max(0, keep - 1):]:
        shutil.rmtree(d, ignore_errors=True)
    return str(path)


_PACKAGE = Path(__file__).resolve().parents[1]      # the gridisc package's directory


# numba's locator for NUMBA_CACHE_DIR (renamed without its underscore in 0.62), and whether
# a source's stamp is its content (numba >= 0.68) rather than its mtime and size
_BASE_LOCATOR = getattr(_caching, "UserProvidedCacheLocator",
                        getattr(_caching, "_UserProvidedCacheLocator", None))
_CONTENT_STAMPS = callable(getattr(_caching, "_hash_source_file", None))


class _PackageCacheLocator(_BASE_LOCATOR or object):
    """numba's locator for a kernel of the gridisc package, in the stamped directory: the
    kernel's cache goes to ``<stamped dir>/<its directory in the package>`` (say
    ``gridisc-<stamp>/gridisc/kernels``), where numba's own locator for ``NUMBA_CACHE_DIR``
    names it by a hash of the source's absolute directory. So a second copy of the same
    sources (a fresh clone, CI's checkout, a reinstalled wheel) loads the kernels the first
    compiled instead of compiling them all again. Safe: the stamped directory is named by
    the package's numba sources (their paths inside the package and their text), and numba
    still checks each file's own content hash (its source stamp) and the CPU in its index.
    Files outside the package (``problems/``, a user's scene) keep numba's locators. Only
    with numba >= 0.68, whose source stamp is the file's content (a sha256): before, it was
    the file's mtime and size, which a fresh clone changes anyway, so the copies would only
    overwrite each other's index (:data:`PackageCacheLocator` is None there, and numba's own
    locator is used)."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        rel = Path(py_file).resolve().parent.relative_to(_PACKAGE.parent)
        self._cache_path = os.path.join(_numba_config.CACHE_DIR, *rel.parts)

    @classmethod
    def from_function(cls, py_func, py_file):
        if _CACHE_DIR is None or _numba_config.CACHE_DIR != _CACHE_DIR:
            return None              # numba's default, or a cache dir changed since import
        try:
            Path(py_file).resolve().relative_to(_PACKAGE)
        except (OSError, ValueError):
            return None
        return super().from_function(py_func, py_file)


PackageCacheLocator = _PackageCacheLocator if _BASE_LOCATOR and _CONTENT_STAMPS else None


_CACHE_DIR = stamped_cache_dir()
if _CACHE_DIR is not None:
    # in numba's config and in the environment: numba re-reads its settings from the
    # environment when a NUMBA_* variable changes, and child processes inherit it
    os.environ["NUMBA_CACHE_DIR"] = _CACHE_DIR
    _numba_config.CACHE_DIR = _CACHE_DIR
    if PackageCacheLocator is not None and \
            PackageCacheLocator not in _caching.CacheImpl._locator_classes:
        _caching.CacheImpl._locator_classes.insert(0, PackageCacheLocator)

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
