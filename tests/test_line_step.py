"""The 1D fast path (gridisc/engine/line_step.py) gives the generic step's numbers bit for bit:
whole runs of the 1D scenes, once on the fast path and once forced onto the generic 2D-kernel
path (ZeusSolver._generic_path) in the same process, must write the same fields, history and
results. If the fast path drifts by one ulp anywhere, a test here fails."""
import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation

# scenes, q, nr, geometry and the boundary kinds the 1D scenes use (and the others)
CASES = [
    ("problem=shock", "nr=100"),
    ("problem=shock", "nr=300", "q=0", "spacing=log", "dt_out=0.5"),
    ("problem=shock", "nr=64", "q=2", "inner=open", "outer=fixed", "omega_frame=0.2",
     "tmax=1"),
    ("problem=linear", "nr=200", "q=0.5", "amp=0.05", "tmax=1"),
    ("problem=linear", "nr=100", "inner=outflow", "outer=open"),
    ("problem=riemann", "case=sod", "nr=200"),
    ("problem=riemann", "case=toro3", "nr=150", "q=0.5", "inner=fixed", "outer=reflecting"),
    ("problem=riemann", "case=toro5", "nr=100", "q=1"),
]


def run(tmp_path, words, generic, name):
    cfg = resolve(parse_argv([*words, f"outdir={tmp_path / name}"]))
    sim = Simulation(cfg)
    if generic:
        sim.solver._generic_path()
    assert sim.solver.fast_path is not generic
    summary = sim.run()
    return summary, sim


def same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.tobytes()


def snapshot_data(path):
    out = {}
    with h5py.File(path) as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
    return out


@pytest.mark.parametrize("words", CASES, ids=[" ".join(c[:3]) for c in CASES])
def test_fast_path_is_the_generic_path_bit_for_bit(tmp_path, words):
    fast, sf = run(tmp_path, words, False, "fast")
    slow, ss = run(tmp_path, words, True, "generic")
    assert fast["status"] == slow["status"] == "ok" and fast["steps"] == slow["steps"] > 20
    for k in sf.solver.state:                 # every field, ghost cells included
        assert same(sf.solver.state[k], ss.solver.state[k]), k
    # as JSON text: every float by its repr, and a NaN (an unresolved measure at nr = 64) equal
    # to a NaN, which == between two NaN objects is not
    assert json.dumps(fast["results"], sort_keys=True) == \
        json.dumps(slow["results"], sort_keys=True)
    assert fast["limiter_counts"] == slow["limiter_counts"]
    a, b = Path(fast["outdir"]), Path(slow["outdir"])
    assert (a / "history.csv").read_text() == (b / "history.csv").read_text()
    snaps = sorted(p.name for p in (a / "snapshots").glob("*.h5"))
    assert snaps == sorted(p.name for p in (b / "snapshots").glob("*.h5")) and snaps
    for name in snaps:
        da, db = snapshot_data(a / "snapshots" / name), snapshot_data(b / "snapshots" / name)
        assert da.keys() == db.keys()
        for k in da:
            if k != "config":
                assert same(da[k], db[k]) if np.asarray(da[k]).dtype.kind == "f" else \
                    np.array_equal(da[k], db[k]), (name, k)
    # the run really evolved (a trivial state would match whatever the kernels did)
    s0 = json.loads((a / "summary.json").read_text())
    assert s0["steps"] == fast["steps"]
    assert np.ptp(sf.solver.state.active("sigma")) > 0


def test_warmup_and_retry_copy_leave_the_fast_path_state_alone(tmp_path):
    """The warm-up's two throw-away steps and a retried step restore the boundary-flux
    accumulators the fused kernel adds to (transport_r keeps them in one array)."""
    cfg = resolve(parse_argv(["problem=shock", "nr=50", f"outdir={tmp_path}"]))
    sim = Simulation(cfg)
    solver = sim.solver
    op = next(o for o in solver.operators if o.name == "transport_r")
    op.load_run_state({"mass_out_inner": 1.5, "j_out_outer": -2.0})
    saved = solver.copy_state()
    solver.warmup()
    assert op.out["mass_out_inner"] == 1.5 and op.out["j_out_outer"] == -2.0
    dt, _ = solver.max_dt(0.0, 0)
    solver.advance(dt, 0)
    solver.restore_state(saved)
    assert op.out == {"mass_out_inner": 1.5, "mass_out_outer": 0.0, "j_out_inner": 0.0,
                      "j_out_outer": -2.0}
    assert solver.integrator.line._acc is op._acc     # the kernel adds to these very values


@pytest.mark.parametrize("words, why", [
    (("problem=disc", "nphi=1", "nr=32", "damping=true"), "wave_damping has no line stage"),
    (("problem=disc", "nphi=4", "nr=16", "transport=orbital_advection"), "a 2D grid"),
])
def test_scenes_without_a_line_stage_take_the_generic_path(tmp_path, words, why):
    cfg = resolve(parse_argv([*words, "tmax=0.05", f"outdir={tmp_path}"]))
    sim = Simulation(cfg)
    assert not sim.solver.fast_path, why
    assert sim.run()["status"] == "ok"


def test_a_1d_disc_takes_the_fast_path(tmp_path):
    """The disc scene on one azimuthal cell: point_mass, forces, viscosity, compression work,
    transport_r (its azimuthal transport is not built in 1D), all with line stages."""
    cfg = resolve(parse_argv(["problem=disc", "nphi=1", "nr=32", "tmax=0.05",
                              f"outdir={tmp_path}"]))
    assert Simulation(cfg).solver.fast_path
