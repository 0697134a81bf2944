"""``python -m gridisc study sheet``: the seeds' combination into one beta_crit, a tiny study's
table, figure and summary checked against its own runs, the reuse of every run by the same
command, and bad input as one line."""
import contextlib
import csv
import io
import json
import math
from pathlib import Path

import pytest

from gridisc.campaign.runner import STAMP
from gridisc.campaign.sheet_study import combine, scene_has
from gridisc.cli.main import main

COLUMNS = ["cells_per_h", "n", "L", "beta_lo", "beta_hi", "beta_crit", "seed_spread",
           "status", "caveats", "seeds", "rounds", "cells_per_h_settled", "runs", "failed_runs",
           "wall_time_per_run_s", "wall_time_s", "cpu_time_per_run_s", "cpu_hours"]
# 16^2 and 32^2 cells, 3 orbits: about 15 runs of a fraction of a second each
TINY = ["cells_per_h=2,4", "L=8", "orbits=3", "beta=bracket(0.25,2)", "tol=0.5", "workers=1"]


def read(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def study(out: Path):
    """Run the tiny study into ``out``: (exit status, stdout, stderr)."""
    o, e = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        rc = main(["study", "sheet", *TINY, f"outdir={out}"])
    return rc, o.getvalue(), e.getvalue()


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("sheet_study")
    return out, *study(out)


def v(seed, frag, not_frag, status="converged"):
    return {"seed": seed, "status": status, "note": "", "frag": frag, "not_frag": not_frag,
            "runs": 4}


def test_two_seeds_make_one_beta_crit():
    # two brackets that do not overlap: the error bar spans both, the estimate is the mean
    # of their midpoints (exact binary fractions, so == is exact)
    c = combine([v(1, 2.75, 3.25), v(2, 3.25, 3.75)])
    assert (c["beta_lo"], c["beta_hi"], c["beta_crit"]) == (2.75, 3.75, 3.25)
    assert c["seed_spread"] == 0.5 and c["status"] == "converged"
    # one seed without a bracket: no beta_crit at all (not the other seed's alone), and why
    c = combine([v(1, 2.75, 3.25), v(2, None, None, "not bracketed")])
    assert c["beta_crit"] == c["beta_lo"] == c["beta_hi"] == ""
    assert c["status"] == "no beta_crit (seed 2: not bracketed)" and c["caveats"] == ""
    # ... and the caveats its seeds' end runs carry are the row's still (they were dropped
    # before 2026-12-25: "not fragmented at every beta" from unresolved runs read as plain)
    c = combine([v(1, 2.75, 3.25), {**v(2, None, None, "not bracketed"),
                                    "caveats": ["beta=20: u"]}])
    assert c["caveats"] == "seed 2 beta=20: u"
    # fragmenting above the boundary and not below it is no beta_crit either
    assert combine([v(1, 3.25, 2.75)])["beta_crit"] == ""


def test_a_seed_not_bracketed_keeps_its_ends_caveats():
    """Not fragmented at both ends of the range, from runs that were unresolved: the seed's
    caveats name them (the row said only "not bracketed" before 2026-12-25)."""
    from gridisc.campaign.bracket import Point
    from gridisc.campaign.runner import RunResult, RunSpec
    from gridisc.campaign.sheet_study import seed_verdict

    def ran(**res):
        return RunResult(RunSpec("r", ()), "ok", {"results": res}, None, "", 0.0)
    plain = {2.0: ran(fragmented=False), 20.0: ran(fragmented=False)}
    p = Point({"seed": 1}, 2.0, 20.0, status="not bracketed", evals=plain)
    assert seed_verdict(p)["caveats"] == []
    p.evals = {2.0: ran(fragmented=False, resolved=False, resolution_note="u"),
               20.0: ran(fragmented=False)}
    assert seed_verdict(p)["caveats"] == ["beta=2: u"]


def test_tiny_study_table_and_figure(tiny):
    out, rc, stdout, stderr = tiny
    rows = read(out / "table.csv")
    runs = read(out / "runs.csv")
    seeds = read(out / "boundary.csv")
    assert list(rows[0]) == COLUMNS
    checked = said = 0          # brackets whose caveats were compared, and caveats found
    assert [(r["cells_per_h"], r["n"]) for r in rows] == [("2", "16"), ("4", "32")]
    assert all(r["status"] == "ok" for r in runs)
    assert rc == (0 if all(r["status"] == "converged" for r in rows) else 1)
    for r in rows:
        mine = [x for x in runs if x["n"] == r["n"]]
        pts = [p for p in seeds if p["n"] == r["n"]]
        assert int(r["runs"]) == len(mine) == sum(int(p["runs"]) for p in pts)
        # the cost is the sum over the resolution's runs (as the runs measured themselves)
        assert math.isclose(float(r["wall_time_s"]), sum(float(x["elapsed_s"]) for x in mine))
        assert math.isclose(float(r["cpu_hours"]), sum(float(x["cpu_hours"]) for x in mine))

        def frag(seed, beta, mine=mine):
            (x,) = [x for x in mine if x["seed"] == seed and float(x["beta"]) == beta]
            return x["fragmented"] == "True"
        # the settled resolution: the smallest beta of each seed that did not fragment
        cells = []
        for p in pts:
            ok = sorted((float(x["beta"]), x) for x in mine if x["seed"] == p["seed"]
                        and x["fragmented"] == "False" and x["cells_per_h"] != "")
            if ok:
                cells.append(float(ok[0][1]["cells_per_h"]))
        if cells:
            assert math.isclose(float(r["cells_per_h_settled"]), sum(cells) / len(cells))
        # each bracket's caveats are those its end runs report (runs.csv)
        for p in pts:
            checked += p["beta_fragmented"] != "" or p["beta_not_fragmented"] != ""
            for end in ("beta_fragmented", "beta_not_fragmented"):
                if p[end] == "":
                    continue
                (x,) = [x for x in mine if x["seed"] == p["seed"] and
                        float(x["beta"]) == float(p[end])]
                named = f"beta={float(p[end]):.6g}: "
                if x["resolved"] == "False":
                    assert named + "unresolved" in p["caveats"], p
                    said += 1
                if x["fragmented"] == "False" and x["quasi_steady"] == "False" and \
                        x["collapsed"] == "False":
                    assert named + "not quasi-steady" in p["caveats"], p
                    said += 1
        if r["status"] != "converged":
            assert r["beta_crit"] == r["beta_lo"] == r["beta_hi"] == ""
            assert any(f"seed {p['seed']}: {p['status']}" in r["status"] for p in pts
                       if p["status"] != "converged")
            continue
        # each seed's bracket is what its runs said: fragmented at one end, not at the other
        for p in pts:
            assert p["status"] == "converged"
            assert frag(p["seed"], float(p["beta_fragmented"]))
            assert not frag(p["seed"], float(p["beta_not_fragmented"]))
        lo = min(float(p["beta_fragmented"]) for p in pts)
        hi = max(float(p["beta_not_fragmented"]) for p in pts)
        crit = sum(float(p["beta"]) for p in pts) / len(pts)
        assert (float(r["beta_lo"]), float(r["beta_hi"])) == (lo, hi)
        assert math.isclose(float(r["beta_crit"]), crit) and lo <= crit <= hi
        assert hi - lo <= 0.5 * (1 + 1e-9) or float(r["seed_spread"]) > 0   # tol, or seeds
    # the tiny study's 3-orbit runs are neither settled nor resolved: the comparison above
    # met brackets and caveats (it is no test if it met none)
    assert checked >= 1 and said >= 1, (checked, said)
    png = (out / "betacrit.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    # the summary printed is the one saved; the JSON has the keys, their sources, the version
    assert stdout == (out / "README.md").read_text()
    s = json.loads((out / "summary.json").read_text())
    from gridisc.version import code_version
    assert s["gridisc_version"] == code_version()
    assert s["keys"]["cells_per_h"] == {"value": "2,4", "source": "command line"}
    assert s["keys"]["seeds"] == {"value": "1,2", "source": "default"}
    assert s["first_run_config"]["config"]["sheet"]["L"]["value"] == 8.0
    # stop_on_fragment=auto forwards true exactly when the scene has that key
    has = scene_has(["problem=sheet", "sg=true", "cooling=true"], "stop_on_fragment")
    assert ("stop_on_fragment=true" in s["scene_words"]) == has
    # progress on stderr, one line per finished run
    assert sum(" steps, " in line for line in stderr.splitlines()) == len(runs)


def test_same_command_reuses_every_run(tiny):
    out, rc, _, _ = tiny
    before = {p: p.stat().st_mtime_ns for p in out.glob(f"runs/*/{STAMP}")}
    table = (out / "table.csv").read_text()
    rc2, _, stderr = study(out)
    rounds = [line for line in stderr.splitlines() if line.startswith("bracket round")]
    assert rounds and all(" 0 to run" in line for line in rounds), rounds
    assert " steps, " not in stderr                    # no run executed
    assert {p: p.stat().st_mtime_ns for p in out.glob(f"runs/*/{STAMP}")} == before
    assert rc2 == rc and (out / "table.csv").read_text() == table   # costs from the stamps


@pytest.mark.parametrize("words, says", [
    (["cells_per_h="], "cells_per_h= is an empty list"),
    (["seeds="], "seeds= is an empty list"),
    (["beta=bracket(3,2)"], "the bracket needs lo < hi"),
    (["beta=bracket(2,2)"], "the bracket needs lo < hi"),
    (["beta=bracket(0,2)"], "the bracket needs lo > 0"),
    (["beta=3"], "must be bracket(lo,hi)"),
    (["cells_per_h=0,8"], "must be numbers > 0"),
    (["cells_per_h=-8"], "must be numbers > 0"),
    (["cells_per_h=2.5", "L=3"], "must be an integer >= 4"),
    (["cells_per_h=8,8"], "lists a resolution twice"),
    (["seeds=1,1"], "must be distinct integers >= 0"),
    (["noise=0"], "no beta fragments it"),
    (["tol=0"], "tol='0' must be a number > 0"),
    (["orbits=-1"], "orbits='-1' must be a number > 0"),
    (["workers=0"], "workers='0' must be an integer >= 1"),
    (["stop_on_fragment=maybe"], "must be auto, true or false"),
    (["follow_h=yes"], "follow_h='yes' must be true or false"),
    (["follow_h=true"], "follow_h=true needs a softening"),
    # refused before any run, not by each run in turn (2026-12-25)
    (["eps=1"], "sheet.eps=1 needs a softening"),
    (["softening=rational"], "needs sheet.eps > 0"),
    (["relax_beta=5"], "relax_orbits=0 makes none"),
    (["cells_per_hh=8"], "did you mean cells_per_h?"),
])
def test_bad_input_is_one_line(tmp_path, capsys, words, says):
    out = tmp_path / "never"
    assert main(["study", "sheet", *words, f"outdir={out}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: study sheet"), err
    assert says in err and "Traceback" not in err
    assert not out.exists()                            # nothing started


@pytest.mark.slow
def test_dask_gives_the_local_table(tiny, tmp_path):
    # the same study on a dask LocalCluster: the same brackets (the times aside)
    out, _, _, _ = tiny
    o, e = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(o), contextlib.redirect_stderr(e):
        # one worker, as the local study: the rounds' values depend on the slots
        main(["study", "sheet", *TINY, "engine=dask", f"outdir={tmp_path}"])
    times = ("wall_time_per_run_s", "wall_time_s", "cpu_time_per_run_s", "cpu_hours")

    def strip(rows):
        return [{k: x for k, x in r.items() if k not in times} for r in rows]
    assert strip(read(tmp_path / "table.csv")) == strip(read(out / "table.csv"))


def test_a_stopped_study_writes_its_partial_table_and_resumes_to_the_same_one(
        tiny, tmp_path, monkeypatch):
    """A signal in round 2 (simulated: the round's first run finishes, then the campaign is
    stopped), on a copy of the tiny study's runs (so every run is reused and the test is
    quick): the study exits 130 with table.csv, boundary.csv, README.md and summary.json
    marked partial, each unfinished seed `interrupted` with its bracket after round 1 (the
    ends and the middle of [0.25, 2]); the same command then writes the uninterrupted
    study's table."""
    import shutil
    from procs import stopping_in_round

    from gridisc.campaign import bracket
    whole, _, _, _ = tiny
    out = tmp_path / "stopped"
    shutil.copytree(whole / "runs", out / "runs")
    real, rounds = bracket.run_specs, []
    monkeypatch.setattr(bracket, "run_specs",
                        stopping_in_round(2, real, rounds, "study stopped by SIGTERM"))
    rc, stdout, stderr = study(out)
    assert rc == 130 and len(rounds) == 2
    assert "partial table and summary" in stderr
    # the points the whole study ended in round 1 are final here too; the others are
    # stopped, with their brackets after round 1 (one half of [0.25, 2]: the middle, 1.125,
    # is one of their ends)
    full_b, b = read(whole / "boundary.csv"), read(out / "boundary.csv")
    late = [int(x["rounds"]) > 1 for x in full_b]
    assert any(late), "the tiny study must need a second round for this test"
    mid = (0.25 + 2) / 2
    for x, y, stopped in zip(b, full_b, late):
        if not stopped:
            assert x == y
            continue
        assert x["status"] == "interrupted" and "rerun the same command" in x["note"]
        assert mid in (float(x["beta_fragmented"]), float(x["beta_not_fragmented"])), x
    rows, full = read(out / "table.csv"), read(whole / "table.csv")
    assert [r["cells_per_h"] for r in rows] == [r["cells_per_h"] for r in full]
    for r, f in zip(rows, full):
        mine = [(x["seed"], s) for x, s in zip(b, late) if x["n"] == r["n"]]
        if not any(s for _, s in mine):
            assert r == f
            continue
        assert r["beta_crit"] == "" and r["status"].startswith("no beta_crit")
        for seed, stopped in mine:
            said = [t for t in r["seeds"].split("; ") if t.startswith(f"seed {seed} ")]
            if stopped:
                assert f"seed {seed}: interrupted" in r["status"], r["status"]
                assert len(said) == 1, r["seeds"]
                assert said[0].split(" [caveats: ")[0].endswith("(interrupted)"), said[0]
                assert f"{mid:g}" in said[0], said[0]
    assert "Partial: the study was stopped" in (out / "README.md").read_text()
    assert "Partial: the study was stopped" in stdout
    assert json.loads((out / "summary.json").read_text())["stopped"] == \
        "study stopped by SIGTERM"
    monkeypatch.setattr(bracket, "run_specs", real)
    rc2, _, _ = study(out)
    assert rc2 == tiny[1] and read(out / "table.csv") == read(whole / "table.csv")
    assert json.loads((out / "summary.json").read_text())["stopped"] is None


def test_a_signal_while_the_study_writes_its_files_waits_for_them(tiny, tmp_path,
                                                                   monkeypatch):
    """A SIGTERM while the finished study draws its figure (called as the signal would call
    the handler in place then, so that a regression fails here rather than kill pytest):
    every file is still written, as the uninterrupted study's, and the command then exits
    130 saying they are complete."""
    import shutil

    from procs import signalled_in

    from gridisc.analysis import betacrit_plot
    whole, _, _, _ = tiny
    out = tmp_path / "late"
    shutil.copytree(whole / "runs", out / "runs")
    monkeypatch.setattr(betacrit_plot, "betacrit_png",
                        signalled_in(betacrit_plot.betacrit_png, "while the study writes"))
    rc, _, stderr = study(out)
    assert rc == 130 and "after its runs had finished; its outputs are complete" in stderr
    for name in ("table.csv", "betacrit.png", "boundary.csv", "runs.csv", "README.md",
                 "summary.json"):
        assert (out / name).stat().st_size > 0, name
    assert read(out / "table.csv") == read(whole / "table.csv")
    assert json.loads((out / "summary.json").read_text())["stopped"] is None
