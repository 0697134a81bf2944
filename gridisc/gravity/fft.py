"""The FFT provider: real-to-complex plans of a fixed shape that run in place, pyfftw or scipy.

An :class:`FFTProvider` hands out :class:`RealFFT` plans (and :class:`PaddedRealFFT`, for
data zero-padded to twice its rows, which never transforms the padding along the rows, and
:class:`PaddedConvolution`, two fixed-kernel convolutions of such data, blocked for cache). A plan
owns two preallocated arrays, ``real`` (float64, the given shape) and ``spec`` (complex128, the
last axis ``n // 2 + 1``), and transforms between them over *all* their axes (2D r2c/c2r, or
1D for a 1D shape):

- ``plan.forward()``: spec <- DFT(real), unnormalised: spec[k] = sum_x real[x] e^{-2 pi i k.x/n};
- ``plan.inverse()``: real <- unnormalised inverse DFT of spec (the sum with e^{+...}), so
  ``inverse(forward(x)) = plan.size * x``; a caller folds ``1 / plan.size`` into a constant.
  The inverse may overwrite ``spec`` (FFTW's c2r always destroys its input).

Backends, chosen once when the provider is built:

- ``pyfftw``: ``pyfftw.FFTW`` plans with ``FFTW_MEASURE`` (by default) and ``threads``,
  executed with ``execute()`` on the plan's own SIMD-aligned arrays, so a call allocates
  nothing. Planning with MEASURE takes 0.3-15 s per shape, so the accumulated FFTW wisdom is
  loaded from and saved to a per-user cache file (:func:`default_wisdom_path`), written
  atomically (temporary file, then rename); a second run of the same size plans at once.
  Each plan is made under a lock of that file, from the wisdom saved there last, and the
  merged wisdom is written back, so concurrent processes (a sweep's workers) take one plan
  per shape and never lose one another's.
  ``planning_time`` (seconds, summed over the provider's plans) lets a caller report it.
- ``scipy``: ``scipy.fft.rfftn``/``irfftn`` with ``workers=threads``; the result is copied into
  the plan's arrays, so each call allocates one temporary (scipy.fft has no ``out=``).

``backend="auto"`` takes pyfftw when it imports, else scipy. Importing this module imports
neither: pyfftw is imported when the first pyfftw provider is built.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from gridisc.errors import ConfigError
from gridisc.gravity.convolution import PaddedConvolution

log = logging.getLogger(__name__)

BACKENDS = ("auto", "pyfftw", "scipy")
EFFORTS = ("FFTW_ESTIMATE", "FFTW_MEASURE", "FFTW_PATIENT", "FFTW_EXHAUSTIVE")
#: the planner efforts a field's ``planning`` key takes (``"FFTW_" + upper()``): measure and
#: patient time candidates (the plan, and so the last bits, from the wisdom cache), estimate
#: does not (the same plans whatever the cache holds)
PLANNING = ("measure", "patient", "estimate")
SLOW_PLANNING_S = 1.0      # planning longer than this is logged at INFO level


def default_wisdom_path() -> Path:
    """``$XDG_CACHE_HOME/gridisc/fftw_wisdom.json``, or ``~/.cache/gridisc/fftw_wisdom.json``."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "gridisc" / "fftw_wisdom.json"


def _import_pyfftw():
    import pyfftw
    return pyfftw


class RealFFT:
    """A real <-> complex transform of one fixed shape over all axes (see the module docstring)."""

    def __init__(self, provider: "FFTProvider", shape: tuple[int, ...], effort: str | None = None,
                 threads: int | None = None):
        th = provider.threads if threads is None else int(threads)
        self.shape = tuple(int(s) for s in shape)
        self.spec_shape = self.shape[:-1] + (self.shape[-1] // 2 + 1,)
        self.size = int(np.prod(self.shape))
        self.axes = tuple(range(len(self.shape)))
        self.backend = provider.backend
        self.real = provider.zeros_aligned(self.shape, np.float64)
        self.spec = provider.zeros_aligned(self.spec_shape, np.complex128)
        self._workers = th
        t0 = time.perf_counter()
        if self.backend == "pyfftw":
            fftw = provider.planner
            flags = (effort or provider.effort,)
            self._fwd = fftw(self.real, self.spec, axes=self.axes, direction="FFTW_FORWARD",
                             flags=flags, threads=th)
            self._inv = fftw(self.spec, self.real, axes=self.axes, direction="FFTW_BACKWARD",
                             flags=flags + ("FFTW_DESTROY_INPUT",), threads=th)
            # planning with MEASURE scribbles on the arrays: hand them back zeroed
            self.real[...] = 0.0
            self.spec[...] = 0.0
            self.forward = self._fwd.execute
            self.inverse = self._inv.execute
        else:
            import scipy.fft
            self._sfft = scipy.fft
        self.planning_time = time.perf_counter() - t0

    # scipy path (the pyfftw path binds forward/inverse to FFTW.execute in __init__)
    def forward(self) -> None:
        self.spec[...] = self._sfft.rfftn(self.real, axes=self.axes, workers=self._workers)

    def inverse(self) -> None:
        self.real[...] = self._sfft.irfftn(self.spec, s=self.shape, axes=self.axes,
                                           norm="forward", workers=self._workers)


def staged_plans(provider: "FFTProvider", real, rows_spec, spec, effort: str | None = None,
                 threads: int | None = None, real_out=None, objects: bool = False):
    """The four FFTW stages of a 2D real transform done in two passes, as ``execute``
    callables, planned in this order: r2c of ``real`` along axis 1 into ``rows_spec`` (the
    first rows of ``spec``, or all of it), in-place c2c of ``spec`` along axis 0 forward and
    backward, and c2r of ``rows_spec`` along axis 1 into ``real_out`` (default ``real``;
    destroying its input; ``real_out`` may be a view into ``spec``'s own memory, an in-place
    c2r). The arrays are zeroed after planning (MEASURE scribbles on them). ``threads``:
    FFTW's (default the provider's; FFTW's threaded plans give other bits than its serial
    ones). ``objects``: the four ``pyfftw.FFTW`` plans instead of their ``execute``."""
    fftw = provider.planner
    th = provider.threads if threads is None else int(threads)
    flags = (effort or provider.effort,)
    out = real if real_out is None else real_out
    plans = (fftw(real, rows_spec, axes=(1,), direction="FFTW_FORWARD", flags=flags,
                  threads=th),
             fftw(spec, spec, axes=(0,), direction="FFTW_FORWARD", flags=flags,
                  threads=th),
             fftw(spec, spec, axes=(0,), direction="FFTW_BACKWARD", flags=flags,
                  threads=th),
             fftw(rows_spec, out, axes=(1,), direction="FFTW_BACKWARD",
                  flags=flags + ("FFTW_DESTROY_INPUT",), threads=th))
    real[...] = 0.0
    out[...] = 0.0
    spec[...] = 0.0
    return plans if objects else tuple(p.execute for p in plans)


class PaddedRealFFT:
    """The 2D real transform of a (2 rows, ncols) array whose rows >= ``rows`` are zero.

    ``real`` is (rows, ncols): only the data rows exist, the zero padding is implicit. ``spec``
    is (2 rows, ncols // 2 + 1), the same numbers as a :class:`RealFFT` of the padded array.
    It runs in two stages, so the padding is never transformed along the rows:

    - ``forward()``: spec[:rows] <- r2c of ``real`` along axis 1; spec[rows:] <- 0; then an
      in-place c2c along axis 0 (length 2 rows);
    - ``inverse()``: in-place inverse c2c along axis 0, then c2r of spec[:rows] along axis 1
      into ``real``: only the first ``rows`` rows of the padded result, unnormalised like
      :class:`RealFFT` (``size`` = 2 rows ncols). ``spec`` is destroyed.

    Measured at 512x1024 (padded 1024x1024), 1 thread: 6.1 ms per forward+inverse pair against
    9.4 ms for the 2D plan of the padded array, with bitwise equal spectra.
    """

    def __init__(self, provider: "FFTProvider", rows: int, ncols: int, effort: str | None = None):
        self.rows, self.ncols = int(rows), int(ncols)
        self.shape = (2 * self.rows, self.ncols)
        self.spec_shape = (2 * self.rows, self.ncols // 2 + 1)
        self.size = 2 * self.rows * self.ncols
        self.backend = provider.backend
        self.real = provider.zeros_aligned((self.rows, self.ncols), np.float64)
        self.spec = provider.zeros_aligned(self.spec_shape, np.complex128)
        self._head, self._tail = self.spec[:self.rows], self.spec[self.rows:]
        self._workers = provider.threads
        t0 = time.perf_counter()
        if self.backend == "pyfftw":
            self._a, self._b, self._bi, self._ai = staged_plans(provider, self.real,
                                                                self._head, self.spec, effort)
        else:
            import scipy.fft
            self._sfft = scipy.fft
        self.planning_time = time.perf_counter() - t0

    def forward(self) -> None:
        if self.backend == "pyfftw":
            self._a()
            self._tail[...] = 0.0
            self._b()
        else:
            f, w = self._sfft, self._workers
            self._head[...] = f.rfft(self.real, axis=1, workers=w)
            self._tail[...] = 0.0
            self.spec[...] = f.fft(self.spec, axis=0, workers=w)

    def inverse(self) -> None:
        if self.backend == "pyfftw":
            self._bi()
            self._ai()
        else:
            f, w = self._sfft, self._workers
            t = f.ifft(self.spec, axis=0, norm="forward", workers=w)
            self.real[...] = f.irfft(t[:self.rows], n=self.ncols, axis=1, norm="forward",
                                     workers=w)


class FFTProvider:
    """Builds :class:`RealFFT` plans with one backend and thread count.

    ``threads``: FFTW threads or scipy workers (default 1: two FFT threads were erratic on the
    2-core machines, PERFORMANCE.md). ``backend``: auto | pyfftw | scipy. ``wisdom``: the
    wisdom file (default :func:`default_wisdom_path`), or False to neither load nor save.
    ``effort``: the FFTW planner flag (FFTW_MEASURE; FFTW_ESTIMATE plans instantly but runs
    about 25 % slower).
    """

    def __init__(self, threads: int = 1, backend: str = "auto", *, wisdom=None,
                 effort: str = "FFTW_MEASURE"):
        if backend not in BACKENDS:
            raise ConfigError(f"fft backend={backend!r} is not one of {', '.join(BACKENDS)}")
        if int(threads) < 1:
            raise ConfigError(f"fft threads={threads} must be >= 1")
        self.threads = int(threads)
        self.effort = effort
        self.planning_time = 0.0
        self._pyfftw = None
        self._saved = None
        # whether the last plans' wisdom reached the file: True once written, False when the
        # write failed (a planning log must not claim it was saved), None before any
        self.wisdom_saved = None
        if backend in ("auto", "pyfftw"):
            try:
                self._pyfftw = _import_pyfftw()
            except ImportError:
                if backend == "pyfftw":
                    raise ConfigError("fft backend=pyfftw but pyfftw does not import: "
                                      "pip install pyfftw, or use backend=scipy") from None
        self.backend = "pyfftw" if self._pyfftw is not None else "scipy"
        if wisdom is None:
            wisdom = default_wisdom_path()
        self.wisdom_path = Path(wisdom) if wisdom is not False else None
        self.wisdom_loaded = False
        if self.backend == "pyfftw" and self.wisdom_path is not None:
            self.wisdom_loaded = self._load_wisdom()

    def planner(self, *args, flags=(), **kw):
        """``pyfftw.FFTW(*args, flags=flags, **kw)``; with FFTW_ESTIMATE planned from no
        wisdom at all. FFTW answers a plan from saved wisdom of the same or a more thorough
        effort, so an ESTIMATE plan of a size that MEASURE had timed (in this process, or in
        the wisdom cache) took MEASURE's plan: whatever the cache held then set the bits. The
        wisdom is put back after the plan."""
        fftw = self._pyfftw.FFTW
        if "FFTW_ESTIMATE" not in flags:
            if self.wisdom_path is None:
                return fftw(*args, flags=flags, **kw)
            with self._wisdom_lock():
                # under the cache's lock: the wisdom other processes saved since this one
                # loaded it, this plan, and the merged wisdom back (before 2026-12-25 each
                # process wrote only its own, so two workers planning at once lost one's plan
                # and its next run, or a resumed one, measured again: other bits; a sweep's
                # table changed with workers=)
                self._load_wisdom()
                plan = fftw(*args, flags=flags, **kw)
                self._save_wisdom()
            return plan
        saved = self._pyfftw.export_wisdom()
        self._pyfftw.forget_wisdom()
        try:
            return fftw(*args, flags=flags, **kw)
        finally:
            self._pyfftw.import_wisdom(saved)

    # -- arrays -------------------------------------------------------------------------------
    def empty_aligned(self, shape, dtype=np.float64) -> np.ndarray:
        """An uninitialised array, SIMD-aligned for FFTW when the backend is pyfftw."""
        if self._pyfftw is not None:
            return self._pyfftw.empty_aligned(shape, dtype=dtype)
        return np.empty(shape, dtype=dtype)

    def zeros_aligned(self, shape, dtype=np.float64) -> np.ndarray:
        a = self.empty_aligned(shape, dtype)
        a[...] = 0
        return a

    # -- plans --------------------------------------------------------------------------------
    def real_fft(self, shape, effort: str | None = None, threads: int | None = None) -> RealFFT:
        """A plan for real arrays of ``shape`` (1D or 2D), transformed over all axes.
        ``effort``: this plan's FFTW planner flag (default: the provider's); ``threads``: its
        FFTW threads or scipy workers (default: the provider's)."""
        if isinstance(shape, int):
            shape = (shape,)
        plan = RealFFT(self, shape, self._effort(effort), threads)
        self._planned(plan)
        return plan

    @staticmethod
    def _effort(effort):
        if effort is not None and effort not in EFFORTS:
            raise ConfigError(f"fft effort={effort!r} is not one of {', '.join(EFFORTS)}")
        return effort

    def _planned(self, plan) -> None:
        self.planning_time += plan.planning_time
        if plan.planning_time > SLOW_PLANNING_S:
            log.info("planning FFTs of shape %s took %.1f s", plan.shape, plan.planning_time)
        if self.backend == "pyfftw" and self.wisdom_path is not None:
            with self._wisdom_lock():         # (an ESTIMATE plan's wisdom: merged too)
                self._load_wisdom()
                self._save_wisdom()

    def plan_alike(self, make, *args, root_only: bool = False, **kw):
        """``make(*args, **kw)``, a plan object built from this provider's plans (the shearing
        sheet's :class:`gridisc.gravity.sheet.SheetFFT`): here just that; on MPI ranks
        (:class:`gridisc.gravity.slab.RankFFTProvider`) planned on the root first, so that
        every rank runs the root's algorithms, and with ``root_only`` made on the root only
        (None on the other ranks, which take part in the planning's collective)."""
        return make(*args, **kw)

    def padded_real_fft(self, rows: int, ncols: int, effort: str | None = None) -> PaddedRealFFT:
        """A plan for (rows, ncols) real data zero-padded to (2 rows, ncols) (see the class).
        ``effort``: this plan's FFTW planner flag (default: the provider's)."""
        plan = PaddedRealFFT(self, rows, ncols, self._effort(effort))
        self._planned(plan)
        return plan

    def padded_convolution(self, rows: int, ncols: int, effort: str | None = None,
                           block: int = 32, out_rows=None,
                           row_block: int = 32, dtype=np.float64,
                           heads=None) -> PaddedConvolution:
        """Two fixed-kernel convolutions of (rows, ncols) real data zero-padded to 2 rows
        (see the class). ``effort``: this plan's FFTW planner flag (default: the provider's).
        ``heads``: the allocator of its spectra (default: SIMD-aligned zeros)."""
        plan = PaddedConvolution(self, rows, ncols, self._effort(effort), block, out_rows,
                                 row_block, dtype, heads)
        self._planned(plan)
        return plan

    # -- wisdom -------------------------------------------------------------------------------
    @contextlib.contextmanager
    def _wisdom_lock(self):
        """An exclusive lock (``flock``) on ``<wisdom file>.lock`` while a plan is made, so that
        processes sharing the cache (a sweep's workers) plan one at a time, each from the
        wisdom the others saved: one plan per shape on the machine, whichever process makes it
        first. Without ``fcntl``, where the lock file cannot be made (a read-only cache:
        planning then only costs time) or where the file system has no ``flock``, no lock."""
        try:
            import fcntl
            self.wisdom_path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(str(self.wisdom_path) + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        except (ImportError, OSError):
            yield
            return
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
            except OSError:                   # no flock on this file system (NFS nolock)
                pass
            yield
        finally:
            os.close(fd)                      # releases the lock

    def _load_wisdom(self) -> bool:
        try:
            data = json.loads(self.wisdom_path.read_text())
            if data.get("pyfftw") != self._pyfftw.__version__:
                return False
            w = tuple(s.encode("latin-1") for s in data["wisdom"])
            ok = bool(self._pyfftw.import_wisdom(w)[0])
            self._saved = self._pyfftw.export_wisdom()     # rewrite only when plans add to it
            return ok
        except (OSError, ValueError, KeyError, TypeError):
            return False       # missing or unreadable wisdom only costs planning time

    def _save_wisdom(self) -> None:
        w = self._pyfftw.export_wisdom()
        if w == self._saved:
            return
        self._saved = w
        data = {"pyfftw": self._pyfftw.__version__, "wisdom": [b.decode("latin-1") for b in w]}
        path = self.wisdom_path
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=path.name, suffix=".tmp", dir=path.parent)
            with os.fdopen(fd, "w") as f:
                json.dump(data, f)
            os.replace(tmp, path)
            self.wisdom_saved = True
        except OSError as exc:     # a read-only cache must not stop a run
            self.wisdom_saved = False
            log.warning("could not save FFTW wisdom to %s: %s", path, exc)

    def describe(self) -> dict:
        return dict(backend=self.backend, threads=self.threads, effort=self.effort,
                    planning_time=self.planning_time, wisdom_loaded=self.wisdom_loaded)
