"""Checkpoints are outside the science: a wall-clock checkpoint or a signal's changes how a
run is computed, never its outputs, its history or its verdict (issue 23, item 1)."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

import gridisc
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation
from gridisc.errors import PhysicalStateError


def _times(out):
    return [gridisc.load(p).time for p in sorted((Path(out) / "snapshots").glob("snap_*.h5"))]


def _history(out):
    return (Path(out) / "history.csv").read_text()


def test_checkpoints_do_not_change_the_fragmentation_verdict(tmp_path):
    """The issue's case, smaller: with checkpoints every 0.03 s of wall clock the verdict, the
    snapshots and the history are those of the run without them (they differed: the
    checkpoints entered the scene's output series, alpha_mean 3.9e-5 against 8.5e-5)."""
    words = ["problem=fragmentation", "res=16", "orbits=0.5", "beta=3", "outputs=8"]
    plain = gridisc.run([*words, f"outdir={tmp_path / 'plain'}"])
    ckpt = gridisc.run([*words, "checkpoint_every=0.0005", f"outdir={tmp_path / 'ckpt'}"])
    assert (tmp_path / "ckpt" / "checkpoints" / "checkpoint.h5").exists()   # some were written
    assert json.dumps(ckpt["results"], sort_keys=True) == \
        json.dumps(plain["results"], sort_keys=True)
    assert _times(tmp_path / "ckpt") == _times(tmp_path / "plain")
    assert _history(tmp_path / "ckpt") == _history(tmp_path / "plain")


def test_a_restart_from_a_checkpoint_continues_the_1d_series(tmp_path):
    """A 1D run restarted from a mid-interval checkpoint: its snapshots come at the output
    times of the uninterrupted run (no checkpoint among them), numbered the same, with the
    same bits, and its history is the same."""
    words = ["problem=shock", "nr=400", "tmax=1", "dt_out=0.2"]
    straight = tmp_path / "straight"
    gridisc.run([*words, f"outdir={straight}"])
    cut = tmp_path / "cut"
    n_steps = gridisc.load(straight).step
    # stop at a step between two outputs: run.max_steps saves the reached state as a checkpoint
    sim = Simulation(resolve(parse_argv([*words, f"max_steps={n_steps // 2 + 1}",
                                         f"outdir={cut}"])))
    with pytest.raises(PhysicalStateError, match="max_steps"):
        sim.run()
    ckpt = Path(sim.summary["last_good_snapshot"])
    assert ckpt.parent.name == "checkpoints" and 0 < gridisc.load(ckpt).time < 1
    gridisc.run([f"restart={ckpt}", "max_steps=10000000"])
    assert _times(cut) == _times(straight)
    names = lambda d: sorted(p.name for p in (d / "snapshots").glob("*.h5"))   # noqa: E731
    assert names(cut) == names(straight)
    for p in sorted((straight / "snapshots").glob("snap_*.h5")):
        a, b = gridisc.load(p), gridisc.load(cut / "snapshots" / p.name)
        for k in a.fields:
            assert np.array_equal(a[k], b[k]), (p.name, k)
    assert _history(cut) == _history(straight)


def test_a_stop_at_a_look_keeps_the_look(tmp_path, monkeypatch):
    """A signal at a step where the scene's analysis is due (not an output step): the
    checkpoint holds that step's look, and the restart gives the uninterrupted run's results
    and history. Before 2026-12-25 the checkpoint was written before the look and the
    restart's next look came after it: the sheet lost one verdict sample and one detector
    look (alpha_mean 9 % off, a review's find), with status ok."""
    words = ["problem=sheet", "n=32", "L=16", "Q=1", "sg=true", "cooling=true", "beta=10",
             "noise=0.01", "orbits=2", "seed=1"]
    plain = gridisc.run([*words, f"outdir={tmp_path / 'plain'}"])
    flag = {}
    step = Simulation._step_with_retries

    def stepping(self, c, every):
        s = step(self, c, every)
        sample = math.floor(s.t_end * self.params.samples / (2 * math.pi) + 1e-9)
        if self.step >= 40 and not s.hit and s.t_end >= c.next_an and not flag and \
                sample > self.memo.get("sample_k", -1):
            flag["t"] = s.t_end   # this step's look (and the verdict's sample) is due: stop now
        return s
    monkeypatch.setattr(Simulation, "_step_with_retries", stepping)
    monkeypatch.setattr(Simulation, "_signal", lambda self, stop: "SIGTERM" if flag else None)
    cut = tmp_path / "cut"
    try:
        gridisc.run([*words, f"outdir={cut}"])
    except (KeyboardInterrupt, gridisc.errors.GridiscError):
        pass                        # (how the API says a stop; the summary below is the test)
    monkeypatch.undo()
    assert json.loads((cut / "summary.json").read_text())["status"] == "interrupted"
    ckpt = cut / "checkpoints" / "checkpoint.h5"
    assert gridisc.load(ckpt).time == flag["t"]
    again = gridisc.run([f"restart={ckpt}", f"outdir={cut}"])
    assert json.dumps(again["results"], sort_keys=True) == \
        json.dumps(plain["results"], sort_keys=True)
    assert _history(cut) == _history(tmp_path / "plain")


def test_a_signal_at_the_step_the_scene_stops_ends_the_run_as_uninterrupted(tmp_path,
                                                                           monkeypatch):
    """A signal in the very step whose look ends the run (stop_on_fragment confirms a
    fragment and sets the memo's stop): the run ends there, ok, with the uninterrupted run's
    results. Before 2026-12-25 the signal won: the checkpoint carried the stop, which a
    restart drops, so the restart ran on past the fragment."""
    words = ["problem=sheet", "n=64", "L=16", "Q=1", "orbits=3", "cooling=true", "sg=true",
             "noise=0.01", "seed=1", "beta=1", "stop_on_fragment=true"]
    plain = gridisc.run([*words, f"outdir={tmp_path / 'plain'}"])
    assert "stopped_early" in plain
    monkeypatch.setattr(Simulation, "_signal",
                        lambda self, stop: "SIGTERM" if "stop" in self.memo else None)
    try:
        cut = gridisc.run([*words, f"outdir={tmp_path / 'cut'}"])
    except KeyboardInterrupt as exc:        # (how a stopped run ends the API call)
        pytest.fail(f"the signal stopped a run that had reached its end: {exc}")
    assert cut["status"] == "ok" and cut["stopped_early"] == plain["stopped_early"]
    assert json.dumps(cut["results"], sort_keys=True) == \
        json.dumps(plain["results"], sort_keys=True)


# ---------------------------------------------------------------------------------------------
# the engine's review of 2026-12-25: what an interruption or a restart could still change

def test_a_signal_while_the_last_output_is_written_leaves_the_run_ok(tmp_path, monkeypatch):
    """A signal that comes once tmax's snapshot is written (the last step done): the run is
    done and ends ok with its results, as uninterrupted. Before 2026-12-25 it became
    "interrupted" with no results, and a restart of that snapshot was refused (not before
    tmax), so only a rerun from the start got the verdict back."""
    words = ["problem=shock", "nr=200", "tmax=0.2", "dt_out=0.1"]
    plain = gridisc.run([*words, f"outdir={tmp_path / 'plain'}"])
    monkeypatch.setattr(Simulation, "_signal",
                        lambda self, stop: "SIGINT" if self.t >= 0.2 else None)
    try:
        late = gridisc.run([*words, f"outdir={tmp_path / 'late'}"])
    except KeyboardInterrupt as exc:
        pytest.fail(f"a signal after the last output stopped a finished run: {exc}")
    assert late["status"] == "ok"
    assert json.dumps(late["results"], sort_keys=True) == \
        json.dumps(plain["results"], sort_keys=True)


def test_a_restart_opens_no_new_window_of_retries(tmp_path, monkeypatch):
    """Runs over RETRY_COPY_CELLS keep the state before a step (to retry it) only in the
    run's first RETRY_COPY_FIRST_STEPS steps. Counted from a restart, that window opened
    again, and a run checkpointed at step 25 and continued was retried past the step where
    the uninterrupted run failed (ok against failed, in the review's case at nr = 140000).
    Here the threshold is lowered to 0 cells so that a small grid is such a run."""
    from gridisc.engine import simulation
    monkeypatch.setattr(simulation, "RETRY_COPY_CELLS", 0)
    words = ["problem=riemann", "case=custom", "rho_l=1", "u_l=-30", "p_l=0.4", "rho_r=1",
             "u_r=30", "p_r=0.4", "cfl=0.9", "tmax=8e-4", "nr=2000"]
    with pytest.raises(PhysicalStateError) as plain:
        gridisc.run([*words, f"outdir={tmp_path / 'plain'}"])
    assert "no retry" in str(plain.value)
    with pytest.raises(PhysicalStateError, match="max_steps"):
        gridisc.run([*words, "max_steps=25", f"outdir={tmp_path / 'cut'}"])
    ckpt = tmp_path / "cut" / "checkpoints" / "checkpoint.h5"
    with pytest.raises(PhysicalStateError) as cont:
        gridisc.run([f"restart={ckpt}", "max_steps=1000000"])
    # the same step, the same cell, the same words (but the last good snapshot's path)
    assert str(cont.value).split("; last good")[0] == str(plain.value).split("; last good")[0]


def test_a_continuation_in_its_own_directory_holds_no_earlier_summary(tmp_path, monkeypatch):
    """While a run is continued in its own directory (and after it, if it is killed), no
    summary of the run before the continuation stays: an "ok" one at the earlier tmax
    stayed there before 2026-12-25 (it went only with later snapshots). The continued run's
    summary then lists every snapshot of the run, as an uninterrupted one's does."""
    words = ["problem=shock", "nr=200", "tmax=0.2", "dt_out=0.1"]
    first = gridisc.run([*words, f"outdir={tmp_path / 'a'}"])
    seen = []
    real = Simulation._start_and_step

    def look(self, *a, **kw):
        seen.append((Path(self.outdir) / "summary.json").exists())
        return real(self, *a, **kw)

    monkeypatch.setattr(Simulation, "_start_and_step", look)
    cont = gridisc.run([f"restart={first['snapshots'][-1]}", "tmax=0.3"])
    assert seen == [False]
    whole = gridisc.run([*words[:-2], "tmax=0.3", "dt_out=0.1", f"outdir={tmp_path / 'whole'}"])
    name = lambda paths: [Path(p).name for p in paths]       # noqa: E731
    assert name(cont["snapshots"]) == name(whole["snapshots"])
    assert len(cont["snapshots"]) == 4


def test_a_rerun_over_a_directory_leaves_no_checkpoint_of_the_run_it_replaced(tmp_path):
    """overwrite=true clears checkpoints/ with the other outputs: a checkpoint left behind
    was the file the docs say to restart from, and continuing it mixed the two runs'
    snapshots and histories into one directory that ended ok (before 2026-12-25)."""
    out = tmp_path / "r"
    with pytest.raises(PhysicalStateError, match="max_steps"):
        gridisc.run(["problem=shock", "nr=200", "tmax=0.2", "max_steps=5", f"outdir={out}"])
    assert (out / "checkpoints" / "checkpoint.h5").is_file()
    gridisc.run(["problem=shock", "nr=200", "tmax=0.1", f"outdir={out}", "overwrite=true"])
    assert not (out / "checkpoints" / "checkpoint.h5").exists()


def test_a_restarts_output_plan_is_judged_by_the_runs_first_step():
    """io.dt_out is refused when far below the first time step; on a restart the step there
    may have grown (a cooling sheet's doubles), and the restart was refused the dt_out its
    start had been given. The smaller of the run's first step and the current one is
    judged."""
    from types import SimpleNamespace

    from gridisc.engine.outputs import DENSE_OUTPUTS, check_output_plan
    from gridisc.errors import ConfigError
    cfg = SimpleNamespace(run=SimpleNamespace(tmax=10.0), io=SimpleNamespace(
        dt_out=0.015, max_output_gb=0.0, dense_outputs=False))
    solver = SimpleNamespace(fields=lambda: {}, max_dt=lambda t, step: (0.188, "cfl"))
    assert 0.188 / 0.015 > DENSE_OUTPUTS > 0.098 / 0.015     # refused alone, not with dt0
    with pytest.raises(ConfigError, match="below the first time step"):
        check_output_plan(cfg, solver, 5.0, 520, 3, Path("."))
    check_output_plan(cfg, solver, 5.0, 520, 3, Path("."), dt0=0.098)


def test_a_continuation_in_its_own_directory_stopped_before_its_next_snapshot(tmp_path,
                                                                             monkeypatch):
    """Stopped (run.max_steps) before it writes a snapshot of its own, a continuation in its
    own directory saves its checkpoint and its summary (the first form of the summary's
    earlier snapshots raised AttributeError there, review of 2026-12-25); and a
    continuation of that checkpoint that fails at once names the checkpoint, not the older
    snapshot before it, as its last good state."""
    out = tmp_path / "r"
    first = gridisc.run(["problem=shock", "nr=200", "tmax=0.4", "dt_out=0.1", f"outdir={out}"])
    snap = first["snapshots"][1]
    k = gridisc.load(snap).step
    with pytest.raises(PhysicalStateError, match="max_steps"):
        gridisc.run([f"restart={snap}", "overwrite=true", f"max_steps={k + 3}"])
    s = json.loads((out / "summary.json").read_text())
    ckpt = out / "checkpoints" / "checkpoint.h5"
    assert s["status"] == "failed" and Path(s["last_good_snapshot"]) == ckpt
    assert gridisc.load(ckpt).step == k + 3

    def boom(self, *a, **kw):
        raise PhysicalStateError("a step went wrong")

    monkeypatch.setattr(Simulation, "_loop", boom)
    with pytest.raises(PhysicalStateError, match="went wrong"):
        gridisc.run([f"restart={ckpt}", "max_steps=1000000"])
    s = json.loads((out / "summary.json").read_text())
    assert Path(s["last_good_snapshot"]) == ckpt


def test_a_rerun_clears_only_the_checkpoint_and_never_its_own_restart(tmp_path):
    """overwrite=true removes checkpoints/checkpoint.h5 of the run it replaces, not the
    user's other files there, and not the snapshot it restarts from, even reached through a
    link of another name (which is followed to its run directory)."""
    from types import SimpleNamespace

    from gridisc.engine.outdir import clear_outputs
    from gridisc.engine.restart import source_run_dir
    ck = tmp_path / "x" / "checkpoints"
    ck.mkdir(parents=True)
    (ck / "checkpoint.h5").write_bytes(b"1")
    (ck / "mine.h5").write_bytes(b"2")
    link = tmp_path / "link"
    link.symlink_to(ck)
    assert source_run_dir(SimpleNamespace(path=link / "checkpoint.h5")) == tmp_path / "x"
    clear_outputs(tmp_path / "x", keep=link / "checkpoint.h5")
    assert (ck / "checkpoint.h5").exists()
    clear_outputs(tmp_path / "x")
    assert not (ck / "checkpoint.h5").exists() and (ck / "mine.h5").exists()
