"""Sweeps of MPI runs (issue 26, item 6; docs/sweeps.md, "MPI runs"): ``sweep ... ranks=K``
launches each run under ``mpiexec -n K`` and keeps every promise of a sweep: the table of a
ranks=2 sweep is the ranks=1 table (the decomposed runs give the serial bits), an interrupted
ranks=2 sweep stops its MPI runs with checkpoints and resumes to the uninterrupted table, a
failed MPI run is one row with its one-line error, and a bad launcher (or a sweep that does
not fit the cores) is one line before any run starts.

The launches need mpi4py and an ``mpiexec`` (``pip install -e ".[mpi]"``); without them they
are skipped with the reason. The input checks that need no launch run everywhere.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gridisc.campaign.launch import Launch, check_capacity, parse_launch
from gridisc.errors import ConfigError
from procs import alive, descendants

ROOT = Path(__file__).resolve().parents[1]
TIMING = {"wall_time_s", "elapsed_s", "cpu_hours"}      # the columns a wall clock sets
# a tiny noisy disc: its results depend on every step, so equal tables mean equal runs
TINY = ["problem=disc", "nphi=64", "nr=32", "noise=0.05", "tmax=2", "seed=1,2"]
# about 2.5 s of steps a run on 2 ranks here (idle machine, 2026-12-24: tmax=300 had become
# 1.2 s as the step got faster, and a run could end before the signal): long enough to be
# stopped mid-run
LONG = ["problem=disc", "nphi=128", "nr=64,80", "noise=0.05", "tmax=600"]
TIMEOUT = 180           # every sweep here ends well within this; a hang is the failure


def _why_no_mpi() -> str | None:
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        return "mpi4py is not installed (pip install -e '.[mpi]')"
    if shutil.which(Launch(2).prefix()[0]) is None:
        return "no mpiexec (pip install -e '.[mpi]' brings MPICH's)"
    return None


needs_mpi = pytest.mark.skipif(_why_no_mpi() is not None, reason=str(_why_no_mpi()))
# a sweep refuses ranks=2 where this process may use fewer than 2 cores (taskset -c 1): the
# sweeps of ranks=2 below are then skipped, with the reason (their refusal is tested apart)
_CORES = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
needs_two_cores = pytest.mark.skipif(
    (_CORES or 1) < 2, reason=f"a ranks=2 sweep needs 2 cores; this process may use {_CORES}")


def _env() -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PMI_", "PMIX_", "OMPI_"))}
    env["PYTHONPATH"] = str(ROOT)
    env["OMP_WAIT_POLICY"] = "PASSIVE"
    return env


def _sweep(*words, check=True):
    p = subprocess.run([sys.executable, "-m", "gridisc", "sweep", *words], env=_env(),
                       capture_output=True, text=True, timeout=TIMEOUT, check=False)
    if check:
        assert p.returncode == 0, p.stderr[-3000:]
    return p


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _values(rows) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in rows]


# ---------------------------------------------------------------------------------------------
# the words, without a launch

def test_ranks_one_launches_nothing_and_a_launcher_needs_ranks():
    assert parse_launch("1", None, "sweep") is None         # today's sweep, unchanged
    with pytest.raises(ConfigError, match="launcher= goes with ranks=K > 1"):
        parse_launch("1", "srun -n {ranks}", "sweep")
    for bad in ("0", "two", "-2"):
        with pytest.raises(ConfigError, match="must be an integer >= 1"):
            parse_launch(bad, None, "sweep")


@pytest.mark.parametrize("launcher, says", [
    ("mpiexec -n 2", "must name the rank count as {ranks}"),
    ("mpiexec -n {ranks} -x {host}", "must name the rank count as {ranks}"),
    ("mpiexec -n {ranks", "is not a command template"),
    ("'mpiexec -n {ranks}", "is not a command template"),     # an unclosed quote
])
def test_a_launcher_template_is_checked(launcher, says):
    with pytest.raises(ConfigError, match=says.replace("{", r"\{").replace("}", r"\}")):
        parse_launch("2", launcher, "sweep")


def test_workers_times_ranks_must_fit_the_cores(monkeypatch):
    monkeypatch.setattr("gridisc.campaign.launch.cores_here", lambda: 4)
    check_capacity(Launch(2), 2, 1, "sweep")                 # 2 x 2 x 1 = 4 cores: fits
    with pytest.raises(ConfigError, match=r"needs 6 cores .* lower workers= to 2"):
        check_capacity(Launch(2), 3, 1, "sweep")
    with pytest.raises(ConfigError, match=r"lower ranks= to at most 2"):
        check_capacity(Launch(4), 1, 2, "sweep")             # 4 ranks x 2 threads > 4 cores
    # srun inside a job: the allocation's tasks count, not this node's cores
    slurm = {"SLURM_JOB_ID": "7", "SLURM_NTASKS": "64"}
    check_capacity(Launch(16, "srun -n {ranks}"), 4, 1, "sweep", environ=slurm)
    with pytest.raises(ConfigError, match="the 64 tasks of Slurm job 7"):
        check_capacity(Launch(16, "srun -n {ranks}"), 5, 1, "sweep", environ=slurm)
    # srun outside a job allocates each run its own: no count applies
    check_capacity(Launch(16, "srun -n {ranks}"), 50, 1, "sweep", environ={})


# ---------------------------------------------------------------------------------------------
# launched sweeps

@needs_mpi
@needs_two_cores
def test_a_ranks_2_sweep_gives_the_ranks_1_table(tmp_path):
    _sweep(*TINY, "workers=1", f"outdir={tmp_path / 'one'}")
    p = _sweep(*TINY, "ranks=2", f"outdir={tmp_path / 'two'}")
    assert "each run under `" in p.stdout and "-n 2`" in p.stdout, p.stdout
    one, two = _rows(tmp_path / "one" / "table.csv"), _rows(tmp_path / "two" / "table.csv")
    assert _values(two) == _values(one)
    assert all(r["status"] == "ok" for r in two)
    for r in two:
        run = tmp_path / "two" / "runs" / r["run"]
        assert json.loads((run / "summary.json").read_text())["ranks"] == 2
        # the CPU time counts both ranks' cores (same float formula: exact)
        assert float(r["cpu_hours"]) == float(r["elapsed_s"]) * 2 / 3600
    # a rerun reuses every run, whichever rank count made it
    again = _sweep(*TINY, "workers=1", f"outdir={tmp_path / 'two'}")
    assert "2 reused" in again.stdout, again.stdout


@needs_mpi
@needs_two_cores
def test_an_interrupted_ranks_2_sweep_stops_its_mpi_runs_and_resumes(tmp_path):
    ref = tmp_path / "ref"
    _sweep(*LONG, "workers=1", f"outdir={ref}")
    out = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "-m", "gridisc", "sweep", *LONG, "ranks=2",
                          f"outdir={out}"], env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not list(out.glob("runs/*/snapshots/snap_00000.h5")):    # the first run started
        assert p.poll() is None and time.time() < deadline, p.communicate()
        time.sleep(0.05)
    time.sleep(1.0)                   # inside its ~2.5 s of steps (after its warm-up, ~0.3 s)
    below = descendants(p.pid)
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=TIMEOUT)
    assert p.returncode == 130 and "Traceback" not in err, err
    assert "stopped by SIGTERM" in err and "rerun the same command" in err, err
    deadline = time.time() + 30
    while alive(below) and time.time() < deadline:
        time.sleep(0.1)
    assert not alive(below), "an MPI run outlived its sweep"
    rows = _rows(out / "table.csv")
    # a run stopped at step 0 (still in its warm-up on a loaded machine) has its initial
    # snapshot as its last good state and no checkpoint; one stopped later has one
    stopped = [r for r in rows if r["status"] == "interrupted" and int(r["steps"] or 0) > 0]
    assert stopped, rows
    ckpts = {r["run"]: out / "runs" / r["run"] / "checkpoints" / "checkpoint.h5"
             for r in stopped}
    assert all(c.is_file() for c in ckpts.values()), "every stopped MPI run checkpointed"
    r = _sweep(*LONG, "ranks=2", f"outdir={out}")
    assert _values(_rows(out / "table.csv")) == _values(_rows(ref / "table.csv"))
    for name, c in ckpts.items():
        s = json.loads((out / "runs" / name / "summary.json").read_text())
        assert s["restarted_from"] == str(c) and s["ranks"] == 2   # continued, not redone
    assert r.returncode == 0


@needs_mpi
@needs_two_cores
def test_a_failed_mpi_run_is_one_row_with_its_error(tmp_path):
    p = _sweep(*TINY, "run.max_steps=3", "ranks=2", f"outdir={tmp_path}", check=False)
    assert p.returncode == 1, p.stderr
    rows = _rows(tmp_path / "table.csv")
    assert [r["status"] for r in rows] == ["failed", "failed"]
    for r in rows:
        assert r["error"].startswith("run.max_steps=3 reached"), r["error"]
        assert "\n" not in r["error"]


@needs_mpi
@needs_two_cores
@pytest.mark.parametrize("words, says", [
    (["launcher=no-such-launcher -n {ranks}"], "no-such-launcher is not a command here"),
    (["launcher=mpiexec -n {ranks} --no-such-flag"], "failed to start 2 ranks of python -c"),
    (["launcher=nice -n {ranks}"], "started 1 MPI job.s. of 1 rank.s., not one job of 2"),
    (["workers=2", "ranks=2", "nr=32,40"], "needs 4 cores at once"),
    (["ranks=9"], "fewer than 4 rings per rank"),
    # (self-gravity runs on ranks since the slab transpose, and the sheet's since 2026-12-24:
    # a still refused switch instead)
    # (on the 1D linear scene: the disc runs under ZEUS only since 2026-12-25)
    (["problem=linear", "nr=32", "tmax=0.1", "seed=1,2", "run.solver=hllc"],
     "run.solver=hllc runs on one process only, not on 2 MPI ranks"),
])
def test_a_bad_launch_is_one_line_before_any_run(tmp_path, words, says):
    import re
    if "needs 4 cores" in says and (os.cpu_count() or 1) >= 4:
        pytest.skip("this machine has 4 cores or more: workers=2 x ranks=2 fits")
    base = [] if words[0].startswith("problem=") else \
        [w for w in TINY if not any(w.split("=")[0] == v.split("=")[0] for v in words)]
    extra = [] if any(w.startswith("ranks=") for w in words) else ["ranks=2"]
    p = _sweep(*base, *words, *extra, f"outdir={tmp_path}", check=False)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: sweep"), \
        p.stderr
    assert re.search(says, lines[0]), lines[0]
    assert not list(tmp_path.glob("runs/*/launch.log")), "no run started"


# ---------------------------------------------------------------------------------------------
# the ranks' agreement on a stop (gridisc.engine.ranks.stop_signal), found by the test above

def test_a_signal_during_the_stop_reduction_waits_for_the_next_step_on_every_rank():
    """A signal that reaches a rank while its ranks reduce "has any rank a signal?" must not
    make that rank stop alone: the reduction said no on every rank, so every rank goes on
    (and stops together after the next step). Read again after the reduction, the rank that
    took the signal stopped while the others stepped on into a collective it never joined
    (a hang of a SIGTERMed ranks=2 sweep, seen here)."""
    import types
    from gridisc.engine.ranks import stop_signal
    stop = types.SimpleNamespace(signal=None)

    class Comm:                     # a rank of 2 whose signal arrives inside the reduction
        size = 2

        def any(self, flag):
            stop.signal = "SIGTERM"
            return bool(flag)       # the other rank had none either

    assert stop_signal(Comm(), stop) is None
    assert stop.signal == "SIGTERM"          # kept, for the next step's reduction


# ---------------------------------------------------------------------------------------------
# bench mpi and the scaling model (docs/parallel.md, "Scaling to many ranks")

@needs_mpi
def test_bench_mpi_measures_on_two_ranks(tmp_path):
    p = subprocess.run([sys.executable, "-m", "gridisc", "bench", "mpi", "repeat=3",
                        f"outdir={tmp_path}"], env=_env(), capture_output=True, text=True,
                       timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stderr
    assert "MPI message costs on 2 ranks" in p.stdout
    r = json.loads((tmp_path / "mpi_bench.json").read_text())
    assert r["ranks"] == 2 and len(r["p2p"]) >= 8 and len(r["alltoallv"]) >= 5
    # every time is a positive duration, and a 16 MB message takes longer than an 8 B one
    assert all(e["best_s"] > 0 and e["median_s"] >= e["best_s"] for e in r["p2p"])
    assert r["p2p"][-1]["best_s"] > r["p2p"][0]["best_s"]
    assert r["latency_s"] > 0 and r["bandwidth_Bps"] > 0


def test_bench_mpi_bad_input_is_one_line():
    p = subprocess.run([sys.executable, "-m", "gridisc", "bench", "mpi", "repeat=1"],
                       env=_env(), capture_output=True, text=True, timeout=60, check=False)
    assert p.returncode == 2 and p.stderr.strip().count("\n") == 0, p.stderr
    assert "repeat=1 must be an integer >= 3" in p.stderr


def test_the_scaling_model_terms_and_the_documented_table():
    from gridisc.cli.mpi_model import COMPLEX, NET, crossover, predict
    shm, rate, copy = {"alpha": 1.84e-6, "beta": 9.0e9}, 23e6, 23.3e9
    rows = {n: predict(n, 2048, 3072, rate, shm, copy) for n in (1, 16, 64, 256)}
    # the halo does not depend on N; the compute is the cells over N (plus the redundant ring)
    assert rows[16]["halo_s"] == rows[256]["halo_s"] > 0
    assert rows[64]["compute_s"] * 64 * rate == 2048 * 3072 * (1 + 1 / 32)
    # the transpose volume: 3 arrays of r x m complex, less the rank's own share
    assert rows[64]["transpose_bytes"] == 3 * 32 * 1537 * COMPLEX * 63 / 64
    # at the crossover the latency term equals the bandwidth term across nodes (N >> p)
    n = crossover(2048, 3072)
    lat = 2 * n * NET["alpha"]
    bw = NET["per_node"] * 3 * 2048 * 1537 * COMPLEX / (n * NET["beta"])
    assert abs(lat / bw - 1) < 1e-12                  # rounding only
    # docs/parallel.md's table is this model's (step ms to its 2 or 3 printed digits)
    text = (ROOT / "docs" / "parallel.md").read_text()
    table = text[text.index("### Predicted step time"):text.index("**Where the transpose")]
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0] in ("16", "64", "256"):
            want = rows[int(cells[0])]["step_s"] * 1e3
            assert abs(float(cells[7]) - want) / want < 0.01, (cells, want)


@needs_mpi
def test_bench_on_two_ranks_counts_each_scenes_own_communication(tmp_path):
    """``bench`` under mpiexec: each scene's communication shares are its own steps' (the
    communicator is shared by the scenes of a group: the disc, without self-gravity, has no
    transpose time though the fragmentation scene beside it has), its history rows apart, and
    the messages' own cost (the least time any rank spent in each call) is part of each."""
    p = subprocess.run([*Launch(2).prefix(), sys.executable, "-m", "gridisc", "bench",
                        "scenes=disc,fragmentation", "sizes=32x64", "steps=10", "warmup=2",
                        f"outdir={tmp_path}"], env=_env(), capture_output=True, text=True,
                       timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "messages)" in p.stdout
    entries = {e["scene"]: e for e in json.loads((tmp_path / "bench.json").read_text())
               ["entries"]}
    disc, frag = entries["disc"], entries["fragmentation"]
    assert disc["comm_shares"].get("transpose", 0.0) == 0.0
    assert frag["comm_shares"]["transpose"] > 0.0
    for e in (disc, frag):
        shares, msgs = e["comm_shares"], e["comm_message_shares"]
        assert msgs is not None and set(msgs) <= set(shares)
        # rank 0's share sums its own time in each call, the messages' part the least time
        # of any rank in each, in the same order: never more
        assert all(0.0 < msgs[k] <= shares[k] for k in msgs), (msgs, shares)
        assert shares["halo"] > 0.0 and shares["reduce"] > 0.0
    # the fragmentation scene's history rows gather the whole state (apart from its steps)
    assert frag["history_comm_seconds"]["reduce"] > 0.0


def test_a_launched_run_stopped_while_it_starts_is_a_stop_not_a_failure(tmp_path):
    """A SIGTERM that reaches the launched job before its ranks have their handlers (the
    imports, the build) ends it by the default action, with no error line of the run's
    own: that is a stop (KeyboardInterrupt, an "interrupted" row), as a serial run's at
    that moment, not a failed run (before 2026-12-25 a failed row: "the launcher exited
    with status 15")."""
    import threading

    from gridisc.campaign import launch as launch_mod
    from gridisc.io.lock import DirLock

    class Sleeper(Launch):
        def command(self, words):
            return [sys.executable, "-c", "import time; time.sleep(30)"]

    fake = Sleeper(ranks=2, launcher="mpiexec -n {ranks}")
    out = tmp_path / "r"
    out.mkdir()
    lock = DirLock(out).__enter__()
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGTERM))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt, match="while it started"):
            launch_mod.run_launched(["problem=shock"], out=out, launch=fake, version="v",
                                    lock=lock)
    finally:
        timer.cancel()
        lock.release()


_DEAF_LAUNCHER = """
import os, signal, subprocess, sys, time
signal.signal(signal.SIGTERM, signal.SIG_IGN)          # a launcher deaf to its SIGTERM
child = subprocess.Popen([sys.executable, "-c",        # and a rank of it, deaf too, in a
    "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(120)"],
    start_new_session=True)                             # session of its own (as hydra's)
open(sys.argv[2], "w").write(str(child.pid))
time.sleep(120)
"""


def test_a_launcher_deaf_to_its_sigterm_is_killed_with_its_ranks(tmp_path, monkeypatch):
    """A launched run still running KILL_AFTER_S after its SIGTERM (a rank hung in a
    collective, or one that ignores it) is sent SIGKILL with its process group, and the run
    ends interrupted, saying so, instead of holding its worker for ever."""
    import threading

    from gridisc.campaign import launch as launch_mod
    monkeypatch.setattr(launch_mod, "KILL_AFTER_S", 1.0)
    script, pidfile = tmp_path / "deaf.py", tmp_path / "child.pid"
    script.write_text(_DEAF_LAUNCHER)
    out = tmp_path / "run"
    out.mkdir()

    class Lock:                      # the run directory's lock the worker would hold
        def release(self):
            pass

        def __enter__(self):
            return self

    def term():                      # the campaign's SIGTERM, once the launcher has started
        deadline = time.time() + 30
        while not pidfile.exists() and time.time() < deadline:
            time.sleep(0.05)
        handler = signal.getsignal(signal.SIGTERM)
        handler(signal.SIGTERM, None)

    t = threading.Thread(target=term)
    t0 = time.time()
    t.start()
    with pytest.raises(KeyboardInterrupt, match=r"still running 1 s after its SIGTERM and "
                                                r"was killed \(SIGKILL\)"):
        launch_mod.run_launched(["problem=disc"], out=out, version="x", lock=Lock(),
                                launch=Launch(2, f"{sys.executable} {script} {{ranks}} "
                                                 f"{pidfile}"))
    t.join()
    assert time.time() - t0 < 30             # not the 120 s the deaf processes sleep
    child = int(pidfile.read_text())
    deadline = time.time() + 10
    while alive({child}) and time.time() < deadline:
        time.sleep(0.1)
    assert not alive({child}), "the launcher's rank outlived its SIGKILL"
