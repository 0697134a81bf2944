"""``python -m gridisc study sheet``: beta_crit of the self-gravitating shearing sheet against
resolution (issue 25, item 7).

For each resolution ``cells_per_h`` (cells per initial scale height H0; the box is ``L`` H0
on a side, so n = cells_per_h * L cells per side) and each seed of ``seeds``, the bracket
sweep (:mod:`gridisc.campaign.bracket`) narrows ``beta=bracket(lo,hi)`` (``beta_cooling.beta``)
to ``tol`` on the predicate ``fragmented`` of the scene's verdict, with the scene

    problem=sheet sg=true cooling=true wave=none Q=1 noise=0.01 orbits=15 (gamma 2, q 1.41)

A (resolution, seed) pair is one point of the sweep: each seed has its own bracket. The two
(or more) seeds of a resolution combine into one row of ``table.csv``:

- ``beta_lo`` = the smallest, over the seeds, of the largest beta that fragmented;
- ``beta_hi`` = the largest, over the seeds, of the smallest beta that did not;
- ``beta_crit`` = the mean of the seeds' bracket midpoints, its uncertainty the interval
  [beta_lo, beta_hi]: the bisection's width and the seed-to-seed scatter together (of the
  betas run, every seed fragmented at and below beta_lo and none at and above beta_hi).

These are filled only when every seed's bracket converged with fragmentation below and none
above; otherwise the row's ``status`` names each seed's outcome (``inverted`` for a bracket
that fragmented above and not below) and they are empty. A seed whose runs cannot tell
(:func:`gridisc.campaign.bracket.judged`: a fragment of the relaxed start, candidates that
could not be tracked) is ``inconclusive``; the caveats of the runs at the brackets' ends
(unresolved, not quasi-steady, ...) are the row's ``caveats``, and the README says them.

    python -m gridisc study sheet                                 # 8, 16, 32 cells per H0
    python -m gridisc study sheet cells_per_h=2,4 L=8 orbits=3 'beta=bracket(0.25,2)' \\
        tol=0.5 outdir=studies/sheet-tiny

Keys (default): ``cells_per_h`` (8,16,32), ``L`` (16), ``seeds`` (1,2), ``beta``
(bracket(1,8)), ``tol`` (0.5), ``per_round`` (1: bisection; the values each round puts in
every seed's bracket, as for ``sweep``), ``orbits`` (15), ``Q`` (1), ``noise`` (0.01), ``gamma`` (2),
``q`` (1.41), ``softening`` (none), ``eps`` (0), ``follow_h`` (false: eps in H0; true: eps
in the sheet's current H, ``sheet.follow_h``), ``relax_orbits`` (0: none; a relaxed start of
that many orbits at ``relax_beta``, 20, before each run's beta, which ``orbits`` then
follows), ``stop_on_fragment`` (auto: true when the
sheet scene has that key, else not passed), ``engine`` (local or dask), ``workers`` (2),
``scheduler``, ``retries`` (0), ``outdir`` (studies/sheet). docs/sheet.md, "The beta_crit
study", says why each default is what it is.

Writes into ``outdir``: ``table.csv`` (one row per resolution), ``betacrit.png``,
``boundary.csv`` (one row per resolution and seed), ``runs.csv`` (every run), ``README.md``
(the summary printed at the end) and ``summary.json`` (the resolved keys, the runs'
configuration, the code version). Runs go to ``<outdir>/runs/<name>/`` through
:mod:`gridisc.campaign.runner`: the same command again reuses every finished run (the bracket
rounds choose the same values), so an interrupted study resumes. Stopped by a signal, the
study writes these files from what is done, marked partial (the unfinished seeds
``interrupted``, with their brackets after the last whole round), and exits 130. Progress
goes to stderr, one line per finished run.
"""
from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from gridisc.campaign.bracket import Point
from gridisc.errors import ConfigError, GridiscError

W = "study sheet"
KEY = "beta"                       # the bracketed scene key (beta_cooling.beta)
PREDICATE = "fragmented"
DEFAULTS = {
    "cells_per_h": "8,16,32", "L": "16", "seeds": "1,2", "beta": "bracket(1,8)", "tol": "0.5",
    "per_round": "1", "orbits": "15", "Q": "1", "noise": "0.01", "gamma": "2", "q": "1.41",
    "softening": "none", "eps": "0", "follow_h": "false", "relax_orbits": "0",
    "relax_beta": "20",
    "stop_on_fragment": "auto",
    "engine": "local", "workers": "2", "scheduler": "", "retries": "0",
    "outdir": "studies/sheet",
}
# the study key -> the scene key it is forwarded as (sheet.softening and sheet.eps: the bare
# names are also sheet_gravity's)
FORWARD = {"Q": "Q", "noise": "noise", "gamma": "gamma", "q": "q", "orbits": "orbits",
           "L": "L", "softening": "sheet.softening", "eps": "sheet.eps"}
SCENE = ("problem=sheet", "sg=true", "cooling=true", "wave=none")


def _number(opts, key: str, lo_ok=lambda v: v > 0, what: str = "a number > 0") -> float:
    try:
        v = float(opts[key])
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and lo_ok(v)):
        raise ConfigError(f"{W}: {key}={opts[key]!r} must be {what}")
    return v


def parse(argv: list[str]) -> dict[str, Any]:
    """The study's words, checked before anything runs (each error one line)."""
    from gridisc.campaign.runner import check_engine
    from gridisc.config.words import convert_list, parse_bracket, parse_words
    given = {w.split("=", 1)[0].strip() for w in argv if "=" in w}
    opts = parse_words(argv, DEFAULTS, where=W)
    L = _number(opts, "L")
    cph = convert_list(opts["cells_per_h"], "cells_per_h", float, "numbers", where=W)
    if any(not (math.isfinite(c) and c > 0) for c in cph):
        raise ConfigError(f"{W}: cells_per_h={opts['cells_per_h']} must be numbers > 0 "
                          f"(cells per initial scale height H0)")
    ns = [c * L for c in cph]
    bad = [c for c, n in zip(cph, ns) if abs(n - round(n)) > 1e-9 * n or round(n) < 4]
    if bad:
        raise ConfigError(f"{W}: cells_per_h={bad[0]:g} with L={L:g} gives n = {bad[0] * L:g} "
                          f"cells per side: n = cells_per_h * L must be an integer >= 4")
    ns = [round(n) for n in ns]
    if len(set(ns)) != len(ns):
        raise ConfigError(f"{W}: cells_per_h={opts['cells_per_h']} lists a resolution twice")
    seeds = convert_list(opts["seeds"], "seeds", int, "integers", where=W)
    if any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ConfigError(f"{W}: seeds={opts['seeds']} must be distinct integers >= 0")
    b = parse_bracket(opts["beta"], "beta", where=W)
    if b is None:
        raise ConfigError(f"{W}: beta={opts['beta']} must be bracket(lo,hi), the range "
                          f"searched for beta_crit")
    if not b[0] > 0:
        raise ConfigError(f"{W}: beta={opts['beta']}: the bracket needs lo > 0 (t_cool = "
                          f"beta / Omega)")
    tol = _number(opts, "tol")
    from gridisc.campaign.specs import parse_per_round
    per_round = parse_per_round(opts["per_round"], W)
    _number(opts, "orbits")
    for k in ("Q", "gamma"):
        _number(opts, k)
    # an unseeded sheet is an exact equilibrium: no beta would fragment it, and the bracket
    # would report a beta_crit below its range as if measured
    _number(opts, "noise", lambda v: v > 0, "a number > 0 (the sheet's seed: with none, no "
            "beta fragments it)")
    for k in ("eps", "q", "relax_orbits"):
        _number(opts, k, lambda v: v >= 0, "a number >= 0")
    _number(opts, "relax_beta")
    if float(opts["relax_orbits"]) == 0 and float(opts["relax_beta"]) != \
            float(DEFAULTS["relax_beta"]):
        # (it went to no run before 2026-12-25, and the study recorded it as given)
        raise ConfigError(f"{W}: relax_beta={opts['relax_beta']} is the relaxed start's beta, "
                          f"and relax_orbits=0 makes none: leave it out, or give relax_orbits")
    if opts["follow_h"].lower() not in ("true", "false"):
        raise ConfigError(f"{W}: follow_h={opts['follow_h']!r} must be true or false")
    if opts["follow_h"].lower() == "true" and (opts["softening"] == "none" or
                                               not float(opts["eps"]) > 0):
        raise ConfigError(f"{W}: follow_h=true needs a softening (softening=rational or "
                          f"exponential) and eps > 0, in units of H")
    stop = opts["stop_on_fragment"].lower()
    if stop not in ("auto", "true", "false"):
        raise ConfigError(f"{W}: stop_on_fragment={opts['stop_on_fragment']!r} must be auto, "
                          f"true or false")
    workers = check_engine(opts["engine"], opts["workers"], opts["scheduler"], W)
    try:
        retries = int(opts["retries"])
    except ValueError:
        retries = -1
    if retries < 0:
        raise ConfigError(f"{W}: retries={opts['retries']!r} must be an integer >= 0")
    return {"raw": opts, "given": sorted(given & set(DEFAULTS)), "L": L,
            "cells_per_h": cph, "n": ns, "seeds": seeds, "bracket": (KEY, *b), "tol": tol,
            "per_round": per_round, "stop_on_fragment": stop, "engine": opts["engine"],
            "workers": workers,
            "scheduler": opts["scheduler"], "retries": retries,
            "outdir": Path(opts["outdir"]).expanduser().resolve()}


def scene_has(words: list[str], key: str) -> bool:
    """Whether the scene these words run has ``key`` (the resolved configuration, as
    ``describe`` lists it)."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import key_type, resolve
    try:
        key_type(resolve(parse_argv(words)), key)
    except ConfigError:
        return False
    return True


def common_words(opts) -> list[str]:
    """The words every run shares (the bracket's key, n and the seed are added per run)."""
    raw = opts["raw"]
    words = [*SCENE, *(f"{FORWARD[k]}={raw[k]}" for k in FORWARD)]
    if raw["follow_h"].lower() == "true":   # (false: the words as before)
        words.append("sheet.follow_h=true")
    if float(raw["relax_orbits"]) > 0:      # a relaxed start (none: the words as before)
        words += [f"relax_orbits={raw['relax_orbits']}",
                  f"beta_cooling.relax_beta={raw['relax_beta']}"]
    stop = opts["stop_on_fragment"]
    if stop == "auto":
        stop = "true" if scene_has(words, "stop_on_fragment") else ""
    if stop:
        words.append(f"stop_on_fragment={stop}")
    return words


def sweep_opts(opts) -> dict[str, Any]:
    """The bracket sweep's options: n and the seed swept (together, the points), beta
    bracketed. The same runs as ``python -m gridisc sweep`` with these words would make."""
    return {"outdir": opts["outdir"], "engine": opts["engine"], "workers": opts["workers"],
            "scheduler": opts["scheduler"], "retries": opts["retries"],
            "swept": {"n": [str(n) for n in opts["n"]], "seed": [str(s) for s in opts["seeds"]]},
            "common": common_words(opts), "bracket": opts["bracket"], "tol": opts["tol"],
            "per_round": opts["per_round"], "predicate": PREDICATE, "x": "n"}


def sweep_command(opts, sw) -> str:
    lo, hi = opts["bracket"][1:]
    return " ".join(["python -m gridisc sweep", *sw["common"],
                     *(f"{k}={','.join(v)}" for k, v in sw["swept"].items()),
                     f"'{KEY}=bracket({lo:g},{hi:g})'", f"tol={opts['tol']:g}",
                     *([f"per_round={opts['per_round']}"] if opts["per_round"] != 1 else []),
                     f"outdir={opts['outdir']}"])


def seed_verdict(p: Point) -> dict[str, Any]:
    """One seed's outcome: the largest beta that fragmented (``frag``), the smallest that did
    not (``not_frag``), as the bracket left them (None where it has none; a study stopped by
    a signal gives each unfinished seed's bracket after its last whole round)."""
    from gridisc.campaign.bracket import bracketed_so_far, end_caveats, outcome
    out: dict[str, Any] = {"seed": int(p.assign["seed"]), "status": p.status, "note": p.note,
                           "frag": None, "not_frag": None, "runs": len(p.evals),
                           "caveats": []}
    if p.status in ("converged", "non-monotonic", "stopped") or \
            bracketed_so_far(p, PREDICATE):
        ends = {v: outcome(p.evals[v], PREDICATE) for v in (p.lo, p.hi)}
        out["frag"] = next((v for v, o in ends.items() if o), None)
        out["not_frag"] = next((v for v, o in ends.items() if not o), None)
        out["caveats"] = end_caveats(p, KEY, PREDICATE)
    elif p.status == "not bracketed":
        # the same answer at both ends of the range: what those runs say of their own
        # verdict (unresolved, not quasi-steady, ...) qualifies it as much (before
        # 2026-12-25 such a seed's row had none)
        out["caveats"] = end_caveats(p, KEY, PREDICATE)
    return out


def verdict_text(v: dict[str, Any]) -> str:
    if v["frag"] is not None and v["not_frag"] is not None:
        text = (f"seed {v['seed']} fragmented at {v['frag']:.6g}, not at "
                f"{v['not_frag']:.6g} ({_seed_status(v)})")
    else:
        text = f"seed {v['seed']}: {v['status']}" + (f" ({v['note']})" if v["note"] else "")
    # (" | " between caveats, which may hold "; " themselves, as the notes do)
    return text + (f" [caveats: {' | '.join(v['caveats'])}]" if v.get("caveats") else "")


def _seed_status(v: dict[str, Any]) -> str:
    """A seed's status, ``inverted`` for a converged bracket that fragmented above and not
    below (no beta_crit of the kind the study measures)."""
    if v["status"] == "converged" and not v["frag"] < v["not_frag"]:
        return "inverted: fragmented above the boundary and not below it"
    return v["status"]


def combine(verdicts: list[dict[str, Any]]) -> dict[str, Any]:
    """The seeds of one resolution as one beta_crit (the rule of the module's docstring)."""
    if not verdicts:
        return {"beta_lo": "", "beta_hi": "", "beta_crit": "", "seed_spread": "",
                "status": "no beta_crit (no seed)", "caveats": ""}
    bad = [v for v in verdicts if _seed_status(v) != "converged"]
    if bad:
        why = "; ".join(f"seed {v['seed']}: {_seed_status(v)}" for v in bad)
        return {"beta_lo": "", "beta_hi": "", "beta_crit": "", "seed_spread": "",
                "status": f"no beta_crit ({why})",
                "caveats": " | ".join(f"seed {v['seed']} {c}" for v in verdicts
                                      for c in v.get("caveats", ()))}
    mids = [(v["frag"] + v["not_frag"]) / 2 for v in verdicts]
    return {"beta_lo": min(v["frag"] for v in verdicts),
            "beta_hi": max(v["not_frag"] for v in verdicts),
            "beta_crit": sum(mids) / len(mids), "seed_spread": max(mids) - min(mids),
            "status": "converged",
            "caveats": " | ".join(f"seed {v['seed']} {c}" for v in verdicts
                                  for c in v.get("caveats", ()))}


def settled_cells(p: Point) -> float | None:
    """results.cells_per_h (the settled cells per H, the fewest over the settled samples) of
    the seed's smallest beta that did not fragment: the settled sheet nearest the boundary."""
    from gridisc.campaign.bracket import outcome
    for v in sorted(p.evals):
        r = p.evals[v]
        if r.ok and not outcome(r, PREDICATE):
            c = ((r.summary or {}).get("results") or {}).get("cells_per_h")
            return float(c) if isinstance(c, (int, float)) and math.isfinite(c) else None
    return None


def cost(points: list[Point]) -> dict[str, Any]:
    from gridisc.campaign.specs import made_with, threads_of
    runs = [r for p in points for r in p.evals.values()]
    el = [r.elapsed_s for r in runs if math.isfinite(r.elapsed_s)]
    cpu = [r.elapsed_s * threads_of(made_with(r)) for r in runs if math.isfinite(r.elapsed_s)]
    return {"runs": len(runs), "failed_runs": sum(not r.ok for r in runs),
            "wall_time_per_run_s": sum(el) / len(el) if el else "",
            "wall_time_s": sum(el), "cpu_time_per_run_s": sum(cpu) / len(cpu) if cpu else "",
            "cpu_hours": sum(cpu) / 3600}


def table_rows(opts, points: list[Point]) -> list[dict[str, Any]]:
    """One row per resolution."""
    rows = []
    for c, n in zip(opts["cells_per_h"], opts["n"]):
        pts = [p for p in points if p.assign["n"] == str(n)]
        verdicts = [seed_verdict(p) for p in pts]
        cells = [x for x in (settled_cells(p) for p in pts) if x is not None]
        row: dict[str, Any] = {"cells_per_h": f"{c:g}", "n": n, "L": f"{opts['L']:g}"}
        row.update(combine(verdicts))
        row["seeds"] = "; ".join(verdict_text(v) for v in verdicts)
        row["rounds"] = max((p.rounds for p in pts), default=0)
        row["cells_per_h_settled"] = sum(cells) / len(cells) if cells else ""
        row.update(cost(pts))
        rows.append(row)
    return rows


def _fmt(v: Any, spec: str = ".4g") -> str:
    return format(v, spec) if isinstance(v, float) else str(v)


def summary_text(opts, rows, files, wall_s, n_runs, n_reused, sweep_cmd,
                 stopped: str = "") -> str:
    from gridisc.version import code_version
    lo, hi = opts["bracket"][1:]
    raw = opts["raw"]
    lines = [f"# beta_crit of the shearing sheet (study sheet, gridisc {code_version()})", "",
             (f"Scene: problem=sheet sg=true cooling=true wave=none L={raw['L']} Q={raw['Q']} "
              f"noise={raw['noise']} gamma={raw['gamma']} q={raw['q']} "
              f"softening={raw['softening']} eps={raw['eps']}"
              f"{' follow_h=true (eps in H(t))' if raw['follow_h'].lower() == 'true' else ''} "
              f"orbits={raw['orbits']}; "
              f"beta in [{lo:g}, {hi:g}] to tol={opts['tol']:g}, seeds "
              f"{','.join(map(str, opts['seeds']))} (one bracket each; beta_crit = the mean of "
              f"their midpoints, the error bar [beta_lo, beta_hi] holds every seed's "
              f"bracket)."), "",
             ("| cells/H0 | n | beta_lo | beta_crit | beta_hi | settled cells/H | runs | "
              "s per run | CPU-hours | status |"),
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    if stopped:
        lines[1:1] = ["", f"**Partial: the study was stopped** ({stopped}). The unfinished "
                      "seeds are `interrupted`, with their brackets after the last whole "
                      "round (in the first round only where both ends had finished); "
                      "the same command continues the study, reusing every finished run."]
    for r in rows:
        lines.append(f"| {r['cells_per_h']} | {r['n']} | {_fmt(r['beta_lo'])} | "
                     f"{_fmt(r['beta_crit'])} | {_fmt(r['beta_hi'])} | "
                     f"{_fmt(r['cells_per_h_settled'], '.3g')} | {r['runs']} | "
                     f"{_fmt(r['wall_time_per_run_s'], '.3g')} | {_fmt(r['cpu_hours'], '.3g')} "
                     f"| {r['status']}{' (caveats below)' if r.get('caveats') else ''} |")
    lines += ["", "Seeds:"] + [f"- {r['cells_per_h']} cells/H0: {r['seeds']}" for r in rows]
    lines += ["", (f"{n_runs} runs ({n_reused} reused), study wall time {wall_s:.0f} s, "
                   f"{sum(r['cpu_hours'] for r in rows):.3g} CPU-hours in its runs."),
              "Files: " + ", ".join(str(f) for f in files),
              f"The same runs as a sweep (in this outdir it reuses them, and its own "
              f"table.csv replaces this one): {sweep_cmd}"]
    return "\n".join(lines) + "\n"


def write_outputs(opts, sw, points, assigns, results, wall_s,
                  stopped: str = "") -> list[dict[str, Any]]:
    """Every file of the study (the module docstring), and the summary on stdout.
    ``stopped``: the signal's message when the study was stopped, so that the files say they
    are partial (the unfinished seeds' status ``interrupted``, their brackets those of the
    last whole round)."""
    from gridisc.analysis.betacrit_plot import betacrit_png
    from gridisc.campaign.bracket import boundary_rows
    from gridisc.campaign.specs import csv_text, run_table
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import OutputError
    from gridisc.io.files import atomic_write_set
    from gridisc.version import code_version
    out: Path = opts["outdir"]
    rows = table_rows(opts, points)
    # every file made first, then written as one set: a failed write leaves the old set
    # whole (before 2026-12-25 the first files were new and the rest old)
    files_out: dict[Path, bytes | str] = {
        out / "table.csv": csv_text(rows),
        out / "boundary.csv": csv_text(boundary_rows(points, KEY, PREDICATE)),
        out / "runs.csv": csv_text(run_table(sw, assigns, results))}
    raw = opts["raw"]
    gravity = "razor-thin gravity" if raw["softening"] == "none" else \
        (f"{raw['softening']} softening, eps = {raw['eps']} " +
         ("H(t)" if raw["follow_h"].lower() == "true" else "H0"))
    title = (f"sheet L = {raw['L']} H0, Q = {raw['Q']}, gamma = {raw['gamma']}, q = {raw['q']}, "
             f"{gravity}, {raw['orbits']} orbits, seeds {','.join(map(str, opts['seeds']))}")
    fig = out / "betacrit.png"
    files_out[fig] = betacrit_png(rows, [dict(seed_verdict(p), n=int(p.assign["n"]))
                                         for p in points], opts["bracket"][1:], title,
                                  source=out.resolve())
    files = [out / f for f in ("table.csv", "betacrit.png", "boundary.csv", "runs.csv",
                               "README.md", "summary.json")]
    n_reused = sum(r.reused for r in results)
    cmd = sweep_command(opts, sw)
    # a stopped round's runs that never started are rows of runs.csv, not runs
    n_run = sum(r.status != "not run" for r in results)
    text = summary_text(opts, rows, files, wall_s, n_run, n_reused, cmd, stopped)
    files_out[out / "README.md"] = text
    first = results[0].spec.words if results else ()
    run_cfg = json.loads(resolve(parse_argv([*first, f"outdir={results[0].outdir}"])).to_json()) \
        if results else None
    summary = {"study": "sheet", "gridisc_version": code_version(),
               "keys": {k: {"value": raw[k], "source": "command line" if k in opts["given"]
                            else "default"} for k in DEFAULTS},
               "scene_words": sw["common"], "swept": sw["swept"],
               "bracket": {"key": KEY, "lo": opts["bracket"][1], "hi": opts["bracket"][2],
                           "tol": opts["tol"], "predicate": PREDICATE},
               "seed_rule": "beta_crit = mean of the seeds' bracket midpoints; beta_lo = min "
                            "of their fragmented ends, beta_hi = max of their not-fragmented "
                            "ends; empty unless every seed converged",
               "equivalent_sweep": cmd, "table": rows,
               "runs": n_run, "reused": n_reused, "wall_time_s": wall_s,
               "figure": str(fig), "first_run_config": run_cfg,
               "stopped": stopped or None}
    files_out[out / "summary.json"] = json.dumps(summary, indent=1, default=str) + "\n"
    try:
        atomic_write_set(files_out)
    except OutputError as exc:
        raise OutputError(f"{W}: {exc}; none of its files was replaced, and the runs are "
                          f"kept in {out / 'runs'}: rerun the same command to write them "
                          f"(it reuses them)") from None
    print(text, end="", flush=True)
    return rows


def main(argv: list[str]) -> int:
    from gridisc.campaign import bracket
    from gridisc.campaign.runner import CampaignInterrupted, Engine, campaign_lock
    from gridisc.campaign.specs import make_spec, validate
    from gridisc.engine.signals import campaign_stop
    opts = parse(argv)
    sw = sweep_opts(opts)
    lo, hi = opts["bracket"][1:]
    # every resolution and seed at both ends of the bracket resolves, before any run starts
    ends = [make_spec(sw, {"n": n, "seed": s, KEY: repr(v)}) for n in sw["swept"]["n"]
            for s in sw["swept"]["seed"] for v in (lo, hi)]
    try:
        validate(sw, ends)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("sweep (", f"{W} (", 1)) from None
    try:
        (opts["outdir"] / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{W}: outdir {opts['outdir']} cannot be written: "
                          f"{exc.strerror}") from None

    def log(m: str) -> None:
        print(m, file=sys.stderr, flush=True)

    t0 = time.perf_counter()
    # the directory held between the rounds and the signals held, from start to end
    with campaign_lock(opts["outdir"] / "runs", W), campaign_stop(W):
        try:
            with Engine(opts["engine"], opts["workers"], opts["scheduler"], where=W) as eng:
                points, assigns, results = bracket.run(sw, eng, lambda: eng.slots, log)
        except CampaignInterrupted as stop:
            done = getattr(stop, "bracket", None)
            if done is not None:    # what is done, marked partial; then exit as a run (130)
                try:
                    write_outputs(opts, sw, *done, time.perf_counter() - t0,
                                  stopped=str(stop))
                    log(f"{W}: the partial table and summary are in {opts['outdir']} (the "
                        f"study was stopped)")
                except (GridiscError, OSError) as exc:   # the stop stays the exit status
                    log(f"{W}: the partial set of files was not all written ({exc}); the "
                        f"same command writes them")
            raise
        rows = write_outputs(opts, sw, points, assigns, results, time.perf_counter() - t0)
    bad = [r for r in rows if r["status"] != "converged"]
    if bad:
        print(f"{W}: {len(bad)} of {len(rows)} resolution(s) have no beta_crit (the status "
              f"column of table.csv says why; widen beta=bracket(lo,hi) if not bracketed)",
              file=sys.stderr)
        return 1
    return 0
