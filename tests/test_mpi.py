"""One run on many MPI ranks (docs/parallel.md): the radial decomposition gives the serial
bits, on 2 and 3 ranks (an uneven split), for 2D and 1D scenes; outputs keep the serial layout;
restarts cross rank counts; too few rings per rank is refused in one line; an error on one
rank or a SIGTERM to the launcher ends every rank, never a hang.

The launches need mpi4py and an ``mpiexec`` (``pip install -e ".[mpi]"``); without them those
tests are skipped with the reason. The serial checks run everywhere.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from gridisc.engine.comm import SerialComm, launched_size
from gridisc.engine.mpi import split_rows

ROOT = Path(__file__).resolve().parents[1]


def _mpiexec() -> str | None:
    """The mpiexec beside this interpreter (the mpich wheel's), else one on PATH."""
    here = Path(sys.executable).parent / "mpiexec"
    return str(here) if here.exists() else shutil.which("mpiexec")


def _have_mpi() -> str | None:
    """Why the MPI launches cannot run here, or None."""
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        return "mpi4py is not installed (pip install -e '.[mpi]')"
    if _mpiexec() is None:
        return "no mpiexec (pip install -e '.[mpi]' brings MPICH's)"
    return None


needs_mpi = pytest.mark.skipif(_have_mpi() is not None, reason=str(_have_mpi()))

# every launch ends well within this (each takes a few seconds; a hang is the failure)
TIMEOUT = 120


def _env() -> dict:
    env = dict(os.environ)
    env.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    # a test run inside a launch (pytest under mpiexec) must not make these runs think so
    for k in ("PMI_SIZE", "PMI_RANK", "PMI_FD", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE"):
        env.pop(k, None)
    return env


def _run(args: list[str], ranks: int, tmp: Path, check: bool = True, **kw):
    cmd = [sys.executable, "-m", "gridisc", *args]
    if ranks > 1:
        # MPICH's hydra runs as root and oversubscribes a 2-core machine without a flag
        cmd = [_mpiexec(), "-n", str(ranks), *cmd]
    p = subprocess.run(cmd, cwd=tmp, env=_env(), capture_output=True, text=True, check=False,
                       timeout=TIMEOUT, **kw)
    if check:
        assert p.returncode == 0, p.stderr[-2000:]
    return p


def _snapshot_bytes(path: Path) -> dict:
    """Every dataset's bytes and every root attribute of a snapshot, the config without the
    keys that name where the run is and what it continued (outdir, restart) or when it
    checkpoints (checkpoint_every), and the values only (not where each came from)."""
    import h5py
    out = {}
    with h5py.File(path) as f:
        for k, v in f.attrs.items():
            if k == "config":
                # the values (a restart's provenance says "restart <path>")
                cfg = {sec: {k: d["value"] for k, d in keys.items()}
                       for sec, keys in json.loads(v)["config"].items()}
                for key in ("outdir", "restart", "checkpoint_every"):   # (a wall-clock key)
                    cfg["run"].pop(key, None)
                v = json.dumps(cfg, sort_keys=True)
            out[f"@{k}"] = np.asarray(v).tobytes()

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = (obj.dtype.str, obj.shape, obj[()].tobytes(),
                             sorted((a, str(b)) for a, b in obj.attrs.items()
                                    if a not in ("DIMENSION_LIST", "REFERENCE_LIST")))
        f.visititems(visit)
    return out


def _same_outputs(a: Path, b: Path) -> None:
    sa = sorted(p.name for p in (a / "snapshots").glob("*.h5"))
    sb = sorted(p.name for p in (b / "snapshots").glob("*.h5"))
    assert sa == sb and len(sa) >= 2, (sa, sb)
    for name in sa:
        x, y = _snapshot_bytes(a / "snapshots" / name), _snapshot_bytes(b / "snapshots" / name)
        assert x.keys() == y.keys(), name
        diff = [k for k in x if x[k] != y[k]]
        assert not diff, f"{name}: {diff} differ"
    assert (a / "history.csv").read_text() == (b / "history.csv").read_text()
    ra = json.loads((a / "summary.json").read_text())
    rb = json.loads((b / "summary.json").read_text())
    assert ra["results"] == rb["results"] and ra["limiter_counts"] == rb["limiter_counts"]


# -- serial: nothing new on the serial path ------------------------------------------------

def test_serial_run_imports_no_mpi(tmp_path):
    """A serial run imports neither mpi4py nor the decomposition (the issue: the serial path
    imports nothing new)."""
    code = ("import sys; from gridisc.cli.main import main; "
            f"rc = main(['problem=shock', 'grid.nr=32', 'run.tmax=0.05', 'io.dt_out=0.05', "
            f"'outdir={tmp_path / 'run'}']); "
            "bad = [m for m in ('mpi4py', 'gridisc.engine.mpi', 'gridisc.engine.decomposed') "
            "if m in sys.modules]; print(rc, bad); sys.exit(rc or len(bad))")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=_env(),
                       capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stdout + p.stderr[-2000:]
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["ranks"] == 1


def test_launched_rank_reads_the_launchers_variables():
    from gridisc.engine.comm import launched_rank
    assert launched_rank({}) == 0
    assert launched_rank({"PMI_RANK": "1"}) == 1
    assert launched_rank({"OMPI_COMM_WORLD_RANK": "2"}) == 2
    assert launched_rank({"PMI_RANK": "x", "PMIX_RANK": "3"}) == 3


def test_launched_size_reads_the_launchers_variables():
    assert launched_size({}) == 1
    assert launched_size({"PMI_SIZE": "1"}) == 1            # mpiexec -n 1: a serial run
    assert launched_size({"PMI_SIZE": "3"}) == 3            # MPICH's hydra, Slurm's PMI
    assert launched_size({"OMPI_COMM_WORLD_SIZE": "4"}) == 4
    assert launched_size({"PMI_SIZE": "x"}) == 1


def test_split_rows_is_contiguous_and_balanced():
    for nr in (12, 13, 64, 101):
        for size in (1, 2, 3, 4):
            blocks = split_rows(nr, size)
            assert blocks[0][0] == 0 and blocks[-1][1] == nr
            assert all(blocks[k][1] == blocks[k + 1][0] for k in range(size - 1))
            sizes = [e - s for s, e in blocks]
            assert max(sizes) - min(sizes) <= 1
            # the extra rings go first: a later rank also evolves its redundant ring
            assert sizes == sorted(sizes, reverse=True)


def test_local_grid_is_the_global_grid_sliced():
    from gridisc.engine.mpi import local_grid
    from gridisc.mesh.grid import Grid
    g = Grid(20, 0.4, 2.5, nphi=8, spacing="log")
    lg = local_grid(g, g.i0 + 5, g.i0 + 12)
    assert (lg.nr, lg.i0, lg.i1, lg.n) == (7, g.ng, g.ng + 7, 7 + 2 * g.ng)
    lo = g.i0 + 5 - g.ng
    for name in ("r_c", "dr_c", "dr_f", "vol_c", "vol_f"):
        assert getattr(lg, name).tobytes() == getattr(g, name)[lo:lo + lg.n].tobytes(), name
    for name in ("r_f", "area_f"):
        assert getattr(lg, name).tobytes() == getattr(g, name)[lo:lo + lg.n + 1].tobytes()
    assert lg.h_c is lg.r_c and (lg.rmin, lg.rmax) == (g.rmin, g.rmax)


def test_serial_comm_is_the_identity():
    c = SerialComm()
    x = np.arange(6.0).reshape(2, 3)
    assert c.gather_rows(x, 1) is x and c.edge_values(1, 2) == (1, 2)
    assert c.agree(lambda: 5) == 5 and c.bcast("a") == "a"


# -- many ranks: the serial bits -------------------------------------------------------------

SCENES = {
    # 2D, orbital advection, with the indirect term (a per-step global sum), damping zones,
    # seeded noise and the energy budgets (history sums); reflecting edges
    "disc": ["problem=disc", "grid.nr=24", "grid.nphi=32", "run.tmax=1.5", "io.dt_out=0.5",
             "indirect=true", "damping=true", "noise=0.01", "artificial_viscosity.budget=true",
             "compression_work.budget=true"],
    # 2D, van Leer azimuthal transport, open and outflow edges (the boundary fluxes)
    "disc_phi": ["problem=disc", "grid.nr=20", "grid.nphi=16", "run.tmax=1", "io.dt_out=0.5",
                 "transport=transport_phi", "boundary.inner=open", "boundary.outer=outflow"],
    # 1D: the generic step on many ranks against the serial fused fast path
    "shock": ["problem=shock", "grid.nr=48", "run.tmax=0.4", "io.dt_out=0.2"],
    # the shearing sheet: its x ghosts remapped from the other edge rank's rows (at shifts
    # of a fraction of a cell), the flux through x = +Lx/2 from the first rank's through
    # -Lx/2, Hill's terms, orbital advection in y, beta cooling and the scene's verdict
    "sheet": ["problem=sheet", "n=24", "L=4", "orbits=0.2", "noise=0.05", "cooling=true",
              "beta=5", "dt_out=0.4"],
    # its self-gravity: the box's Sigma gathered onto the root, which solves the whole field
    # and broadcasts Phi, with a softening that follows H (the root's, of the gathered box)
    # and the bound-clump detector
    "sheet_sg": ["problem=sheet", "n=24", "L=4", "orbits=0.3", "noise=0.05", "cooling=true",
                 "beta=5", "dt_out=0.4", "sg=true", "sheet.softening=rational",
                 "sheet.eps=0.5", "sheet.follow_h=true", "seed=2"],
}


def _serial_outputs(scenes: dict, base: Path) -> dict:
    """Each scene run on one process into base/<name> (none without MPI: the tests that
    compare with them are skipped then)."""
    out = {}
    if _have_mpi() is None:
        for name, args in scenes.items():
            _run([*args, f"outdir={base / name}"], 1, base)
            out[name] = base / name
    return out


def _ranks_give_the_serial_bits(args, ranks: int, serial: Path, tmp: Path) -> None:
    """The run of ``args`` on ``ranks`` ranks: the serial run's outputs, the root reporting
    once, and the rank count in its summary."""
    out = tmp / "run"
    p = _run([*args, f"outdir={out}"], ranks, tmp)
    assert p.stdout.count("outputs in") == 1          # the root reports, once
    _same_outputs(serial, out)
    assert json.loads((out / "summary.json").read_text())["ranks"] == ranks


def _continues_as_serial(run: Path, serial: Path, first: int) -> list[str]:
    """A continued run's snapshots from snap_<first> on, and its history, are the serial
    run's bits; returns the snapshots' names."""
    names = sorted(p.name for p in (run / "snapshots").glob("*.h5"))
    assert names[0] == f"snap_{first:05d}.h5", names
    for name in names:
        a = _snapshot_bytes(serial / "snapshots" / name)
        b = _snapshot_bytes(run / "snapshots" / name)
        assert not [k for k in a if a[k] != b.get(k)], name
    assert (run / "history.csv").read_text() == (serial / "history.csv").read_text()
    return names


@pytest.fixture(scope="module")
def serial_runs(tmp_path_factory):
    return _serial_outputs(SCENES, tmp_path_factory.mktemp("serial"))


@needs_mpi
@pytest.mark.parametrize("ranks", [2, 3])
@pytest.mark.parametrize("scene", list(SCENES))
def test_ranks_give_the_serial_bits(scene, ranks, serial_runs, tmp_path):
    _ranks_give_the_serial_bits(SCENES[scene], ranks, serial_runs[scene], tmp_path)


@needs_mpi
def test_restart_crosses_rank_counts(serial_runs, tmp_path):
    """A serial snapshot continued on 3 ranks, and that run's snapshot continued on one
    process, give the serial run's bits."""
    serial = serial_runs["disc"]
    args = SCENES["disc"]
    on3 = tmp_path / "on3"
    _run([*args, f"restart={serial / 'snapshots' / 'snap_00001.h5'}", f"outdir={on3}"], 3,
         tmp_path)
    back = tmp_path / "back"
    _run([*args, f"restart={on3 / 'snapshots' / 'snap_00002.h5'}", f"outdir={back}"], 1,
         tmp_path)
    for run, first in ((on3, 2), (back, 3)):
        _continues_as_serial(run, serial, first)


@needs_mpi
@pytest.mark.parametrize("scene", ["sheet", "sheet_sg"])
def test_sheet_restart_crosses_rank_counts(scene, serial_runs, tmp_path):
    """A serial sheet snapshot taken mid-run continued on 2 ranks gives the serial run's
    later snapshots and history (its shearing ghosts rebuilt on the ranks at the snapshot's
    time; with self-gravity, the softening length in use and its step count from the
    snapshot's run state)."""
    serial = serial_runs[scene]
    out = tmp_path / "on2"
    _run([*SCENES[scene], f"restart={serial / 'snapshots' / 'snap_00001.h5'}",
          f"outdir={out}"], 2, tmp_path)
    assert len(_continues_as_serial(out, serial, 2)) >= 2


# Each rank's scalar time-step limit made different (the point mass's is the same constant on
# every rank in a real run): the step must be the least of them on every rank, whichever rank
# holds it (so the value of a rank that has a redundant ring counts too).
SCALAR_DT = textwrap.dedent("""
    from gridisc.cli.bench import _SceneTimer
    st = _SceneTimer(32, 32, 1, "disc")
    comm = st.solver.comm
    pm = next(op for op in st.solver.operators if op.name == "point_mass")
    worst = comm.size - 1 if int(__import__("sys").argv[1]) else 0
    pm._max_dt = 1e-6 * (2.0 if comm.rank == worst else 5.0 + comm.rank)
    dt, which = st.solver.max_dt(0.0, 0)
    lines = comm.comm.gather(f"RANK {comm.rank} {dt!r} {which}", root=0)
    for ln in lines if comm.root else ():
        print(ln, flush=True)
""")


@needs_mpi
@pytest.mark.parametrize("worst", [0, 1])
def test_scalar_time_step_limit_is_the_least_over_ranks(worst, tmp_path):
    """The scalar max_dt terms ride in the rates' gather: the least of the ranks' values on
    every rank, held by the first rank or by the last (3 ranks)."""
    script = tmp_path / "scalar_dt.py"
    script.write_text(SCALAR_DT)
    p = subprocess.run([_mpiexec(), "-n", "3", sys.executable, str(script), str(worst)],
                       cwd=tmp_path, env=_env(), capture_output=True, text=True,
                       timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    lines = [ln.split() for ln in p.stdout.splitlines() if ln.startswith("RANK")]
    assert len(lines) == 3, p.stdout
    assert all(float(ln[2]) == 2e-6 and ln[3] == "point_mass" for ln in lines), p.stdout


# -- what is refused, and how a run ends -----------------------------------------------------

@needs_mpi
def test_too_few_rings_per_rank_is_refused(tmp_path):
    p = _run(["problem=shock", "grid.nr=8", f"outdir={tmp_path / 'x'}"], 3, tmp_path,
             check=False)
    assert p.returncode == 2 and "rings per rank" in p.stderr, p.stderr


@needs_mpi
def test_wall_clock_checkpoints_on_ranks_follow_the_roots_clock(serial_runs, tmp_path):
    """run.checkpoint_every on 2 ranks (6e-6 minutes: a checkpoint about every step of the
    root's clock) with rank 1's clock run a million times slower (so that by its own clock
    it would never checkpoint, and a rank that decided alone would leave the other waiting
    in the checkpoint's collective write until the launch timed out): the root's clock
    decides for both, a checkpoint is written, and the outputs are the serial run's."""
    out = tmp_path / "ckpt"
    words = [*SCENES["disc"], "run.checkpoint_every=6e-6", f"outdir={out}"]
    code = (
        "import os, sys, time\n"
        "import gridisc.engine.simulation as sim\n"
        "rank = next((os.environ[k] for k in ('PMI_RANK', 'OMPI_COMM_WORLD_RANK', "
        "'PMIX_RANK') if k in os.environ), None)\n"
        "if rank == '1':\n"
        "    class Slow:\n"
        "        def __getattr__(self, name):\n"
        "            return getattr(time, name)\n"
        "        def perf_counter(self):\n"
        "            return time.perf_counter() * 1e-6\n"
        "    sim.time = Slow()\n"
        "    print('rank 1 slowed', file=sys.stderr, flush=True)\n"
        "from gridisc.cli.main import main\n"
        f"sys.exit(main({words!r}))\n")
    p = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", code], cwd=tmp_path,
                       env=_env(), capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "rank 1 slowed" in p.stderr        # the launcher told the rank its number
    assert (out / "checkpoints" / "checkpoint.h5").exists()
    _same_outputs(serial_runs["disc"], out)


@needs_mpi
@pytest.mark.parametrize("what", ["regrid", "no pyfftw"])
def test_what_is_not_decomposed_is_refused_on_ranks_in_one_line(tmp_path, what):
    """run.regrid (the prolongation is serial) and self-gravity without pyfftw (the slab
    transpose runs FFTW's plans; pyfftw hidden by a package on PYTHONPATH that fails to
    import) are refused on 2 ranks before any step, in one line said once, exit 2."""
    env = _env()
    if what == "regrid":
        _run(["problem=disc", "grid.nr=16", "grid.nphi=16", "run.tmax=0.5",
              f"outdir={tmp_path / 'a'}"], 1, tmp_path)
        snap = sorted((tmp_path / "a" / "snapshots").glob("snap_*.h5"))[-1]
        args, says = [f"restart={snap}", "run.regrid=2"], \
            "error: run.regrid=2 on 2 MPI ranks: the prolongation is not decomposed yet"
    else:
        hide = tmp_path / "hide" / "pyfftw"
        hide.mkdir(parents=True)
        (hide / "__init__.py").write_text("raise ImportError('pyfftw hidden for a test')\n")
        env["PYTHONPATH"] = os.pathsep.join([str(hide.parent), env.get("PYTHONPATH", "")])
        args, says = ["problem=disc", "sg=true", "grid.nr=32", "grid.nphi=32", "run.tmax=1"], \
            "error: self-gravity on MPI ranks needs pyfftw"
    out = tmp_path / "b"
    p = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-m", "gridisc", *args,
                        f"outdir={out}"], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=TIMEOUT, check=False)
    assert p.returncode == 2, p.stderr
    ours = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert len(ours) == 1 and ours[0].startswith(says), p.stderr
    assert not (out / "snapshots").exists() or not any((out / "snapshots").iterdir())


@needs_mpi
def test_an_unphysical_state_on_ranks_is_the_serial_runs_error(tmp_path):
    """A run that becomes unphysical (docs/errors.md's row: q = 10 at cfl = 1, no retries)
    on 2 ranks: the serial run's one error line, said once (by rank 0), its exit status 3,
    and its failed summary with the same error and last good snapshot."""
    args = ["problem=shock", "q=10", "cfl=1", "retries=0"]
    ends = []
    for ranks in (1, 2):
        out = tmp_path / f"r{ranks}"
        p = _run([*args, f"outdir={out}"], ranks, tmp_path, check=False)
        said = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
        assert p.returncode == 3 and len(said) == 1, p.stderr[-2000:]
        assert said[0].startswith("error: unphysical state after step "), said
        s = json.loads((out / "summary.json").read_text())
        # (the run's own directory, which each names, as <out>)
        ends.append((said[0].replace(str(out), "<out>"), s["status"],
                     s["error"].replace(str(out), "<out>"),
                     Path(s["last_good_snapshot"]).relative_to(out)))
    assert ends[0] == ends[1] and ends[0][1] == "failed"


@needs_mpi
def test_an_error_on_one_rank_stops_every_rank(tmp_path):
    """A failure on rank 1 only (injected in its step): one line naming the rank, and every
    rank ends (MPI_Abort) instead of waiting for it."""
    code = (
        "import sys\n"
        "from gridisc.engine.decomposed import DecomposedZeusSolver as S\n"
        "step = S.advance\n"
        "def advance(self, dt, n):\n"
        "    if self.comm.rank == 1 and n == 3:\n"
        "        raise RuntimeError('injected failure')\n"
        "    step(self, dt, n)\n"
        "S.advance = advance\n"
        "from gridisc.cli.main import main\n"
        f"sys.exit(main(['problem=shock', 'grid.nr=32', 'run.tmax=1', 'io.dt_out=0.5', "
        f"'outdir={tmp_path / 'x'}']))\n")
    t = time.perf_counter()
    p = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", code], cwd=tmp_path,
                       env=_env(), capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert p.returncode != 0
    ours = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    said = "error: MPI rank 1 of 2: RuntimeError: injected failure; stopping every rank"
    assert ours == [said], p.stderr
    assert time.perf_counter() - t < TIMEOUT


@needs_mpi
def test_an_error_every_rank_raises_is_said_once_before_they_end(tmp_path):
    """A failure in a scene hook on the root, which every rank then raises (MPIComm.agree):
    the root's one line comes out before the ranks abort (before 2026-12-25 another rank's
    MPI_Abort could end the root first, and the run ended with no word at all)."""
    code = (
        "import sys\n"
        "from gridisc.scene.loader import Scene\n"
        "orig, n = Scene.on_output, [0]\n"
        "def on_output(self, sol, params, memo):\n"
        "    n[0] += 1\n"
        "    if n[0] == 3:\n"
        "        raise RuntimeError('injected hook failure')\n"
        "    return orig(self, sol, params, memo)\n"
        "Scene.on_output = on_output\n"
        "from gridisc.cli.main import main\n"
        f"sys.exit(main(['problem=fragmentation', 'res=32', 'orbits=0.1', 'outputs=40', "
        f"'outdir={tmp_path / 'x'}']))\n")
    p = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", code], cwd=tmp_path,
                       env=_env(), capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert p.returncode != 0
    ours = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert ours == ["error: RuntimeError: injected hook failure (on every MPI rank); "
                    "stopping"], p.stderr


@needs_mpi
def test_a_command_of_one_process_under_mpiexec_is_refused_once(tmp_path):
    """sweep (and every command but a run and the step bench) under mpiexec: one line from
    the first process, exit 2, no MPI started (before 2026-12-25 a sweep under mpiexec -n 2
    hung at 100 % CPU, one process in MPI_Init waiting for the other, gone); the bench's bad
    input said once."""
    p = _run(["sweep", "problem=shock", "grid.nr=50,60", "tmax=0.05", "workers=1",
              f"outdir={tmp_path / 'sw'}"], 2, tmp_path, check=False)
    ours = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert p.returncode == 2 and len(ours) == 1 and "ranks=K" in ours[0], p.stderr
    assert not (tmp_path / "sw").exists()
    p = _run(["bench", "scenes=nonesuch", "sizes=32x32"], 2, tmp_path, check=False)
    ours = [ln for ln in p.stderr.splitlines() if ln.startswith("error:")]
    assert p.returncode == 2 and len(ours) == 1 and "nonesuch" in ours[0], p.stderr


@needs_mpi
@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_signal_to_the_launcher_checkpoints_every_rank(tmp_path, sig):
    """MPICH's launcher passes SIGTERM (a batch system's limit) and SIGINT (Ctrl-C) to the
    ranks; they agree on the step to stop after, write one checkpoint and an
    ``interrupted`` summary, and exit 130."""
    out = tmp_path / "long"
    cmd = [_mpiexec(), "-n", "2", sys.executable, "-m", "gridisc", "problem=disc",
           "grid.nr=32", "grid.nphi=32", "run.tmax=1e6", "io.dt_out=1e5", f"outdir={out}"]
    p = subprocess.Popen(cmd, cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + TIMEOUT
        while not (out / "snapshots" / "snap_00000.h5").exists():   # stepping has begun
            assert p.poll() is None and time.time() < deadline, p.communicate()
            time.sleep(0.2)
        time.sleep(1.0)
        p.send_signal(getattr(signal, sig))
        _, err = p.communicate(timeout=TIMEOUT)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and sig in summary["error"]
    assert (out / "checkpoints" / "checkpoint.h5").exists()
    assert err.count(f"interrupted: stopped by {sig}") == 1, err
