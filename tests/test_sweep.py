"""``python -m gridisc sweep``: local and dask give one table, resume after a kill, failed
rows, bracketing a known boundary in the expected number of rounds, and bad input."""
import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gridisc.cli.main import main
from gridisc.campaign.runner import STAMP, InlineExecutor

HERE = Path(__file__).resolve().parent
TIMES = ("wall_time_s", "elapsed_s", "cpu_hours")        # all that may differ between runs
SHOCK = ["problem=shock", "q=0,1.41", "nr=100,200", "tmax=0.2"]


@pytest.fixture(autouse=True)
def scenes(monkeypatch):
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))


def table(path):
    with open(path) as fh:
        return [{k: v for k, v in r.items() if k not in TIMES} for r in csv.DictReader(fh)]


def err(capsys, argv, code=2):
    assert main(argv) == code
    e = capsys.readouterr().err.strip()
    assert "Traceback" not in e
    assert len(e.splitlines()) == 1 and e.startswith("error: "), e
    return e


def test_local_and_dask_identical(tmp_path, capsys):
    from distributed import LocalCluster
    assert main(["sweep", *SHOCK, "workers=2", f"outdir={tmp_path / 'local'}"]) == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      scheduler_kwargs={"dashboard": False}) as cluster:
        assert main(["sweep", *SHOCK, "engine=dask", f"scheduler={cluster.scheduler_address}",
                     f"outdir={tmp_path / 'dask'}"]) == 0
    a, b = table(tmp_path / "local" / "table.csv"), table(tmp_path / "dask" / "table.csv")
    assert a == b and len(a) == 4
    assert list(a[0])[:2] == ["q", "nr"]                     # named as on the command line
    assert {(r["q"], r["nr"]) for r in a} == {(q, n) for q in ("0", "1.41")
                                              for n in ("100", "200")}
    assert all(r["status"] == "ok" and r["error"] == "" and int(r["steps"]) > 0 for r in a)
    assert "shock_radius" in a[0] and "max_entropy_change" in a[0]   # the scene's results
    # extend: only the new values run, and it says how many it reused
    capsys.readouterr()
    assert main(["sweep", "problem=shock", "q=0,1.41,2", "nr=100,200", "tmax=0.2",
                 "workers=1", f"outdir={tmp_path / 'local'}"]) == 0
    out = capsys.readouterr().out
    assert "6 runs, 4 reused" in out and "2 to run" in out
    assert len(table(tmp_path / "local" / "table.csv")) == 6


def test_resume_after_kill(tmp_path, capsys):
    words = ["sweep", "problem=threshold", "beta=1,2,3,4,5,6", "delay=0.4", "workers=1"]
    env = {**os.environ, "GRIDISC_PROBLEMS": str(HERE / "problems")}
    d = tmp_path / "killed"
    p = subprocess.Popen([sys.executable, "-m", "gridisc", *words, f"outdir={d}"], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    try:
        deadline = time.time() + 120
        while len(list(d.glob(f"runs/*/{STAMP}"))) < 2 and time.time() < deadline:
            time.sleep(0.05)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    finished = len(list(d.glob(f"runs/*/{STAMP}")))
    assert 2 <= finished < 6 and not (d / "table.csv").exists()
    capsys.readouterr()
    assert main([*words, f"outdir={d}"]) == 0
    out = capsys.readouterr().out
    assert f"6 runs, {finished} reused" in out
    assert sum(ln.lstrip().startswith("[") for ln in out.splitlines()) == 6 - finished
    assert main([*words, f"outdir={tmp_path / 'whole'}"]) == 0
    resumed, whole = table(d / "table.csv"), table(tmp_path / "whole" / "table.csv")
    assert resumed == whole and len(whole) == 6 and all(r["status"] == "ok" for r in whole)
    rec = json.loads((d / "sweep.json").read_text())
    assert rec["status"] == "complete" and rec["failed_runs"] == 0
    assert rec["swept"] == {"beta": ["1", "2", "3", "4", "5", "6"]}
    assert rec["wall_clock"]["workers"] == 1 and rec["files"] == ["table.csv"]
    assert [r["fragmented"] for r in whole] == ["True"] * 6     # threshold 7.3 > every beta


def test_a_run_whose_verdict_cannot_tell_stops_its_point(tmp_path, capsys):
    """A run whose own verdict says its predicate is no evidence (not fragmented, with bound
    candidates it could not track) is never read as "not fragmented": its point ends
    ``inconclusive``, naming the run and the scene's note, with no boundary, and the sweep
    exits 1. Before 2026-12-25 the bracket read ``fragmented`` alone and converged on it."""
    d = tmp_path / "u"
    words = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "workers=1",
             "untracked=15", f"outdir={d}"]
    assert main(words) == 1
    (row,) = table(d / "boundary.csv")
    assert row["status"] == "inconclusive" and row["beta"] == "" and row["width"] == ""
    assert row["note"] == "the run at 20 cannot tell: synthetic: not followed"
    assert "1 of 1 point(s) did not converge" in capsys.readouterr().err
    # the same sweep without it converges (the control: the untracked end was the cause)
    assert main([w for w in words if w != "untracked=15" and not w.startswith("outdir=")]
                + [f"outdir={tmp_path / 'c'}"]) == 0


def test_an_inconclusive_point_keeps_the_bracket_of_its_last_whole_round():
    """A value inside the bracket that cannot tell stops the point, inconclusive; its row
    still gives the bracket its conclusive ends made (before 2026-12-25: none at all)."""
    from gridisc.campaign import bracket
    from gridisc.campaign.runner import RunResult, RunSpec

    def ran(frag, **more):
        return RunResult(RunSpec("r", ()), "ok", {"results": {"fragmented": frag, **more}},
                         None, "", 1.0)

    p = bracket.Point({}, 2.0, 20.0)
    p.evals = {2.0: ran(True), 20.0: ran(False)}
    bracket.update(p, "fragmented", 0.5)
    p.evals[11.0] = ran(False, tracking_resolved=False, tracking_note="not followed")
    bracket.update(p, "fragmented", 0.5)
    assert p.status == "inconclusive" and "the run at 11 cannot tell" in p.note
    (row,) = bracket.boundary_rows([p], "beta", "fragmented")
    assert (row["beta_fragmented"], row["beta_not_fragmented"]) == (2.0, 20.0)
    assert row["beta"] == 11.0 and row["width"] == 18.0


def test_the_caveats_of_a_brackets_ends_are_said(tmp_path, capsys):
    """A converged point whose end runs carry caveats (here: "not fragmented" that was not
    quasi-steady) keeps its boundary and says them: boundary.csv's ``caveats`` names each
    end's value, stderr says so, the exit status stays 0; without them the column is
    empty."""
    from gridisc.campaign import bracket
    d = tmp_path / "q"
    assert main(["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "workers=1",
                 "unsteady=true", f"outdir={d}"]) == 0
    (row,) = table(d / "boundary.csv")
    hi = float(row["beta_not_fragmented"])
    assert row["status"] == "converged" and float(row["beta_fragmented"]) < 7.3 <= hi
    assert row["caveats"] == (f"beta={hi:.6g}: not quasi-steady in its settled half "
                              f"(alpha_mean 0.5 against alpha_cooling 0.05)")
    assert "carry caveats" in capsys.readouterr().err
    assert main(["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "workers=1",
                 f"outdir={tmp_path / 'p'}"]) == 0
    assert table(tmp_path / "p" / "boundary.csv")[0]["caveats"] == ""
    # the rules, one by one, on results as a run reports them
    from gridisc.campaign.runner import RunResult, RunSpec

    def said(**res):
        r = RunResult(RunSpec("r", ()), "ok", {"results": res}, None, "", 0.0)
        return bracket.judged(r, "fragmented")
    assert said(fragmented=True, relax_fragmented=True, relax_note="n")[0] == "n"
    assert said(fragmented=False, tracking_resolved=False)[0].startswith("bound candidates")
    # a fragment confirmed across looks too far apart: kept, with its caveat (before
    # 2026-12-25 none); a disc seeded by round-off alone: a caveat; the unseeded sheet,
    # which tests no beta: no evidence
    assert said(fragmented=True, tracking_resolved=False, tracking_note="far") == \
        (None, ["far"])
    assert said(fragmented=True, tracking_resolved=False)[1][0].startswith("the fragment was")
    assert said(fragmented=False, seed_note="s") == (None, ["s"])
    assert said(fragmented=True, seed_note="s") == (None, ["s"])
    assert said(fragmented=False, seed_note="s", beta_tested=False)[0] == "s"
    assert said(fragmented=False, balance_note="b") == (None, ["b"])    # still heating
    assert said(fragmented=True, quasi_steady=False) == (None, [])        # never, when it did
    assert said(fragmented=False, resolved=False, resolution_note="u") == (None, ["u"])
    # a collapse with no bound candidate ends the run early: it cannot set the stable end
    assert said(fragmented=False, collapsed=True, quasi_steady=False)[0] == \
        "it collapsed (run.dt_floor) with no bound candidate, before its end"
    assert said(fragmented=False, collapsed=True, collapse_note="k")[0] == "k"
    assert said(fragmented=False, pending_note="p") == (None, ["p"])
    assert said(fragmented=True, fragment_lost_note="l") == (None, ["l"])
    assert said(fragmented=True, pending_note="p") == (None, [])   # confirmed: no matter
    assert said(fragmented=True, fragment_in_transient=True, transient_note="t") == \
        (None, ["t"])
    assert said(fragmented=False, cooling_limited=True, cooling_note="c") == (None, ["c"])
    # a stopped sweep's bracket so far needs ends that can tell
    def ran(**res):
        return RunResult(RunSpec("r", ()), "ok", {"results": res}, None, "", 0.0)
    p = bracket.Point({}, 2.0, 20.0, status="interrupted",
                      evals={2.0: ran(fragmented=True), 20.0: ran(fragmented=False)})
    assert bracket.bracketed_so_far(p, "fragmented")
    p.evals[20.0] = ran(fragmented=False, tracking_resolved=False)
    assert not bracket.bracketed_so_far(p, "fragmented")


def test_failed_run_is_a_row(tmp_path, capsys):
    d = tmp_path / "s"
    assert main(["sweep", "problem=threshold", "beta=1,2,9", "explode=2", "workers=1",
                 f"outdir={d}"]) == 1
    assert "1 of 3 run(s) failed" in capsys.readouterr().err
    rows = {r["beta"]: r for r in table(d / "table.csv")}
    assert rows["2"]["status"] == "failed" and "synthetic failure at beta=2" in rows["2"]["error"]
    assert rows["1"]["status"] == "ok" and rows["1"]["fragmented"] == "True"
    assert rows["9"]["status"] == "ok" and rows["9"]["fragmented"] == "False"
    # the scene names its table columns: exactly those, and not the list-valued result
    cols = list(next(csv.DictReader(open(d / "table.csv"))))
    assert cols[:4] == ["beta", "fragmented", "beta_seen", "n_clumps"] and "profile" not in cols


def test_a_rows_notes_keep_the_verdicts_caveats_its_columns_leave_out():
    """A scene that names its columns (the fragmentation scene's six) still shows what its
    verdict says of itself: every *_note result not a column, in ``notes``."""
    from gridisc.campaign.runner import RunResult, RunSpec
    from gridisc.campaign.specs import table
    res = {"fragmented": True, "resolved": False, "resolution_note": "unresolved: H spans",
           "transient_note": "formed in the transient", "seed_note": None}
    (row,) = table([{"beta": "3"}], [RunResult(RunSpec("r", ()), "ok", {"results": res},
                                               None, "/x/r", 1.0)],
                   ["fragmented", "resolved"])
    assert row["notes"] == ("resolution_note: unresolved: H spans | transient_note: formed "
                            "in the transient")
    (row,) = table([{}], [RunResult(RunSpec("r", ()), "ok", {"results": res}, None, "/x/r",
                                    1.0)], ["resolution_note"])
    assert row["notes"] == "transient_note: formed in the transient"   # not said twice


def test_a_row_says_where_its_run_stopped_early():
    """A run that stopped before its tmax (a collapse under run.dt_floor) has status ok and
    its results at the t it reached: the row carries that t and the summary's reason, and a
    run to tmax an empty reason."""
    from gridisc.campaign.runner import RunResult, RunSpec
    from gridisc.campaign.specs import table
    why = "the time step fell below run.dt_floor=0.01 of its initial value ...: a collapse"
    runs = [RunResult(RunSpec("a", ()), "ok", {"results": {}, "t": 3.5, "stopped_early": why},
                      None, "/x/a", 1.0),
            RunResult(RunSpec("b", ()), "ok", {"results": {}, "t": 6.0}, None, "/x/b", 1.0)]
    a, b = table([{"beta": "3"}, {"beta": "4"}], runs, [])
    assert (a["status"], a["t"], a["stopped_early"]) == ("ok", 3.5, why)
    assert (b["t"], b["stopped_early"]) == (6.0, "")


def test_a_generic_predicate_of_a_run_stopped_early_is_a_caveat():
    """A bracket over a predicate other than ``fragmented`` reads it from a run that may
    have stopped before its tmax: that run's caveats say so, with the t it reached."""
    from types import SimpleNamespace
    from gridisc.campaign.bracket import judged
    why = "the time step fell below run.dt_floor=0.01 of its initial value: a collapse"
    run = SimpleNamespace(summary={"results": {"hot": True}, "t": 3.5, "stopped_early": why})
    assert judged(run, "hot") == (None, [f"stopped early at t = 3.5: {why}"])
    run = SimpleNamespace(summary={"results": {"hot": True}, "t": 6.0})
    assert judged(run, "hot") == (None, [])


def expected_rounds(width, tol, k):
    """Each round splits every bracket into k + 1 equal parts (round 1 evaluates both ends
    and k values between them), so after n rounds the width is W / (k + 1)**n."""
    return math.ceil(math.log(width / tol) / math.log(k + 1))


@pytest.mark.parametrize("thresholds,k,slots", [("7.3", 2, 2), ("7.3,11.1", 1, 2),
                                                ("7.3", 4, 4)])
def test_bracketing_converges_in_the_expected_rounds(tmp_path, thresholds, k, slots):
    """bracket(2,20), tol=0.5: with per_round=2, 2 values per round: 18 / 3**n <= 0.5 needs
    n = 4 rounds; with the default (k = 1, bisection) 18 / 2**n <= 0.5 needs n = 6; with
    per_round=4, 18 / 5**n <= 0.5 needs n = 3."""
    from gridisc.campaign import specs as sweep
    from gridisc.campaign import bracket
    opts = sweep.parse(["problem=threshold", "beta=bracket(2,20)", "tol=0.5",
                        f"threshold={thresholds}", f"outdir={tmp_path}",
                        *([f"per_round={k}"] if k != 1 else [])])
    points, assigns, results = bracket.run(opts, InlineExecutor(), slots, log=lambda m: None)
    n = expected_rounds(18, 0.5, k)
    assert n == {1: 6, 2: 4, 4: 3}[k]
    for p in points:
        thr = float(p.assign.get("threshold", thresholds))
        assert p.status == "converged" and p.rounds == n
        assert p.lo < thr <= p.hi and p.hi - p.lo <= 0.5
        assert len(p.evals) == (k + 2) + k * (n - 1)        # no value evaluated twice
    assert len(results) == sum(len(p.evals) for p in points)


@pytest.mark.parametrize("thresholds", ["7.3", "7.3,11.1"])
def test_the_workers_never_change_a_bracket(tmp_path, thresholds):
    """The same sweep on 1, 2 and 4 slots runs the same values and ends with the same
    brackets: the values a round puts inside a bracket are per_round's, not the workers'
    (with k = slots // active points, one point on 2 slots ended in [7.1111, 7.3333] and on
    1 slot in [7.0625, 7.3438]). With more slots than values, one line says so."""
    from gridisc.campaign import specs as sweep
    from gridisc.campaign import bracket
    opts = sweep.parse(["problem=threshold", "beta=bracket(2,20)", "tol=0.5",
                        f"threshold={thresholds}", f"outdir={tmp_path}"])
    seen, said = [], {}
    for slots in (1, 2, 4):
        lines = []
        points, assigns, results = bracket.run(opts, InlineExecutor(), slots, log=lines.append)
        seen.append(([(p.assign, p.lo, p.hi, p.status, sorted(p.evals)) for p in points],
                     assigns))
        said[slots] = [m for m in lines if "would keep them busy" in m]
    assert seen[0] == seen[1] == seen[2]
    n = len(thresholds.split(","))
    assert all(p[3] == "converged" for p in seen[0][0])
    assert [bool(said[s]) for s in (1, 2, 4)] == [False, n < 2, True]
    assert len(said[4]) == 1 and f"per_round={4 // n}" in said[4][0]


def test_bracket_command_writes_boundary_and_figure(tmp_path, capsys):
    d = tmp_path / "b"
    argv = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "nr=8,16",
            "threshold=7.3,11.1", "workers=1", f"outdir={d}"]
    assert main(argv) == 0
    rows = list(csv.DictReader(open(d / "boundary.csv")))
    assert len(rows) == 4
    for r in rows:
        lo, hi = float(r["beta_fragmented"]), float(r["beta_not_fragmented"])
        assert lo < float(r["threshold"]) <= hi and hi - lo <= 0.5 + 1e-12
        assert r["status"] == "converged" and float(r["cpu_hours"]) > 0
        assert float(r["wall_time_per_run_s"]) > 0 and int(r["runs"]) > 0
    assert (d / "boundary.png").stat().st_size > 0
    runs = len(table(d / "table.csv"))
    assert runs == sum(int(r["runs"]) for r in rows)
    # the record beside the tables: the code version, the command, the bracket's settings
    # (before 2026-12-25 the tables and the figure carried neither version nor settings)
    from PIL import Image

    from gridisc.version import code_version
    rec = json.loads((d / "sweep.json").read_text())
    assert rec["gridisc_version"] == code_version() and rec["status"] == "complete"
    assert rec["words"] == argv[1:] and rec["command"].startswith("python -m gridisc sweep ")
    assert rec["bracket"] == {"key": "beta", "lo": 2.0, "hi": 20.0, "tol": 0.5,
                              "predicate": "fragmented", "per_round": 1}
    assert rec["swept"] == {"nr": ["8", "16"], "threshold": ["7.3", "11.1"]}
    assert rec["files"] == ["table.csv", "boundary.csv", "boundary.png"]
    text = Image.open(d / "boundary.png").text
    assert text["Description"] == rec["command"] and code_version() in text["Software"]
    # rerun: every round is found on disk
    capsys.readouterr()
    assert main(argv) == 0
    assert f"({runs} runs, {runs} reused)" in capsys.readouterr().out


def test_a_stopped_bracket_writes_what_is_done_and_resumes_to_the_same_boundary(
        tmp_path, capsys, monkeypatch):
    """A signal in round 3 (simulated: the round's first run finishes, then the campaign is
    stopped): the sweep exits 130 with table.csv holding every run so far (the stopped
    round's other `not run`) and boundary.csv each point's bracket after round 2, status
    interrupted; the same command then ends with the tables of an uninterrupted sweep,
    reusing the runs."""
    from procs import stopping_in_round

    from gridisc.campaign import bracket
    argv = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5",
            "threshold=7.3,11.1", "workers=1"]
    whole = tmp_path / "whole"
    assert main([*argv, f"outdir={whole}"]) == 0
    real, rounds = bracket.run_specs, []
    monkeypatch.setattr(bracket, "run_specs",
                        stopping_in_round(3, real, rounds, "sweep stopped by SIGTERM"))
    d = tmp_path / "b"
    assert main([*argv, f"outdir={d}"]) == 130
    assert "partial: the sweep was stopped" in capsys.readouterr().out
    # two points on one slot (k = 1): the ends and the middle, then one value a round each
    rows = table(d / "table.csv")
    assert rounds == [6, 2, 2] and len(rows) == 6 + 2 + 2
    assert [r["status"] for r in rows] == ["ok"] * 9 + ["not run"]
    b = list(csv.DictReader(open(d / "boundary.csv")))
    assert [r["status"] for r in b] == ["interrupted"] * 2
    assert json.loads((d / "sweep.json").read_text())["status"] == "stopped"
    assert all("rerun the same command" in r["note"] for r in b)
    # after two bisections of [2, 20]: [6.5, 11] holds 7.3 and [11, 15.5] holds 11.1 (the
    # test scene fragments below its threshold)
    assert [(float(r["beta_fragmented"]), float(r["beta_not_fragmented"])) for r in b] == \
        [(6.5, 11.0), (11.0, 15.5)]
    # the stopped round's finished run counts as the point's (and is reused below)
    assert [int(r["runs"]) for r in b] == [5, 4]
    monkeypatch.setattr(bracket, "run_specs", real)
    capsys.readouterr()
    assert main([*argv, f"outdir={d}"]) == 0
    assert ", 9 reused)" in capsys.readouterr().out
    drop = ("wall_time_per_run_s", "cpu_hours")
    same = [{k: v for k, v in r.items() if k not in drop}
            for r in csv.DictReader(open(d / "boundary.csv"))]
    assert same == [{k: v for k, v in r.items() if k not in drop}
                    for r in csv.DictReader(open(whole / "boundary.csv"))]
    assert table(d / "table.csv") == table(whole / "table.csv")


def test_a_bracket_stopped_between_rounds_starts_no_new_round(tmp_path, capsys, monkeypatch):
    """A SIGTERM that comes when every run of its round has finished (run_specs returns them
    all) still stops the sweep before its next round: exit 130, the tables of the two whole
    rounds, and the same command then ends as an uninterrupted sweep."""
    import signal
    from gridisc.campaign import bracket
    argv = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "threshold=7.3",
            "workers=1"]
    whole = tmp_path / "whole"
    assert main([*argv, f"outdir={whole}"]) == 0
    real, rounds = bracket.run_specs, []

    def signalled_after_round_2(specs, root, executor, **kw):
        rounds.append(len(specs))
        res = real(specs, root, executor, **kw)
        if len(rounds) == 2:       # between rounds: the handler in place then takes it (called
            # as the signal would call it, so that a regression fails here, not kills pytest)
            handler = signal.getsignal(signal.SIGTERM)
            assert callable(handler), "no SIGTERM handler between the rounds"
            handler(signal.SIGTERM, None)
        return res
    monkeypatch.setattr(bracket, "run_specs", signalled_after_round_2)
    d = tmp_path / "b"
    assert main([*argv, f"outdir={d}"]) == 130
    assert "before round 3" in capsys.readouterr().err
    assert rounds == [3, 1] and len(table(d / "table.csv")) == 4
    (b,) = list(csv.DictReader(open(d / "boundary.csv")))
    assert b["status"] == "interrupted" and "before round 3" in b["note"]
    assert (float(b["beta_fragmented"]), float(b["beta_not_fragmented"])) == (6.5, 11.0)
    monkeypatch.setattr(bracket, "run_specs", real)
    assert main([*argv, f"outdir={d}"]) == 0
    assert table(d / "table.csv") == table(whole / "table.csv")


def test_a_bracket_stopped_in_its_first_round_with_a_bad_predicate_still_exits_130(
        tmp_path, capsys, monkeypatch):
    """Stopped in round 1 after both ends finished, with a predicate= the round's check would
    have refused: the stop is the exit (130), both partial tables are written, and the point
    has no bracket (its ends are not readable as the predicate)."""
    import math
    from gridisc.campaign import bracket
    from gridisc.campaign.runner import CampaignInterrupted, RunResult
    real = bracket.run_specs

    def stopped_with_the_ends_done(specs, root, executor, **kw):
        ends = real([specs[0], specs[-1]], root, executor, **kw)
        rest = [RunResult(s, "not run", None, "the campaign was stopped", str(root / s.name),
                          math.nan) for s in specs[1:-1]]
        raise CampaignInterrupted("sweep stopped by SIGTERM", [ends[0], *rest, ends[1]])
    monkeypatch.setattr(bracket, "run_specs", stopped_with_the_ends_done)
    d = tmp_path / "b"
    words = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "workers=1",
             "predicate=n_clumps"]
    assert main([*words, f"outdir={d}"]) == 130
    assert len(table(d / "table.csv")) == 3
    (b,) = list(csv.DictReader(open(d / "boundary.csv")))
    assert b["status"] == "interrupted" and b["beta_n_clumps"] == b["beta"] == ""
    # a partial table that cannot be written (here a directory in its place) is said, and
    # the other is still written: the stop stays the exit status
    e = tmp_path / "e"
    (e / "boundary.csv").mkdir(parents=True)
    capsys.readouterr()
    assert main([*words, f"outdir={e}"]) == 130
    assert "the partial boundary.csv was not written" in capsys.readouterr().out
    assert len(table(e / "table.csv")) == 3


def test_bracket_predicate_must_be_a_boolean_result(tmp_path, capsys):
    base = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=5", "workers=1"]
    e = err(capsys, [*base, "predicate=n_clumps", f"outdir={tmp_path / 'a'}"])
    assert "is not a boolean result" in e
    e = err(capsys, [*base, "predicate=nosuch", f"outdir={tmp_path / 'b'}"])
    assert "no 'nosuch'" in e and "fragmented" in e
    # predicate= names any boolean result (here the same one, spelled out)
    assert main([*base, "predicate=fragmented", f"outdir={tmp_path / 'c'}"]) == 0


def test_a_shipped_scene_refuses_an_undeclared_predicate_before_any_run(tmp_path, capsys):
    """A shipped scene declares the boolean results a bracket can take (VERDICTS): any other
    predicate is refused before the first round, so no run starts (before 2026-12-25 a
    misspelt one was first looked for in that round's results, after its runs)."""
    base = ["sweep", "problem=shock", "q=bracket(0.5,1.5)", "tol=0.5", "nr=100", "tmax=0.2",
            "workers=1"]
    d = tmp_path / "a"
    e = err(capsys, [*base, "predicate=probes_resolvd", f"outdir={d}"])
    assert "did you mean probes_resolved?" in e and "probe_resolved_at_r1.125" in e, e
    # a probe the run does not have is no result of it (the run's probe_radii name them)
    e = err(capsys, [*base, "predicate=probe_resolved_at_r9", f"outdir={tmp_path / 'p'}"])
    assert "no such boolean result" in e, e
    assert not [r for r in (d / "runs").glob("*") if r.is_dir()]   # no run started
    e = err(capsys, [*base, f"outdir={tmp_path / 'b'}"])          # the default, fragmented
    assert "problem shock has no such boolean result" in e, e
    e = err(capsys, ["sweep", "problem=disc", "sigma0=bracket(1e-3,2e-3)", "tol=1e-3",
                     f"outdir={tmp_path / 'c'}"])
    assert "it has no boolean one" in e, e
    # a result the scene's pattern covers is taken, and the rounds read it (False at both
    # ends here: the point is not bracketed, which the exit status 1 says)
    d = tmp_path / "d"
    assert main([*base, "predicate=probe_resolved_at_r1.125", f"outdir={d}"]) == 1
    (b,) = list(csv.DictReader(open(d / "boundary.csv")))
    assert b["status"] == "not bracketed" and "r1.125 is False" in b["note"], b


BAD = [
    (["beta=bracket(20,2)", "tol=1"], "lo < hi"),
    (["beta=bracket(2,2)", "tol=1"], "lo < hi"),
    (["beta=bracket(2,20)"], "needs tol="),
    (["beta=bracket(2,20)", "tol=0"], "must be a number > 0"),
    (["beta=1,2", "tol=1"], "only go with a key=bracket"),
    (["betta=1,2"], "did you mean"),
    (["beta=1,2", "nrr=8"], "unknown key 'nrr'"),
    (["beta=,"], "empty list"),
    (["beta=1,,2"], "empty item"),
    (["beta=1,1"], "lists a value twice"),
    (["beta=1,1.0"], "are one run"),          # the same value, spelled twice
    (["seed=1,01"], "are one run"),
    (["beta=1,2", "beta=3"], "given twice"),
    (["beta=1,x"], "is not a valid float"),
    (["beta=1,2", "engine=spark"], "is not one of local, dask"),
    (["beta=1,2", "workers=0"], "workers"),
    (["beta=1,2", "scheduler=tcp://x:1"], "scheduler= is for engine=dask"),
    (["beta=1,2", "overwrite=true"], "set by the sweep"),
    (["beta=1,2", "engine=dask", "scheduler=/nonexistent/s.json"], "does not exist"),
    (["beta=1,2", "beta=bracket(1,2)", "tol=1"], "given twice"),
]


def _no_run(d) -> bool:
    """Nothing under the sweep's runs/ but the campaign's lock file (taken before the engine
    starts, and held to the end)."""
    return [p.name for p in d.glob("runs/*")] in ([], [".campaign.lock"])


@pytest.mark.parametrize("words,msg", BAD, ids=[" ".join(w) for w, _ in BAD])
def test_bad_input_one_line_no_run(capsys, tmp_path, words, msg):
    d = tmp_path / "s"
    e = err(capsys, ["sweep", "problem=threshold", *words, f"outdir={d}"])
    assert msg in e, e
    assert _no_run(d)


def test_missing_outdir(capsys):
    assert "give outdir=" in err(capsys, ["sweep", "problem=threshold", "beta=1,2"])


def test_dask_not_installed(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    monkeypatch.setitem(sys.modules, "distributed", None)
    d = tmp_path / "s"
    e = err(capsys, ["sweep", "problem=threshold", "beta=1,2", "engine=dask", f"outdir={d}"])
    assert 'pip install -e ".[dask]"' in e
    assert _no_run(d)


def test_unreachable_scheduler(capsys, tmp_path, monkeypatch):
    import socket
    from gridisc.campaign import runner
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:                 # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    d = tmp_path / "s"
    t = time.perf_counter()
    e = err(capsys, ["sweep", "problem=threshold", "beta=1,2", "engine=dask",
                     f"scheduler=tcp://127.0.0.1:{port}", f"outdir={d}"])
    assert "cannot reach the dask scheduler" in e and time.perf_counter() - t < 10
    assert _no_run(d)


def test_help_lists_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("run", "describe", "list", "study", "bench", "sweep"):
        assert f"\n  {cmd} " in out, cmd
    assert main(["sweep", "--help"]) == 0
    assert "bracket(lo,hi)" in capsys.readouterr().out
    assert main(["study", "--help"]) == 0
    assert "study entropy" in capsys.readouterr().out
    # run and describe have pages for users (they printed the config module's docstring)
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert "Exit status: 0 ok, 2 bad input" in out and "restart=SNAPSHOT" in out
    assert "Typed, layered configuration" not in out
    assert main(["describe", "--help"]) == 0
    assert "--markdown prints every parameter table" in capsys.readouterr().out
    e = err(capsys, ["frobnicate"])
    assert "unknown command 'frobnicate'" in e and "sweep" in e


def test_bracket_on_a_local_dask_cluster(tmp_path):
    """engine=dask without scheduler= starts a LocalCluster of workers=2 processes, which run
    each round's two values at once: one point, per_round=2, so 4 rounds (as above)."""
    d = tmp_path / "b"
    assert main(["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "engine=dask",
                 "workers=2", "per_round=2", f"outdir={d}"]) == 0
    (row,) = list(csv.DictReader(open(d / "boundary.csv")))
    assert row["status"] == "converged" and int(row["rounds"]) == 4 and int(row["runs"]) == 10
    assert float(row["beta_fragmented"]) < 7.3 <= float(row["beta_not_fragmented"])


def test_table_write_on_a_full_disk_is_one_line_and_keeps_the_runs(tmp_path, capsys,
                                                                   monkeypatch):
    """table.csv hitting a full disk: exit 4, one line saying the runs are kept and the same
    command writes the table, no temporary file left; the rerun reuses every run and writes
    it (issue 23)."""
    import errno
    import gridisc.io.files as files
    real = files.write_all

    def full_disk(fd, data):
        if ".table.csv." in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd, data)
    words = ["sweep", "problem=threshold", "beta=1,9", "workers=1", f"outdir={tmp_path / 's'}"]
    monkeypatch.setattr(files, "write_all", full_disk)
    e = err(capsys, words, code=4)
    assert "table.csv" in e and os.strerror(errno.ENOSPC) in e, e
    assert "runs are kept" in e and "rerun the same command" in e, e
    assert not [p for p in tmp_path.rglob("*") if ".tmp" in p.name]
    assert not (tmp_path / "s" / "table.csv").exists()
    assert len(list((tmp_path / "s").glob(f"runs/*/{STAMP}"))) == 2      # the runs are kept
    monkeypatch.setattr(files, "write_all", real)
    assert main(words) == 0
    assert "2 runs, 2 reused" in capsys.readouterr().out
    assert [r["beta"] for r in table(tmp_path / "s" / "table.csv")] == ["1", "9"]


@pytest.mark.parametrize("words,msg", [
    (["nr=bracket(100,200)", "tol=10"], "grid.nr is an int"),
    (["grid.nr=bracket(100,200)"], "grid.nr is an int"),
    (["solver=bracket(0,1)", "tol=0.5"], "run.solver is a str"),
])
def test_bracket_of_a_key_that_is_not_a_float(tmp_path, capsys, words, msg):
    """Bracketing narrows a real interval: an int or str key is refused in one line that names
    the key and its type, before anything is written (issue 23: it said "grid.nr='100.0' is
    not a valid int")."""
    e = err(capsys, ["sweep", "problem=shock", *words, f"outdir={tmp_path / 'b'}"])
    assert "bracketing is for float keys" in e and msg in e, e
    assert not (tmp_path / "b").exists()


def test_sweep_checks_threads_against_a_one_cpu_affinity_before_any_run(tmp_path):
    """Under a one-CPU affinity (taskset -c N) a local sweep with threads=2 fails at once
    with the run's one-line error, and runs nothing (issue 23: its runs started and failed
    one by one)."""
    cpu = min(os.sched_getaffinity(0))
    env = {**os.environ, "PYTHONPATH": str(HERE.parent), "OMP_WAIT_POLICY": "PASSIVE"}
    env.pop("NUMBA_NUM_THREADS", None)            # numba's count is the affinity's
    d = tmp_path / "t"
    r = subprocess.run([sys.executable, "-m", "gridisc", "sweep", "problem=shock", "q=0,1",
                        "nr=100", "threads=2", f"outdir={d}"], capture_output=True, text=True,
                       env=env, timeout=120, preexec_fn=lambda: os.sched_setaffinity(0, {cpu}))
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [r.stderr.strip()] and "Traceback" not in r.stderr
    assert "sweep (q0): run.threads=2 exceeds the 1 threads numba can use here" in r.stderr
    assert not d.exists() and r.stdout == ""


def test_a_run_of_another_code_version_is_said_before_it_is_replaced(tmp_path, capsys):
    """A finished run on disk made by another code version is not reused (its numbers may
    differ); the sweep says so, with the version, before its runs start."""
    import json
    out = tmp_path / "s"
    words = ["sweep", "problem=shock", "q=0.5,1.41", "nr=50", "tmax=0.05", "workers=1",
             f"outdir={out}"]
    assert main(words) == 0
    stamps = sorted(out.glob(f"runs/*/{STAMP}"))
    assert len(stamps) == 2
    st = json.loads(stamps[0].read_text())
    st["gridisc_version"] = "0.0.1+older"
    stamps[0].write_text(json.dumps(st))
    capsys.readouterr()
    assert main(words) == 0
    said = capsys.readouterr()
    text = said.out + said.err
    assert "2 runs, 1 reused" in text
    assert "1 of them finished on disk with another code version (0.0.1+older" in text
    # the rerun replaced it with this version's
    assert json.loads(stamps[0].read_text())["gridisc_version"] != "0.0.1+older"


@pytest.mark.parametrize("window", ["after the last round", "while it writes"])
def test_a_signal_after_a_brackets_runs_waits_for_its_files(tmp_path, capsys, monkeypatch,
                                                            window):
    """A SIGTERM when the bracket's last point has just ended (its round's runs all done, so
    no round is left to stop; it was forgotten and the sweep exited 0), or while the
    finished bracket draws boundary.png (it killed the sweep, leaving no figure): the handler
    in place then, called as the signal would call it. Both tables and the figure are
    written, as without the signal, and the sweep exits 130 saying they are complete."""
    from procs import signalled_in

    from gridisc.analysis import sweep_plot
    from gridisc.campaign import bracket
    argv = ["sweep", "problem=threshold", "beta=bracket(2,20)", "tol=0.5", "threshold=7.3",
            "workers=1"]
    whole = tmp_path / "whole"
    assert main([*argv, f"outdir={whole}"]) == 0
    if window == "while it writes":
        monkeypatch.setattr(sweep_plot, "boundary_figure",
                            signalled_in(sweep_plot.boundary_figure, "while the sweep writes"))
    else:
        monkeypatch.setattr(bracket, "update", signalled_in(
            bracket.update, "after the last round", after=True,
            when=lambda p, *a: p.status != "running"))
    d = tmp_path / "b"
    capsys.readouterr()
    assert main([*argv, f"outdir={d}"]) == 130
    assert "after its runs had finished; its outputs are complete" in capsys.readouterr().err
    assert (d / "boundary.png").stat().st_size > 0
    assert table(d / "table.csv") == table(whole / "table.csv")
    drop = ("wall_time_per_run_s", "cpu_hours")
    assert [{k: v for k, v in r.items() if k not in drop}
            for r in csv.DictReader(open(d / "boundary.csv"))] == \
        [{k: v for k, v in r.items() if k not in drop}
         for r in csv.DictReader(open(whole / "boundary.csv"))]


def test_a_signal_after_a_sweeps_runs_waits_for_its_table(tmp_path, capsys, monkeypatch):
    """A product sweep whose SIGTERM comes after its last run finished (run_specs has
    returned them all; it was forgotten and the sweep exited 0): the table is written, as
    without the signal, and the sweep exits 130 saying it is complete."""
    from procs import signalled_in

    from gridisc.campaign import runner
    argv = ["sweep", "problem=shock", "nr=32", "q=1,2", "tmax=0.05", "workers=1"]
    whole = tmp_path / "whole"
    assert main([*argv, f"outdir={whole}"]) == 0
    monkeypatch.setattr(runner, "run_specs",
                        signalled_in(runner.run_specs, "after the runs", after=True))
    d = tmp_path / "b"
    capsys.readouterr()
    assert main([*argv, f"outdir={d}"]) == 130
    assert "after its runs had finished; its outputs are complete" in capsys.readouterr().err
    assert table(d / "table.csv") == table(whole / "table.csv")


def test_an_edited_config_file_or_scene_is_not_reused(tmp_path, capsys, monkeypatch):
    """A run is reused only if what it read is unchanged: the words, the code version, and
    (since 2026-12-25) the bytes of its config= file and of a scene module outside the
    shipped ones. Before, an edited file left "3 runs, 3 reused" and the old verdicts."""
    import shutil
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    shutil.copy(HERE / "problems" / "threshold.py", scenes / "threshold.py")
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(scenes))
    cfg = tmp_path / "c.toml"
    cfg.write_text("threshold = 7.3\n")
    out = tmp_path / "s"
    words = ["sweep", "problem=threshold", f"config={cfg}", "beta=1,5,9", "workers=1",
             f"outdir={out}"]
    assert main(words) == 0
    assert [r["fragmented"] for r in table(out / "table.csv")] == ["True", "True", "False"]
    capsys.readouterr()
    assert main(words) == 0
    assert "3 runs, 3 reused" in capsys.readouterr().out      # unchanged: all reused
    cfg.write_text("threshold = 3\n")
    assert main(words) == 0
    said = capsys.readouterr()
    assert "3 runs, 0 reused" in said.out
    assert "3 of them finished on disk from a config= file or a scene module that has " \
           "changed" in said.out + said.err
    assert [r["fragmented"] for r in table(out / "table.csv")] == ["True", "False", "False"]
    # the scene's own text: its default threshold edited (the runs, on workers=1, execute
    # in this process, which had loaded the old module) runs them again, with the new code
    words = ["sweep", "problem=threshold", "beta=1,5,9", "workers=1", f"outdir={out}"]
    assert main(words) == 0
    assert [r["fragmented"] for r in table(out / "table.csv")] == ["True", "True", "False"]
    src = scenes / "threshold.py"
    text = src.read_text()
    edited = text.replace('param(7.3, "fragmented when', 'param(3.0, "fragmented when')
    assert edited != text
    src.write_text(edited)
    capsys.readouterr()
    assert main(words) == 0
    assert "3 runs, 0 reused" in capsys.readouterr().out
    assert [r["fragmented"] for r in table(out / "table.csv")] == ["True", "False", "False"]
    # however the words name the scene, and only its bytes (not where it lies) count
    from gridisc.campaign.runner import inputs_digest
    d = inputs_digest(["problem=threshold"])
    assert d and inputs_digest(["run.problem=threshold"]) == d
    named = tmp_path / "named.toml"
    named.write_text('problem = "threshold"\n')
    before = inputs_digest([f"config={named}"])
    src.write_text(edited + "\n# edited again\n")     # the scene a config file names
    assert inputs_digest([f"config={named}"]) != before
    assert inputs_digest(["problem=shock"]) == ""            # a shipped scene: the version's


def test_cpu_hours_count_the_threads_a_config_file_gives(tmp_path):
    """run.threads from a config= file is what the run holds: its cpu_hours are elapsed x 2
    (before 2026-12-25 only the command's words were read, and they counted one thread)."""
    import csv
    from gridisc.cli.main import main
    f = tmp_path / "thr.toml"
    f.write_text("[run]\nthreads = 2\n")
    d = tmp_path / "s"
    assert main(["sweep", "problem=shock", "nr=64", "tmax=0.05", "q=1,2", f"config={f}",
                 "workers=1", f"outdir={d}"]) == 0
    rows = list(csv.DictReader(open(d / "table.csv", newline="")))
    assert len(rows) == 2
    for r in rows:       # the same two numbers, as written (rounding of the csv aside)
        assert float(r["cpu_hours"]) == pytest.approx(2 * float(r["elapsed_s"]) / 3600,
                                                      rel=1e-9)


def _numba_threads() -> int:
    import numba
    return numba.config.NUMBA_NUM_THREADS


@pytest.mark.skipif(_numba_threads() < 2, reason="numba may use one thread here (a one-CPU "
                    "affinity, e.g. taskset -c 1): a sweep refuses threads=2")
def test_a_rerun_with_other_wall_clock_words_reuses_the_runs(tmp_path, capsys):
    """threads= and checkpoint_every= change how a run is computed, never its outputs: a
    finished sweep rerun with them reuses every run (before 2026-12-25 it ran them all again
    into new directories), its table is the same, and the cpu_hours of a reused run count
    the threads it was made with; a sweep over threads alone is one run twice, refused."""
    import csv
    d = tmp_path / "s"
    words = ["sweep", "problem=shock", "nr=64", "tmax=0.05", "q=1,2", "workers=1",
             f"outdir={d}"]
    assert main(words) == 0
    first = list(csv.DictReader(open(d / "table.csv", newline="")))
    capsys.readouterr()
    assert main([*words, "threads=2", "checkpoint_every=5"]) == 0
    out = capsys.readouterr().out
    assert "2 runs, 2 reused" in out and "0 to run" in out, out
    again = list(csv.DictReader(open(d / "table.csv", newline="")))
    assert [{k: v for k, v in r.items() if k not in TIMES} for r in again] == \
        [{k: v for k, v in r.items() if k not in TIMES} for r in first]
    for r in again:                 # made on one thread: elapsed x 1
        assert float(r["cpu_hours"]) == pytest.approx(float(r["elapsed_s"]) / 3600, rel=1e-9)
    assert sorted(p.name for p in (d / "runs").iterdir() if p.is_dir()) == \
        sorted(r["run"] for r in first)
    e = err(capsys, ["sweep", "problem=shock", "nr=64", "tmax=0.05", "threads=1,2",
                     f"outdir={tmp_path / 't'}"])
    assert "are one run" in e and "run.threads" in e, e


def test_a_partial_table_that_failed_is_not_in_the_stop_record(tmp_path):
    """write_partial returns what it wrote, so that sweep.json's files after a stop name only
    tables there are (a review found a failed partial table listed, 2026-12-25)."""
    from gridisc.campaign.specs import write_partial
    from gridisc.errors import OutputError

    def full():
        raise OutputError("the disk is full")
    said = []
    got = write_partial([(tmp_path / "table.csv", lambda: [{"a": 1}]),
                         (tmp_path / "boundary.csv", full)], said.append)
    assert got == ["table.csv"] and (tmp_path / "table.csv").exists()
    assert not (tmp_path / "boundary.csv").exists()
    assert any("boundary.csv was not written" in s for s in said)
