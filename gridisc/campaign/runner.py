"""Run many runs: a list of run specs on a ``concurrent.futures.Executor``, resumably.

Used by ``study`` and ``sweep``. A run is its words (the command-line overrides) plus the code
version (:func:`gridisc.code_version`): each run writes its own directory ``<root>/<name>/``
and, only after it succeeded, a stamp file (``run_stamp.json``: the words, the code version and
the run's elapsed time). A run whose directory (or any directory under ``root``) holds a stamp
with the same words and code version and an ``ok`` summary is reused, not run again; so a
killed campaign loses only the runs that were in flight, and a campaign extended with more
values runs only the new ones.

Results come back through the executor (the worker returns the summary); the only disk the
coordinator and the workers share is ``root``, which each worker writes its run into.

Interruptions change nothing (docs/sweeps.md, "Interrupted sweeps"):

- a campaign holds ``root/.campaign.lock`` and each run its directory's lock
  (:mod:`gridisc.io.lock`), so no two processes write one run; a resumed campaign waits up to
  ``LOCK_WAIT_S`` for a run still held (an orphan of a killed campaign checkpointing);
- a local pool's workers watch their parent: when the campaign dies (``kill -9`` included)
  a worker's run stops after its step with a checkpoint, and the worker exits;
- SIGINT, SIGTERM or SIGHUP to the campaign stop it: no run starts after, the runs in flight
  are sent SIGTERM and stop with a checkpoint, the table is written with what is done, and the
  campaign exits 130 (as a run does) saying so;
- a run started again continues from its checkpoint (``restart=``, bit for bit the
  uninterrupted run) when the checkpoint was made by the same words and code version;
- a run is reused only when it is complete: its stamp and ``ok`` summary, every snapshot the
  summary names on disk, and a history whose times increase to the summary's.

Engines (:class:`Engine`): ``local`` (a process pool with ``workers`` processes; 1 runs in this
process) and ``dask`` (a ``dask.distributed`` client: ``scheduler=ADDRESS``, or
``scheduler=FILE.json``, the file a scheduler writes, for an existing cluster; else a
``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1). With an Engine's
``launch`` each run is an MPI job its worker launches (:mod:`gridisc.campaign.launch`).
A run that raises is recorded as failed with its error and does not stop the campaign;
``retries`` reruns it that many times. A worker lost mid-run counts as a failed attempt
(dask itself moves the task to another worker first).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import json
import logging
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

from gridisc.errors import ConfigError
from gridisc.io.lock import CAMPAIGN_LOCK, DirectoryInUse, DirLock

log = logging.getLogger("gridisc")

STAMP = "run_stamp.json"
STARTED = "run_started.json"   # the words and code version a run was started with (its checkpoint's)
LOCK_WAIT_S = 120.0           # a resumed campaign's wait for a run another process still holds
#: the run keys that change how a run is computed, never its outputs or its verdict: no part
#: of a run's identity (:func:`identity`)
WALL_CLOCK = ("run.threads", "run.checkpoint_every", "io.progress_s")
ORPHAN_POLL_S = 0.5           # how often a pool worker checks that its campaign is alive
TRACKER_QUIET = "ignore:resource_tracker:UserWarning"
CONNECT_TIMEOUT_S = 10.0      # how long engine=dask waits for scheduler=ADDRESS to answer
ENGINES = ("local", "dask")


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One run: its directory name under the campaign's root, and its words."""
    name: str
    words: tuple[str, ...]


@dataclasses.dataclass
class RunResult:
    spec: RunSpec
    status: str                       # "ok" or "failed"
    summary: dict | None              # the run's summary.json (None if it never got one)
    error: str | None
    outdir: str
    elapsed_s: float                  # the whole run as the worker saw it (build, compile, io)
    reused: bool = False
    attempts: int = 0

    @property
    def ok(self) -> bool:
        return self.status == "ok"


def _one_line(exc: BaseException) -> str:
    from gridisc.errors import GridiscError
    text = (str(exc).strip().splitlines() or [""])[0]
    return text if isinstance(exc, GridiscError) else f"{type(exc).__name__}: {text}"


# ---------------------------------------------------------------------------------------------
# the worker's side

_IN_RUN = threading.Event()      # this worker is inside execute()
_ORPHANED = threading.Event()    # its campaign died
_STOPPED = threading.Event()     # a signal stopped this worker's campaign: start no run
_IN_WORKER = False               # this process is a local pool's worker (worker_init ran)


def _note_signal(signum, frame) -> None:
    """A pool worker between runs is not killed by the campaign's signals (the campaign shuts
    the pool down itself) but starts no further run; inside a run, the run's own handlers take
    them (a stop with a checkpoint), and a run still building stops once they are."""
    from gridisc.engine import signals
    _STOPPED.set()
    signals.NOTED = signals.NOTED or signal.Signals(signum).name


def worker_init() -> None:
    """A local pool worker's start: the campaign's signals do not kill it between runs, and a
    thread watches its parent, so that it never outlives its campaign."""
    global _IN_WORKER
    _IN_WORKER = True
    for name in ("SIGINT", "SIGTERM", "SIGHUP"):
        signal.signal(getattr(signal, name), _note_signal)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(ORPHAN_POLL_S)
        _ORPHANED.set()
        while True:
            if not _IN_RUN.is_set():
                os._exit(128 + signal.SIGTERM)
            # stop the run after its step, with a checkpoint (repeated, in case the first
            # came before the run's handlers were in place); execute() exits after it
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5.0)
    threading.Thread(target=watch, name="gridisc-parent-watch", daemon=True).start()


def identity(words) -> tuple[str, ...]:
    """The words that make a run what it is: all but the wall-clock ones (:data:`WALL_CLOCK`,
    by full or short key), in their order. A finished run is reused, and a stopped one
    continued from its checkpoint, when these and the code version agree: before 2026-12-25
    a campaign rerun with ``threads=2`` ran every finished run again, into new directories.
    (A ``config=`` file is part of the run by its bytes, wall-clock keys in it included.)"""
    drop = set(WALL_CLOCK) | {k.split(".", 1)[1] for k in WALL_CLOCK}
    return tuple(w for w in words if w.split("=", 1)[0] not in drop)


def inputs_digest(words) -> str:
    """A hash of what a run reads besides its words and the package's code (which
    :func:`gridisc.version.code_version` names): the bytes of each ``config=`` file (its path
    is in the words), and the bytes of the scene's module when it lies outside the shipped
    scenes (a ``$GRIDISC_PROBLEMS`` or ``./problems`` scene, however the words name it: a
    ``problem=`` word, ``run.problem=``, or a config file's key); '' when there is none. A
    finished run or a checkpoint is reused only with the same digest: before 2026-12-25 an
    edited config file or scene was not noticed, and a rerun reused the runs of the old
    one. Only bytes are hashed, so a worker that finds the same files at other paths agrees."""
    import hashlib
    h, seen = hashlib.sha256(), False
    for w in words:
        if w.startswith("config="):
            h.update(b"config\0" + _bytes(Path(w.split("=", 1)[1])))
            seen = True
    scene = _scene_file(words)
    if scene is not None:
        h.update(b"scene\0" + _bytes(scene))
        seen = True
    return h.hexdigest()[:16] if seen else ""


def _bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError:
        return b"\0unreadable"


def _scene_file(words) -> Path | None:
    """The module of the scene the words run, if it is not a shipped one (the scene as the
    configuration resolves it; from the words alone when they do not resolve)."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import ConfigError
    from gridisc.scene import loader
    try:
        name = resolve(parse_argv([w for w in words if not w.startswith("restart=")])).problem
    except (ConfigError, OSError):
        names = [w.split("=", 1)[1] for w in words
                 if w.split("=", 1)[0] in ("problem", "run.problem")]
        name = names[-1] if names else None
    path = loader.available().get(name) if name else None
    if path is None:
        return None
    try:
        path.resolve().relative_to(loader.builtin_dir().resolve())
        return None
    except ValueError:
        return path.resolve()


def read_stamp(run_dir: Path) -> dict:
    """A run directory's stamp (its words, code version, inputs and elapsed time), {} when
    it has none or it cannot be read."""
    try:
        stamp = json.loads((Path(run_dir) / STAMP).read_text())
    except (OSError, ValueError):
        return {}
    return stamp if isinstance(stamp, dict) else {}


def _started(out: Path) -> dict:
    try:
        return json.loads((out / STARTED).read_text())
    except (OSError, ValueError):
        return {}


def _snapshot_step(path: Path, version: str) -> int | None:
    """The step of a whole snapshot made by this code version from which the run goes on
    (None otherwise): not the final one of a run that ended there on its own (its scene's
    memo holds the reason to stop, e.g. ``stop_on_fragment``), which a restart would
    continue past (a restart drops the reason: docs/running.md)."""
    try:
        import h5py
        with h5py.File(path, "r") as f:
            if str(f.attrs.get("gridisc_version", "")) != version:
                return None
            if "stop" in json.loads(str(f.attrs.get("scene_memo", "{}")) or "{}"):
                return None
            return int(f.attrs["step"])
    except (OSError, KeyError, ValueError, TypeError):
        return None


def _resumable_checkpoint(out: Path, words, version: str,
                          inputs: str | None = None) -> Path | None:
    """Where the run can continue from: the newest of its checkpoint and its numbered
    snapshots (a stop at an output step leaves the snapshot as its last good state), each
    made by this code version, in a directory whose run was started by these words and this
    version; None for a run to start afresh. A snapshot where the run ended on its own is no
    such point (:func:`_snapshot_step`): the one before it is."""
    if not _started_by(out, words, version, inputs):
        return None
    best, best_step = None, 0
    for p in [out / "checkpoints" / "checkpoint.h5",
              *sorted((out / "snapshots").glob("snap_*.h5"))]:
        step = _snapshot_step(p, version) if p.is_file() else None
        if step is not None and step > best_step:
            best, best_step = p, step
    return best


def _started_by(out: Path, words, version: str, inputs: str | None = None) -> bool:
    """Whether the directory's run was started by these words, code version and inputs."""
    st = _started(out)
    return identity(st.get("words") or ()) == identity(words) and \
        st.get("gridisc_version") == version and \
        st.get("inputs", "") == (inputs_digest(words) if inputs is None else inputs)


def _finished_unstamped(out: Path, words, version: str,
                        inputs: str | None = None) -> tuple[dict, str | None] | None:
    """A run of these words and version that wrote its ``ok`` summary but has no valid stamp
    (killed between the two, or a file of it lost since): (its summary, why it is not whole
    or None); None when no such run is here. A whole one needs only its stamp; one that is
    not whole starts afresh (a continuation would step past its end and could not make
    again what was lost: before 2026-12-25 it continued from its final snapshot)."""
    if not _started_by(out, words, version, inputs):
        return None
    summary = _summary_since(out)
    if not summary or summary.get("status") != "ok" or \
            summary.get("gridisc_version") != version:
        return None
    return summary, incomplete(out, summary)


def _stamp(out: Path, words, version: str, inputs: str, elapsed: float) -> None:
    from gridisc.io.files import atomic_write_text
    atomic_write_text(out / STAMP, json.dumps({"words": list(words), "gridisc_version": version,
                                                "inputs": inputs,
                                                "elapsed_s": elapsed}) + "\n")


def _start_afresh(out: Path, words, version: str, inputs: str | None = None) -> None:
    """A run that starts from its initial state: no checkpoint of an earlier attempt stays to
    be continued later, and the directory says which words and version it runs."""
    from gridisc.io.files import atomic_write_text
    _drop_checkpoint(out)
    atomic_write_text(out / STARTED, json.dumps({"words": list(words),
                                                 "gridisc_version": version,
                                                 "inputs": inputs_digest(words)
                                                 if inputs is None else inputs}) + "\n")


def _drop_checkpoint(out: Path) -> None:
    """The run directory's checkpoint goes: a run that starts afresh must not continue an
    earlier attempt's later, and a finished (stamped) run's is a state behind its end, which
    a restart refuses and a reuse never reads (before 2026-12-25 every run a resumed
    campaign continued kept one, a snapshot's size each)."""
    import shutil
    shutil.rmtree(out / "checkpoints", ignore_errors=True)


def _summary_since(out: Path) -> dict | None:
    """The run's summary.json if this attempt wrote it (the attempt removes an earlier one
    before it starts)."""
    try:
        return json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def execute(words: list[str], outdir: str, version: str, launch=None) -> dict:
    """Run one spec in a worker, holding its directory's lock: the run's directory is written
    here (continued from its checkpoint if it has one of these words), the result returned.
    With ``launch`` (a :class:`gridisc.campaign.launch.Launch`) the run is an MPI job the
    worker starts under its launcher and waits for, in place of running it itself."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    import gridisc
    here = gridisc.code_version()
    if here != version:
        return {"status": "failed", "summary": None, "elapsed_s": 0.0,
                "error": f"this worker runs gridisc {here}, the campaign {version}: install "
                         f"the same code on every worker"}
    out = Path(outdir)
    if _STOPPED.is_set():            # queued in this worker before its campaign was stopped
        return {"status": "not run", "summary": None, "elapsed_s": 0.0,
                "error": "the campaign was stopped before this run started"}
    _IN_RUN.set()
    try:
        try:
            lock = DirLock(out, what="run directory", wait_s=LOCK_WAIT_S).__enter__()
        except DirectoryInUse as exc:
            return {"status": "failed", "summary": None, "elapsed_s": 0.0, "error": str(exc)}
        except OSError as exc:       # a file where the directory goes, a read-only parent
            return {"status": "failed", "summary": None, "elapsed_s": 0.0,
                    "error": f"run directory {out} cannot be used: {exc.strerror or exc}"}
        try:
            return _execute_locked(gridisc, words, out, version, launch, lock)
        finally:
            lock.release()
    finally:
        _IN_RUN.clear()
        if _ORPHANED.is_set():          # nobody to return the result to: the run is on disk
            os._exit(128 + signal.SIGTERM)


def _execute_locked(gridisc, words: list[str], out: Path, version: str, launch=None,
                    lock=None) -> dict:
    from gridisc.io.files import atomic_write_text
    run = gridisc.run
    if launch is not None:
        import functools
        from gridisc.campaign.launch import run_launched
        run = functools.partial(run_launched, out=out, launch=launch, version=version,
                                lock=lock)
    if _STOPPED.is_set():            # stopped while it waited for the directory's lock
        return {"status": "not run", "summary": None, "elapsed_s": 0.0,
                "error": "the campaign was stopped before this run started"}
    # the inputs as the run reads them, now: stamped as such, even if a file changes while
    # the run goes on (a later campaign then sees the change)
    inputs = inputs_digest(words)
    done = reusable(out, words, version, inputs=inputs)
    if done is not None:             # finished meanwhile (by an orphan of a killed campaign)
        return {"status": "ok", "summary": done[0], "error": None, "elapsed_s": done[1]}
    finished = _finished_unstamped(out, words, version, inputs)
    if finished is not None and finished[1] is None:    # killed before its stamp: it is done
        summary = finished[0]
        elapsed = float(_started(out).get("elapsed_s", 0.0)) + \
            float(summary.get("wall_time_s") or 0.0) + float(summary.get("warmup_s") or 0.0)
        _stamp(out, words, version, inputs, elapsed)
        _drop_checkpoint(out)
        return {"status": "ok", "summary": summary, "error": None, "elapsed_s": elapsed}
    (out / STAMP).unlink(missing_ok=True)        # a rerun in progress never looks finished
    (out / "summary.json").unlink(missing_ok=True)   # this attempt's summary is its own
    ckpt = None if finished is not None else _resumable_checkpoint(out, words, version, inputs)
    before = float(_started(out).get("elapsed_s", 0.0)) if ckpt else 0.0
    if ckpt is None:
        _start_afresh(out, words, version, inputs)
    t0 = time.perf_counter()
    run_words = [*words, f"outdir={out}", "overwrite=true"]
    # a restart takes the snapshot's configuration: a config= file is not given again (the
    # other words are checked against the snapshot's values)
    restart_words = [w for w in run_words if not w.startswith("config=")]
    try:
        try:
            summary = (run(restart_words + [f"restart={ckpt}"]) if ckpt
                       else run(run_words))
        except ConfigError as exc:
            # a directory another process holds (a launched run's lock taken back) is no
            # damaged checkpoint: the run fails as it is, the checkpoint kept (before
            # 2026-12-25 it was removed to start afresh)
            if ckpt is None or _summary_since(out) is not None or \
                    isinstance(exc, DirectoryInUse):
                raise
            # the checkpoint cannot be continued (damaged, or refused): start afresh
            log.warning(f"{out.name}: {exc}; it starts afresh")
            _start_afresh(out, words, version, inputs)
            before, ckpt = 0.0, None
            summary = run(run_words)
    except KeyboardInterrupt as exc:            # stopped by a signal, with a checkpoint
        if _IN_WORKER:
            _STOPPED.set()      # this worker starts no further run (the campaign is stopping)
        elapsed = before + time.perf_counter() - t0
        atomic_write_text(out / STARTED, json.dumps({"words": list(words),
                                                     "gridisc_version": version,
                                                     "inputs": inputs,
                                                     "elapsed_s": elapsed}) + "\n")
        return {"status": "interrupted", "summary": _summary_since(out),
                "error": str(exc) or "interrupted", "elapsed_s": elapsed}
    except Exception as exc:                    # recorded as a failed run; the campaign goes on
        return {"status": "failed", "summary": _summary_since(out),
                "error": _one_line(exc), "elapsed_s": before + time.perf_counter() - t0}
    elapsed = before + time.perf_counter() - t0
    _stamp(out, words, version, inputs, elapsed)
    _drop_checkpoint(out)
    # the summary as written (summary.json: NaN as null, numpy numbers as JSON's), which a
    # reuse of the run reads: a fresh, a resumed and a reused table are then the same
    summary = _summary_since(out) or summary
    return {"status": "ok", "summary": summary, "error": None, "elapsed_s": elapsed}


# ---------------------------------------------------------------------------------------------
# reuse

def incomplete(run_dir: Path, summary: dict) -> str | None:
    """Why a stamped ``ok`` run is not whole (None if it is): a snapshot its summary names is
    missing or empty, or its history's times do not increase to the summary's time."""
    import csv
    for snap in summary.get("snapshots") or []:
        p = run_dir / "snapshots" / Path(snap).name
        try:
            if p.stat().st_size == 0:
                return f"snapshot {p.name} is empty"
        except OSError:
            return f"snapshot {p.name} is missing"
    hist = run_dir / "history.csv"
    if not hist.exists():
        return None if not summary.get("snapshots") else "history.csv is missing"
    try:
        with open(hist, newline="") as fh:
            times = [float(row["t"]) for row in csv.DictReader(
                line for line in fh if not line.startswith("#"))]
    except (OSError, ValueError, KeyError, TypeError):
        return "history.csv cannot be read"
    if any(b <= a for a, b in zip(times, times[1:])):
        return "history.csv has repeated or decreasing times (two writers?)"
    t = summary.get("t")
    if times and isinstance(t, (int, float)) and times[-1] != t:
        return f"history.csv ends at t={times[-1]:.6g}, the summary at t={t:.6g}"
    return None


def reusable(run_dir: Path, words, version: str,
             log: Callable[[str], None] | None = None,
             inputs: str | None = None) -> tuple[dict, float] | None:
    """(summary, elapsed_s) of a finished, complete run made by the same words and code
    version (an incomplete one is said through ``log`` and run again)."""
    stamp = read_stamp(run_dir)
    try:
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if not stamp or identity(stamp.get("words") or ()) != identity(words) or \
            stamp.get("gridisc_version") != version or \
            stamp.get("inputs", "") != (inputs_digest(words) if inputs is None else inputs) \
            or summary.get("status") != "ok":
        return None
    why = incomplete(run_dir, summary)
    if why is not None:
        if log is not None:
            log(f"  {run_dir.name}: finished but incomplete ({why}); it runs again")
        return None
    return summary, float(stamp.get("elapsed_s", math.nan))


def _other_versions(root: Path, todo, version: str,
                    inputs: dict[str, str] | None = None) -> dict[str, int]:
    """Of the runs about to run, those whose directory holds a finished run of the same
    words made by another code version: {that version: how many} (a rerun replaces them);
    those of this version whose config file or scene module changed count as "inputs"."""
    out: dict[str, int] = {}
    for s in todo:
        stamp = read_stamp(root / s.name)
        if not stamp:
            continue
        v = stamp.get("gridisc_version")
        same = identity(stamp.get("words") or ()) == identity(s.words)
        if same and v and v != version:
            out[str(v)] = out.get(str(v), 0) + 1
        elif same and v == version and \
                stamp.get("inputs", "") != (inputs[s.name] if inputs is not None
                                            else inputs_digest(s.words)):
            out["inputs"] = out.get("inputs", 0) + 1
    return out


def _stamp_index(root: Path) -> dict[tuple[str, ...], Path]:
    """Every stamped run directory under root, by its words' :func:`identity` (to reuse a
    run made under another name, e.g. when a key that was fixed becomes swept)."""
    out: dict[tuple[str, ...], Path] = {}
    for p in sorted(root.glob(f"*/{STAMP}")):
        words = read_stamp(p.parent).get("words")
        if isinstance(words, list):
            out.setdefault(identity(words), p.parent)
    return out


def fmt_time(s: float) -> str:
    """A duration for a progress line: 42s, 3m07s, 5h02m, and beyond 100 hours in days
    (``1.2e+27d``: an absurd estimate stays one short word)."""
    if not math.isfinite(s):
        return "?"
    if s < 60:
        return f"{s:.0f}s"
    if s < 3600:
        return f"{int(s // 60)}m{int(s % 60):02d}s"
    if s < 100 * 3600:
        return f"{int(s // 3600)}h{int(s % 3600 // 60):02d}m"
    return f"{s / 86400:.3g}d"


# ---------------------------------------------------------------------------------------------
# executors

class InlineExecutor(cf.Executor):
    """Runs each call at once in this process (``engine=local workers=1``: no start-up cost)."""

    def submit(self, fn, /, *args, **kwargs):
        f: cf.Future = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except Exception as exc:
            f.set_exception(exc)
        return f


def check_engine(engine: str, workers: Any, scheduler: str, where: str) -> int:
    """Validate the engine words before anything starts; returns workers as an int."""
    if engine not in ENGINES:
        raise ConfigError(f"{where}: engine={engine!r} is not one of {', '.join(ENGINES)}")
    try:
        n = int(workers)
    except (TypeError, ValueError):
        raise ConfigError(f"{where}: workers={workers!r} must be an integer >= 1") from None
    if n < 1:
        raise ConfigError(f"{where}: workers={workers!r} must be an integer >= 1")
    if scheduler and engine != "dask":
        raise ConfigError(f"{where}: scheduler= is for engine=dask")
    return n


#: how long a broken local pool's processes are waited for before their runs are judged
RECOVER_WAIT_S = 60.0


def _dask_executing(dask_worker) -> int:
    """On a dask worker (``Client.run``): the tasks it is executing."""
    return int(dask_worker.state.executing_count)


class Engine:
    """A context manager holding an Executor: ``with Engine(...) as eng: eng.executor``.

    ``slots`` is how many runs it executes at once (for bracketing); ``renew()`` replaces a
    broken local pool.
    """

    def __init__(self, engine: str = "local", workers: int = 2, scheduler: str = "",
                 where: str = "runner", launch=None):
        self.workers = check_engine(engine, workers, scheduler, where)
        self.launch = launch          # runs as MPI jobs (gridisc.campaign.launch), or None
        self.engine, self.scheduler, self.where = engine, scheduler, where
        self.executor: cf.Executor | None = None
        self._client = self._cluster = None

    def __enter__(self) -> "Engine":
        # multiprocessing's resource tracker (started with this interpreter's -W options)
        # removes the pool's semaphores when a killed campaign leaves them, and warns that it
        # did; the clean-up is right, the warning is not for the user
        if TRACKER_QUIET not in sys.warnoptions:
            sys.warnoptions.append(TRACKER_QUIET)
        if self.engine == "dask":
            self._open_dask()
        else:
            self.executor = self._local_pool()
        return self

    def _local_pool(self) -> cf.Executor:
        if self.workers == 1:
            return InlineExecutor()
        import multiprocessing as mp
        return cf.ProcessPoolExecutor(max_workers=self.workers,
                                      mp_context=mp.get_context("spawn"),
                                      initializer=worker_init)

    def _open_dask(self) -> None:
        try:
            from dask.distributed import Client, LocalCluster
            # the CLI logs at INFO; dask's start-up and shut-down chatter is not for the user
            logging.getLogger("distributed").setLevel(logging.ERROR)
        except ImportError:
            raise ConfigError(f'{self.where}: engine=dask needs dask.distributed, which is not '
                              f'installed: pip install -e ".[dask]"') from None
        if self.scheduler:
            # an address (tcp://host:8786), or the JSON file a scheduler writes (dask-mpi,
            # dask scheduler --scheduler-file)
            where = {"address": self.scheduler}
            if self.scheduler.endswith(".json"):
                if not Path(self.scheduler).is_file():
                    raise ConfigError(f"{self.where}: scheduler file {self.scheduler} does not "
                                      f"exist (start the scheduler first)")
                where = {"scheduler_file": self.scheduler}
            try:
                self._client = Client(**where, timeout=CONNECT_TIMEOUT_S)
            except Exception as exc:
                raise ConfigError(f"{self.where}: cannot reach the dask scheduler at "
                                  f"{self.scheduler} within {CONNECT_TIMEOUT_S:g} s "
                                  f"({_one_line(exc)})") from None
        else:
            self._cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1,
                                         processes=True, host="127.0.0.1",
                                         scheduler_kwargs={"dashboard": False},
                                         silence_logs=logging.ERROR)
            self._client = Client(self._cluster)
        self.executor = self._client.get_executor(pure=False)

    @property
    def slots(self) -> int:
        if self._client is not None:
            info = self._client.scheduler_info()
            n = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
            return max(1, n)
        return self.workers

    def describe(self) -> str:
        how = f", {self.launch.describe()}" if self.launch is not None else ""
        if self.engine == "dask":
            where = self.scheduler or "a local cluster"
            return f"dask ({where}, {self.slots} worker thread(s)){how}"
        return f"{self.workers} local worker(s){how}"

    def stop_runs(self) -> int:
        """SIGTERM to the local pool's workers (each run in flight stops after its step with
        a checkpoint; an idle worker ignores it); returns how many were sent. Dask's workers
        are not signalled (its tasks run in threads, which take no signals): the campaign
        cancels its futures instead (``run_specs``' stop), and a run in flight is not
        checkpointed (docs/sweeps.md, "Interrupted sweeps")."""
        n = 0
        for p in list((getattr(self.executor, "_processes", None) or {}).values()):
            try:
                os.kill(p.pid, signal.SIGTERM)
                n += 1
            except (ProcessLookupError, AttributeError, TypeError):
                pass
        return n

    def executing(self) -> int | None:
        """How many tasks dask's workers are executing now (their worker state's
        ``executing_count``), or None when that cannot be asked (a local pool, an old
        distributed, a scheduler that does not answer)."""
        if self._client is None:
            return None
        try:
            counts = self._client.run(_dask_executing, wait=True)
            return int(sum(counts.values()))
        except Exception:       # whatever the cluster does, the stop goes on with no count
            return None

    def renew(self, wait: float = 0.0) -> cf.Executor:
        """A fresh local pool for a broken one; ``wait``: up to that many seconds for the old
        pool's processes to exit, so that their runs' directories say how each ended (not
        the pool's own shutdown(wait=True): a worker whose result outgrows the pipe blocks
        its exit until someone reads it, and the pool's manager would join it for ever)."""
        if self.engine == "local":
            procs = list((getattr(self.executor, "_processes", None) or {}).values())
            self.executor.shutdown(wait=False, cancel_futures=True)   # a broken pool
            deadline = time.monotonic() + wait
            for p in procs:
                try:
                    p.join(max(0.0, deadline - time.monotonic()))
                except (AssertionError, ValueError, AttributeError):
                    pass                     # not a child process of ours, or closed
            self.executor = self._local_pool()
        return self.executor

    def __exit__(self, *exc) -> None:
        if self.executor is not None:
            try:
                self.executor.shutdown(wait=exc[0] is None, cancel_futures=True)
            except TypeError:          # dask's ClientExecutor: no cancel_futures
                self.executor.shutdown(wait=exc[0] is None)
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()


# ---------------------------------------------------------------------------------------------
# the campaign

class CampaignInterrupted(KeyboardInterrupt):
    """A campaign stopped by a signal: ``results`` in the order of its specs (the runs not
    finished have status ``interrupted``, with a checkpoint, or ``not run``)."""

    def __init__(self, message: str, results: list[RunResult]):
        super().__init__(message)
        self.results = results


def campaign_lock(root: Path, label: str) -> DirLock:
    """``with campaign_lock(root, label):`` a whole command's hold on ``root``'s campaign
    lock, from its first run to its last table and figure: a bracket's rounds call
    :func:`run_specs` one after another, and without it a second campaign could take the
    directory between two rounds, or after the runs while the tables were written (before
    2026-12-25). Re-entrant: :func:`run_specs` takes it again inside."""
    return DirLock(Path(root), CAMPAIGN_LOCK, what=f"{label} directory")


def run_specs(specs: list[RunSpec], root: Path, executor: cf.Executor | Engine, *,
              retries: int = 0, log: Callable[[str], None] = print, label: str = "runs",
              describe: str = "") -> list[RunResult]:
    """Run every spec not already finished under ``root``; results in the order of ``specs``.

    One progress line per finished run: done/total (reused runs count as done), its status,
    steps and time, the campaign's elapsed time and an ETA from the runs finished so far.
    Holds ``root``'s campaign lock; a signal stops it (:class:`CampaignInterrupted`, after the
    runs in flight have checkpointed).
    """
    from gridisc.engine.signals import SignalStop
    root = Path(root).resolve()
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{label}: {root} cannot be written: {exc.strerror}") from None
    with DirLock(root, CAMPAIGN_LOCK, what=f"{label} directory"), \
            SignalStop(what=f"the {label}", doing="waits for its runs in flight to save their "
                                                  "checkpoints", propagate=True) as stop:
        return _run_specs(specs, root, executor, retries, log, label, describe, stop)


def _run_specs(specs, root: Path, executor, retries, log, label, describe, stop):
    from gridisc.version import code_version
    engine = executor if isinstance(executor, Engine) else None
    ex = engine.executor if engine else executor
    launch = engine.launch if engine else None
    version = code_version()
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError("run specs must have distinct names")
    index: dict | None = None
    results: dict[str, RunResult] = {}
    todo: list[RunSpec] = []
    inputs = {s.name: inputs_digest(s.words) for s in specs}    # once per spec (it resolves)
    for s in specs:
        found = reusable(root / s.name, s.words, version, log, inputs[s.name])
        where = root / s.name
        if found is None:
            if index is None:
                index = _stamp_index(root)
            other = index.get(identity(s.words))
            if other is not None and other != where:
                found, where = reusable(other, s.words, version, log, inputs[s.name]), other
        if found is not None:
            results[s.name] = RunResult(s, "ok", found[0], None, str(where), found[1],
                                        reused=True)
        else:
            todo.append(s)
    total = len(specs)
    desc = describe or (engine.describe() if engine else type(ex).__name__)
    log(f"{label}: {total} runs, {total - len(todo)} reused (already on disk), {len(todo)} to "
        f"run on {desc}")
    other = _other_versions(root, todo, version, inputs)
    changed = other.pop("inputs", 0)
    if other:
        log(f"{label}: {sum(other.values())} of them finished on disk with another code "
            f"version ({', '.join(sorted(other))}; this is {version}): they run again, and "
            f"their outputs are replaced (another outdir= keeps them)")
    if changed:
        log(f"{label}: {changed} of them finished on disk from a config= file or a scene "
            f"module that has changed since: they run again, and their outputs are replaced "
            f"(another outdir= keeps them)")
    t0 = time.perf_counter()
    t_wall0 = time.time() - 1.0        # a run directory touched since then was begun here
    done, new_done = total - len(todo), 0
    attempts = {s.name: 0 for s in todo}
    pending: dict[cf.Future, RunSpec] = {}
    owner: dict[cf.Future, cf.Executor] = {}     # the pool each pending run went to
    free = {s.name: False for s in todo}        # taken again once after a broken pool
    dask_running: list = []     # at a dask stop: how many runs its workers were executing
    stopping: list[str] = []          # the signal that stops the campaign, once noted

    def submit(s: RunSpec) -> None:
        nonlocal ex
        if stop.signal or stopping:
            return
        attempts[s.name] += 1
        args = (execute, list(s.words), str(root / s.name), version)
        if launch is not None:          # else the call of every campaign before MPI sweeps
            args += (launch,)
        try:
            f = ex.submit(*args)
        except (cf.BrokenExecutor, RuntimeError):
            if engine is None:
                raise
            ex = engine.renew()
            f = ex.submit(*args)
        pending[f] = s
        owner[f] = ex
        # a run in this process (workers=1) has already ended: a signal it took stops the
        # campaign before the next one starts
        if f.done() and f.exception() is None and f.result()["status"] == "interrupted":
            stop_now(f"a run was {f.result()['error'] or 'interrupted'}")

    def stop_now(why: str) -> None:
        if stopping:
            return
        stopping.append(why)
        # dask: its runs in flight, asked before their futures are cancelled (a dask future
        # cancels whether or not its task runs, and the task runs on: before 2026-12-25 the
        # stop said "no run was in flight" while two ran on and wrote their directories)
        on_dask = engine is not None and engine.engine == "dask"
        executing = engine.executing() if on_dask else None
        if on_dask:
            dask_running.append(executing)
        running = [f for f in pending if not f.cancel()]
        for f in [f for f in pending if f.cancelled()]:
            del pending[f]
        sent = engine.stop_runs() if engine is not None else 0
        # a local pool has queued a few runs to its workers beyond those running, which it
        # cannot take back (each says "not run"): at most one run per worker is in flight
        # (before 2026-12-25 the count said 4 at most on 2 workers)
        n_flight = min(len(running), engine.workers) if engine is not None and \
            engine.engine == "local" else len(running)
        flight = (f"the runs in flight ({n_flight} at most) stop after their step with a "
                  f"checkpoint" + (f" (SIGTERM sent to {sent} worker(s))" if sent else "")
                  if running else "no run was in flight")
        if on_dask and executing != 0:
            flight = (f"{'any' if executing is None else executing} run(s) in flight on dask's "
                      f"workers cannot be stopped or checkpointed: cancelled, each may still "
                      f"finish and write its directory (a rerun reuses any that did; the "
                      f"others run again from their start)")
        log(f"{label}: {why}: no new run starts; {flight}; rerun the same command to "
            f"continue")

    def broken(f: cf.Future) -> bool:
        return (engine is not None and engine.engine == "local" and f.done()
                and not f.cancelled() and isinstance(f.exception(), cf.BrokenExecutor))

    def recover(why: str) -> None:
        """A local pool broken by a dead worker fails every run it held, those queued and
        the other worker's too: a fresh pool takes again each run that had not started
        here (no directory, or none touched since the campaign began) or that stopped
        with a summary (the other workers' runs, stopped by the pool's SIGTERM with a
        checkpoint), without counting an attempt, once per run (a second time it is a
        failed attempt: a pool broken again and again before any run begins, as by a worker
        that dies starting up, must not resubmit for ever); the run the dead worker held
        (begun here, no summary: its attempt removes the old one) is the failed row, which
        retries= resubmits. Before 2026-12-25 every unfinished run became a failed row."""
        nonlocal ex
        held = [(g, s) for g, s in list(pending.items()) if broken(g) or g.cancelled()]
        if any(owner.get(g) is ex for g, _ in held):
            # (a pool submit() already replaced is not renewed again: that would cancel
            # the fresh pool's runs)
            ex = engine.renew(wait=RECOVER_WAIT_S)
        for g, _ in held:
            del pending[g]
            owner.pop(g, None)
        lost = []
        for g, s in held:
            out_dir = root / s.name
            begun = out_dir.is_dir() and out_dir.stat().st_mtime >= t_wall0
            # once per run without an attempt: a pool that breaks again and again before
            # any run begins (a worker that dies starting up) must not resubmit for ever
            if ((out_dir / "summary.json").exists() or not begun or g.cancelled()) and \
                    not free[s.name]:
                free[s.name] = True
                attempts[s.name] -= 1           # taken again: no attempt of its own
                submit(s)
            else:
                lost.append(s)
        for s in lost:
            finish(s, {"status": "failed", "summary": None, "elapsed_s": math.nan,
                       "error": f"worker lost: {why}"})

    def collect(f: cf.Future) -> None:
        """A finished run: its result, a retry, or a stop; one progress line."""
        if broken(f) or (f.cancelled() and not stopping):    # (a renewed pool's queue)
            recover(_one_line(f.exception()) if broken(f) else "its pool was renewed")
            return
        s = pending.pop(f)
        owner.pop(f, None)
        try:
            out = f.result()
        except Exception as exc:      # the worker died (dask gave up)
            out = {"status": "failed", "summary": None, "elapsed_s": math.nan,
                   "error": f"worker lost: {_one_line(exc)}"}
        finish(s, out)

    def finish(s: RunSpec, out: dict) -> None:
        nonlocal done, new_done
        if out["status"] in ("interrupted", "not run"):
            stop_now(f"a run was {out['error'] or 'interrupted'}")
        elif out["status"] != "ok" and attempts[s.name] <= retries and not stopping:
            log(f"  {s.name}: failed ({out['error']}); retry {attempts[s.name]}/{retries}")
            submit(s)
            return
        r = RunResult(s, out["status"], out["summary"], out["error"], str(root / s.name),
                      out["elapsed_s"], attempts=attempts[s.name])
        results[s.name] = r
        done += 1
        new_done += 1
        el = time.perf_counter() - t0
        eta = el / new_done * (total - done)
        # the run's own wall time (the table's wall_time_s: its steps and outputs; of its
        # last part, for a run continued from a checkpoint) and the whole call's, set-up
        # and compilation included (before 2026-12-25 only the second, unlabelled: 7.64 s
        # on a line against 0.0088 s in the table)
        what = (f"{r.summary['steps']} steps, {r.summary.get('wall_time_s', math.nan):.3g} s "
                f"run time, {r.elapsed_s:.2f} s with its set-up" if r.ok
                else f"{r.status.upper()}: {r.error}")
        if r.ok and r.summary.get("stopped_early"):
            what += f", stopped early at t={r.summary.get('t', float('nan')):.6g}"
        log(f"  [{done}/{total}] {s.name}: {what}  (elapsed {fmt_time(el)}, "
            f"ETA {fmt_time(eta)})")

    inline = isinstance(ex, InlineExecutor)
    for s in todo:
        submit(s)
        # a run in this process (workers=1) has ended inside submit: its line now, not
        # after the last run's (before 2026-12-25 every line of a workers=1 campaign came at
        # its end, each with the whole campaign's elapsed time)
        for f in [f for f in pending if f.done()] if inline else ():
            if f in pending:
                collect(f)
    while pending:
        finished, _ = cf.wait(list(pending), timeout=0.25, return_when=cf.FIRST_COMPLETED)
        if stop.signal:
            stop_now(f"stopped by {stop.signal}")
        for f in finished:
            if f in pending:
                collect(f)
    if stop.signal:
        stop_now(f"stopped by {stop.signal}")
    if not stopping or all(results.get(s.name) and results[s.name].ok for s in specs):
        if stopping:
            log(f"{label}: every run had finished when it was {stopping[0]}")
        return [results[s.name] for s in specs]
    out = [results.get(s.name) or RunResult(s, "not run", None, "the campaign was stopped",
                                            str(root / s.name), math.nan) for s in specs]
    # the runs the stop took back before they started have no line of their own (the pool's
    # queued ones have one, NOT RUN): one line names them, so that the lines list every run
    # the table marks (an audit found three of four not-run runs unsaid, 2026-12-25)
    unsaid = [s.name for s in specs if s.name not in results]
    if unsaid:
        # a dask future cancels whether or not its task runs: those dask's workers were
        # executing are among these, and may still finish (the stop's line says so too)
        ran = dask_running[0] if dask_running else 0
        why = ("not started before the stop" if ran == 0 else
               f"cancelled by the stop; {'some' if ran is None else ran} of them were "
               f"running on dask's workers and may still finish")
        log(f"  NOT RUN ({why}): {', '.join(unsaid)}")
    n_ok = sum(r.ok for r in out)
    n_int = sum(r.status == "interrupted" for r in out)
    # "<label> stopped by SIGTERM: ..." or "<label> stopped (a run was ...): ..." (before
    # 2026-12-25 the second read "sweep a run was stopped by ...")
    why = stopping[0] if stopping[0].startswith("stopped by") else f"stopped ({stopping[0]})"
    raise CampaignInterrupted(
        f"{label} {why}: {n_ok} of {len(out)} runs done, {n_int} stopped with a "
        f"checkpoint, {len(out) - n_ok - n_int} not finished; rerun the same command to "
        f"continue (finished runs are reused, stopped ones continue from their checkpoints)",
        out)
