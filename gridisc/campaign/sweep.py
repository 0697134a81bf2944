"""``python -m gridisc sweep``: a campaign of runs over a product of parameter values.

    python -m gridisc sweep problem=shock q=0,1.41 nr=100,200 tmax=0.2 outdir=sweeps/q
    python -m gridisc sweep problem=fragmentation beta=bracket(2,20) tol=0.5 res=256,512 \\
        q=0.5,1.41 outdir=sweeps/bcrit engine=dask

A word ``key=a,b,c`` sweeps that key; ``key=bracket(lo,hi)`` (one key at most, with ``tol=``)
finds the boundary of a boolean result in it (:mod:`gridisc.campaign.bracket`); every other
word applies to all runs. The sweep's own keys: ``outdir`` (required: the sweep's directory,
rerun with the same one to resume or extend), ``engine=local|dask``, ``workers``,
``scheduler``, ``retries``, ``ranks`` and ``launcher`` (MPI runs, docs/sweeps.md), and for a
bracket ``tol``, ``predicate`` (the boolean result, default ``fragmented``), ``x`` (the
figure's x axis) and ``per_round`` (values per bracket and round, default 1: bisection; the
brackets depend on it, never on the workers). A scene key with one of these names is
reached by its section (``section.key=``). Runs go to ``<outdir>/runs/<name>/``;
``<outdir>/table.csv`` has one row per run, and ``<outdir>/sweep.json`` records the code
version, the command and its settings (:func:`~gridisc.campaign.specs.write_record`). The runs are run through :mod:`gridisc.campaign.runner`:
finished runs are reused, so a killed sweep is resumed and an extended one runs only the new
values. A SIGINT, SIGTERM or SIGHUP stops the sweep: its runs in flight stop with checkpoints,
the table is written with what is done (a bracket's ``boundary.csv`` too, with the brackets
of its last whole round), and it exits 130; the same command continues it.
"""
from __future__ import annotations

import sys

from gridisc.campaign.specs import (W, grid, make_spec, parse, run_table, validate, write_csv,
                                    write_partial, write_record)
from gridisc.errors import ConfigError


def main(argv: list[str], log=None) -> int:
    from gridisc.campaign.runner import CampaignInterrupted, Engine, campaign_lock, run_specs
    from gridisc.engine.signals import campaign_stop
    log = log or (lambda m: print(m, flush=True))
    opts = parse(argv)
    out = opts["outdir"]
    if opts["bracket"] is not None:
        from gridisc.campaign.bracket import main as bracket_main
        return bracket_main(opts, log)
    assigns = grid(opts)
    specs = [make_spec(opts, a) for a in assigns]
    validate(opts, specs)
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"sweep: outdir {out} cannot be written: {exc.strerror}") from None
    # the directory held and the signals held, from start to end (runner, engine.signals)
    with campaign_lock(out / "runs", "sweep"), campaign_stop("the sweep"):
        try:
            with Engine(opts["engine"], opts["workers"], opts["scheduler"], where=W,
                        launch=opts["launch"]) as eng:
                results = run_specs(specs, out / "runs", eng, retries=opts["retries"],
                                    log=log, label="sweep")
        except CampaignInterrupted as stopped:
            # the table of what is done (the rest: interrupted / not run), then exit as a run
            written = write_partial([(out / "table.csv", lambda done=stopped.results:
                                      run_table(opts, assigns, done))], log)
            write_record(opts, "stopped", written, log)
            raise
        rows = run_table(opts, assigns, results)
        write_csv(out / "table.csv", rows)
        failed = [r for r in results if not r.ok]
        write_record(opts, "complete", ["table.csv"], log, failed=len(failed))
    log(f"table: {out / 'table.csv'} ({len(rows)} runs, {sum(r.reused for r in results)} "
        f"reused, {len(failed)} failed)")
    if failed:
        print(f"sweep: {len(failed)} of {len(rows)} run(s) failed (their rows in table.csv "
              f"say why); rerun the same command to retry them", file=sys.stderr)
        return 1
    return 0
