"""A summary.json that cannot be written: the run still ends in one OutputError (an ``ok`` run
becomes an ``io_error``) whose one-line message names the file and the last good snapshot, and
the snapshots it wrote stay; a run that had already failed keeps its own error and says the
summary could not be written too."""
import errno
from pathlib import Path

import pytest

import gridisc
from gridisc.cli import main
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation
from gridisc.errors import OutputError, PhysicalStateError
from gridisc.io import files


def _summary_write_fails(monkeypatch):
    """The atomic write of summary.json fails with ENOSPC (every other file is written)."""
    real = files.new_temporary

    def new_temporary(path):
        if Path(path).name == "summary.json":
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(path)
    monkeypatch.setattr(files, "new_temporary", new_temporary)


def _sim(out, *words):
    words = words or ("tmax=0.1", "dt_out=0.05")
    return Simulation(resolve(parse_argv(["problem=shock", "nr=32", f"outdir={out}", *words])))


def test_an_ok_run_whose_summary_cannot_be_written_is_one_output_error(tmp_path, monkeypatch):
    out = tmp_path / "r"
    sim = _sim(out)
    _summary_write_fails(monkeypatch)
    with pytest.raises(OutputError) as e:
        sim.run()
    msg = str(e.value)
    snaps = sorted((out / "snapshots").glob("snap_*.h5"))
    assert "\n" not in msg and "KeyError" not in msg
    assert msg.startswith(f"cannot write {out / 'summary.json'}: No space left on device")
    assert f"last good snapshot: {snaps[-1]}" in msg
    assert msg.count("summary.json") == 1                  # the error is not said twice
    # the snapshots are kept (the last one, at tmax, loads), no summary and no temporary
    assert [p.name for p in snaps] == ["snap_00000.h5", "snap_00001.h5", "snap_00002.h5"]
    assert gridisc.load(snaps[-1]).time == pytest.approx(0.1)
    assert not (out / "summary.json").exists()
    assert [p for p in out.rglob("*") if p.name.endswith(".tmp")] == []
    # the summary in memory says what happened
    assert sim.summary["status"] == "io_error" and sim.summary["error"] in msg
    assert sim.summary["last_good_snapshot"] == str(snaps[-1])


def test_a_failed_run_whose_summary_cannot_be_written_keeps_its_error(tmp_path, monkeypatch):
    out = tmp_path / "r"
    sim = _sim(out, "tmax=1", "max_steps=3")
    _summary_write_fails(monkeypatch)
    with pytest.raises(PhysicalStateError) as e:
        sim.run()
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith("run.max_steps=3 reached")
    assert "(summary.json could not be written: cannot write" in msg
    assert "last good snapshot: " in msg and sim.summary["status"] == "failed"
    assert sorted(p.name for p in (out / "snapshots").glob("snap_*.h5")) == \
        ["snap_00000.h5"]                                  # the first output
    assert (out / "checkpoints" / "checkpoint.h5").exists()   # and the max_steps state


def test_the_cli_says_it_in_one_line(tmp_path, monkeypatch, capsys):
    out = tmp_path / "c"
    _summary_write_fails(monkeypatch)
    assert main(["problem=shock", "nr=32", "tmax=0.05", f"outdir={out}"]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "summary.json" in err and "Traceback" not in err
    assert "last good snapshot" in err and "KeyError" not in err
    assert sorted((out / "snapshots").glob("snap_*.h5"))
