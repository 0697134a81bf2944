"""The run specs of a sweep: its words parsed (the swept keys, the bracket, the common
words), the product of values, one :class:`~gridisc.campaign.runner.RunSpec` per point with
a stable name, their validation before anything runs, and the results table.

Both :mod:`gridisc.campaign.sweep` and :mod:`gridisc.campaign.bracket` build on it."""
from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import re
from pathlib import Path
from typing import Any

from gridisc.errors import ConfigError, OutputError
from gridisc.campaign.runner import (WALL_CLOCK, RunResult, RunSpec, check_engine, identity,
                                     read_stamp)
from gridisc.config.words import parse_bracket, split_list, split_words

W = "sweep"
OWN = {"outdir": "", "engine": "local", "workers": "2", "scheduler": "", "retries": "0",
       "tol": "", "predicate": "fragmented", "x": "", "per_round": "1", "ranks": "1",
       "launcher": ""}
BRACKET_ONLY = ("tol", "predicate", "x", "per_round")
RESERVED = ("run.outdir", "overwrite", "run.overwrite", "restart", "run.restart")
_NOT_THE_RUN = ("run.outdir", *WALL_CLOCK)     # keys that do not tell two runs apart


def parse(argv: list[str]) -> dict[str, Any]:
    """The sweep's words: its own keys, the swept keys (in order), the bracket, the rest."""
    own = dict(OWN)
    given: set[str] = set()
    swept: dict[str, list[str]] = {}
    common: list[str] = []
    bracket: tuple[str, float, float] | None = None
    for k, v in split_words(argv, where=W):
        if k in OWN:
            own[k] = v
            given.add(k)
            continue
        if k in RESERVED:
            raise ConfigError(f"sweep: {k}= is set by the sweep for each run (every run writes "
                              f"<outdir>/runs/<name>/); leave it out")
        if k == "config":
            common.append(f"config={Path(v).expanduser().resolve()}")
            continue
        b = parse_bracket(v, k, where=W)
        if b is not None:
            if bracket is not None:
                raise ConfigError(f"sweep: only one key can be a bracket ({bracket[0]} and {k})")
            bracket = (k, *b)
            continue
        items = split_list(v, k, where=W, allow_empty=True)
        if len(items) > 1:
            if len(set(items)) != len(items):
                raise ConfigError(f"sweep: {k}={v} lists a value twice")
            swept[k] = items
        else:
            common.append(f"{k}={v}")
    if not own["outdir"]:
        raise ConfigError("sweep: give outdir=DIR, the sweep's directory (rerun with the same "
                          "one to resume or extend it)")
    workers = check_engine(own["engine"], own["workers"], own["scheduler"], W)
    from gridisc.campaign.launch import parse_launch
    launch = parse_launch(own["ranks"], own["launcher"] if "launcher" in given else None, W)
    try:
        retries = int(own["retries"])
    except ValueError:
        retries = -1
    if retries < 0:
        raise ConfigError(f"sweep: retries={own['retries']!r} must be an integer >= 0")
    if bracket is not None:
        check_bracket_key(bracket, common + [f"{k}={v[0]}" for k, v in swept.items()])
    tol, per_round = None, 1
    if bracket is None:
        extra = sorted(k for k in BRACKET_ONLY if k in given)
        if extra:
            raise ConfigError(f"sweep: {', '.join(extra)}= only go with a key=bracket(lo,hi)")
    else:
        try:
            tol = float(own["tol"])
        except ValueError:
            raise ConfigError("sweep: a bracket needs tol=, a number > 0 (the width to find "
                              "the boundary to)") from None
        if not (tol > 0 and math.isfinite(tol)):
            raise ConfigError(f"sweep: tol={own['tol']} must be a number > 0")
        per_round = parse_per_round(own["per_round"], W)
        if own["x"] and own["x"] not in swept:
            raise ConfigError(f"sweep: x={own['x']} is not a swept key "
                              f"({', '.join(swept) or 'none'})")
    return {"outdir": Path(own["outdir"]).expanduser().resolve(), "engine": own["engine"],
            "workers": workers, "scheduler": own["scheduler"], "retries": retries,
            "swept": swept, "common": common, "bracket": bracket, "tol": tol,
            "predicate": own["predicate"], "x": own["x"], "per_round": per_round,
            "launch": launch,
            "workers_given": "workers" in given, "argv": list(argv)}


def parse_per_round(v: str, where: str) -> int:
    """``per_round=K``: how many values each round puts inside every active bracket (an
    integer >= 1; 1 is bisection). A key of the sweep's answer, not of its speed: the values
    run, and so the brackets, depend on it and on nothing else (never on the workers)."""
    try:
        k = int(v)
    except ValueError:
        k = 0
    if k < 1:
        raise ConfigError(f"{where}: per_round={v!r} must be an integer >= 1 (the values put "
                          f"inside each bracket per round; 1 is bisection)")
    return k


def canonical(words: list[str]) -> tuple[str, ...]:
    """A run's words in one order (config files in their order first, then sorted), so the
    same run is recognised however the command line was ordered."""
    cfg = [w for w in words if w.startswith("config=")]
    return tuple(cfg + sorted(w for w in words if not w.startswith("config=")))


def run_name(assign: dict[str, str], words: tuple[str, ...]) -> str:
    """A readable directory name from the swept values, plus a hash of the words that make
    the run (:func:`gridisc.campaign.runner.identity`: not the wall-clock ones, so a rerun
    with another ``threads=`` finds its runs): two different runs never share a directory."""
    readable = "_".join(f"{k}{v}" for k, v in assign.items()) or "run"
    readable = re.sub(r"[^A-Za-z0-9.+-]+", "-", readable)[:80]
    h = hashlib.sha1("\0".join(identity(words)).encode()).hexdigest()[:8]
    return f"{readable}-{h}"


def make_spec(opts, assign: dict[str, str]) -> RunSpec:
    words = canonical(opts["common"] + [f"{k}={v}" for k, v in assign.items()])
    return RunSpec(run_name(assign, words), words)


def validate(opts, specs: list[RunSpec]) -> None:
    """Resolve every run's configuration before any runs: a bad key or value is a one-line
    error naming the run. On the local engine each run is also checked against this machine
    (its threads and its memory), as the run itself would check it when it starts; a Dask
    worker may be another machine, so there the run checks for itself."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.memory import check_memory
    from gridisc.engine.threads import check_threads
    same: dict[str, str] = {}
    for s in specs:
        try:
            cfg = resolve(parse_argv([*s.words, f"outdir={opts['outdir'] / 'runs' / s.name}"]))
            if opts.get("engine", "local") == "local":
                check_threads(cfg.run.threads)
                check_memory(cfg)
        except ConfigError as exc:
            raise ConfigError(f"sweep ({s.name.rsplit('-', 1)[0]}): {exc}") from None
        if opts.get("bracket") is not None:
            check_predicate(opts["predicate"], cfg)
        # two values that resolve alike (q=0,0.0; seed=1,01) are one run twice
        # (nor do two that differ only in a wall-clock key: threads=1,2 is one run's answer)
        values = {sec: {k: v["value"] if isinstance(v, dict) and "value" in v else v
                        for k, v in keys.items() if f"{sec}.{k}" not in _NOT_THE_RUN}
                  for sec, keys in json.loads(cfg.to_json())["config"].items()}
        key = json.dumps(values, sort_keys=True)
        if key in same:
            raise ConfigError(f"sweep: the runs {same[key].rsplit('-', 1)[0]} and "
                              f"{s.name.rsplit('-', 1)[0]} are one run (their values resolve "
                              f"to the same configuration, the wall-clock keys "
                              f"{', '.join(WALL_CLOCK)} aside: they never change a run's "
                              f"outputs); list each value once")
        same[key] = s.name
    if opts.get("launch") is not None:
        check_launch(opts, specs)


def check_predicate(predicate: str, cfg) -> None:
    """A bracket's ``predicate=`` is one of the boolean results the scene declares for this
    run's configuration (``VERDICTS``), refused before any run starts: a misspelt one cost a
    whole first round before 2026-12-25, when it was first looked for in the round's
    results. A scene that declares none is still checked on those results
    (:func:`gridisc.campaign.bracket.outcome`)."""
    import difflib
    from gridisc.scene import loader
    names = loader.get(cfg.problem).verdicts_for(cfg.get(cfg.problem))
    if names is None or predicate in names:
        return
    close = difflib.get_close_matches(predicate, list(names), n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    raise ConfigError(f"sweep: predicate={predicate}: problem {cfg.problem} has no such boolean "
                      f"result{hint}; a bracket can take "
                      f"{', '.join(names) if names else 'none of its results (it has no boolean one)'}")


def check_launch(opts, specs: list[RunSpec]) -> None:
    """Runs launched as MPI jobs (``ranks=K``): each run decomposes on K ranks; the launcher
    works (:func:`gridisc.campaign.launch.check_launcher`); and on this machine (the local
    engine, or dask's local cluster) ``workers x ranks x run.threads`` fits the cores. Without
    ``workers=``, the local engine takes as many workers as fit (at least 1)."""
    from gridisc.campaign.launch import capacity, check_capacity, check_launcher
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.decomposed import check_decomposable
    from gridisc.engine.mpi import MIN_ROWS
    from gridisc.scene import loader as problems
    launch = opts["launch"]
    for s in specs:
        cfg = resolve(parse_argv([*s.words, f"outdir={opts['outdir'] / 'runs' / s.name}"]))
        try:
            check_decomposable(cfg, problems.get(cfg.problem), launch.ranks)
            if cfg.grid.nr < MIN_ROWS * launch.ranks:
                raise ConfigError(f"grid.nr={cfg.grid.nr} on {launch.ranks} MPI ranks leaves "
                                  f"fewer than {MIN_ROWS} rings per rank: use at most "
                                  f"{cfg.grid.nr // MIN_ROWS} ranks or raise grid.nr")
        except ConfigError as exc:
            raise ConfigError(f"sweep ({s.name.rsplit('-', 1)[0]}, ranks={launch.ranks}): "
                              f"{exc}") from None
    here = opts.get("engine", "local") == "local" or not opts.get("scheduler")
    check_launcher(launch, W, local=here)
    if not here:                  # a dask cluster's workers: their machines, not this one
        return
    threads = max(threads_of(s.words) for s in specs)
    if opts["engine"] == "local" and not opts.get("workers_given"):
        top, _ = capacity(launch)
        if top is not None:
            opts["workers"] = max(1, top // (launch.ranks * threads))
    slots = opts["workers"] if opts["engine"] == "dask" else min(opts["workers"], len(specs))
    check_capacity(launch, slots, threads, W)


def check_bracket_key(bracket: tuple[str, float, float], words: list[str]) -> None:
    """``key=bracket(lo,hi)`` narrows a real interval: the key must be a float key (an int
    key such as grid.nr is swept as a list). Its type is read from the configuration of
    ``words`` (the common words and the first value of every swept key); if they do not
    resolve, the run's own error follows in :func:`validate`."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import key_type, resolve
    key, lo, hi = bracket
    try:
        full, typ = key_type(resolve(parse_argv(words)), key)
    except ConfigError:
        return
    if typ is not float:
        name = getattr(typ, "__name__", str(typ))
        raise ConfigError(f"sweep: {key}=bracket({lo:g},{hi:g}): bracketing is for float "
                          f"keys, and {full} is {'an' if name[0] in 'aeiou' else 'a'} {name}; "
                          f"sweep it as a list ({key}=a,b,c)")


def grid(opts) -> list[dict[str, str]]:
    keys = list(opts["swept"])
    return [dict(zip(keys, vals)) for vals in itertools.product(*opts["swept"].values())]


def scalar(v: Any) -> bool:
    return isinstance(v, (bool, int, float, str)) or v is None


def result_columns(problem_name: str, results: list[RunResult]) -> list[str]:
    """The scene's ``TABLE_COLUMNS`` if it names them, else every scalar result (in order)."""
    from gridisc.scene import loader as problems
    try:
        named = getattr(problems.get(problem_name).module, "TABLE_COLUMNS", None)
    except ConfigError:
        named = None
    if named:
        return list(named)
    cols: list[str] = []
    for r in results:
        for k, v in ((r.summary or {}).get("results") or {}).items():
            if scalar(v) and k not in cols:
                cols.append(k)
    return cols


def threads_of(words) -> int:
    """run.threads of the run these words make, as its configuration resolves it (a
    ``config=`` file's ``[run] threads`` included: before 2026-12-25 only the words were
    read, so such a run's cpu_hours and the cores check counted one thread). Resolved each
    time (about 2.5 ms): a file edited meanwhile is read as it is now."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    try:
        return int(resolve(parse_argv(list(words))).run.threads)
    except (ConfigError, ValueError, TypeError, OSError):
        pass                      # the run's own error says why; count the words' value
    for w in words:
        k, v = w.split("=", 1)
        if k in ("threads", "run.threads"):
            try:
                return int(v)
            except ValueError:
                return 1
    return 1


def made_with(r: RunResult) -> tuple[str, ...]:
    """The words a run was made with: its stamp's (a finished run reused by a campaign whose
    wall-clock words differ, ``threads=`` say), else the spec's."""
    words = read_stamp(r.outdir).get("words") if r.outdir else None
    return tuple(words) if isinstance(words, list) else tuple(r.spec.words)


def cpu_seconds(r: RunResult) -> float:
    """The run's elapsed time times the cores it held: run.threads of the words it was made
    with (:func:`made_with`), times its MPI ranks (as its summary says; 1 without one)."""
    ranks = (r.summary or {}).get("ranks", 1)
    return r.elapsed_s * threads_of(made_with(r)) * (ranks if isinstance(ranks, int) else 1)


def table(assigns: list[dict[str, str]], results: list[RunResult], cols: list[str]):
    rows = []
    for a, r in zip(assigns, results):
        res = (r.summary or {}).get("results") or {}
        row: dict[str, Any] = dict(a)
        for c in cols:
            v = res.get(c, "")
            row[c] = v if scalar(v) else ""
        # what the run's verdict says of itself (every ``*_note`` its results carry and the
        # columns do not show), so that a row whose scene names its columns keeps its
        # caveats (before 2026-12-25 a fragmentation row dropped them)
        row["notes"] = " | ".join(f"{k}: {v}" for k, v in res.items()
                                  if k.endswith("_note") and k not in cols and v)
        s = r.summary or {}
        # where the run ended and why before its tmax: a run that stopped early (a collapse
        # under run.dt_floor, a scene's stop_on_fragment) has status ok and its results at
        # that t, which the row says (before 2026-12-25 it read as a run to tmax)
        row.update({"status": r.status, "error": r.error or "", "t": s.get("t", ""),
                    "stopped_early": s.get("stopped_early") or "", "steps": s.get("steps", ""),
                    "wall_time_s": s.get("wall_time_s", ""), "elapsed_s": r.elapsed_s,
                    "cpu_hours": cpu_seconds(r) / 3600,
                    "run": Path(r.outdir).name})
        rows.append(row)
    return rows


def run_table(opts, assigns: list[dict[str, str]], results: list[RunResult]) -> list[dict]:
    """table.csv's rows: one per run, its swept values, the scene's scalar results, and the
    run's status and cost (:func:`table` with the scene's :func:`result_columns`)."""
    return table(assigns, results, result_columns(problem_of(opts), results))


def write_partial(files, log, who: str = "sweep") -> list[str]:
    """After a stop: each of ``files`` ((path, rows) pairs, ``rows`` a callable) written as a
    CSV in turn and said on one line; a failed one is said and the next is tried, so that
    the stop stays the command's exit status (130). Returns the names of those written (the
    ones a record beside them describes)."""
    from gridisc.errors import GridiscError
    written = []
    for path, rows in files:
        try:
            write_csv(path, rows(), who=who)
            log(f"{path.name}: {path} (partial: the {who} was stopped)")
            written.append(path.name)
        except GridiscError as exc:
            log(f"{who}: the partial {path.name} was not written: {exc}")
    return written


def csv_text(rows: list[dict]) -> str:
    """``rows`` as CSV: every key of every row a column, in order of first appearance."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


def write_csv(path: Path, rows: list[dict], who: str = "sweep") -> None:
    """``rows`` as a CSV file at ``path`` (every key of every row a column, in order of first
    appearance), written atomically. A failed write (disk full) is one
    :class:`~gridisc.errors.OutputError` that leaves no temporary file and the old file, if
    any, as it was; the runs the table describes are untouched, so the same command writes it
    again (reusing them)."""
    from gridisc.io.files import atomic_write_text
    try:
        atomic_write_text(path, csv_text(rows))
    except OutputError as exc:
        raise OutputError(f"{who}: {exc}; the runs are kept in {path.parent / 'runs'}: "
                          f"rerun the same command to write {path.name} (it reuses them)") \
            from None


def command(opts) -> str:
    """The command line that made (and, rerun, resumes) the sweep."""
    import shlex
    return "python -m gridisc sweep " + shlex.join(opts["argv"])


def write_record(opts, status: str, files: list[str], log, failed: int = 0) -> None:
    """``<outdir>/sweep.json``, written beside each table (the partial ones too): the code
    version, the command and its words as parsed (the swept values, the bracket, ``tol``,
    ``predicate``, ``per_round``, the words common to every run), the wall-clock settings
    (engine, workers, retries, ranks: they change how the runs are computed, never the
    tables), the sweep's ``status`` (``complete``, or ``stopped`` with partial tables) and
    the files the record describes. Before 2026-12-25 the tables and the figure carried no
    code version and no settings; only the runs' own stamps did. A failed write is said and
    leaves the tables, so a stop stays the command's exit status."""
    import time
    from gridisc.errors import GridiscError
    from gridisc.io.files import atomic_write_text
    from gridisc.version import code_version
    b = opts["bracket"]
    rec = {"gridisc_version": code_version(), "command": command(opts),
           "words": list(opts["argv"]), "status": status, "failed_runs": failed,
           "files": list(files), "swept": opts["swept"],
           "bracket": None if b is None else {"key": b[0], "lo": b[1], "hi": b[2],
                                              "tol": opts["tol"],
                                              "predicate": opts["predicate"],
                                              "per_round": opts["per_round"]},
           "common": list(opts["common"]),
           "wall_clock": {"engine": opts["engine"], "workers": opts["workers"],
                          "scheduler": opts["scheduler"], "retries": opts["retries"],
                          "ranks": 1 if opts["launch"] is None else opts["launch"].ranks,
                          "launcher": None if opts["launch"] is None
                          else opts["launch"].launcher},
           "written": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    path = opts["outdir"] / "sweep.json"
    try:
        atomic_write_text(path, json.dumps(rec, indent=1, default=str) + "\n")
    except GridiscError as exc:
        log(f"sweep: {path.name} was not written: {exc}")


def problem_of(opts) -> str:
    """The scene (the first one, if problem= is swept)."""
    from gridisc.config.schema import Run
    for k in ("problem", "run.problem"):
        if k in opts["swept"]:
            return opts["swept"][k][0]
    for w in opts["common"]:
        k, v = w.split("=", 1)
        if k in ("problem", "run.problem"):
            return v
    return Run.problem
