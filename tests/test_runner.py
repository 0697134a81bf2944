"""The runner (reuse by stamp, failures, lost workers) and the one key=value parser."""
import json
from pathlib import Path

import pytest
from hypothesis import given, strategies as st

import gridisc
from gridisc.errors import ConfigError
from gridisc.campaign.runner import STAMP, Engine, InlineExecutor, RunSpec, run_specs
from gridisc.config.words import convert_list, parse_bracket, parse_words, split_list, split_words

HERE = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def scenes(monkeypatch):
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))


def spec(beta, *extra):
    return RunSpec(f"b{beta}", ("problem=threshold", f"beta={beta}", *extra))


def quiet(m):
    pass


# --- words --------------------------------------------------------------------------------

def test_split_words_and_duplicates():
    assert split_words(["a=1", "b= x ", "c=p=q"]) == [("a", "1"), ("b", "x"), ("c", "p=q")]
    with pytest.raises(ConfigError, match="nr is given twice"):
        split_words(["nr=1", "q=2", "nr=3"])
    # config files stack, so config= may repeat
    assert len(split_words(["config=a.toml", "config=b.toml"])) == 2
    with pytest.raises(ConfigError, match="expected key=value"):
        split_words(["nr"])
    with pytest.raises(ConfigError, match="expected key=value"):
        split_words(["=3"])


def test_duplicate_key_on_the_command_line(capsys):
    from gridisc.cli.main import main
    assert main(["problem=shock", "nr=100", "nr=200", "outdir=/nonexistent/never"]) == 2
    e = capsys.readouterr().err.strip()
    assert e.startswith("error: ") and len(e.splitlines()) == 1 and "given twice" in e
    # and through the config parser that existing callers use
    from gridisc.config.convert import parse_argv
    with pytest.raises(ConfigError, match="given twice"):
        parse_argv(["q=1", "q=2"])


def test_lists_and_brackets():
    assert split_list("a, b,c") == ["a", "b", "c"]
    assert split_list("bracket(2,20),x") == ["bracket(2,20)", "x"]
    assert split_list("", allow_empty=True) == []
    for bad in ("", ",", "a,,b"):
        with pytest.raises(ConfigError):
            split_list(bad, "q")
    assert convert_list("1,2.5", "q", float, "numbers") == [1.0, 2.5]
    with pytest.raises(ConfigError, match="comma list of numbers"):
        convert_list("1,x", "q", float, "numbers")
    assert parse_bracket("bracket(2, 20)") == (2.0, 20.0)
    assert parse_bracket("2,20") is None
    for bad, msg in (("bracket(20,2)", "lo < hi"), ("bracket(2,2)", "lo < hi"),
                     ("bracket(2)", "two numbers"), ("bracket(a,b)", "two numbers"),
                     ("bracket(2,inf)", "finite"), ("bracket(2,3", "bracket(lo,hi)")):
        with pytest.raises(ConfigError, match=msg.replace("(", r"\(").replace(")", r"\)")):
            parse_bracket(bad, "beta")


def test_parse_words_fixed_keys():
    assert parse_words(["steps=3"], {"steps": "1", "outdir": ""}) == {"steps": "3",
                                                                      "outdir": ""}
    with pytest.raises(ConfigError, match="did you mean steps"):
        parse_words(["stepz=3"], {"steps": "1"}, where="bench")
    with pytest.raises(ConfigError, match="given twice"):
        parse_words(["steps=3", "steps=4"], {"steps": "1"})


# --- the runner ----------------------------------------------------------------------------

def test_reuse_by_words_and_version(tmp_path, monkeypatch):
    specs = [spec(b) for b in (1, 2, 3)]
    res = run_specs(specs, tmp_path, InlineExecutor(), log=quiet)
    assert [r.status for r in res] == ["ok"] * 3 and not any(r.reused for r in res)
    assert [r.summary["results"]["fragmented"] for r in res] == [True, True, True]
    for r in res:
        stamp = json.loads((Path(r.outdir) / STAMP).read_text())
        assert stamp["words"] == list(r.spec.words)
        assert stamp["gridisc_version"] == gridisc.code_version()
    lines = []
    res2 = run_specs(specs + [spec(9)], tmp_path, InlineExecutor(), log=lines.append)
    assert [r.reused for r in res2] == [True, True, True, False]
    assert "1 to run" in lines[0] and "3 reused" in lines[0]
    assert res2[3].summary["results"]["fragmented"] is False
    # a run made under another name with the same words is found too
    moved = [RunSpec("other-name", specs[0].words)]
    assert run_specs(moved, tmp_path, InlineExecutor(), log=quiet)[0].reused
    # another code version: nothing is reused
    monkeypatch.setattr(gridisc.version, "code_version", lambda: "0.0.0+other")
    res3 = run_specs(specs, tmp_path, InlineExecutor(), log=quiet)
    assert not any(r.reused for r in res3)


def test_identity_leaves_out_the_wall_clock_words(tmp_path):
    """A run's identity is its words without threads, checkpoint_every and progress_s (short
    or full key): with only those changed a stopped run continues from its checkpoint and a
    finished one is reused (tests/test_sweep.py runs the second); any other word tells runs
    apart."""
    from gridisc.campaign.runner import _started_by, _start_afresh, identity
    words = ("problem=threshold", "beta=2")
    assert identity(words + ("threads=2", "run.checkpoint_every=5", "io.progress_s=1")) == words
    assert identity(("threads=2",) + words + ("progress_s=3",)) == words
    assert identity(words + ("retries=1",)) == words + ("retries=1",)   # retries change steps
    v = gridisc.code_version()
    _start_afresh(tmp_path, words + ("threads=1",), v)
    assert _started_by(tmp_path, words + ("threads=2", "checkpoint_every=1"), v)
    assert not _started_by(tmp_path, ("problem=threshold", "beta=3", "threads=1"), v)


def test_failed_run_recorded_and_campaign_goes_on(tmp_path):
    specs = [spec(b, "explode=2") for b in (1, 2, 3)]
    lines = []
    res = run_specs(specs, tmp_path, InlineExecutor(), retries=1, log=lines.append)
    assert [r.status for r in res] == ["ok", "failed", "ok"]
    assert "synthetic failure at beta=2" in res[1].error and res[1].attempts == 2
    assert any("retry 1/1" in ln for ln in lines)
    # the stamp is written only after success
    assert not (tmp_path / "b2" / STAMP).exists() and (tmp_path / "b1" / STAMP).exists()
    # one progress line per finished run, with done/total and an ETA
    prog = [ln for ln in lines if ln.lstrip().startswith("[")]
    assert len(prog) == 3 and "[3/3]" in prog[-1] and all("ETA" in ln for ln in prog)
    # a failed run is tried again next time, and the finished ones are reused
    res2 = run_specs(specs, tmp_path, InlineExecutor(), log=quiet)
    assert [r.reused for r in res2] == [True, False, True]


def test_lost_worker_loses_nothing_finished(tmp_path):
    """A worker process that dies mid-run breaks the local pool: the run it held is failed
    ('worker lost'), the others (queued, or stopped on the other worker by the broken pool)
    run on a fresh pool (before 2026-12-25 every unfinished run was a failed row), every
    run that had finished is kept, and a rerun reuses them."""
    specs = [spec(b, "die=4") for b in (1, 2, 3, 4)]
    with Engine("local", 2) as eng:
        res = run_specs(specs, tmp_path, eng, log=quiet)
    by = {r.spec.name: r for r in res}
    assert by["b4"].status == "failed" and "worker lost" in by["b4"].error
    # the first run dies at once, the other worker's sleeps 1 s, two are queued
    first = [spec(b, "die=1", "delay=1") for b in (1, 2, 3, 4)]
    with Engine("local", 2) as eng:
        res1 = run_specs(first, tmp_path / "first", eng, log=quiet)
    by1 = {r.spec.name: r for r in res1}
    assert by1["b1"].status == "failed" and "worker lost" in by1["b1"].error
    assert [by1[n].status for n in ("b2", "b3", "b4")] == ["ok"] * 3
    assert all(by1[n].attempts == 1 for n in ("b2", "b3", "b4"))
    ok = [r.spec.name for r in res if r.ok]
    for name in ok:
        assert (tmp_path / name / STAMP).exists()
    rest = [s for s in specs if s.name != "b4"]           # (b4 would kill this process)
    res2 = run_specs(rest, tmp_path, InlineExecutor(), log=quiet)
    # every run that had finished is reused; a run in flight when the pool broke may have
    # finished (and stamped itself) after it: a pool worker takes the pool's SIGTERM as a
    # stop after the step, so that one is reused too, or continued from its checkpoint
    reused = {r.spec.name for r in res2 if r.reused}
    assert set(ok) <= reused and all(r.ok for r in res2)


def test_a_pool_that_breaks_before_any_run_ends_the_campaign(tmp_path):
    """Workers that die as they start break each fresh pool before any run begins: each run
    is taken again once without an attempt, then is a failed row (a review found the
    first form of the recovery resubmitting for ever)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor
    from procs import die_at_start

    class Dying(Engine):
        def _local_pool(self):
            return ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("spawn"),
                                       initializer=die_at_start)
    with Dying("local", 2) as eng:
        res = run_specs([spec(1), spec(2)], tmp_path, eng, log=quiet)
    assert [r.status for r in res] == ["failed", "failed"]
    assert all("worker lost" in r.error for r in res)


def test_results_come_back_through_the_executor(tmp_path):
    """The summary is what the worker returned, not re-read from the coordinator's disk."""
    res = run_specs([spec(5)], tmp_path, InlineExecutor(), log=quiet)[0]
    (Path(res.outdir) / "summary.json").unlink()
    assert res.summary["results"]["beta_seen"] == 5.0


def test_study_records_a_failed_run_and_finishes_the_rest(tmp_path):
    """study entropy on the runner: a run that becomes unphysical (Toro 5 without viscosity
    at CFL 1, as in test_cli) is a failed row with its error; the others are in the table."""
    from gridisc.campaign.entropy_study import failed_rows, parse, run_all, table_rows
    opts = parse(["workers=1", f"outdir={tmp_path}"])
    runs = [{"name": "ok", "problem": "riemann", "solver": "zeus", "q": 1.41, "nr": 100,
             "words": ["problem=riemann", "case=sod", "q=1.41", "nr=100"]},
            {"name": "bad", "problem": "riemann", "solver": "zeus", "q": 0.0, "nr": 100,
             "words": ["problem=riemann", "case=toro5", "q=0", "cfl=1", "retries=0"]}]
    res = run_all(opts, runs, log=quiet)
    assert [r.get("status", "ok") for r in res] == ["ok", "failed"]
    assert len(table_rows(res)) == 1
    (bad,) = failed_rows(res)
    assert bad["status"] == "failed" and "cell" in bad["error"]


# --- property-based: the word parser round-trips what it is given ---------------------------

_key = st.from_regex(r"[a-z][a-z0-9_]{0,6}(\.[a-z][a-z0-9_]{0,6})?", fullmatch=True)
_value = st.from_regex(r"[A-Za-z0-9_.+/:-]{0,8}", fullmatch=True)
_item = st.from_regex(r"[A-Za-z0-9_.+-]{1,6}", fullmatch=True)


@given(st.dictionaries(_key, _value, max_size=6))
def test_split_words_round_trip(d):
    words = [f"{k}={v}" for k, v in d.items()]
    assert split_words(words) == list(d.items())
    k = next(iter(d), "config")
    if k != "config":                      # config= may repeat (its files stack)
        with pytest.raises(ConfigError, match="given twice"):
            split_words(words + [f"{k}=x"])


@given(st.lists(_item, min_size=1, max_size=6))
def test_split_list_round_trip(items):
    assert split_list(",".join(items)) == items
    assert split_list(" , ".join(items)) == items


@pytest.mark.parametrize("words,msg", [
    (["q=0.5,0.5"], "q=0.5,0.5 lists a value twice (0.5)"),
    (["nr=100,100.0"], "nr=100,100.0 lists a value twice (100)"),
    (["riemann_nr=100,100"], "lists a value twice"),
    (["hllc_nr=100,100"], "lists a value twice"),
    (["solvers=zeus,zeus"], "solvers=zeus,zeus lists a value twice (zeus)"),
    (["q=inf"], "finite numbers >= 0"),
    (["q=1e400"], "finite numbers >= 0"),
    (["cfl=0"], "cfl='0' must be a number in (0, 1]"),
    (["cfl=1.5"], "must be a number in (0, 1]"),
    (["cfl=x"], "must be a number in (0, 1]"),
])
def test_study_entropy_refuses_a_repeated_or_infinite_value_in_one_line(capsys, tmp_path,
                                                                       words, msg):
    """Before 2026-12-25 a value twice was a traceback (run specs must have distinct names),
    and q=inf a failed row after the study had started."""
    from gridisc.cli.main import main
    assert main(["study", "entropy", *words, f"outdir={tmp_path / 's'}"]) == 2
    e = capsys.readouterr().err
    assert "Traceback" not in e and msg in e, e
    assert not (tmp_path / "s" / "runs").exists()


def test_study_entropy_takes_a_courant_number_and_records_it(tmp_path):
    """cfl= (since 2026-12-25; "unknown key" before): every run's run.cfl, in its words,
    name, table row and the regenerate command; the default keeps the runs' own words and
    names, so a study at the default reuses the runs made before the key existed."""
    from gridisc.analysis.entropy_report import regenerate_command
    from gridisc.campaign.entropy_study import parse, plan, table_rows
    base = ["q=0.5", "nr=100", "problems=shock", f"outdir={tmp_path}"]
    plain, other = plan(parse(base)), plan(parse([*base, "cfl=0.2"]))
    assert all(not any(w.startswith("run.cfl") for w in r["words"]) for r in plain)
    assert all("cfl" not in r["name"] for r in plain) and {r["cfl"] for r in plain} == {0.5}
    assert all("run.cfl=0.2" in r["words"] and r["name"].endswith("-cfl0.2") for r in other)
    assert "cfl=0.2" in regenerate_command(parse([*base, "cfl=0.2"]))
    assert "cfl=0.5" in regenerate_command(parse(base))
    summary = {"results": {"entropy_change_integral": 1.0}, "steps": 1, "wall_time_s": 1.0,
               "step_time_s": 1.0, "cell_updates_per_s": 1.0}
    rows = table_rows([{**r, "summary": summary} for r in other])
    assert {row["cfl"] for row in rows} == {0.2}


def test_study_entropy_names_close_q_apart():
    """%g made q=1.0000001 and 1.0000002 one name ("q1"), one run directory for both."""
    from gridisc.campaign.entropy_study import fmt_q
    assert fmt_q(1.0000001) != fmt_q(1.0000002)
    assert [fmt_q(q) for q in (0.0, 0.5, 1.41, 3.0)] == ["0", "0.5", "1.41", "3"]


def test_study_entropy_runs_dir_that_cannot_be_made_is_one_line(capsys, tmp_path):
    from gridisc.cli.main import main
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "runs").write_text("")
    assert main(["study", "entropy", "q=0.5", "nr=100", f"outdir={tmp_path / 's'}"]) == 2
    e = capsys.readouterr().err
    assert "Traceback" not in e and "cannot be written" in e, e
