"""``python -m gridisc study entropy``: Rice et al. (2014) Sect. 4 reproduced and priced.

Runs the ``linear`` and ``shock`` scenes over a grid of q and nr with the ZEUS solver, the
HLLC reference at each nr (and a finer one), and the ``riemann`` Sod tube against its exact
solution; writes one CSV row per run, the figures and a report that checks the paper's claims
against the measured numbers. Runs go to ``<outdir>/runs/<name>/``; a finished run made by the
same command words and the same code version is not run again, so a study can be resumed or
extended (and a code change reruns everything). The runs go through :mod:`gridisc.campaign.runner`
(``engine=local workers=N`` or ``engine=dask``; ``retries=`` reruns a failed run).

    python -m gridisc study entropy                                   # the full default study
    python -m gridisc study entropy q=0,0.5,1.41 nr=100,1000 solvers=zeus,hllc outdir=studies/x
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any

from gridisc.errors import ConfigError
from gridisc.campaign.runner import Engine, RunSpec, check_engine, run_specs
from gridisc.config.words import convert_list, first_repeat, parse_words, split_list

DEFAULTS = {
    "q": "0,0.25,0.5,0.75,1,1.41,2,2.41,3",
    "nr": "100,300,1000,3000,10000",
    "hllc_nr": "",                 # empty: the nr list plus 30000
    "solvers": "zeus,hllc",
    "problems": "linear,shock,riemann",
    "riemann_nr": "100,300,1000,3000",
    "cfl": "",                     # empty: the runs' own run.cfl default (0.5)
    "workers": "2",
    "engine": "local",             # or dask (see docs/sweeps.md)
    "scheduler": "",
    "retries": "0",
    "outdir": "studies/entropy",
}
KEYS = tuple(DEFAULTS)


def parse(argv: list[str]) -> dict[str, Any]:
    W = "study entropy"
    opts = parse_words(argv, DEFAULTS, where=W)

    def once(key, vals):
        # a value twice (q=0.5,0.5, nr=100,100.0) is no second run: one line, as the sweep's
        v = first_repeat(vals)
        if v is not None:
            shown = f"{v:g}" if isinstance(v, float) else f"{v}"
            raise ConfigError(f"study entropy: {key}={opts[key]} lists a value twice "
                              f"({shown})")
        return vals

    def floats(key, allow_empty=False):
        vals = convert_list(opts[key], key, float, "numbers", where=W, allow_empty=allow_empty)
        if any(not (v >= 0 and math.isfinite(v)) for v in vals):
            raise ConfigError(f"study entropy: {key} values must be finite numbers >= 0")
        return once(key, vals)

    def ints(key, allow_empty=False):
        vals = floats(key, allow_empty)
        if any(v != int(v) or v < 4 for v in vals):
            raise ConfigError(f"study entropy: {key} values must be integers >= 4")
        return [int(v) for v in vals]

    out = {"q": floats("q"), "nr": ints("nr"), "riemann_nr": ints("riemann_nr"),
           "solvers": once("solvers", split_list(opts["solvers"], "solvers", where=W)),
           "problems": once("problems", split_list(opts["problems"], "problems", where=W)),
           "outdir": Path(opts["outdir"])}
    out["hllc_nr"] = ints("hllc_nr", True) or sorted(set(out["nr"]) | {30000})
    out["cfl"] = _cfl(opts["cfl"])
    for s in out["solvers"]:
        if s not in ("zeus", "hllc"):
            raise ConfigError(f"study entropy: unknown solver {s!r}; use zeus, hllc")
    for p in out["problems"]:
        if p not in ("linear", "shock", "riemann"):
            raise ConfigError(f"study entropy: unknown problem {p!r}; use linear, shock, riemann")
    out["workers"] = check_engine(opts["engine"], opts["workers"], opts["scheduler"], W)
    out["engine"], out["scheduler"] = opts["engine"], opts["scheduler"]
    try:
        out["retries"] = int(opts["retries"])
    except ValueError:
        out["retries"] = -1
    if out["retries"] < 0:
        raise ConfigError(f"study entropy: retries={opts['retries']!r} must be an integer >= 0")
    return out


def default_cfl() -> float:
    """The runs' own Courant number when the study gives none (``run.cfl``'s default)."""
    from gridisc.config.schema import Run
    return float(Run.cfl)


def _cfl(v: str) -> float:
    """``cfl=C``: every run's run.cfl (ZEUS and HLLC alike), a number in (0, 1]. At q < 1
    the shock's heating depends on it (docs/entropy_study.md, "The time step at q < 1"), so
    the study and its table record it (before 2026-12-25 it was not a key: "unknown key")."""
    if v == "":
        return default_cfl()
    try:
        c = float(v)
    except ValueError:
        c = math.nan
    if not (0.0 < c <= 1.0):
        raise ConfigError(f"study entropy: cfl={v!r} must be a number in (0, 1] (the runs' "
                          f"Courant number, run.cfl)")
    return c


def fmt_q(q: float) -> str:
    """q in a run's name: %g, unless that loses digits (q=1.0000001 and 1.0000002 were both
    "q1", one run's directory for two values), then repr."""
    short = f"{q:g}"
    return short if float(short) == q else repr(q)


def plan(opts) -> list[dict[str, Any]]:
    """Every run of the study: name, problem, solver, q (None for hllc), nr, words."""
    runs = []
    cfl = opts["cfl"]
    # the default's runs keep their words and names (a study at cfl = 0.5 reuses them)
    other = cfl != default_cfl()
    tail = f"-cfl{fmt_q(cfl)}" if other else ""
    for prob in opts["problems"]:
        nrs = opts["riemann_nr"] if prob == "riemann" else opts["nr"]
        extra = (["case=sod"] if prob == "riemann" else []) + \
            ([f"run.cfl={cfl!r}"] if other else [])
        if "zeus" in opts["solvers"]:
            for q in opts["q"]:
                for nr in nrs:
                    runs.append({"name": f"{prob}-zeus-q{fmt_q(q)}-nr{nr}{tail}",
                                 "problem": prob, "solver": "zeus", "q": q, "nr": nr,
                                 "cfl": cfl,
                                 "words": [f"problem={prob}", f"q={q}", f"nr={nr}", *extra]})
        if "hllc" in opts["solvers"]:
            hn = nrs if prob == "riemann" else opts["hllc_nr"]
            for nr in hn:
                runs.append({"name": f"{prob}-hllc-nr{nr}{tail}", "problem": prob,
                             "solver": "hllc", "q": None, "nr": nr, "cfl": cfl,
                             "words": [f"problem={prob}", "solver=hllc", f"nr={nr}", *extra]})
    # the most expensive first, so the pool is not left waiting on one long run at the end
    runs.sort(key=lambda r: -r["nr"] * (1 + (r["q"] or 0) ** 2))
    return runs


def run_all(opts, runs, log=print) -> list[dict]:
    """Run (or reuse) every planned run through :mod:`gridisc.campaign.runner`; each result is the
    plan's dict plus its ``summary`` (and ``status``/``error`` when it failed)."""
    specs = [RunSpec(r["name"], tuple(r["words"])) for r in runs]
    with Engine(opts.get("engine", "local"), opts["workers"], opts.get("scheduler", ""),
                where="study entropy") as eng:
        res = run_specs(specs, Path(opts["outdir"]) / "runs", eng,
                        retries=opts.get("retries", 0), log=log, label="study entropy")
    out = []
    for r, res_ in zip(runs, res):
        d = {**r, "summary": res_.summary}
        if not res_.ok:
            d.update(status="failed", error=res_.error)
        out.append(d)
    return out


def table_rows(results: list[dict]) -> list[dict]:
    """One row per finished run (failed runs are left out: see :func:`failed_rows`)."""
    rows = []
    for r in results:
        if r.get("status") == "failed":
            continue
        s = r["summary"]
        row = {"problem": r["problem"], "solver": r["solver"],
               "q": "" if r["q"] is None else r["q"], "nr": r["nr"],
               "cfl": r.get("cfl", "")}
        for k, v in s["results"].items():
            # the numbers (a NaN is null in summary.json: left out, fresh or reused alike)
            # and the run's own notes (a probe ahead of the shock, entropy that fell, ...)
            if isinstance(v, (int, float)) or (k.endswith("_note") and isinstance(v, str)):
                row[k] = v
        row.update({"steps": s["steps"], "wall_time_s": s["wall_time_s"],
                    "step_time_s": s["step_time_s"],
                    "cell_updates_per_s": s["cell_updates_per_s"],
                    # the run's time-step retries (a retried step is a step that failed
                    # first) and the code that ran it: every output carries its version
                    "retries": s.get("retries", 0),
                    "gridisc_version": s.get("gridisc_version", "")})
        rows.append(row)
    rows.sort(key=lambda r: (r["problem"], r["solver"], r["q"] if r["q"] != "" else -1,
                             r["nr"]))
    return rows


def failed_rows(results: list[dict]) -> list[dict]:
    return [{"problem": r["problem"], "solver": r["solver"],
             "q": "" if r["q"] is None else r["q"], "nr": r["nr"],
             "cfl": r.get("cfl", ""), "status": "failed",
             "error": r["error"]} for r in results if r.get("status") == "failed"]


def write_csv(path: Path, rows: list[dict]) -> None:
    """The study's table, written atomically (a full disk is one line and leaves nothing
    behind: :func:`gridisc.campaign.specs.write_csv`)."""
    from gridisc.campaign.specs import write_csv as atomic_csv
    atomic_csv(path, rows, who="study entropy")


def main(argv: list[str]) -> int:
    opts = parse(argv)
    try:
        (opts["outdir"] / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"study entropy: outdir {opts['outdir']} cannot be written: "
                          f"{exc.strerror}") from None
    t0 = time.perf_counter()
    runs = plan(opts)
    from gridisc.campaign.runner import campaign_lock
    from gridisc.engine.signals import campaign_stop
    # the directory held and the signals held, from start to end (runner, engine.signals)
    with campaign_lock(opts["outdir"] / "runs", "study entropy"), \
            campaign_stop("study entropy"):
        results = run_all(opts, runs, log=lambda m: print(m, flush=True))
        rows = table_rows(results)
        failed = failed_rows(results)
        # a failed run is a row with its error (the columns status, error appear only then);
        # the figures and the report are made from the runs that finished
        write_csv(opts["outdir"] / "table.csv",
                  [{**r, "status": "ok", "error": ""} for r in rows] + failed if failed
                  else rows)
        from gridisc.analysis.entropy_report import regenerate_command, write_report
        from gridisc.analysis.plots import entropy_figures
        figs = entropy_figures(rows, opts["outdir"], regenerate_command(opts))
        wall = time.perf_counter() - t0
        report = write_report(rows, opts, figs, wall)
    print(f"table: {opts['outdir'] / 'table.csv'}")
    # only the figures drawn: one with nothing to show (say a shock work-precision figure
    # without the HLLC reference) is neither written nor listed
    print(f"figures: {', '.join(str(f) for f in figs) or 'none (no run has their data)'}")
    print(f"report: {report}")
    print(f"study wall time: {wall:.0f} s")
    if failed:
        print(f"study entropy: {len(failed)} run(s) failed (their rows in table.csv say why); "
              f"rerun the same command to retry them", file=sys.stderr)
        return 1
    return 0
