"""Mass and angular momentum budgets close with the accumulated boundary fluxes, and the
accumulated fluxes continue exactly across a restart."""

import numpy as np

import gridisc
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation

WORDS = ["problem=disc", "nr=32", "nphi=64", "inner=open", "outer=open", "noise=0.05",
         "seed=1", "tmax=6", "history_every=1", "dt_out=2"]


def test_budgets_close_with_open_edges(run):
    s, sim = run(*WORDS)
    h = gridisc.load_history(s["outdir"], pandas=False)
    out_m = h["mass_out_inner"] + h["mass_out_outer"]
    out_j = h["j_out_inner"] + h["j_out_outer"]
    assert abs(out_m[-1]) > 1e-9 * h["mass"][0]           # gas really crossed the edges
    # sums of ~2000 cells over ~300 steps: round-off ~1e-14 relative
    np.testing.assert_allclose(h["mass"] + out_m, h["mass"][0], rtol=1e-12)
    np.testing.assert_allclose(h["angular_momentum"] + out_j, h["angular_momentum"][0],
                               rtol=1e-12)


def test_reflecting_edges_pass_nothing(run):
    s, _ = run("problem=disc", "nr=16", "nphi=32", "tmax=1", name="refl")
    h = gridisc.load_history(s["outdir"], pandas=False)
    assert np.all(h["mass_out_inner"] == 0) and np.all(h["mass_out_outer"] == 0)


def test_fluxes_continue_exactly_on_restart(tmp_path):
    full = Simulation(resolve(parse_argv(WORDS + [f"outdir={tmp_path / 'full'}"]))).run()
    part = Simulation(resolve(parse_argv([w for w in WORDS if not w.startswith("tmax")] +
                                         ["tmax=4", f"outdir={tmp_path / 'part'}"])))
    part.run()
    snap = sorted((tmp_path / "part" / "snapshots").glob("snap_*.h5"))[-2]    # t = 2
    cfg = resolve(parse_argv([f"restart={snap}", "tmax=6", f"outdir={tmp_path / 'cont'}"]))
    cont = Simulation(cfg)
    cont.run()
    a = gridisc.load_history(full["outdir"], pandas=False)
    b = gridisc.load_history(tmp_path / "cont", pandas=False)
    for k in ("mass_out_inner", "mass_out_outer", "j_out_inner", "j_out_outer"):
        assert a[k][-1] == b[k][-1], k                       # bit for bit
