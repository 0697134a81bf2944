"""A restart from any snapshot continues exactly as the uninterrupted run."""
import math
import json

import numpy as np
import pytest

import gridisc


def test_restart_bitwise(run, tmp_path):
    full, sim_full = run("problem=shock", "nr=200", "tmax=0.6", "dt_out=0.2", name="full")
    snaps = full["snapshots"]
    assert len(snaps) == 4                 # t = 0, 0.2, 0.4, 0.6
    for k in (1, 2):
        part, sim = run(f"restart={snaps[k]}", name=f"re{k}")
        assert part["t"] == full["t"] and part["steps"] == full["steps"]
        for name, a in sim_full.solver.state.evolved.items():
            assert np.array_equal(a, sim.solver.state[name]), name
        # as JSON text: every float by its repr, and a NaN measure (the young shell's
        # contact_width) equal to a NaN, which == between two NaN objects is not
        assert json.dumps(part["results"], sort_keys=True) == \
            json.dumps(full["results"], sort_keys=True)


def test_restart_in_place_continues_history(run):
    full, _ = run("problem=linear", "nr=100", "tmax=0.4", "dt_out=0.2", "history_every=1",
                  name="full")
    first, _ = run("problem=linear", "nr=100", "tmax=0.2", "dt_out=0.2", "history_every=1",
                   name="short")
    from pathlib import Path
    snap = Path(first["outdir"]) / "snapshots" / "snap_00001.h5"
    cont, _ = run(f"restart={snap}", "tmax=0.4", name="short")
    a = (Path(full["outdir"]) / "history.csv").read_text()
    b = (Path(cont["outdir"]) / "history.csv").read_text()
    assert a == b
    last = gridisc.load(cont["outdir"])
    assert last.time == 0.4


def test_a_continuation_in_place_records_its_runs_outdir(run):
    """A restart with no outdir= continues in the snapshot's run, and its config files keep
    that run's outdir (before 2026-12-25 they said outdir = "", so the file re-run started
    a new run under runs/ instead of being refused as the uninterrupted run's file is)."""
    from pathlib import Path
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    first, _ = run("problem=linear", "nr=100", "tmax=0.2", "dt_out=0.2", name="own")
    out = Path(first["outdir"])
    snap = out / "snapshots" / "snap_00001.h5"
    cont = Simulation(resolve(parse_argv([f"restart={snap}", "tmax=0.4"]))).run()
    assert Path(cont["outdir"]).resolve() == out.resolve()
    assert f'outdir = "{out}"' in (out / "config.toml").read_text()
    rec = json.loads((out / "config.json").read_text())["config"]["run"]["outdir"]
    assert rec["value"] == str(out)
    # and the next continuation, from the first one's snapshot, of the run moved elsewhere
    # (a review found the first form kept it for one restart only, and the old place)
    moved = out.parent / "moved"
    out.rename(moved)
    snap2 = moved / "snapshots" / "snap_00002.h5"
    Simulation(resolve(parse_argv([f"restart={snap2}", "tmax=0.6"]))).run()
    assert f'outdir = "{moved.resolve()}"' in (moved / "config.toml").read_text()
    import h5py
    with h5py.File(moved / "snapshots" / "snap_00003.h5") as f:
        assert json.loads(f.attrs["config"])["config"]["run"]["outdir"]["value"] == \
            str(moved.resolve())


def test_restart_2d_orbital_advection(run):
    """The 2D step (alternating sweeps, orbital advection shifts) restarts exactly too."""
    full, sf = run("problem=blob", "isentropic=true", "nphi=128", "tmax=0.6", "dt_out=0.3",
                   name="f2d")
    part, sp = run(f"restart={full['snapshots'][1]}", name="p2d")
    assert part["steps"] == full["steps"]
    for name, a in sf.solver.state.evolved.items():
        assert np.array_equal(a, sp.solver.state[name]), name


def test_restart_refuses_to_mix_runs(run, capsys):
    """Continuing in place never silently mixes two runs' outputs or changes the physics."""
    from gridisc.cli.main import main
    full, _ = run("problem=shock", "nr=50", "tmax=0.2", "dt_out=0.05", name="g")
    snap = full["snapshots"][1]
    before = {p: open(p, "rb").read() for p in full["snapshots"]}
    for argv, msg in (([f"restart={snap}"], "already has later snapshots"),
                      ([f"restart={snap}", "q=0.3", "overwrite=true"],
                       "artificial_viscosity.q cannot change"),
                      ([f"restart={snap}", "nr=60"], "grid.nr cannot change"),
                      ([f"restart={snap}", "config=x.toml"], "cannot be combined"),
                      ):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert msg in err and "Traceback" not in err, err
    assert before == {p: open(p, "rb").read() for p in full["snapshots"]}
    # explicitly replacing the later snapshots is allowed, and reproduces them exactly
    import gridisc
    old = {p: gridisc.load(p) for p in full["snapshots"]}
    assert main([f"restart={snap}", "overwrite=true"]) == 0
    for p in full["snapshots"]:
        new = gridisc.load(p)
        assert new.time == old[p].time and new.step == old[p].step
        for k in old[p].fields:
            assert np.array_equal(new.fields[k], old[p].fields[k]), (p, k)


def test_restart_into_new_outdir_keeps_history(run):
    from pathlib import Path
    full, _ = run("problem=linear", "nr=100", "tmax=0.4", "dt_out=0.2", "history_every=1",
                  name="src")
    cont, _ = run(f"restart={full['snapshots'][1]}", name="dst")
    a = (Path(full["outdir"]) / "history.csv").read_text()
    b = (Path(cont["outdir"]) / "history.csv").read_text()
    assert a == b
    assert cont["limiter_counts"] == full["limiter_counts"]


def test_restart_extends_tmax_and_changes_cadence(run, capsys):
    """A later tmax continues the run (with dt_out = 0 too), a new dt_out numbers the new
    snapshots on from the restart point, and a restart with nothing left to do is an error."""
    import gridisc
    from gridisc.cli.main import main
    a, _ = run("problem=shock", "nr=100", "tmax=0.1", name="a")
    snap = a["snapshots"][-1]
    b, _ = run(f"restart={snap}", "tmax=0.2", name="b")
    assert b["t"] == 0.2 and b["steps_this_run"] > 0
    c, _ = run(f"restart={a['snapshots'][-1]}", "tmax=0.3", "dt_out=0.05", name="c")
    names = [p.rsplit("/", 1)[1] for p in c["snapshots"]]
    assert names == [f"snap_{k:05d}.h5" for k in range(2, 2 + len(names))]
    assert [round(gridisc.load(p).time, 12) for p in c["snapshots"]] == \
        [0.15, 0.2, 0.25, 0.3]
    assert main([f"restart={snap}", "outdir=" + a["outdir"] + "-x"]) == 2
    assert "not before tmax" in capsys.readouterr().err


def test_restart_not_from_a_config_file(run, tmp_path, capsys):
    from pathlib import Path
    from gridisc.cli.main import main
    a, _ = run("problem=shock", "nr=50", "tmax=0.1", "dt_out=0.05", name="a")
    toml = (Path(a["outdir"]) / "config.toml").read_text()
    assert not [ln for ln in toml.splitlines() if ln.startswith("restart")]   # reproduces the run
    f = tmp_path / "r.toml"
    f.write_text(f'[run]\nrestart = "{a["snapshots"][1]}"\n')
    assert main([f"config={f}", f"outdir={tmp_path / 'x'}"]) == 2
    assert "command line" in capsys.readouterr().err


def _shock_radius(r, p, p_out, level):
    """The outermost pressure front, where p falls through p_out + level (p_peak - p_out),
    p_peak where the front levels off inwards from its foot (the outermost cell above p_out
    by 1e-3), interpolated linearly between the two cells around the crossing: the shock
    scene's definition, written again here with numpy."""
    foot = np.nonzero(p > p_out * (1 + 1e-3))[0].max()
    # the front, inwards from its foot, while it rises by more than 1 % of p - p_out a cell
    steep = -np.diff(p[:foot + 1]) > 0.01 * (p[1:foot + 1] - p_out)
    flat = np.nonzero(~steep)[0]
    peak = flat.max() + 1 if flat.size else 0
    target = p_out + level * (p[peak] - p_out)
    i = peak + np.nonzero(p[peak:foot + 1] > target)[0].max()
    return r[i] + (p[i] - target) / (p[i] - p[i + 1]) * (r[i + 1] - r[i])


def test_analysis_only_parameters_may_change_on_restart(run):
    """A restart with the shock scene's analysis-only keys changed (shock_level,
    probe_radii) continues the same physics, bit for bit, and its results are the analysis
    that the new keys ask for, of those same fields."""
    full, sim_full = run("problem=shock", "nr=200", "tmax=0.4", "dt_out=0.2", name="full")
    part, sim = run(f"restart={full['snapshots'][1]}", "shock_level=0.3",
                    "probe_radii=1.01,1.02", name="part")
    assert part["restarted_from"] and part["steps_this_run"] > 0
    assert part["t"] == full["t"] and part["steps"] == full["steps"]
    for name, a in sim_full.solver.state.evolved.items():
        assert np.array_equal(a, sim.solver.state[name]), name
    snap_full, snap = gridisc.load(full["outdir"]), gridisc.load(part["outdir"])
    for k in snap_full.fields:
        assert np.array_equal(snap.fields[k], snap_full.fields[k]), k
    # the new keys are recorded with the run ...
    cfg = snap.config_values()
    assert cfg["shock.shock_level"] == 0.3 and cfg["shock.probe_radii"] == [1.01, 1.02]
    # ... and are the ones its results used: the shock radius at the new threshold (the
    # same fields, so the same arithmetic: to a few ulps of r), not at the old one
    gamma = cfg["eos.gamma"]
    r = snap.grid["r_centres"]
    p = (gamma - 1.0) * snap["e"][:, 0]
    res, old = part["results"], full["results"]
    p_out = 0.05 ** 2 / gamma * 0.1 ** gamma          # the scene's undisturbed outer pressure
    assert res["shock_radius"] == pytest.approx(_shock_radius(r, p, p_out, 0.3), rel=1e-14)
    assert old["shock_radius"] == pytest.approx(_shock_radius(r, p, p_out, 0.5), rel=1e-14)
    assert res["shock_radius"] > old["shock_radius"]     # a lower level: further out
    # the entropy change |s - s0| / s0 at the new probe radii, inside the shocked shell,
    # and no longer at the old ones (the scene's formula, grouped differently: a few ulps of
    # ds ~ 1e-2, so 1e-12 relative)
    s0 = cfg["shock.cs0"] ** 2 / gamma
    ds = np.abs(p / snap["sigma"][:, 0] ** gamma - s0) / s0
    for rp in (1.01, 1.02):
        assert res[f"entropy_change_at_r{rp:g}"] == pytest.approx(np.interp(rp, r, ds),
                                                                  rel=1e-12)
        assert res[f"entropy_change_at_r{rp:g}"] > 1e-3     # the shell really is there
    assert not [k for k in res if k.startswith("entropy_change_at_r1.1")]
    # what does not depend on the analysis keys is what the uninterrupted run reported
    for k in ("max_entropy_change", "entropy_change_integral"):
        assert res[k] == old[k], k


def _two_restarts(run, caplog, name, marker, change):
    """A short shock run restarted from its second snapshot twice, before and after
    ``change(full, snap)``: the warnings of each restart that contain ``marker``, the second
    restart's result, the run and the snapshot."""
    import logging
    full, _ = run("problem=shock", "nr=50", "tmax=0.1", "dt_out=0.05", name=name)
    snap = full["snapshots"][1]
    said = []
    for before in (lambda: None, lambda: change(full, snap)):
        before()
        caplog.clear()
        with caplog.at_level(logging.WARNING, logger="gridisc"):
            cont, _ = run(f"restart={snap}", "overwrite=true", name=name)
        said.append([r.getMessage() for r in caplog.records if marker in r.getMessage()])
    return said[0], said[1], cont, full, snap


def test_restart_without_history_warns_once(run, caplog):
    """A run directory whose history.csv is gone continues with a history that starts at the
    restart: one warning says so, naming the file and the step (issue 23); a directory with
    its history says nothing of the kind."""
    import json
    from pathlib import Path
    first, said, cont, full, snap = _two_restarts(
        run, caplog, "h", "history",
        lambda full, snap: (Path(full["outdir"]) / "history.csv").unlink())
    assert not first
    assert len(said) == 1 and "history.csv is missing" in said[0], said
    assert f"step {gridisc.load(snap).step}" in said[0] and "\n" not in said[0]
    assert cont["status"] == "ok"
    # and the summary keeps it: a run's warnings are part of its record
    kept = json.loads((Path(full["outdir"]) / "summary.json").read_text())["warnings"]
    assert kept == said


def test_restart_under_another_code_version_warns(run, caplog):
    """A snapshot whose gridisc_version is not this code's continues, and one warning says
    which versions (the continuation is exact only under the code that wrote it); the same
    version says nothing of it."""
    import h5py
    from gridisc.version import code_version

    def other_version(full, snap):
        with h5py.File(snap, "r+") as f:
            f.attrs["gridisc_version"] = "0.0.1+gdeadbeef0000"
    first, said, cont, _, _ = _two_restarts(run, caplog, "v", "written by gridisc",
                                            other_version)
    assert not first
    assert len(said) == 1 and "0.0.1+gdeadbeef0000" in said[0] and code_version() in said[0]
    assert cont["status"] == "ok"


@pytest.mark.parametrize("change,msg", [
    ("problem=riemann", "run.problem cannot change when continuing a run (the snapshot has "
                        "'shock')"),
    ("solver=hllc", "run.solver cannot change when continuing a run (the snapshot has "
                    "'zeus')"),
])
def test_restart_names_a_changed_problem_or_solver(run, capsys, change, msg):
    """The snapshot's keys belong to its scene and solver: changing either is the restart
    error, not an unknown key of the other scene (issue 23)."""
    from gridisc.cli.main import main
    full, _ = run("problem=shock", "nr=50", "tmax=0.05", "dt_out=0.025", name="p")
    assert main([f"restart={full['snapshots'][1]}", change, "overwrite=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [err] and msg in err and "start a new run" in err, err


def test_restart_cannot_switch_self_gravity(run, capsys):
    """disc.sg selects the physics: a restart that turns it off says that it cannot change
    and which operator the snapshot's run has, not that self_gravity is inactive."""
    from gridisc.cli.main import main
    full, _ = run("problem=disc", "nr=16", "nphi=32", "sg=true", "sigma0=4e-3", "tmax=0.05",
                  name="sg")
    assert main([f"restart={full['snapshots'][0]}", "sg=false", "overwrite=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert "disc.sg cannot change when continuing a run" in err, err
    assert "the snapshot's run has self_gravity" in err and "is not active" not in err, err


def test_restart_that_changes_a_run_length_key_points_to_tmax(run, capsys):
    """The sheet's run.tmax is derived from sheet.orbits: a restart given orbits= is refused
    and told that tmax= runs it on (before 2026-12-25: "start a new run instead")."""
    from gridisc.cli.main import main
    full, _ = run("problem=sheet", "n=16", "orbits=0.02", name="len")
    assert main([f"restart={full['snapshots'][-1]}", "orbits=0.04", "overwrite=true"]) == 2
    err = capsys.readouterr().err.strip()
    assert "sheet.orbits cannot change when continuing a run" in err, err
    assert "give the restart tmax=" in err and "start a new run" not in err, err


def test_a_restart_may_end_inside_the_relaxed_start(run):
    """A new run whose relaxed start lasts to its end is refused (beta would never act), but
    a restart that continues a run in pieces may end inside it (the check made at the
    operator's build refused it before it was limited to new runs, 2026-12-25)."""
    from gridisc.cli.main import main
    full, _ = run("problem=sheet", "n=16", "cooling=true", "noise=0.01",
                  "relax_orbits=0.1", "orbits=0.05", name="relax")
    t_relax = 2 * math.pi * 0.1
    assert main([f"restart={full['snapshots'][0]}", f"tmax={0.5 * t_relax}",
                 "overwrite=true"]) == 0
