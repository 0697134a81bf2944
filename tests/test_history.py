"""The history: appended (never rewritten) CSV that pandas reads in one line, with units."""
import errno
import json
import math
import os

import numpy as np
import pytest

import gridisc
from gridisc.io import history as history_mod
from gridisc.errors import GridiscError, OutputError
from gridisc.io.history import History, read_history, sidecar


def _row(step, **extra):
    return {"step": step, "t": 0.1 * step, "dt": 0.1, "limiter": "sound",
            "mass": 1.0 + step / 3, **extra}


def test_write_appends_and_pandas_reads_it(tmp_path):
    """A second write appends: the file keeps its inode and its old bytes as a prefix.
    pandas reads it with no arguments, and every float comes back exactly."""
    pd = pytest.importorskip("pandas")
    h = History(tmp_path / "history.csv", every=1)
    for k in range(3):
        h.add(_row(k))
    h.write()
    before, ino = (tmp_path / "history.csv").read_bytes(), os.stat(tmp_path / "history.csv").st_ino
    for k in range(3, 6):
        h.add(_row(k))
    h.write()
    after = (tmp_path / "history.csv").read_bytes()
    assert after.startswith(before) and len(after) > len(before)
    assert os.stat(tmp_path / "history.csv").st_ino == ino        # not replaced by a rewrite
    df = pd.read_csv(tmp_path / "history.csv")
    assert list(df.columns) == ["step", "t", "dt", "limiter", "mass"]
    assert df["step"].tolist() == list(range(6))
    assert df["mass"].tolist() == [1.0 + k / 3 for k in range(6)]     # repr round-trips
    units = json.loads(sidecar(tmp_path / "history.csv").read_text())["columns"]
    assert units["t"]["units"] == "t0" and units["mass"]["units"] == "M_star"


def test_resume_drops_rows_after_the_restart_step(tmp_path):
    """Resuming at step 3 rewrites the file once with the rows up to 3; later writes append
    after them. A truncated last line (an interrupted append) is dropped, not an error."""
    path = tmp_path / "history.csv"
    h = History(path, every=1)
    for k in range(6):
        h.add(_row(k))
    h.write()
    with open(path, "a") as fh:
        fh.write("6,0.6,0.1,so")                 # what a kill -9 mid-append leaves
    h2 = History(path, every=1)
    h2.resume(3)
    header, rows = read_history(path)
    assert [int(r[0]) for r in rows] == [0, 1, 2, 3]
    h2.add(_row(4, extra=2.5))                # restart with a newer code: a new column
    h2.write()
    header, rows = read_history(path)
    assert header[-1] == "extra" and [int(r[0]) for r in rows] == [0, 1, 2, 3, 4]
    assert rows[0][-1] == "" and float(rows[-1][-1]) == 2.5
    # resume from another run's file (a restart into a new directory)
    h3 = History(tmp_path / "other.csv", every=1)
    h3.resume(1, source=path)
    assert [int(r[0]) for r in read_history(tmp_path / "other.csv")[1]] == [0, 1]


def test_garbled_history_is_an_error_naming_the_line(tmp_path):
    path = tmp_path / "history.csv"
    path.write_text("step,t\n0,0.0\nxx,1.0\n1,2.0\n")
    with pytest.raises(GridiscError, match="line 3"):
        read_history(path)
    path.write_text("t,step\n")
    with pytest.raises(GridiscError, match="header"):
        History(path, 1).resume(0)


def test_columns_are_fixed_by_the_first_write(tmp_path):
    """Rows written together take the union of their keys; a missing value is an empty
    cell (NaN in pandas); a new column later widens the header once."""
    h = History(tmp_path / "history.csv", every=1)
    h.declare("q_min", "1", "minimum Toomre Q")
    h.add(_row(0))
    h.add(_row(1, q_min=1.5))
    h.write()
    h.add(_row(2))
    h.add(_row(3, e_cool=float("nan")))
    h.write()
    d = gridisc.load_history(tmp_path, pandas=False)
    assert d["step"].tolist() == [0, 1, 2, 3]
    assert math.isnan(d["q_min"][0]) and d["q_min"][1] == 1.5 and math.isnan(d["q_min"][2])
    assert np.isnan(d["e_cool"]).all()
    assert d["limiter"].tolist() == ["sound"] * 4
    assert d["units"]["q_min"] == "1"


def test_load_history_of_a_run(run):
    pd = pytest.importorskip("pandas")
    summary, _ = run("problem=shock", "nr=64", "tmax=0.2", "dt_out=0.1", "history_every=1")
    df = gridisc.load_history(summary["outdir"])
    assert isinstance(df, pd.DataFrame)
    assert df["step"].iloc[-1] == summary["steps"] and df["t"].iloc[-1] == pytest.approx(0.2)
    assert df.attrs["units"]["t"] == "t0"
    d = gridisc.load_history(summary["outdir"], pandas=False)
    np.testing.assert_array_equal(d["mass"], df["mass"].to_numpy())
    with pytest.raises(GridiscError, match="no history"):
        gridisc.load_history(summary["outdir"] + "/nope")


def test_failed_append_leaves_the_complete_rows(tmp_path, monkeypatch):
    """Disk full in the middle of an append: the file is cut back to its last complete row and
    the error is one OutputError."""
    path = tmp_path / "history.csv"
    h = History(path, every=1)
    h.add(_row(0))
    h.write()
    good = path.read_bytes()
    real_open = open

    class Full:
        def __init__(self, fh):
            self.fh = fh

        def __getattr__(self, name):
            return getattr(self.fh, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            self.fh.write(data[: len(data) // 2])        # part of it reached the disk
            raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(history_mod, "open", lambda *a, **k: Full(real_open(*a, **k)),
                        raising=False)
    h.add(_row(1))
    h.add(_row(2))
    with pytest.raises(OutputError, match="No space left"):
        h.write()
    assert path.read_bytes() == good


@pytest.mark.parametrize("words", [
    ("problem=riemann", "run.solver=hllc"),
    ("problem=riemann", "run.solver=exact"),
    ("problem=disc", "sg=true", "nr=16", "nphi=16", "spacing=log", "tmax=0.05"),
    ("problem=disc", "sg=true", "nr=16", "nphi=1", "spacing=log", "tmax=0.05",
     "self_gravity.mode=axisymmetric"),
])
def test_every_history_column_has_units(run, words):
    """The sidecar gives every column units (the scenes' and operators' columns and the
    reference solvers' too: they declare them)."""
    s, _ = run(*words)
    cols = json.loads(sidecar(s["outdir"] + "/history.csv").read_text())["columns"]
    missing = [k for k, v in cols.items() if k != "limiter" and not v["units"]]
    assert not missing, missing
