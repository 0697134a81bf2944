"""Interrupted campaigns lose nothing and change nothing (issue 23, item 2).

A run directory has one writer (its lock, taken over from a dead holder); a sweep killed by
SIGKILL leaves no worker behind (they stop their runs with checkpoints and exit), one stopped
by SIGTERM or SIGHUP says so and exits 130 with a partial table; a resumed sweep continues
the stopped runs from their checkpoints and ends with the uninterrupted sweep's table; a
stamped run whose history was written twice is not reused.
"""
import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gridisc.io.lock import DirectoryInUse, DirLock
from procs import alive, descendants

ROOT = Path(__file__).resolve().parents[1]
# a 2D disc with noise: a few seconds a run, results that depend on every step
SWEEP = ["sweep", "problem=disc", "nphi=256", "noise=0.05", "tmax=80", "nr=128,160",
         "seed=1,2", "workers=2"]
TIMING = {"wall_time_s", "elapsed_s", "cpu_hours"}      # the columns a wall clock sets


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT)
    env["OMP_WAIT_POLICY"] = "PASSIVE"
    return env


def _gd(*words, **kw):
    return subprocess.Popen([sys.executable, "-m", "gridisc", *words], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def _wait_gone(pids, timeout=60.0) -> set[int]:
    deadline = time.time() + timeout
    while alive(pids) and time.time() < deadline:
        time.sleep(0.1)
    return alive(pids)


def _table(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(fh)]


def _stepping(out: Path, n: int, p, timeout=120.0) -> None:
    """Wait until n runs of the sweep are stepping (their first time-loop snapshot)."""
    deadline = time.time() + timeout
    while len(list(out.glob("runs/*/snapshots/snap_00001.h5"))) < n:
        assert p.poll() is None and time.time() < deadline, p.communicate()
        time.sleep(0.05)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted sweep's table."""
    out = tmp_path_factory.mktemp("ref") / "s"
    p = _gd(*SWEEP, f"outdir={out}")
    _, err = p.communicate(timeout=300)
    assert p.returncode == 0, err.decode()
    return _table(out / "table.csv")


# ---------------------------------------------------------------------------------------------
# the lock

HOLD = ("import sys, time; from gridisc.io.lock import DirLock; "
        "l = DirLock(sys.argv[1]).__enter__(); print('locked', flush=True); time.sleep(600)")


def test_a_directory_lock_excludes_others_and_dies_with_its_holder(tmp_path):
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path)], env=_env(),
                              stdout=subprocess.PIPE)
    try:
        assert holder.stdout.readline().strip() == b"locked"
        with pytest.raises(DirectoryInUse, match=f"process {holder.pid} "):
            DirLock(tmp_path).__enter__()
        # a run into it is refused in one line, naming the holder
        p = _gd("problem=shock", "nr=32", f"outdir={tmp_path}")
        _, err = p.communicate(timeout=120)
        assert p.returncode == 2 and "is being written by process" in err.decode(), err
        assert "Traceback" not in err.decode()
    finally:
        holder.kill()                   # SIGKILL: the kernel drops its lock
        holder.wait()
    with DirLock(tmp_path) as lock:     # taken over from the dead holder
        with DirLock(tmp_path):         # re-entrant within a process
            pass
        assert f"process {os.getpid()} " in (tmp_path / ".gridisc.lock").read_text()
        lock.release()


HOLD_FOR = ("import sys, time; from gridisc.io.lock import DirLock; "
            "l = DirLock(sys.argv[1]).__enter__(); print('locked', flush=True); "
            "time.sleep(float(sys.argv[2])); l.release(); time.sleep(600)")


def test_a_lock_waits_for_its_holder_up_to_wait_s(tmp_path):
    """DirLock's wait_s (a resumed campaign's wait for a run still held sets it to
    runner.LOCK_WAIT_S, 2 minutes; here a holder that lets go after 1.5 s): wait_s = 0.3
    gives up naming the holder, after at least 0.3 s; wait_s = 30 takes the lock once the
    holder has let go (after about 1.5 s, not at the deadline), while the holder process
    still lives."""
    holder = subprocess.Popen([sys.executable, "-c", HOLD_FOR, str(tmp_path), "1.5"],
                              env=_env(), stdout=subprocess.PIPE)
    try:
        assert holder.stdout.readline().strip() == b"locked"
        t0 = time.monotonic()
        with pytest.raises(DirectoryInUse, match=f"process {holder.pid} "):
            DirLock(tmp_path, wait_s=0.3).__enter__()
        assert time.monotonic() - t0 >= 0.3
        with DirLock(tmp_path, wait_s=30.0):
            waited = time.monotonic() - t0
            assert holder.poll() is None            # let go, not died
        # the holder lets go 1.5 s after saying "locked", which came before t0: so at least
        # 1.0 s (0.5 s of slack for a late start of its sleep) and far below the 30 s deadline
        assert 1.0 < waited < 20.0, waited
    finally:
        holder.kill()
        holder.wait()


@pytest.mark.parametrize("wait_s, held_s, ends", [(30.0, 1.5, "ok"), (0.3, 600.0, "failed")])
def test_a_sweep_waits_for_a_run_directory_another_process_holds(tmp_path, monkeypatch,
                                                                 wait_s, held_s, ends):
    """The runner's use of the lock's wait (runner.LOCK_WAIT_S, 2 minutes; here shortened):
    a run whose directory another process holds (an orphan of a killed sweep still saving
    its checkpoint) waits for it; the holder letting go after 1.5 s, the run then goes on
    (ok); one still held after the wait is that run's failed row, naming the holder."""
    from gridisc.campaign import runner
    from gridisc.cli.main import main
    words = ["sweep", "problem=shock", "nr=32", "q=1", "tmax=0.05", "workers=1",
             f"outdir={tmp_path}"]
    assert main(words) == 0
    (run,) = [d for d in (tmp_path / "runs").iterdir() if d.is_dir()]
    (run / runner.STAMP).unlink()               # so that the same command runs it again
    monkeypatch.setattr(runner, "LOCK_WAIT_S", wait_s)
    holder = subprocess.Popen([sys.executable, "-c", HOLD_FOR, str(run), str(held_s)],
                              env=_env(), stdout=subprocess.PIPE)
    try:
        assert holder.stdout.readline().strip() == b"locked"
        assert main(words) == (0 if ends == "ok" else 1)
    finally:
        holder.kill()
        holder.wait()
    (row,) = _table(tmp_path / "table.csv")
    assert row["status"] == ends
    if ends == "failed":
        assert f"is being written by process {holder.pid} " in row["error"], row


def test_a_file_system_without_flock_warns_once_and_goes_on(tmp_path, monkeypatch, caplog):
    """flock failing with ENOLCK (some network mounts): the lock is taken unprotected, with
    one warning for the directory however often it is taken."""
    import errno
    import fcntl
    import logging

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, "No locks available")
    monkeypatch.setattr(fcntl, "flock", no_locks)
    d = tmp_path / "nfs"
    with caplog.at_level(logging.WARNING, logger="gridisc"):
        for _ in range(3):
            with DirLock(d):
                pass
    said = [r.getMessage() for r in caplog.records if "does not lock files" in r.getMessage()]
    assert said == [f"warning: {d}: the file system does not lock files; nothing stops two "
                    f"processes writing it at once"]


def test_a_stamped_run_written_twice_is_run_again(tmp_path):
    """A reused run is checked for completeness, not only for its stamp: a history with every
    row twice (two writers, before the lock) makes it run again."""
    from gridisc.cli.main import main
    words = ["sweep", "problem=shock", "nr=64", "q=1,2", "tmax=0.2", "workers=1",
             f"outdir={tmp_path}"]
    assert main(words) == 0
    run = next((tmp_path / "runs").glob("q1-*"))
    hist = run / "history.csv"
    lines = hist.read_text().splitlines(keepends=True)
    hist.write_text(lines[0] + "".join(lines[1:]) + "".join(lines[1:]))
    table = _table(tmp_path / "table.csv")
    assert main(words) == 0
    assert _table(tmp_path / "table.csv") == table
    again = hist.read_text().splitlines()
    assert len(again) == len(lines)                 # run again: one row per step
    assert json.loads((run / "summary.json").read_text())["status"] == "ok"


# ---------------------------------------------------------------------------------------------
# killed and stopped sweeps

def test_a_killed_sweep_leaves_no_worker_and_resumes_from_checkpoints(tmp_path, reference):
    out = tmp_path / "k"
    p = _gd(*SWEEP, f"outdir={out}")
    _stepping(out, 2, p)
    below = descendants(p.pid)
    assert below, "the pool's workers"
    p.kill()
    p.communicate()
    assert not _wait_gone(below), "workers outlived their sweep"
    ckpts = list(out.glob("runs/*/checkpoints/checkpoint.h5"))
    assert ckpts, "the orphaned runs stopped with checkpoints"
    r = _gd(*SWEEP, f"outdir={out}")
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err.decode()
    assert _table(out / "table.csv") == reference
    for c in ckpts:
        s = json.loads((c.parent.parent / "summary.json").read_text())
        assert s["restarted_from"] == str(c)            # continued, not started again
        assert not c.exists()       # and, finished, its checkpoint (behind its end) is gone


@pytest.mark.parametrize("sig, then", [("SIGTERM", None), ("SIGHUP", "SIGTERM")])
def test_a_signalled_sweep_stops_its_runs_and_says_so(tmp_path, reference, sig, then):
    """A signal stops the sweep after its runs in flight have checkpointed; a second one
    (``then``, 20 ms later, while they are still saving: their step, checkpoint and exit
    take far longer) is said on one line and aborts nothing."""
    out = tmp_path / "s"
    p = _gd(*SWEEP, f"outdir={out}")
    _stepping(out, 2, p)
    below = descendants(p.pid)
    p.send_signal(getattr(signal, sig))
    if then:
        time.sleep(0.02)
        p.send_signal(getattr(signal, then))
    log, err = p.communicate(timeout=120)
    err, log = err.decode(), log.decode()
    assert p.returncode == 130 and "Traceback" not in err, err
    assert f"sweep stopped by {sig}" in err and "rerun the same command" in err, err
    # at most one run per worker is in flight (not the runs the pool had queued as well)
    import re
    flight = re.search(r"the runs in flight \((\d+) at most\)", log + err)
    assert flight and int(flight.group(1)) <= 2, log + err
    said = [line for line in err.splitlines() if " again: " in line]
    assert len(said) == (1 if then else 0), err
    if then:
        assert said[0].startswith(f"gridisc: {then} again: the sweep ") and \
            "kill -9 forces an exit without them" in said[0], said
    assert not _wait_gone(below, 10), "workers outlived their sweep"
    rows = _table(out / "table.csv")
    assert {r["status"] for r in rows} <= {"ok", "interrupted", "not run"}
    assert any(r["status"] == "interrupted" for r in rows)
    # every run the table marks unfinished is named in the lines (the runs the stop took
    # back before they started had no line before 2026-12-25)
    lines = log + err
    for row in rows:
        if row["status"] != "ok":
            assert row["run"] in lines, (row["run"], lines)
    r = _gd(*SWEEP, f"outdir={out}")
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err.decode()
    assert _table(out / "table.csv") == reference


def test_a_signalled_dask_sweep_cancels_its_runs_and_resumes(tmp_path, reference):
    """engine=dask (a LocalCluster of two worker processes): SIGTERM while two runs step
    cancels them (dask's threads take no signals, so no checkpoint; a numbered snapshot
    they wrote is continued from), writes the partial table and exits 130; no process of
    the cluster outlives the sweep, and the same command ends with the local sweep's
    table."""
    out = tmp_path / "d"
    words = [*SWEEP, "engine=dask", f"outdir={out}"]
    p = _gd(*words)
    _stepping(out, 2, p)
    below = descendants(p.pid)
    p.send_signal(signal.SIGTERM)
    log, err = p.communicate(timeout=120)
    err, log = err.decode(), log.decode()
    assert p.returncode == 130 and "Traceback" not in err, err
    assert "sweep stopped by SIGTERM" in err and "rerun the same command" in err, err
    # the two runs stepping are said to be in flight, asked of the workers (before
    # 2026-12-25: "no run was in flight", their futures cancelled while their tasks ran on)
    import re
    flight = re.search(r"(\d+) run\(s\) in flight on dask's workers", log + err)
    assert flight and int(flight.group(1)) in (1, 2), log + err      # 2 workers
    assert "no run was in flight" not in log + err
    # the runs the stop cancelled are named, not as "not started" (those dask ran are among
    # them: the first form of the line said so of all four, 2026-12-25)
    named = [ln for ln in (log + err).splitlines() if "NOT RUN (" in ln and "):" in ln]
    assert named and all("not started" not in ln for ln in named), log + err
    assert "may still finish" in named[0]
    # (30 s: a cluster's workers get its close at the sweep's end, and exit within seconds)
    assert not _wait_gone(below, 30), "the cluster outlived its sweep"
    rows = _table(out / "table.csv")
    assert len(rows) == len(reference) and any(r["status"] != "ok" for r in rows), rows
    assert {r["status"] for r in rows} <= {"ok", "interrupted", "not run"}
    r = _gd(*words)
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err.decode()
    assert _table(out / "table.csv") == reference


def test_a_second_sweep_on_the_same_outdir_is_refused(tmp_path):
    out = tmp_path / "two"
    p = _gd(*SWEEP, f"outdir={out}")
    try:
        _stepping(out, 1, p)
        q = _gd(*SWEEP, f"outdir={out}")
        _, err = q.communicate(timeout=120)
        assert q.returncode == 2 and "is being written by process" in err.decode(), err
    finally:
        p.terminate()
        p.communicate(timeout=120)


@pytest.mark.slow
def test_a_sweep_killed_at_random_moments_ends_as_the_uninterrupted_one(tmp_path, reference):
    """The stress test: SIGKILL, SIGTERM and SIGHUP at random moments, each followed by a
    resume, several times; then a resume to the end. The table equals the uninterrupted
    sweep's, and no process is left."""
    out = tmp_path / "stress"
    rng = random.Random(23)
    left: set[int] = set()
    for k in range(6):
        p = _gd(*SWEEP, f"outdir={out}")
        time.sleep(rng.uniform(0.5, 6.0))
        below = descendants(p.pid)
        left |= below
        if p.poll() is None:
            p.send_signal(rng.choice([signal.SIGKILL, signal.SIGTERM, signal.SIGHUP]))
        _, err = p.communicate(timeout=300)
        assert "Traceback" not in err.decode(), err.decode()
        assert not _wait_gone(left, 60), f"after kill {k}: processes left"
    r = _gd(*SWEEP, f"outdir={out}")
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err.decode()
    assert _table(out / "table.csv") == reference
    for run in (p for p in (out / "runs").iterdir() if p.is_dir()):
        h = (run / "history.csv").read_text().splitlines()[1:]
        steps = [int(float(line.split(",")[0])) for line in h]
        assert steps == sorted(set(steps)), run               # one writer: no row twice


# ---------------------------------------------------------------------------------------------
# where a resumed run continues from (review of dcf6295)

def test_a_resume_continues_from_the_newest_state_of_this_version_only(tmp_path):
    """The newest whole state (checkpoint or numbered snapshot) of the same code version, in a
    directory started by the same words; a fresh start removes an earlier checkpoint."""
    import h5py

    from gridisc.campaign import runner
    from gridisc.version import code_version
    words = ["problem=shock", "nr=64", "tmax=0.2", "dt_out=0.05"]
    out = tmp_path / "r"
    res = runner.execute(words, str(out), code_version())
    assert res["status"] == "ok"
    snaps = sorted((out / "snapshots").glob("snap_*.h5"))
    assert runner._resumable_checkpoint(out, words, code_version()) == snaps[-1]
    assert runner._resumable_checkpoint(out, words + ["q=2"], code_version()) is None
    assert runner._resumable_checkpoint(out, words, "another version") is None
    # a checkpoint of another version is never continued, even when it is the newest
    ck = out / "checkpoints"
    ck.mkdir()
    (ck / "checkpoint.h5").write_bytes(snaps[-1].read_bytes())
    with h5py.File(ck / "checkpoint.h5", "r+") as f:
        f.attrs["gridisc_version"] = "0.0.0+old"
        f.attrs["step"] = 10 ** 6
    assert runner._resumable_checkpoint(out, words, code_version()) == snaps[-1]
    runner._start_afresh(out, words, code_version())
    assert not ck.exists()


def test_a_signal_while_an_inline_run_builds_stops_the_campaign(tmp_path, monkeypatch):
    """workers=1: a SIGTERM that arrives while the first run is still being built reaches it
    (it stops after its warm-up, with its first snapshot as the last good state), and the
    next run does not start."""
    from gridisc.campaign.runner import CampaignInterrupted, InlineExecutor, RunSpec, run_specs
    from gridisc.engine import zeus
    real = zeus.ZeusSolver.__init__

    def building(self, *a, **kw):
        os.kill(os.getpid(), signal.SIGTERM)
        real(self, *a, **kw)
    monkeypatch.setattr(zeus.ZeusSolver, "__init__", building)
    specs = [RunSpec(f"r{k}", ("problem=shock", "nr=64", "tmax=0.2", f"q={k}"))
             for k in (1, 2)]
    with pytest.raises(CampaignInterrupted) as stopped:
        run_specs(specs, tmp_path, InlineExecutor(), log=lambda m: None)
    first, second = stopped.value.results
    assert first.status == "interrupted" and "SIGTERM" in first.error
    assert second.status == "not run"
    from gridisc.engine import signals
    assert signals.NOTED is None            # nothing left for a later campaign of this process


def test_an_inline_campaign_reports_each_run_as_it_ends(tmp_path):
    """workers=1: each run's progress line comes before the next run starts (before
    2026-12-25 every line came after the last run, each with the campaign's whole elapsed
    time); and a run interrupted by a signal reads "<label> stopped (a run was ...)"."""
    from gridisc.campaign.runner import (CampaignInterrupted, InlineExecutor, RunSpec,
                                         run_specs)
    events = []

    class Recording(InlineExecutor):
        def submit(self, fn, /, *args, **kwargs):
            events.append(f"start {Path(args[1]).name}")
            return super().submit(fn, *args, **kwargs)
    specs = [RunSpec(f"r{k}", ("problem=shock", "nr=64", "tmax=0.05", f"q={k}"))
             for k in (1, 2, 3)]
    run_specs(specs, tmp_path / "a", Recording(),
              log=lambda m: events.append("line " + m.split(":")[0].split()[-1])
              if m.lstrip().startswith("[") else None)
    assert events == ["start r1", "line r1", "start r2", "line r2", "start r3", "line r3"]

    def stopped(*a, **kw):
        return {"status": "interrupted", "summary": None, "elapsed_s": 0.0,
                "error": "stopped by SIGTERM at step 3"}

    class Stopping(InlineExecutor):
        def submit(self, fn, /, *args, **kwargs):
            return super().submit(stopped)
    with pytest.raises(CampaignInterrupted) as caught:
        run_specs(specs, tmp_path / "b", Stopping(), log=lambda m: None, label="sweep")
    assert str(caught.value).startswith("sweep stopped (a run was stopped by SIGTERM at step "
                                        "3): 0 of 3 runs done"), str(caught.value)


# ---------------------------------------------------------------------------------------------
# a run that ended on its own, and the directory between a bracket's rounds (review 2026-12-25)

def _ended(summary: dict) -> str:
    return json.dumps({k: summary[k] for k in ("status", "t", "steps", "results",
                                               "stopped_early")}, sort_keys=True)


def test_a_run_that_ended_on_its_own_is_never_continued_past_its_end(tmp_path):
    """A run that stopped itself (stop_on_fragment, before tmax) is found: unstamped (killed
    between its summary and its stamp) it is taken as it is, nothing run; with a snapshot
    lost, or killed between its final snapshot and its summary, it runs again from its
    start. Each ends with the uninterrupted run's summary. Before 2026-12-25 each continued
    from the final snapshot, whose restart drops the stop: it stepped on past the fragment
    (t 15.08 -> 15.24 in the review's case) and was stamped ok. The result is also the
    summary as written (NaN as null), as a reuse reads it."""
    from gridisc.campaign import runner
    from gridisc.version import code_version
    v = code_version()
    words = ["problem=sheet", "n=32", "L=8", "Q=1", "orbits=3", "cooling=true", "sg=true",
             "noise=0.01", "seed=1", "beta=1", "stop_on_fragment=true"]
    out = tmp_path / "r"
    first = runner.execute(words, str(out), v)
    assert first["status"] == "ok" and "stopped_early" in first["summary"]
    assert first["summary"] == json.loads((out / "summary.json").read_text())
    ref = _ended(first["summary"])
    snaps = out / "snapshots"
    final = sorted(snaps.glob("snap_*.h5"))[-1]
    assert runner._resumable_checkpoint(out, words, v) != final   # the stop's: no such point

    # killed between summary.json and the stamp: the stamp, and nothing run
    (out / runner.STAMP).unlink()
    stamps = {p.name: p.stat().st_mtime_ns for p in snaps.iterdir()}
    again = runner.execute(words, str(out), v)
    assert again["status"] == "ok" and _ended(again["summary"]) == ref
    assert {p.name: p.stat().st_mtime_ns for p in snaps.iterdir()} == stamps
    assert runner.reusable(out, words, v) is not None

    # a snapshot lost since: run again from the start, not from the final snapshot
    (snaps / "snap_00000.h5").unlink()
    third = runner.execute(words, str(out), v)
    assert third["status"] == "ok" and third["summary"]["restarted_from"] is None
    assert _ended(third["summary"]) == ref and (snaps / "snap_00000.h5").is_file()

    # killed between the final snapshot and the summary: the same
    (out / runner.STAMP).unlink()
    (out / "summary.json").unlink()
    fourth = runner.execute(words, str(out), v)
    assert fourth["status"] == "ok" and fourth["summary"]["restarted_from"] is None
    assert _ended(fourth["summary"]) == ref


def _another_process_takes(lock: Path) -> bool:
    code = ("import fcntl, os, sys\nfd = os.open(sys.argv[1], os.O_RDWR)\n"
            "fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)\n")
    return subprocess.run([sys.executable, "-c", code, str(lock)],
                          capture_output=True).returncode == 0


def test_a_bracketing_sweep_holds_its_directory_between_rounds(tmp_path, monkeypatch):
    """The campaign lock is held from the first round to the last file: between two rounds
    (each a run_specs call) no other process can take it. Before 2026-12-25 each round took
    and let go of it, and a second sweep could come in between, or while the tables were
    written (its table.csv beside the first's boundary.csv)."""
    from gridisc.campaign import bracket
    from gridisc.cli.main import main
    between = []
    real = bracket.run_specs

    def spy(specs, root, *a, **kw):
        res = real(specs, root, *a, **kw)
        between.append(_another_process_takes(Path(root) / ".campaign.lock"))
        return res

    monkeypatch.setattr(bracket, "run_specs", spy)
    words = ["sweep", "problem=riemann", "case=custom", "rho_l=1", "u_l=0", "p_l=0.4",
             "rho_r=1", "p_r=0.4", "tmax=0.1", "u_r=bracket(0,12)", "tol=3",
             "predicate=vacuum_generated", "nr=100", "workers=1", f"outdir={tmp_path}"]
    assert main(words) == 0
    assert len(between) >= 2 and not any(between), between
    assert _another_process_takes(tmp_path / "runs" / ".campaign.lock")   # let go at the end


def test_a_file_where_a_run_directory_goes_is_a_failed_row_that_says_so(tmp_path):
    """Not "worker lost: FileExistsError" (no worker was lost): the run's row says its
    directory cannot be used, and the rest of the sweep runs."""
    import csv
    from gridisc.cli.main import main
    words = ["sweep", "problem=shock", "nr=64", "tmax=0.05", "q=0,1", "workers=1",
             f"outdir={tmp_path}"]
    assert main(words) == 0
    run = next((tmp_path / "runs").glob("q0-*"))
    import shutil
    shutil.rmtree(run)
    run.write_text("")
    assert main(words) == 1
    rows = {r["q"]: r for r in csv.DictReader(open(tmp_path / "table.csv", newline=""))}
    assert rows["1"]["status"] == "ok"
    assert "cannot be used: File exists" in rows["0"]["error"]
    assert "worker lost" not in rows["0"]["error"]


def test_a_collapse_on_an_output_step_is_in_that_snapshot_and_never_continued(tmp_path):
    """A collapse (run.dt_floor) at a step that writes a snapshot (here every step does) is
    noted before that snapshot, which then carries the stop as a scene's stop does; so a
    resume never continues from it (before 2026-12-25 the stop came after the snapshot, and
    a run killed before its summary was continued one step past its collapse)."""
    import gridisc
    from gridisc.campaign import runner
    from gridisc.version import code_version
    words = ["problem=shock", "nr=200", "tmax=0.2", "dt_floor=0.99", "dt_out=0.0005",
             "io.dense_outputs=true"]
    out = tmp_path / "c"
    s = runner.execute(words, str(out), code_version())["summary"]
    assert "dt_floor" in s["stopped_early"]
    last = gridisc.load(s["snapshots"][-1])
    assert last.step == s["steps"] and "stop" in json.loads(last.attrs["scene_memo"])
    ckpt = runner._resumable_checkpoint(out, words, code_version())
    assert ckpt is not None and gridisc.load(ckpt).step < s["steps"]
