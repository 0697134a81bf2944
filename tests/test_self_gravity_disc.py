"""The self-gravitating disc scene: equilibrium with self-gravity, seeded noise, outputs, errors."""
import math

import numpy as np
import pytest

import gridisc
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve

ORBIT = 2 * math.pi
# Q = c_s Omega / (pi Sigma) = h0 / (pi sigma0) r^-1 here: Q_min = 2 at the outer edge r = 2.5
SG_DISC = ["problem=disc", "sg=true", f"sigma0={0.05 / (math.pi * 2 * 2.5)!r}", "nr=64",
           "nphi=128"]


def test_self_gravitating_disc_stays_in_equilibrium(run):
    s, sim = run(*SG_DISC, f"tmax={10 * ORBIT}", "io.history_every=100")
    res = s["results"]
    assert res["q_min"] == pytest.approx(2.0, rel=3e-2)     # at the last centre, r < 2.5
    # the bound; measured ~1e-13 (the SG field of the initial Sigma is in the balance)
    assert res["max_rel_sigma_change"] < 1e-8
    assert res["max_vr_over_vk"] < 1e-10
    # the self-gravity really is there: without it in the balance the disc is not steady
    snap = gridisc.load(s["outdir"])
    assert snap.centring["g_sg_r"] == "r_face" and snap.centring["g_sg_phi"] == "phi_face"
    g = snap["g_sg_r"]
    assert np.max(np.abs(g)) > 1e-3          # ~ 2 pi G Sigma: a few per cent of GM/r^2
    assert snap.attrs["self_gravity_kernel"] == "plummer"
    assert snap.attrs["self_gravity_eps"] == pytest.approx(0.3 * 0.05)
    hist = gridisc.load_history(s["outdir"], pandas=False)
    assert np.all(hist["e_grav"] < 0)
    # a steady disc keeps its gravitational energy (to the same round-off)
    assert np.ptp(hist["e_grav"]) < 1e-9 * abs(hist["e_grav"][0])


def test_single_precision_disc_stays_in_equilibrium(run):
    """self_gravity.precision=single: the balance is built with the float32 field, and a Sigma
    that moves by less than float32 resolves gives that field bit for bit, so the disc stays
    as steady as in double (the same 1e-8 bound, 2 orbits; measured ~1e-13 over 10)."""
    s, sim = run(*SG_DISC, "self_gravity.precision=single", f"tmax={2 * ORBIT}",
                 "io.history_every=100", name="single")
    res = s["results"]
    assert res["max_rel_sigma_change"] < 1e-8
    assert res["max_vr_over_vk"] < 1e-10
    snap = gridisc.load(s["outdir"])
    assert snap.attrs["self_gravity_precision"] == "single"
    sg = next(op for op in sim.solver.operators if op.name == "self_gravity")
    assert sg.field._pr.dtype == np.float32


@pytest.mark.parametrize("noise, warned", [(1e-6, True), (1e-3, False)])
def test_single_precision_warns_of_small_seeds(tmp_path, caplog, noise, warned):
    """precision=single with a seed too small for its round-off says so (one line); a seed
    of 1e-3 does not."""
    import logging

    from gridisc.engine.simulation import Simulation
    cfg = resolve(parse_argv(SG_DISC[:2] + ["nr=16", "nphi=32", "self_gravity.precision=single",
                                            f"noise={noise}", f"outdir={tmp_path / 'o'}"]))
    with caplog.at_level(logging.WARNING):
        Simulation(cfg)
    hits = [r.getMessage() for r in caplog.records if "precision=single" in r.getMessage()]
    assert bool(hits) == warned
    if warned:
        assert "precision=double" in hits[0] and "\n" not in hits[0]


def test_balance_without_self_gravity_is_not_steady(run):
    """The check above can fail: the same disc with its self-gravity left out of the balance
    (a hand-made initial state) moves at once."""
    from gridisc.engine.initial import initial_fields
    s, sim = run(*SG_DISC, "tmax=0.5", name="ref")
    solver = sim.solver
    moved = solver.solution(0.5).vr_faces
    assert np.max(np.abs(moved)) < 1e-12
    # remove the SG term from the balance: vphi of the disc without self-gravity
    cfg = resolve(parse_argv(SG_DISC[:1] + SG_DISC[2:] + ["tmax=0.5"]))
    from gridisc.scene.loader import get
    p = get("disc")
    bare = initial_fields(p, solver.grid, cfg.get("disc"), solver.eos, cfg)
    assert not np.allclose(bare["vphi"], solver.ctx.initial["vphi"], rtol=1e-6, atol=0)


def test_noise_is_seeded(tmp_path):
    from gridisc.engine.simulation import Simulation

    def sigma(seed):
        cfg = resolve(parse_argv(["problem=disc", "noise=0.01", f"seed={seed}", "nr=16",
                                  "nphi=32", f"outdir={tmp_path / str(seed)}"]))
        return Simulation(cfg).solver.state.active("sigma").copy()

    a, b, c = sigma(3), sigma(3), sigma(4)
    np.testing.assert_array_equal(a, b)                    # reproducible
    assert not np.array_equal(a, c)
    smooth = 1e-3 * np.repeat(Simulation(resolve(parse_argv(
        ["problem=disc", "nr=16", "nphi=32", f"outdir={tmp_path / 's'}"]))).solver.grid.r_c_active[:, None]
        ** -1.0, 32, axis=1)
    rel = a / smooth - 1
    assert 0.005 < np.max(np.abs(rel)) <= 0.01 + 1e-15     # amplitude as asked


@pytest.mark.parametrize("words,msg", [
    (["problem=disc", "sg=true", "spacing=uniform"], "self_gravity needs grid.spacing=log"),
    (["problem=disc", "sg=true", "eps_h=0"], "eps_h=0.0 is out of range"),
    (["problem=disc", "eps_h=0.6"], "set disc.sg=true to use it"),
    (["problem=disc", "sg=true", "self_gravity.kernel=bessel"], "is not one of"),
])
def test_bad_input(tmp_path, capsys, words, msg):
    from gridisc.cli.main import main
    assert main(words + [f"outdir={tmp_path / 'o'}"]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1, err


def test_softening_follows_a_cooling_disc(run, tmp_path):
    """With self_gravity.adapt_every the kernels follow the disc's mass-weighted aspect ratio
    as beta cooling lowers it; a restart continues bit for bit (h and the step count are the
    operator's run state)."""
    import glob
    words = ["problem=fragmentation", "res=16", "orbits=0.1", "outputs=20", "beta=2", "floor=0.2",
             "self_gravity.adapt_every=5", "history_every=1"]
    s, sim = run(*words, name="adapt")
    snaps = sorted(glob.glob(s["outdir"] + "/snapshots/*.h5"))
    h = [gridisc.load(f).attrs["self_gravity_h"] for f in snaps]
    assert h[-1] < 0.9 * h[0]                          # it cooled, and the softening followed
    assert all(b <= a for a, b in zip(h, h[1:]))       # monotone while cooling
    op = next(o for o in sim.solver.operators if o.name == "self_gravity")
    assert op.field.h == pytest.approx(op.disc_h(sim.solver.state), rel=2e-2)
    # the one-pass ring sums against the NumPy expressions of the whole field: equal to the
    # rounding of two sums over 16 x 64 cells in another order (1e-13 is about 500 ulps)
    st, g, gam = sim.solver.state, op.grid, op.eos.gamma
    sig, e = st["sigma"][g.active], st["e"][g.active]
    m = sig * op._area
    cs = np.sqrt(gam * (gam - 1.0) * e / sig)
    want = float(np.sum(m * cs / op._vk)) / float(np.sum(m))
    assert op.disc_h(st) == pytest.approx(want, rel=1e-13)
    # and exactly the sums of the rings' partials in ring order
    rings = (m * cs / op._vk).sum(axis=1), m.sum(axis=1)
    assert abs(op.disc_h(st) / (float(np.sum(rings[0])) / float(np.sum(rings[1]))) - 1) < 1e-15
    # restart from the middle: the same final state, bit for bit
    part, _ = run(f"restart={snaps[len(snaps) // 2]}", name="cont")
    a, b = gridisc.load(s["outdir"]), gridisc.load(tmp_path / "cont")
    assert a.step == b.step
    for k in a.fields:
        assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("extra", [[], ["indirect=true"], ["self_gravity.mode=axisymmetric"]])
def test_self_gravity_writes_static_plus_its_field(extra):
    """Self-gravity takes over the accumulators' reset (gr = static + g_sg in its face pass):
    after every step gr holds exactly the static part, self-gravity and, with the indirect
    term, that term's share, and repeating a step's gravity does not accumulate."""
    from gridisc.scene import loader as problems
    from gridisc.engine.zeus import ZeusSolver
    cfg = resolve(parse_argv(["problem=disc", "sg=true", "nr=16", "nphi=32", "outdir=unused",
                              *extra]))
    solver = ZeusSolver(cfg, problems.get(cfg.problem))
    integ, state = solver.integrator, solver.state
    full = "self_gravity.mode=axisymmetric" not in extra
    assert integ._reset_keys == ([] if full else ["gphi"])
    static = integ.gravity_static
    ops = [op for op in integ.sources if type(op).gravity]
    for k in range(3):
        dt, _ = solver.max_dt(0.0, k)
        integ.advance(dt, k)
        results = []
        for _ in range(2):                    # the gravity of this state, twice: no build-up
            integ._reset_gravity()
            for op in ops:
                op.apply(state, dt)
            results.append({key: state[key].copy() for key in ("gr", "gphi")})
        for key in ("gr", "gphi"):
            assert np.array_equal(results[0][key], results[1][key])
        if not extra:
            assert np.array_equal(state["gr"], static["gr"] + state["g_sg_r"])
            assert np.array_equal(state["gphi"], static["gphi"] + state["g_sg_phi"])


def test_output_fields_are_skipped_only_between_outputs():
    """Told that no output follows a step, self-gravity leaves g_sg_r, g_sg_phi alone and
    the step is otherwise bit for bit the same; refresh_outputs then writes the field of the
    current Sigma."""
    from gridisc.scene import loader as problems
    from gridisc.engine.zeus import ZeusSolver
    cfg = resolve(parse_argv([*SG_DISC[:3], "nr=16", "nphi=32", "noise=0.01", "outdir=unused"]))
    a, b = (ZeusSolver(cfg, problems.get(cfg.problem)) for _ in range(2))
    a.outputs_due(False)
    for k in range(3):
        for s in (a, b):
            dt, _ = s.max_dt(0.0, k)
            s.advance(dt, k)
    for key in [*a.state.evolved, "gr", "gphi"]:
        assert np.array_equal(a.state[key], b.state[key]), key
    assert not a.state["g_sg_r"].any() and not a.state["g_sg_phi"].any()   # never written
    assert np.abs(b.state["g_sg_r"]).max() > 0
    a.refresh_outputs(stepped=True)
    op = next(op for op in a.operators if op.name == "self_gravity")
    gr, gp = np.zeros_like(a.state["sigma"]), np.zeros_like(a.state["sigma"])
    op.field.compute(a.state["sigma"], gr, gp)
    assert np.array_equal(a.state["g_sg_r"], gr) and np.array_equal(a.state["g_sg_phi"], gp)


def test_run_outputs_are_those_of_keeping_the_field_every_step(run, monkeypatch):
    """A run writes the self-gravity field only on the steps a history row follows; its
    snapshots and its history (the fragmentation scene, a row every 3 steps; its stresses
    read the centred field of the row's own Sigma) are bitwise those of a run that writes it
    every step; and each snapshot
    holds the field of its own Sigma."""
    from gridisc.engine.zeus import ZeusSolver
    words = ["problem=fragmentation", "res=16", "orbits=0.004", "outputs=1000", "beta=5",
             "io.history_every=3"]
    s1, sim = run(*words, name="skip")

    def keep_always(self, due):                   # the per-step writes of before
        for op in self.operators:
            if op.name == "self_gravity":
                op.keep = True
    monkeypatch.setattr(ZeusSolver, "outputs_due", keep_always)
    s2, _ = run(*words, name="keep")
    assert s1["status"] == s2["status"] == "ok" and len(s1["snapshots"]) == 5
    assert sim.step > 12                                # rows between the snapshots too
    for p1, p2 in zip(s1["snapshots"], s2["snapshots"]):
        a, b = gridisc.load(p1), gridisc.load(p2)
        for k in a.fields:
            assert np.array_equal(a[k], b[k]), k
        assert np.abs(a["g_sg_r"]).max() > 0          # the t = 0 snapshot too
        # every snapshot holds the field of its own Sigma (refreshed before it is written),
        # not the field of the step before it
        gr, gp = _field_of_own_sigma(sim, a)
        assert np.array_equal(a["g_sg_r"], gr) and np.array_equal(a["g_sg_phi"], gp), p1
    h1 = gridisc.load_history(s1["outdir"], pandas=False)
    h2 = gridisc.load_history(s2["outdir"], pandas=False)
    assert len(h1["step"]) > 6 and np.any(h1["torque_sg"] != 0)
    for k in h1:
        assert np.array_equal(h1[k], h2[k]), k


def _field_of_own_sigma(sim, snap):
    """(g_sg_r, g_sg_phi) of a snapshot's own Sigma and h, as saved (active cells)."""
    op = next(o for o in sim.solver.operators if o.name == "self_gravity")
    g = sim.solver.grid
    sig = np.zeros((g.n, g.nphi))
    sig[g.active] = snap["sigma"]
    gr, gp = np.zeros_like(sig), np.zeros_like(sig)
    op.field.set_h(float(snap.attrs["self_gravity_h"]))
    op.field.compute(sig, gr, gp)
    return gr[g.active], gp[g.active]


@pytest.mark.parametrize("every", [1, 2])
def test_checkpoint_after_a_history_step_holds_its_own_field(tmp_path, every):
    """A stop's checkpoint (run.max_steps) right after a step that wrote the field for a
    history row (io.history_every=1, or 2 with an even step count) holds the field of its
    own Sigma, not that step's field of the Sigma before it."""
    from gridisc.errors import PhysicalStateError
    from gridisc.engine.simulation import Simulation
    sim = Simulation(resolve(parse_argv([
        "problem=fragmentation", "res=16", "orbits=0.2", "outputs=1", "beta=3",
        f"io.history_every={every}", "run.max_steps=40", f"outdir={tmp_path}"])))
    with pytest.raises(PhysicalStateError, match="max_steps"):
        sim.run()
    last = gridisc.load(sim.summary["last_good_snapshot"])   # the checkpoint
    assert last.step == 40 and last.path.parent.name == "checkpoints"
    gr, gp = _field_of_own_sigma(sim, last)
    assert np.array_equal(last["g_sg_r"], gr) and np.array_equal(last["g_sg_phi"], gp)


def test_output_after_no_step_is_refreshed(run, tmp_path):
    """A restart that stops before its first step (run.max_steps reached) writes a checkpoint
    whose self-gravity field is that of its own Sigma, not what the warm-up's undone steps
    left behind."""
    from gridisc.errors import PhysicalStateError
    from gridisc.engine.simulation import Simulation
    words = [*SG_DISC, "noise=0.01"]
    s, sim = run(*words, "tmax=0.2", name="full")
    cfg = resolve(parse_argv([*words, f"restart={s['snapshots'][-1]}", "tmax=0.4",
                              f"run.max_steps={sim.step}", f"outdir={tmp_path / 'again'}"]))
    again = Simulation(cfg)
    with pytest.raises(PhysicalStateError, match="max_steps"):
        again.run()
    solver = again.solver
    st, g = solver.state, solver.grid
    op = next(op for op in solver.operators if op.name == "self_gravity")
    gr, gp = np.zeros_like(st["sigma"]), np.zeros_like(st["sigma"])
    op.field.compute(st["sigma"], gr, gp)
    assert np.array_equal(st["g_sg_r"], gr) and np.array_equal(st["g_sg_phi"], gp)
    ck = gridisc.load(again.summary["last_good_snapshot"])   # the checkpoint holds that field
    assert np.array_equal(ck["g_sg_phi"], gp[g.active])


@pytest.mark.parametrize("nphi", [1, 2, 5, 8, 13, 96])
def test_ring_torques_equal_numpy(nphi):
    """The per-ring torque kernel (a vectorised sum over phi) equals the numpy sum of
    m_face r g_phi, for nphi below, at and past the vector widths, and writes only its rows."""
    from gridisc.kernels.self_gravity import ring_torques
    rng = np.random.default_rng(nphi)
    sig, buf, w = rng.random((7, nphi)), rng.standard_normal((4, nphi)), rng.random(7)
    out = np.full(7, -1.0)
    ring_torques(buf, 2, sig, w, out)
    ref = w[2:6] * np.sum(0.5 * (sig[2:6] + np.roll(sig[2:6], 1, axis=1)) * buf, axis=1)
    # sums of nphi terms of both signs in another order: round-off of their magnitudes
    mag = w[2:6] * np.sum(np.abs(sig[2:6] * buf), axis=1)
    assert np.all(np.abs(out[2:6] - ref) <= 1e-15 * nphi * mag)
    assert np.all(out[[0, 1, 6]] == -1.0)
