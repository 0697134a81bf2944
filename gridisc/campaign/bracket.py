"""Find where a boolean result flips: ``sweep ... beta=bracket(lo,hi) tol=T``.

For each combination of the other swept keys (a *point*), the bracket [lo, hi] is narrowed
until it is at most ``tol`` wide, its two ends evaluated with different outcomes of the
predicate (default ``results["fragmented"]``): for the fragmentation boundary, the largest
beta that fragmented and the smallest that did not.

Each round puts k = ``per_round`` values (default 1: bisection) inside every active
bracket, evenly spaced, so the bracket shrinks by a factor k + 1 per round; the runs of a
round (every active point's) execute at once on the engine's workers. Round 0 also
evaluates both ends. A bracket of width W therefore converges after
``ceil(log(W / tol) / log(k + 1))`` rounds. k is a key of the sweep, never the number of
workers: the values run, and so every bracket and its verdict, are the same on any number of
workers (before 2026-12-25 k was slots // active points, so a sweep on 1 worker and on 2
could report two different boundaries). Bisection needs the fewest runs for a width; a
larger k fewer rounds, for workers that would otherwise wait (the sweep says when they do).

A point stops as ``not bracketed`` when the predicate is the same at both ends,
``non-monotonic`` when it flips more than once (the first flip is reported), ``failed``
when one of its runs failed (its error is kept), or ``inconclusive`` when a run's own
verdict says its predicate is no evidence (:func:`judged`: a fragment of the relaxed start,
candidates that could not be tracked). The caveats the runs at a bracket's two ends carry
(unresolved, not quasi-steady, ...) are listed in its row's ``caveats``. Writes ``boundary.csv`` (one row per point,
with the cost: mean wall time per run and the total CPU-hours of the point), the sweep's
``table.csv`` (every run) and ``boundary.png``. A sweep stopped by a signal (in a round, or
between two: no round starts after it) writes both tables with what is done and no figure:
every run so far in ``table.csv`` (the stopped round's as they ended: ``ok``, ``failed``,
``interrupted`` or ``not run``) and each unfinished point's bracket after its last whole round
in ``boundary.csv`` (blank when stopped in the first round, unless both ends had finished with
different outcomes), status ``interrupted``; the same command continues it, reusing the runs.
"""
from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

from gridisc.config.convert import shown
from gridisc.errors import ConfigError
from gridisc.campaign.runner import CampaignInterrupted, RunResult, run_specs
from gridisc.campaign.specs import (W, cpu_seconds, grid, make_spec, run_table, validate,
                                    write_csv, write_partial, write_record, command)

MAX_ROUNDS = 64           # a width halves at least every round: 64 rounds span 2**64


@dataclasses.dataclass
class Point:
    assign: dict[str, str]                          # the other swept keys
    lo: float
    hi: float
    evals: dict[float, RunResult] = dataclasses.field(default_factory=dict)
    status: str = "running"
    note: str = ""
    rounds: int = 0


def values_in(lo: float, hi: float, k: int, ends: bool) -> list[float]:
    """k values splitting [lo, hi] into k + 1 equal parts (and the ends themselves)."""
    inner = [lo + (hi - lo) * i / (k + 1) for i in range(1, k + 1)]
    return [lo, *inner, hi] if ends else inner


def outcome(r: RunResult, predicate: str) -> bool:
    res = (r.summary or {}).get("results") or {}
    if predicate not in res:
        bools = [k for k, v in res.items() if isinstance(v, bool)]
        raise ConfigError(f"sweep: predicate={predicate}: the scene's results have no "
                          f"{predicate!r}; its boolean results: {', '.join(bools) or 'none'}")
    v = res[predicate]
    if not isinstance(v, bool):
        raise ConfigError(f"sweep: predicate={predicate}: {predicate} = {shown(v)} is not a "
                          f"boolean result")
    return v


def judged(r: RunResult, predicate: str) -> tuple[str | None, list[str]]:
    """What the run's own verdict says of its predicate, from the scene's results: (why its
    value says nothing, or None; the caveats it carries). For any predicate, ``resolved``
    false is a caveat. For ``fragmented`` (the fragmentation scene's and the sheet's keys,
    docs/fragmentation.md, docs/sheet.md) the value says nothing when the run tests no beta
    (``beta_tested`` false: the sheet unseeded), when a fragment bound in a
    relaxed start (``relax_fragmented``: the run does not test beta), when "not fragmented"
    comes with ``tracking_resolved`` false (bound candidates that could not be followed), from
    a disc that never became gravitationally active (``inactive_note``, 2026-12-25), or
    from a collapse with no bound candidate (``collapse_note``; a caveat before
    2026-12-25); caveats are a clump still bound and unconfirmed at the end
    (``pending_note``), confirmed fragments none of which was followed to the end
    (``fragment_lost_note``), a fragment confirmed across looks too far apart
    (``tracking_resolved`` false), a disc seeded by round-off alone (``seed_note``,
    ``noise=0``), a "not fragmented" that was not
    ``quasi_steady``, not in thermal balance (``balance_note``, the sheet's) or whose box
    held less than one most unstable wavelength
    (``box_wavelengths`` < 1, the sheet's), ``cooling_limited``, a fragment formed in the switch-on transient
    (``fragment_in_transient``), a band alpha set by frozen rings (``alpha_note``) and a "not
    fragmented" with too few settled outputs to judge (``settled_note``), and a viscosity
    of q < 1, whose heating depends on the time step (``viscosity_note``, 2026-12-25). For any other predicate a run that stopped before its tmax
    (the summary's ``stopped_early``) is a caveat. Before 2026-12-25 only the predicate was
    read."""
    summary = r.summary or {}
    res = summary.get("results") or {}
    caveats = []
    if res.get("resolved") is False:
        caveats.append(res.get("resolution_note") or "unresolved (results.resolved is false)")
    if predicate != "fragmented":
        # a run stopped before its tmax (a collapse under run.dt_floor) gave its predicate at
        # the t it reached: a caveat (the fragmentation verdicts judge their own stops)
        why = summary.get("stopped_early")
        if why:
            caveats.append(f"stopped early at t = {summary.get('t', float('nan')):.6g}: {why}")
        return None, caveats
    frag = res.get(predicate)
    if res.get("beta_tested") is False:        # the sheet's exact equilibrium, noise=0
        return (res.get("seed_note") or "the run tests no beta (beta_tested is false)"), \
            caveats
    if res.get("relax_fragmented") is True:
        return (res.get("relax_note") or "a fragment bound during the relaxed start: the run "
                "does not test beta"), caveats
    if frag is False and res.get("tracking_resolved") is False:
        return (res.get("tracking_note") or "bound candidates could not be followed to a "
                "confirmation (tracking_resolved is false)"), caveats
    if frag is False and res.get("inactive_note"):
        # the disc never cooled to Q < q_active: nothing in it was tested (2026-12-25)
        return res["inactive_note"], caveats
    if frag is False and res.get("collapsed") is True:
        # a collapse stops the run before its end, as a fragment's collapse does (a caveat
        # only before 2026-12-25, so that such a run could set the stable end of beta_crit)
        return (res.get("collapse_note") or "it collapsed (run.dt_floor) with no bound "
                "candidate, before its end"), caveats
    if frag is False and res.get("pending_note"):
        caveats.append(res["pending_note"])
    if frag is True and res.get("fragment_lost_note"):
        caveats.append(res["fragment_lost_note"])
    if frag is True and res.get("tracking_resolved") is False:
        caveats.append(res.get("tracking_note") or "the fragment was confirmed across looks "
                       "too far apart for the tracker (tracking_resolved is false)")
    if res.get("seed_note"):
        caveats.append(res["seed_note"])
    if res.get("viscosity_note"):       # q < 1: the heating depends on the step (2026-12-25)
        caveats.append(res["viscosity_note"])
    if frag is False and res.get("quasi_steady") is None and res.get("quasi_note"):
        caveats.append(res["quasi_note"])
    elif frag is False and res.get("quasi_steady") is False:
        a, c = res.get("alpha_mean"), res.get("alpha_cooling")
        caveats.append("not quasi-steady in its settled half" + (
            f" (alpha_mean {a:.3g} against alpha_cooling {c:.3g})"
            if isinstance(a, float) and isinstance(c, float) and math.isfinite(a) else ""))
    if frag is False and res.get("balance_note"):       # the sheet's (2026-12-25)
        caveats.append(res["balance_note"])
    if frag is False and isinstance(res.get("box_wavelengths"), float) and \
            res["box_wavelengths"] < 1.0:
        caveats.append(res.get("box_note") or "the box holds less than one most unstable "
                       "wavelength")
    if res.get("cooling_limited") is True:
        caveats.append(res.get("cooling_note") or "a floor withheld part of the cooling "
                       "(cooling_limited)")
    if frag is True and res.get("fragment_in_transient") is True:
        caveats.append(res.get("transient_note") or "the fragment formed in the switch-on "
                       "transient (fragment_in_transient)")
    if res.get("alpha_note"):
        # frozen rings set the band's alpha: t_turbulent (and so whether a fragment was of
        # the switch-on transient) or quasi_steady not judged (2026-12-25)
        caveats.append(res["alpha_note"])
    if frag is False and res.get("settled_note"):
        caveats.append(res["settled_note"])
    return None, caveats


def end_caveats(p: Point, key: str, predicate: str) -> list[str]:
    """The caveats of the runs at the point's two bracket ends (:func:`judged`), each named
    by its value."""
    return [f"{key}={v:.6g}: {c}" for v in (p.lo, p.hi) if v in p.evals and p.evals[v].ok
            for c in judged(p.evals[v], predicate)[1]]


def update(p: Point, predicate: str, tol: float) -> None:
    """Narrow the point's bracket from everything evaluated so far."""
    bad = [r for r in p.evals.values() if not r.ok]
    if bad:
        p.status, p.note = "failed", bad[0].error or "a run failed"
        return
    for v in sorted(p.evals):
        why = judged(p.evals[v], predicate)[0]
        if why is not None:          # its predicate is no evidence: the bracket cannot use it
            p.status, p.note = "inconclusive", f"the run at {v:.6g} cannot tell: {why}"
            return
    vals = sorted(p.evals)
    outs = [outcome(p.evals[v], predicate) for v in vals]
    flips = [i for i in range(len(vals) - 1) if outs[i] != outs[i + 1]]
    if not flips:
        p.status, p.note = "not bracketed", f"{predicate} is {outs[0]} at every value"
        return
    i = flips[0]
    p.lo, p.hi = vals[i], vals[i + 1]
    if len(flips) > 1:
        p.status = "non-monotonic"
        p.note = f"{predicate} flips {len(flips)} times; the first flip is reported"
    elif p.hi - p.lo <= tol * (1 + 1e-9):       # the 1e-9: equal spacing in floating point
        p.status = "converged"


def run(opts, executor, slots, log=print) -> tuple[list[Point], list, list]:
    """The rounds. ``slots``: how many runs execute at once (an int, or a callable), read
    only to say when workers would wait (the values run are set by ``per_round``). Returns the points, and
    every run's (assignment, result) in order."""
    from gridisc.engine.signals import SignalStop
    # a signal between two rounds, or one that came when every run of its round had
    # finished (run_specs then returns them all), still stops the rounds: no new run starts
    with SignalStop(what="the sweep", doing="stops before its next round",
                    propagate=True) as stop:
        points, assigns, results = _rounds(opts, executor, slots, log, stop)
    for p in points:
        if p.status == "running":
            p.status, p.note = "stopped", f"not within tol after {MAX_ROUNDS} rounds"
    return points, assigns, results


def _say_idle(points: int, slots: int, k: int, log) -> None:
    """One line when a round after the first (k values in each of ``points`` brackets) leaves
    some of the ``slots`` workers waiting: the brackets depend on per_round, not on them."""
    if slots > points * k:
        log(f"bracket: a round after the first runs at most {points * k} value(s) "
            f"(per_round={k} in each of {points} bracket(s)) on {slots} workers; "
            f"per_round={-(-slots // points)} would keep them busy (the brackets depend on "
            f"per_round, never on the number of workers)")


def _interrupted(active: list[Point], why: str) -> None:
    for p in active:
        p.status, p.note = "interrupted", f"{why}; rerun the same command to continue"


def _rounds(opts, executor, slots, log, stop) -> tuple[list[Point], list, list]:
    """The rounds of :func:`run` until every point has ended (or MAX_ROUNDS); a stop raises
    CampaignInterrupted carrying ``bracket`` = (points, assignments, results) so far."""
    key, lo, hi = opts["bracket"]
    tol, predicate = opts["tol"], opts["predicate"]
    points = [Point(a, lo, hi) for a in grid(opts)]
    assigns: list[dict[str, str]] = []
    results: list[RunResult] = []
    for rnd in range(MAX_ROUNDS):
        active = [p for p in points if p.status == "running"]
        if not active:
            break
        if stop.signal:
            _interrupted(active, f"the sweep was stopped by {stop.signal} before round "
                                 f"{rnd + 1}")
            exc = CampaignInterrupted(
                f"bracket stopped by {stop.signal} before round {rnd + 1}: "
                f"{sum(r.ok for r in results)} of its {len(results)} runs so far done, none "
                f"in flight; rerun the same command to continue (finished runs are reused)",
                list(results))
            exc.bracket = (points, assigns, results)
            raise exc
        k = opts.get("per_round", 1)
        batch = [(p, v) for p in active for v in values_in(p.lo, p.hi, k, rnd == 0)
                 if v not in p.evals]
        specs = [make_spec(opts, {**p.assign, key: repr(v)}) for p, v in batch]
        if rnd == 0:
            validate(opts, specs)          # both ends of every point: bad input, no run starts
            _say_idle(len(active), slots() if callable(slots) else slots, k, log)
        try:
            res = run_specs(specs, opts["outdir"] / "runs", executor,
                            retries=opts["retries"], log=log, label=f"bracket round {rnd + 1}")
        except CampaignInterrupted as stopped:
            # the round's finished runs are kept (a resume reuses them anyway), every run
            # goes in the table, and the brackets stay those of the last whole round: a
            # partial round could make a point look not bracketed
            for (p, v), r in zip(batch, stopped.results):
                if r.ok:
                    p.evals[v] = r
                assigns.append({**p.assign, key: repr(v)})
                results.append(r)
            _interrupted(active, f"the sweep was stopped in round {rnd + 1}")
            stopped.bracket = (points, assigns, results)
            raise
        for (p, v), r in zip(batch, res):
            p.evals[v] = r
            p.rounds = rnd + 1
            assigns.append({**p.assign, key: repr(v)})
            results.append(r)
        for p in active:
            update(p, predicate, tol)
            where = ", ".join(f"{a}={b}" for a, b in p.assign.items()) or "the bracket"
            log(f"  {where}: {key} in [{p.lo:.6g}, {p.hi:.6g}] (width {p.hi - p.lo:.3g}) "
                f"{p.status}{': ' + p.note if p.note else ''}")
    return points, assigns, results


def unresolved_runs(p: Point) -> int | None:
    """How many of the point's runs say ``results.resolved`` is false (the fragmentation
    scene's resolution check); None when no run of the point reports ``resolved``."""
    flags = [((r.summary or {}).get("results") or {}).get("resolved") for r in p.evals.values()]
    flags = [f for f in flags if isinstance(f, bool)]
    return sum(not f for f in flags) if flags else None


def bracketed_so_far(p: Point, predicate: str) -> bool:
    """An interrupted or inconclusive point whose bracket's two ends are evaluated, with
    different outcomes (the bracket of its last whole round: after the first round always;
    in the first only if both ends finished and could tell); False when the predicate
    cannot be read from them (a bad predicate= stopped before the round's check) or an end's
    own verdict says it cannot tell (:func:`judged`). Before 2026-12-25 an inconclusive
    point showed no bracket, though a value inside it was the one that could not tell."""
    if p.status not in ("interrupted", "inconclusive") or p.lo not in p.evals or \
            p.hi not in p.evals:
        return False
    ends = (p.evals[p.lo], p.evals[p.hi])
    if any(not r.ok or judged(r, predicate)[0] is not None for r in ends):
        return False                # an end that cannot tell bounds nothing
    try:
        return outcome(ends[0], predicate) != outcome(ends[1], predicate)
    except ConfigError:
        return False


def boundary_rows(points: list[Point], key: str, predicate: str) -> list[dict[str, Any]]:
    """One row of boundary.csv per point; a point whose every run says it was unresolved
    (``results.resolved`` false) says so in its note, which the figure reads too."""
    from gridisc.analysis.sweep_plot import UNRESOLVED
    rows = []
    for p in points:
        row: dict[str, Any] = dict(p.assign)
        ends = {v: outcome(p.evals[v], predicate) for v in (p.lo, p.hi) if v in p.evals} \
            if p.status in ("converged", "non-monotonic", "stopped") or \
            bracketed_so_far(p, predicate) else {}
        t = [v for v in (p.lo, p.hi) if ends.get(v) is True]
        f = [v for v in (p.lo, p.hi) if ends.get(v) is False]
        row[f"{key}_{predicate}"] = t[0] if t else ""
        row[f"{key}_not_{predicate}"] = f[0] if f else ""
        row[key] = (p.lo + p.hi) / 2 if ends else ""
        row["width"] = p.hi - p.lo if ends else ""
        el = [r.elapsed_s for r in p.evals.values() if math.isfinite(r.elapsed_s)]
        unresolved = unresolved_runs(p)
        note = p.note
        if unresolved is not None and unresolved == len(p.evals):
            note += ("; " if note else "") + (
                f"{UNRESOLVED} (results.resolved is false in all {unresolved}): its "
                f"{predicate} verdicts are not evidence about the physics (raise the "
                f"resolution)")
        row.update({"status": p.status, "note": note,
                    "caveats": " | ".join(end_caveats(p, key, predicate)) if ends else "",
                    "rounds": p.rounds,
                    "runs": len(p.evals),
                    "unresolved_runs": "" if unresolved is None else unresolved,
                    "wall_time_per_run_s": sum(el) / len(el) if el else "",
                    "cpu_hours": sum(cpu_seconds(r) for r in p.evals.values()
                                     if math.isfinite(r.elapsed_s)) / 3600})
        rows.append(row)
    return rows


def main(opts, log) -> int:
    from gridisc.campaign.runner import Engine, campaign_lock
    from gridisc.engine.signals import campaign_stop
    key = opts["bracket"][0]
    out: Path = opts["outdir"]
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"sweep: outdir {out} cannot be written: {exc.strerror}") from None
    # the directory held between the rounds and the signals held, from start to end
    with campaign_lock(out / "runs", "sweep"), campaign_stop("the sweep"):
        try:
            with Engine(opts["engine"], opts["workers"], opts["scheduler"], where=W,
                        launch=opts["launch"]) as eng:
                points, assigns, results = run(opts, eng, lambda: eng.slots, log)
        except CampaignInterrupted as stopped:
            done = getattr(stopped, "bracket", None)
            if done is not None:        # the tables of what is done, then exit as a run (130)
                points, assigns, results = done
                written = write_partial(
                    [(out / "table.csv", lambda: run_table(opts, assigns, results)),
                     (out / "boundary.csv",
                      lambda: boundary_rows(points, key, opts["predicate"]))], log)
                write_record(opts, "stopped", written, log)
            raise
        write_csv(out / "table.csv", run_table(opts, assigns, results))
        rows = boundary_rows(points, key, opts["predicate"])
        write_csv(out / "boundary.csv", rows)
        from gridisc.analysis.sweep_plot import boundary_figure
        fig = boundary_figure(rows, key, opts["predicate"], list(opts["swept"]), opts["x"],
                              out / "boundary.png", bracket=tuple(opts["bracket"][1:]),
                              description=command(opts))
        write_record(opts, "complete", ["table.csv", "boundary.csv", "boundary.png"], log,
                     failed=sum(not r.ok for r in results))
    log(f"boundary: {out / 'boundary.csv'}; figure: {fig}; table: {out / 'table.csv'} "
        f"({len(results)} runs, {sum(r.reused for r in results)} reused)")
    bad = [r for r in rows if r["status"] != "converged"]
    warned = [r for r in rows if r["status"] == "converged" and r["caveats"]]
    if warned:
        print(f"sweep: {len(warned)} of {len(rows)} converged point(s) carry caveats from "
              f"the runs at their bracket's ends (the caveats column of boundary.csv): "
              f"{warned[0]['caveats']}" + (" ..." if len(warned) > 1 else ""),
              file=sys.stderr)
    if bad:
        print(f"sweep: {len(bad)} of {len(rows)} point(s) did not converge (see the status "
              f"column of boundary.csv)", file=sys.stderr)
        return 1
    return 0
