"""Outputs under faults: the umask is respected, a killed write's temporary file is removed by
the next run, and a failing disk gives one OutputError with everything earlier intact."""
import errno
import json
import os
import stat
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import gridisc
from gridisc.io import snapshot as io
from gridisc.io import files
from gridisc.errors import GridiscError, OutputError
from gridisc.mesh.grid import Grid
from gridisc.io.history import History


def _write(path, value=1.0):
    g = Grid(4, 1.0, 2.0, nphi=2)
    io.write_snapshot(path, grid=g, fields={"sigma": (np.full((4, 2), value), "cell")}, time=0.0,
                      step=0, meta={"problem": "shock", "solver": "zeus", "physics": [],
                                    "config": '{"config": {}}'})


def _temporaries(d):
    return [p for p in Path(d).rglob("*") if p.name.endswith(".tmp")]


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002])
def test_files_respect_the_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        _write(tmp_path / "s.h5")
        io.write_json(tmp_path / "summary.json", {"a": 1})
        h = History(tmp_path / "history.csv", every=1)
        h.add({"step": 0, "t": 0.0})
        h.write()
    finally:
        os.umask(old)
    assert files.umask() == old
    for name in ("s.h5", "summary.json", "history.csv", "history.columns.json"):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == 0o666 & ~mask, name


def test_a_run_respects_the_umask(tmp_path):
    """The whole run directory, through the CLI in a fresh process with umask 002."""
    out = tmp_path / "r"
    code = ("import os, sys; os.umask(0o002); from gridisc.cli import main; "
            "sys.exit(main(sys.argv[1:]))")
    subprocess.run([sys.executable, "-c", code, "problem=shock", "nr=32", "tmax=0.05",
                    f"outdir={out}"], check=True, capture_output=True)
    made = [p for p in out.rglob("*") if p.is_file()]
    assert len(made) >= 6
    for p in made:
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o664, p


def test_stale_temporaries_are_removed(tmp_path):
    snaps = tmp_path / "snapshots"
    snaps.mkdir()
    stale = [snaps / ".snap_00003.h5.k2j4_9ab.tmp", tmp_path / ".history.csv.abcdefgh.tmp"]
    keep = [tmp_path / "notes.tmp", tmp_path / ".snap_1.h5.short.tmp", snaps / "snap_00001.h5"]
    for p in stale + keep:
        p.write_text("x")
    removed = gridisc.io.clean_stale_temporaries(tmp_path)
    assert sorted(removed) == sorted(stale)
    assert not any(p.exists() for p in stale) and all(p.exists() for p in keep)
    assert gridisc.io.clean_stale_temporaries(tmp_path / "missing") == []


def test_a_killed_write_leaves_a_temporary_that_the_restart_removes(run, tmp_path):
    """kill -9 in the middle of writing a snapshot: the temporary file stays, the target is
    never half-written, and a restart in that directory removes the temporary file."""
    summary, _ = run("problem=shock", "nr=64", "tmax=0.2", "dt_out=0.1")
    snaps = Path(summary["outdir"]) / "snapshots"
    target = snaps / "snap_00009.h5"
    script = textwrap.dedent(f"""
        import os, signal
        from gridisc.io import files
        real = files.write_all
        def dying(fd, data):
            real(fd, bytes(data)[:100])
            os.kill(os.getpid(), signal.SIGKILL)
        files.write_all = dying
        files.atomic_write_bytes({str(target)!r}, b"x" * 10000)
    """)
    p = subprocess.run([sys.executable, "-c", script], capture_output=True)
    assert p.returncode == -9
    assert not target.exists() and len(_temporaries(snaps)) == 1
    first = sorted(snaps.glob("snap_*.h5"))[1]
    run("problem=shock", "nr=64", "tmax=0.3", "dt_out=0.1", f"restart={first}",
        "overwrite=true", name="run")
    assert _temporaries(snaps) == []


def _full_disk(monkeypatch, target="."):
    """Writes of files whose name contains ``target`` fail with ENOSPC, half-written."""
    real_new, real_write, names = files.new_temporary, files.write_all, {}

    def new_temporary(path):
        fd, tmp = real_new(path)
        names[fd] = Path(path).name
        return fd, tmp

    def write_all(fd, data):
        if target in names.get(fd, ""):
            real_write(fd, bytes(data)[: len(data) // 2])
            raise OSError(errno.ENOSPC, "No space left on device")
        real_write(fd, data)

    monkeypatch.setattr(files, "new_temporary", new_temporary)
    monkeypatch.setattr(files, "write_all", write_all)


def test_a_failed_snapshot_write_is_one_output_error(tmp_path, monkeypatch):
    _write(tmp_path / "s.h5", 1.0)
    before = (tmp_path / "s.h5").read_bytes()
    _full_disk(monkeypatch)
    with pytest.raises(OutputError, match=r"cannot write .*s\.h5: No space left on device"):
        _write(tmp_path / "s.h5", 2.0)
    with pytest.raises(OutputError):
        io.write_json(tmp_path / "summary.json", {"a": 1})
    assert (tmp_path / "s.h5").read_bytes() == before          # the old file, untouched
    assert not (tmp_path / "summary.json").exists() and _temporaries(tmp_path) == []
    assert isinstance(OutputError("x"), (GridiscError, OSError))


def test_an_hdf5_failure_is_an_output_error(tmp_path, monkeypatch):
    def broken(*a, **k):
        raise RuntimeError("Can't synchronously write data (HDF5 error)")
    monkeypatch.setattr(io, "_snapshot_image", broken)
    with pytest.raises(OutputError, match="HDF5 error"):
        _write(tmp_path / "s.h5")
    assert list(tmp_path.iterdir()) == []


def test_disk_full_mid_run_keeps_earlier_outputs(tmp_path, monkeypatch):
    """The third snapshot cannot be written: the run stops with OutputError, the snapshots
    before it load, the history holds the rows up to the last snapshot, no temporary is left."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    out = tmp_path / "r"
    sim = Simulation(resolve(parse_argv(["problem=shock", "nr=64", "tmax=0.5", "dt_out=0.1",
                                         "history_every=1", f"outdir={out}"])))
    _full_disk(monkeypatch, target="snap_00002")
    with pytest.raises(OutputError):
        sim.run()
    snaps = sorted((out / "snapshots").glob("snap_*.h5"))
    assert [p.name for p in snaps] == ["snap_00000.h5", "snap_00001.h5"]
    last = gridisc.load(snaps[-1])
    hist = gridisc.load_history(out, pandas=False)
    # the history is written before each snapshot, so it holds every row up to the failed
    # output (a record of what the run computed); a restart from the last snapshot cuts it back
    assert hist["step"][-1] >= last.step and np.all(np.diff(hist["step"]) == 1)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "io_error" and summary["last_good_snapshot"] == str(snaps[-1])
    assert _temporaries(out) == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0, reason="needs root to mount")
def test_disk_full_on_a_small_tmpfs(tmp_path):
    """A real full disk: a 200 kB tmpfs fills up after a few snapshots of a 1D run."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    try:
        out = mnt / "r"
        p = subprocess.run([sys.executable, "-m", "gridisc", "problem=shock", "nr=1000",
                            "tmax=0.5", "dt_out=0.02", "io.max_output_gb=0",
                            f"outdir={out}"],
                           capture_output=True, text=True)
        assert p.returncode != 0
        assert "No space left on device" in p.stderr and "Traceback" not in p.stderr
        snaps = sorted((out / "snapshots").glob("snap_*.h5"))
        assert len(snaps) >= 2
        for s in snaps:
            gridisc.load(s)                                  # each one complete
        hist = gridisc.load_history(out, pandas=False)
        assert hist["step"][-1] >= gridisc.load(snaps[-1]).step
        assert _temporaries(out) == []
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_a_set_of_files_is_replaced_whole_or_not_at_all(tmp_path, monkeypatch):
    """atomic_write_set: a write that fails (disk full at the third file) replaces none of
    the set and leaves no temporary; one that succeeds replaces them all."""
    old = {tmp_path / f"f{i}.txt": f"old {i}" for i in range(4)}
    for p, text in old.items():
        p.write_text(text)
    real, calls = files.write_all, []

    def full(fd, data):
        calls.append(1)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd, data)

    monkeypatch.setattr(files, "write_all", full)
    with pytest.raises(OutputError, match="f2.txt: No space left"):
        files.atomic_write_set({p: f"new {i}" for i, p in enumerate(old)})
    assert {p: p.read_text() for p in old} == old
    assert sorted(q.name for q in tmp_path.iterdir()) == sorted(p.name for p in old)
    monkeypatch.setattr(files, "write_all", real)
    files.atomic_write_set({p: f"new {i}".encode() for i, p in enumerate(old)})
    assert [p.read_text() for p in old] == [f"new {i}" for i in range(4)]
