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

Engines (:class:`Engine`): ``local`` (a process pool with ``workers`` processes; 1 runs in this
process) and ``dask`` (a ``dask.distributed`` client: ``scheduler=ADDRESS``, or
``scheduler=FILE.json``, the file a scheduler writes, for an existing cluster; else a
``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1).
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
import time
from pathlib import Path
from typing import Any, Callable

from gridisc.errors import ConfigError

STAMP = "run_stamp.json"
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


def execute(words: list[str], outdir: str, version: str) -> dict:
    """Run one spec in a worker: the run's directory is written here, the result returned."""
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    import gridisc
    here = gridisc.code_version()
    if here != version:
        return {"status": "failed", "summary": None, "elapsed_s": 0.0,
                "error": f"this worker runs gridisc {here}, the campaign {version}: install "
                         f"the same code on every worker"}
    out = Path(outdir)
    (out / STAMP).unlink(missing_ok=True)        # a rerun in progress never looks finished
    t0 = time.perf_counter()
    wall0 = time.time()
    try:
        summary = gridisc.run([*words, f"outdir={outdir}", "overwrite=true"])
    except Exception as exc:                    # recorded as a failed run; the campaign goes on
        summary = None
        try:
            s = json.loads((out / "summary.json").read_text())
            if (out / "summary.json").stat().st_mtime >= wall0 - 1:
                summary = s
        except (OSError, ValueError):
            pass
        return {"status": "failed", "summary": summary, "error": _one_line(exc),
                "elapsed_s": time.perf_counter() - t0}
    elapsed = time.perf_counter() - t0
    from gridisc.io.files import atomic_write_text
    atomic_write_text(out / STAMP, json.dumps({"words": list(words), "gridisc_version": version,
                                                "elapsed_s": elapsed}) + "\n")
    return {"status": "ok", "summary": summary, "error": None, "elapsed_s": elapsed}


def reusable(run_dir: Path, words, version: str) -> tuple[dict, float] | None:
    """(summary, elapsed_s) of a finished run made by the same words and code version."""
    try:
        stamp = json.loads((run_dir / STAMP).read_text())
        summary = json.loads((run_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    if stamp.get("words") != list(words) or stamp.get("gridisc_version") != version or \
            summary.get("status") != "ok":
        return None
    return summary, float(stamp.get("elapsed_s", math.nan))


def _stamp_index(root: Path) -> dict[tuple[str, ...], Path]:
    """Every stamped run directory under root, by its words (to reuse a run made under
    another name, e.g. when a key that was fixed becomes swept)."""
    out: dict[tuple[str, ...], Path] = {}
    for p in sorted(root.glob(f"*/{STAMP}")):
        try:
            out.setdefault(tuple(json.loads(p.read_text()).get("words", ())), p.parent)
        except (OSError, ValueError, TypeError):
            continue
    return out


def fmt_time(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    if s < 60:
        return f"{s:.0f}s"
    if s < 3600:
        return f"{int(s // 60)}m{int(s % 60):02d}s"
    return f"{int(s // 3600)}h{int(s % 3600 // 60):02d}m"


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


class Engine:
    """A context manager holding an Executor: ``with Engine(...) as eng: eng.executor``.

    ``slots`` is how many runs it executes at once (for bracketing); ``renew()`` replaces a
    broken local pool.
    """

    def __init__(self, engine: str = "local", workers: int = 2, scheduler: str = "",
                 where: str = "runner"):
        self.workers = check_engine(engine, workers, scheduler, where)
        self.engine, self.scheduler, self.where = engine, scheduler, where
        self.executor: cf.Executor | None = None
        self._client = self._cluster = None

    def __enter__(self) -> "Engine":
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
                                      mp_context=mp.get_context("spawn"))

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
        if self.engine == "dask":
            where = self.scheduler or "a local cluster"
            return f"dask ({where}, {self.slots} worker thread(s))"
        return f"{self.workers} local worker(s)"

    def renew(self) -> cf.Executor:
        if self.engine == "local":
            self.executor.shutdown(wait=False, cancel_futures=True)   # a broken pool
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

def run_specs(specs: list[RunSpec], root: Path, executor: cf.Executor | Engine, *,
              retries: int = 0, log: Callable[[str], None] = print, label: str = "runs",
              describe: str = "") -> list[RunResult]:
    """Run every spec not already finished under ``root``; results in the order of ``specs``.

    One progress line per finished run: done/total (reused runs count as done), its status,
    steps and time, the campaign's elapsed time and an ETA from the runs finished so far.
    """
    from gridisc.version import code_version
    engine = executor if isinstance(executor, Engine) else None
    ex = engine.executor if engine else executor
    root = Path(root).resolve()
    root.mkdir(parents=True, exist_ok=True)
    version = code_version()
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError("run specs must have distinct names")
    index: dict | None = None
    results: dict[str, RunResult] = {}
    todo: list[RunSpec] = []
    for s in specs:
        found = reusable(root / s.name, s.words, version)
        where = root / s.name
        if found is None:
            if index is None:
                index = _stamp_index(root)
            other = index.get(tuple(s.words))
            if other is not None:
                found, where = reusable(other, s.words, version), other
        if found is not None:
            results[s.name] = RunResult(s, "ok", found[0], None, str(where), found[1],
                                        reused=True)
        else:
            todo.append(s)
    total = len(specs)
    desc = describe or (engine.describe() if engine else type(ex).__name__)
    log(f"{label}: {total} runs, {total - len(todo)} reused (already on disk), {len(todo)} to "
        f"run on {desc}")
    t0 = time.perf_counter()
    done, new_done = total - len(todo), 0
    attempts = {s.name: 0 for s in todo}
    pending: dict[cf.Future, RunSpec] = {}

    def submit(s: RunSpec) -> None:
        nonlocal ex
        attempts[s.name] += 1
        args = (execute, list(s.words), str(root / s.name), version)
        try:
            pending[ex.submit(*args)] = s
        except (cf.BrokenExecutor, RuntimeError):
            if engine is None:
                raise
            ex = engine.renew()
            pending[ex.submit(*args)] = s

    for s in todo:
        submit(s)
    while pending:
        finished, _ = cf.wait(list(pending), return_when=cf.FIRST_COMPLETED)
        for f in finished:
            s = pending.pop(f)
            try:
                out = f.result()
            except Exception as exc:      # the worker died (pool broken, dask gave up)
                out = {"status": "failed", "summary": None, "elapsed_s": math.nan,
                       "error": f"worker lost: {_one_line(exc)}"}
            if out["status"] != "ok" and attempts[s.name] <= retries:
                log(f"  {s.name}: failed ({out['error']}); retry {attempts[s.name]}/{retries}")
                submit(s)
                continue
            r = RunResult(s, out["status"], out["summary"], out["error"], str(root / s.name),
                          out["elapsed_s"], attempts=attempts[s.name])
            results[s.name] = r
            done += 1
            new_done += 1
            el = time.perf_counter() - t0
            eta = el / new_done * (total - done)
            what = (f"{r.summary['steps']} steps, {r.elapsed_s:.2f} s" if r.ok
                    else f"FAILED: {r.error}")
            log(f"  [{done}/{total}] {s.name}: {what}  (elapsed {fmt_time(el)}, "
                f"ETA {fmt_time(eta)})")
    return [results[s.name] for s in specs]
