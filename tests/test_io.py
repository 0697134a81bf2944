"""Snapshots are self-describing and load back through gridisc.load."""
import json

import h5py
import numpy as np
import pytest

import gridisc
from gridisc.errors import GridiscError


def test_snapshot_contents(run):
    summary, sim = run("problem=shock", "nr=64", "tmax=0.2", "dt_out=0.1")
    snap = gridisc.load(summary["snapshots"][-1])
    assert snap.time == pytest.approx(0.2) and snap.step == summary["steps"]
    assert snap.problem == "shock" and snap.solver == "zeus"
    assert snap.centring == {"sigma": "cell", "e": "cell", "vr": "r_face", "vphi": "phi_face"}
    g = sim.solver.grid
    np.testing.assert_array_equal(snap.grid["r_faces"], g.r_f[g.i0:g.i1 + 1])
    np.testing.assert_array_equal(snap["sigma"], sim.solver.state.active("sigma"))
    assert snap.config["artificial_viscosity"]["q"] == {"value": 1.41, "source": "default"}
    assert snap.attrs["gridisc_version"].startswith(gridisc.__version__)
    assert json.loads(snap.attrs["physics"])[0] == "point_mass"
    with h5py.File(snap.path) as f:        # dimension scales for xarray and friends
        assert int(f.attrs["format_version"]) == 2
        assert f["sigma"].dims[0][0].name == "/r" and f["sigma"].dims[1][0].name == "/phi"
        assert f["vr"].dims[0][0].name == "/r_face"
        assert f["vphi"].dims[1][0].name == "/phi_face"
        assert f["sigma"].attrs["units"] == "M_star r0^-2"
    np.testing.assert_array_equal(snap.grid["r_inner_faces"], g.r_f[g.i0:g.i1])
    assert snap.grid["nr"] == 64 and snap.grid["spacing"] == "uniform"
    assert snap.field_attrs["vr"]["long_name"] == "radial velocity"
    # the run directory is a front door too: it gives the last snapshot
    assert gridisc.load(summary["outdir"]).path == snap.path
    s = json.loads((sim.outdir / "summary.json").read_text())
    for key in ("results", "t", "steps", "wall_time_s", "cell_updates_per_s",
                "gridisc_version"):
        assert key in s


def test_load_errors(tmp_path):
    with pytest.raises(GridiscError, match="no such snapshot"):
        gridisc.load(tmp_path / "nope.h5")
    (tmp_path / "x.h5").write_text("not hdf5")
    with pytest.raises(GridiscError, match="not an HDF5 file"):
        gridisc.load(tmp_path / "x.h5")
    with h5py.File(tmp_path / "y.h5", "w") as f:
        f.attrs["format"] = "other"
    with pytest.raises(GridiscError, match="not a gridisc snapshot"):
        gridisc.load(tmp_path / "y.h5")
    with pytest.raises(GridiscError, match="no snapshots"):
        gridisc.load(tmp_path)


def test_interrupted_run_keeps_history_and_summary(tmp_path, monkeypatch):
    """Ctrl-C mid-run: the snapshots so far stay, and history.csv and summary.json say where
    the run stopped."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    sim = Simulation(resolve(parse_argv(["problem=shock", "nr=1000", "tmax=0.5", "dt_out=0.1",
                                         "history_every=1", f"outdir={tmp_path / 'r'}"])))
    real = sim.solver.advance
    calls = {"n": 0}

    def advance(dt, step):
        calls["n"] += 1
        if calls["n"] == 40:
            raise KeyboardInterrupt
        real(dt, step)

    monkeypatch.setattr(sim.solver, "advance", advance)
    with pytest.raises(KeyboardInterrupt):
        sim.run()
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    # the warm-up takes two calls, so the 40th call is the 38th step: 37 were done
    assert s["status"] == "interrupted" and s["steps"] == 37
    assert s["last_good_snapshot"].endswith(".h5")
    rows = (tmp_path / "r" / "history.csv").read_text().splitlines()
    assert len(rows) == 1 + 1 + 37             # header, t = 0, 37 steps


def test_load_reads_format_1(request):
    """An old snapshot (format 1: fields in fields/, scales in grid/) still loads; the values
    are compared with a direct h5py read of the same file, not with numbers from a run."""
    path = request.path.parent / "data" / "snap_v1_disc.h5"
    snap = gridisc.load(path)
    with h5py.File(path) as f:
        assert int(f.attrs["format_version"]) == 1
        assert snap.time == f.attrs["time"] and snap.step == f.attrs["step"]
        for name in ("sigma", "e", "vr", "vphi"):
            np.testing.assert_array_equal(snap[name], f["fields"][name][()])
        np.testing.assert_array_equal(snap.grid["r_faces"], f["grid/r_faces"][()])
    assert snap.problem == "disc" and snap.solver == "zeus"
    assert snap.centring == {"sigma": "cell", "e": "cell", "vr": "r_face", "vphi": "phi_face"}
    assert snap["sigma"].shape == (8, 8) and snap.grid["nphi"] == 8
    assert snap.config_values()["grid.spacing"] == "log"


def test_version_is_fixed_when_the_run_is_built(tmp_path):
    """A long run's outputs name the code it imported: the version is taken when the
    Simulation is built, so a tree edited under the run does not change what it writes."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    gridisc.code_version.cache_clear()
    Simulation(resolve(parse_argv(["problem=shock", "nr=16", f"outdir={tmp_path}"])))
    assert gridisc.code_version.cache_info().currsize == 1


def test_snapshots_are_listed_in_the_order_of_their_numbers(tmp_path):
    """Past snap_99999 the names' text order is not their numbers' (snap_100000 sorted
    before snap_99999, and load(run) took the wrong last snapshot)."""
    from gridisc.io.snapshot import snapshots_in
    (tmp_path / "snapshots").mkdir()
    for name in ("snap_99999.h5", "snap_100000.h5", "snap_00002.h5"):
        (tmp_path / "snapshots" / name).write_bytes(b"")
    assert [p.name for p in snapshots_in(tmp_path)] == \
        ["snap_00002.h5", "snap_99999.h5", "snap_100000.h5"]
