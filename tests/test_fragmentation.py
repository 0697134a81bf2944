"""The fragmentation scene: setup, budgets closed by the accounted boundary fluxes, every
diagnostic written, bad input; slow: the issue's expectations that beta = 3 fragments and
beta = 20 settles at Gammie's alpha, strict xfails (docs/fragmentation.md says why)."""
import json
import math

import numpy as np
import pytest

import gridisc
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.errors import ConfigError
from gridisc.engine.simulation import Simulation


def _cfg(tmp_path, *words):
    return resolve(parse_argv(["problem=fragmentation", *words, f"outdir={tmp_path}"]))


def test_setup_matches_meru_bate(tmp_path):
    from gridisc.analysis.disc_diagnostics import toomre_q_rings
    cfg = _cfg(tmp_path, "res=64", "noise=0")
    assert cfg.grid.nphi == 96 and cfg.grid.spacing == "log"   # 2 pi/du = 87 -> 96
    assert cfg.eos.gamma == pytest.approx(5 / 3)
    sim = Simulation(cfg)
    g, s = sim.solver.grid, sim.solver.state
    a = g.active
    mass = np.sum(s["sigma"][a] * g.vol_c[a, None] * g.dphi)
    # the continuous profile's mass, which the grid holds to round-off for p = 1 (Sigma at
    # the mid-point r_c times the exact ring area); 1e-12: the round-off of the sum over the
    # cells (measured 1e-16 at res 64)
    assert mass == pytest.approx(0.1, rel=1e-12)
    q = toomre_q_rings(g.r_c_active, s["sigma"][a], s["e"][a], cfg.eos.gamma, 1.0)
    # Q ~ r^-3/4 decreases outward; Q(r_out) = 2 at the edge, the last centre is inside it
    assert np.all(np.diff(q) < 0)
    assert q[-1] == pytest.approx(2.0 * (g.r_c_active[-1] / 25.0) ** -0.75, rel=1e-9)
    # the smooth disc starts in the discrete balance (star + its own field + pressure)
    sim.solver.advance(0.0625, 0)
    assert np.max(np.abs(sim.solver.state["vr"][g.i0 + 1:g.i1])) < 1e-9 * 2.0


def test_ring_history_equals_the_numpy_diagnostics(tmp_path):
    """The history's q_min, sigma_contrast, alpha_reyn and alpha_grav (one kernel
    pass over the state) equal the numpy definitions of gridisc.analysis.disc_diagnostics,
    applied to the same state, on a noisy disc with a turbulent-like velocity field; and the
    kernel gives the same bits on one thread and on two."""
    import numba
    from gridisc.analysis.disc_diagnostics import (alpha_profiles, band_mean, cell_centred,
                                                   sigma_contrast, toomre_q_rings)
    cfg = _cfg(tmp_path, "res=32", "noise=0.3")
    sim = Simulation(cfg)
    sol, g = sim.solver, sim.solver.grid
    st, a, rng = sol.state, g.active, np.random.default_rng(5)
    st["vr"][...] = 0.05 * rng.standard_normal(st["vr"].shape)
    st["vphi"][...] *= 1.0 + 0.05 * rng.standard_normal(st["vphi"].shape)
    for op in sol.operators:                       # what a history row does first:
        op.before_history(st)                      # the centred field of this Sigma
    p, gamma = cfg.fragmentation, cfg.eos.gamma
    from gridisc.analysis.fragmentation import ring_history
    numba.set_num_threads(1)
    got = ring_history(g, st, sol.eos, p)
    if numba.config.NUMBA_NUM_THREADS >= 2:
        numba.set_num_threads(2)
        assert ring_history(g, st, sol.eos, p) == got      # rings in parallel, same bits
        numba.set_num_threads(1)
    sigma, e = st["sigma"][a], st["e"][a]
    vr_c, vphi_c = cell_centred(st["vr"][g.i0:g.i1 + 1], st["vphi"][a])
    field = next(op for op in sol.operators if op.name == "self_gravity").field
    gr_c, gp_c = field.compute_centres(st["sigma"])        # what the snapshots' profiles use
    a_re, a_gr = alpha_profiles(g.r_c_active, sigma, e, vr_c, vphi_c, gr_c, gp_c, gamma,
                                p.m_star)
    area = g.vol_c[a] * 2.0 * math.pi
    ref = (float(np.min(toomre_q_rings(g.r_c_active, sigma, e, gamma, p.m_star))),
           sigma_contrast(sigma),
           band_mean(g.r_c_active, area, sigma, a_re, p.band_lo, p.band_hi),
           band_mean(g.r_c_active, area, sigma, a_gr, p.band_lo, p.band_hi))
    assert all(abs(x) > 0 for x in ref)            # every quantity is exercised
    # the kernel sums each ring in order, numpy pairwise: they differ by round-off, ~1e-15
    # relative for the sums of like-signed terms (Q, the contrast); the stresses sum terms
    # of both signs, whose ring sums are smaller than the sum of their magnitudes by a median
    # factor 7 (Reynolds) and 150 (gravity) here, up to 1e4 in one ring: hence 1e-11
    for name, x, y in zip(("q_min", "sigma_contrast", "alpha_reyn", "alpha_grav"), got, ref):
        assert x == pytest.approx(y, rel=1e-11, abs=0), name


def test_ring_history_on_a_1d_grid(tmp_path):
    """Axisymmetric self-gravity on one cell per ring: no g_phi, so no gravitational stress
    and no torque; Q and the contrast as the numpy functions give them."""
    from gridisc.analysis.disc_diagnostics import toomre_q_rings
    cfg = _cfg(tmp_path, "res=16", "self_gravity.mode=axisymmetric", "grid.nphi=1")
    sim = Simulation(cfg)
    g, st = sim.solver.grid, sim.solver.state
    assert not np.any(st["g_sg_phi"])             # saved, and 0: no azimuthal field
    d = sim.solver.diagnostics()
    assert d["alpha_grav"] == 0.0 and d["torque_sg"] == 0.0 and d["sigma_contrast"] == 1.0
    q = toomre_q_rings(g.r_c_active, st["sigma"][g.active], st["e"][g.active], cfg.eos.gamma, 1.0)
    assert d["q_min"] == pytest.approx(float(np.min(q)), rel=1e-14)   # one cell: exact sums


def test_budgets_close_with_the_boundary_fluxes(tmp_path):
    """Mass and angular momentum change only by the fluxes through the two edge faces (taken
    from the radial transport's own flux arrays) and the self-gravity torque."""
    cfg = _cfg(tmp_path, "res=32", "beta=3")
    sim = Simulation(cfg)
    sol = sim.solver
    g, s = sol.grid, sol.state
    a = g.active
    vol = g.vol_c[a, None] * g.dphi
    r = g.r_c_active[:, None]
    tr = next(op for op in sol.operators if op.name == "transport_r")

    def totals():
        sig = s["sigma"][a]
        m_face = 0.5 * (sig + np.roll(sig, 1, axis=1)) * vol
        return float(np.sum(sig * vol)), float(np.sum(m_face * r * (s["vphi"][a] + 0.0))), m_face

    sg = next(op for op in sol.operators if op.name == "self_gravity")
    m0, l0, _ = totals()
    flux_m = flux_l = torque = 0.0
    t = 0.0
    for step in range(300):
        dt, _ = sol.max_dt(t, step)
        _, _, m_face = totals()
        sol.advance(dt, step)
        t += dt
        fm_in, fm_out, fl_in, fl_out = tr.edge_fluxes()
        flux_m += float(np.sum(fm_out - fm_in)) * g.dphi
        flux_l += float(np.sum(fl_out - fl_in)) * g.dphi
        tq = float(np.sum(m_face * r * s["g_sg_phi"][a]))
        # the operator's torque of the step: the same sum, its rings in another order
        assert abs(sg.torque - tq) < 1e-13 * float(np.sum(np.abs(m_face * r * s["g_sg_phi"][a])))
        torque += tq * dt
    m1, l1, _ = totals()
    assert flux_m != 0.0                    # the open edges do let mass out
    # round-off of 300 steps of sums over the grid
    assert abs(m1 - (m0 - flux_m)) < 1e-12 * m0
    assert abs(l1 - (l0 - flux_l + torque)) < 1e-12 * l0
    assert abs(torque) > 0.0
    assert abs(sg.j_sg - torque) < 1e-12 * l0       # its integral, the history's j_sg


def test_history_closes_the_angular_momentum_budget(run):
    """From the history alone: mass + mass_out_* and angular_momentum + j_out_* - j_sg stay
    constant over a run (a row every step), and torque_sg is the torque of each step's own
    field and Sigma, not the next step's Sigma against this field: a mismatch of one step's
    orbital advection would give a torque far larger than j_sg's rate."""
    s, _ = run("problem=fragmentation", "res=32", "orbits=0.03", "outputs=10", "beta=3",
               "io.history_every=1")
    assert s["status"] == "ok"
    h = gridisc.load_history(s["outdir"], pandas=False)
    m = h["mass"] + h["mass_out_inner"] + h["mass_out_outer"]
    j = h["angular_momentum"] + h["j_out_inner"] + h["j_out_outer"] - h["j_sg"]
    assert len(m) > 100 and np.all(h["j_sg"][1:] != 0)
    # round-off of sums over the grid, accumulated over the run's ~380 steps: measured 3e-16;
    # 1e-14 still fails a torque 3 % off (1.8e-13), which 1e-12 let through
    assert np.abs(m / m[0] - 1).max() < 1e-14
    assert np.abs(j / j[0] - 1).max() < 1e-14
    # the Plummer kernel's net torque is what the budget needs: without it J drifts by more
    j_raw = h["angular_momentum"] + h["j_out_inner"] + h["j_out_outer"]
    assert np.abs(j_raw / j_raw[0] - 1).max() > 100 * np.abs(j / j[0] - 1).max()
    # j_sg is the integral of torque_sg (rectangle rule over the rows, each the step's rate)
    dj = np.diff(h["j_sg"])
    assert np.allclose(dj, h["torque_sg"][1:] * h["dt"][1:], rtol=1e-12, atol=0)


def test_short_run_writes_every_diagnostic(run):
    s, sim = run("problem=fragmentation", "res=32", "orbits=0.03", "outputs=100", "beta=5")
    assert s["status"] == "ok"
    res = s["results"]
    for key in ("fragmented", "t_fragment", "clumps", "n_clumps", "quasi_steady",
                "alpha_mean", "alpha_gammie"):
        assert key in res
    assert res["alpha_gammie"] == pytest.approx(4 / (9 * 5 / 3 * 2 / 3 * 5))
    hist = gridisc.load_history(s["outdir"], pandas=False)
    for col in ("q_min", "sigma_contrast", "alpha_reyn", "alpha_grav", "e_av_heat", "e_pdv",
                "e_cooled", "mdot_inner", "mdot_outer", "torque_sg", "j_sg", "mass",
                "angular_momentum", "e_grav", "mass_out_inner", "j_out_outer"):
        assert np.all(np.isfinite(hist[col])), col
    # every column says its units in the sidecar (the scene's and the operators' too)
    missing = [k for k in hist if k not in ("units", "limiter") and not hist["units"].get(k)]
    assert not missing, missing
    assert np.all(np.diff(hist["e_cooled"]) > 0)          # cooling removes energy every step
    assert np.all(hist["e_av_heat"] >= 0)                 # viscosity only heats
    # open edges: nothing flows in
    assert np.all(hist["mdot_inner"] >= 0) and np.all(hist["mdot_outer"] >= 0)
    snap = gridisc.load(s["outdir"])
    import h5py
    with h5py.File(snap.path) as f:         # each profile says its units (none before 12-25)
        units = {k: f[f"profile_{k}"].attrs.get("units") for k in snap.profiles}
    assert units == {"sigma_mean": "M_star r0^-2", "q": "1", "alpha_reyn": "1",
                     "alpha_grav": "1"}
    ds = gridisc.to_xarray(snap.path)          # and they are in its dataset, on r
    assert ds["profile_q"].dims == ("r",) and ds["profile_q"].attrs["units"] == "1"
    assert np.array_equal(ds["profile_q"].values, snap.profiles["q"])
    for name in ("sigma_mean", "q", "alpha_reyn", "alpha_grav"):
        prof = snap.profiles[name]
        assert prof.shape == (32,) and np.all(np.isfinite(prof)), name
    assert snap["e_cooled"].shape == (32, 48)
    memo = json.loads(snap.attrs["scene_memo"])
    assert len(memo["series"]) == len(sim.snapshots)
    unit = sim.problem.time_unit(sim.cfg)
    assert unit == ("outer orbits", pytest.approx(2 * math.pi * 125.0))
    from gridisc.analysis.run_plots import time_unit
    assert time_unit(snap) == unit                     # recorded for the plots of the run
    # the resolution check, recomputed from the last snapshot: H = c_s/Omega_K over dr on the
    # rings with Q < 1.5 (or the ring of lowest Q); res = 32 leaves H under one cell at r_out
    sig, e = snap["sigma"], snap["e"]
    r, r_f = snap.grid["r_centres"], snap.grid["r_faces"]
    cs = np.sqrt(5 / 3 * 2 / 3 * e.mean(axis=1) / sig.mean(axis=1))
    q = cs * np.sqrt(1.0 / r ** 3) / (np.pi * sig.mean(axis=1))
    n_h = cs / np.sqrt(1.0 / r ** 3) / np.diff(r_f)
    rings = q < 1.5 if np.any(q < 1.5) else q == q.min()
    assert memo["resolution"][-1][1] == pytest.approx(n_h[rings].min(), rel=1e-12)
    assert res["resolved"] is False and res["cells_per_h_min"] < 4.0
    assert "unresolved" in res["resolution_note"] and "raise res" in res["resolution_note"]


@pytest.mark.parametrize("words, needle", [
    (("grid.spacing=uniform",), "grid.spacing=log"),
    (("q_out=1e4",), "lower q_out"),
    (("grid.rmin=0.5",), "fragmentation.r_in"),
])
def test_bad_input_is_one_line(tmp_path, words, needle):
    with pytest.raises(ConfigError) as exc:
        _cfg(tmp_path, "res=16", *words)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg


def test_a_cold_disc_keeps_its_softening(tmp_path):
    """A very cold disc (Q_out = 1e-6: h ~ 1e-7) is a valid, if unresolved, disc: its
    resolved softening aspect ratio is the mass-weighted h to 6 significant digits, never
    rounded to 0 (which was refused as self_gravity.h=0.0, a key the user never set)."""
    from gridisc.scene.loader import get
    mod = get("fragmentation").module
    cfg = _cfg(tmp_path, "res=16", "q_out=1e-6")
    h = mod._mass_weighted_h(cfg.fragmentation)
    assert 0 < h < 1e-6
    assert cfg.self_gravity.h == pytest.approx(h, rel=1e-5)      # 6 significant digits
    assert _cfg(tmp_path, "res=16").self_gravity.h == round(
        mod._mass_weighted_h(_cfg(tmp_path, "res=16").fragmentation), 6)   # the default: as before


def test_detector_thresholds_are_scene_keys(tmp_path):
    """Every detector threshold can be set on the command line, and reaches the detector."""
    cfg = _cfg(tmp_path, "res=16", "clump_threshold=20", "clump_contour=0.1",
               "clump_min_cells=9", "clump_match_radius=3", "bound_orbits=2",
               "clump_bound_threshold=5")
    from gridisc.analysis.fragmentation import detector_params
    d = detector_params(cfg.fragmentation)
    assert (d.threshold, d.contour, d.min_cells, d.match_radius, d.bound_orbits,
            d.bound_threshold) == (20.0, 0.1, 9, 3.0, 2.0, 5.0)
    for bad, key in (("clump_contour=1", "clump_contour"),
                     ("clump_bound_threshold=11", "clump_bound_threshold")):
        with pytest.raises(ConfigError) as exc:
            _cfg(tmp_path, "res=16", bad)
        assert key in str(exc.value) and "\n" not in str(exc.value)


def _long(run, beta, orbits, res, name, *extra):
    s, _ = run("problem=fragmentation", f"res={res}", f"orbits={orbits}", f"beta={beta}",
               "outputs=4", *extra, name=name)
    return s


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the issue's expectation; measured: no fragment within "
                   "4-5 outer orbits at res <= 256, gravito-turbulent once the softening "
                   "follows h (docs/fragmentation.md). strict: a pass is reported")
def test_beta3_fragments(run):
    # the issue's claim. Measured (docs/fragmentation.md): it FAILS here - with MB12's cooling
    # res 128 runs its 4 outer orbits with no fragment (not gravito-turbulent: H spans 0.006
    # cells in the band's inner rings), and res 256 is quasi-steady at alpha 0.08
    s = _long(run, 3, 4, 128, "b3", "stop_on_fragment=true")
    res = s["results"]
    print(json.dumps({k: res[k] for k in ("fragmented", "t_fragment_orbits", "n_clumps",
                                          "collapsed", "alpha_mean")}))
    assert res["fragmented"], res
    assert res["t_fragment_orbits"] < 4


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="the issue's expectation; measured: not quasi-steady "
                   "at res 64 (alpha_mean 1.1e-3 against alpha_gammie 0.02 before the "
                   "softening followed h, still failing with it; docs/fragmentation.md)")
def test_beta20_settles_with_gammies_alpha(run):
    # the outer cooling time is beta / Omega(r_out) = 3.2 outer orbits: give the disc several.
    # Measured with the floor at every radius: no fragment, but alpha_mean = 1.1e-3 (alpha_reyn
    # noisy) vs alpha_gammie = 0.02, so quasi_steady is false and this FAILS at res 64; with
    # MB12's cooling it still fails (this run, 2026-12-24)
    s = _long(run, 20, 16, 64, "b20")
    res = s["results"]
    print(json.dumps({k: res[k] for k in ("fragmented", "quasi_steady", "alpha_mean",
                                          "alpha_gammie")}))
    assert not res["fragmented"], res
    assert res["quasi_steady"], res
    # Gammie's local balance: within a factor 2 (the bound)
    assert 0.5 < res["alpha_mean"] / res["alpha_gammie"] < 2.0


def test_restart_continues_exactly(run):
    """State, energy counters, history and verdict continue bitwise from a mid-run snapshot
    (the ramp's clock and the tracker in the memo included)."""
    words = ("problem=fragmentation", "res=16", "orbits=0.03", "outputs=100", "beta=3",
             "beta_cooling.ramp=5", "history_every=1")
    full, sf = run(*words, name="full")
    part, sp = run(f"restart={full['snapshots'][1]}", name="part")
    assert part["steps"] == full["steps"]
    for name, a in sf.solver.state.evolved.items():
        assert np.array_equal(a, sp.solver.state[name]), name
    # as JSON text, so NaN (alpha_mean: not enough outputs) compares equal to NaN
    assert json.dumps(part["results"], sort_keys=True) == json.dumps(full["results"],
                                                                     sort_keys=True)
    ha = gridisc.load_history(full["outdir"], pandas=False)
    hb = gridisc.load_history(part["outdir"], pandas=False)
    for col in ("e_cooled", "e_av_heat", "e_pdv", "alpha_grav"):
        assert np.array_equal(ha[col][-1:], hb[col][-1:]), col


def test_diagnostics_use_the_operators_current_softening(run):
    """The detector's and alpha_grav's self-gravity follow the softening the operator uses
    now (it changes with self_gravity.adapt_every as the disc cools), not the initial one."""
    s, sim = run("problem=fragmentation", "res=16", "orbits=0.1", "outputs=4", "beta=2",
                 "floor=0.2", "self_gravity.adapt_every=5", name="soft")
    op = next(o for o in sim.solver.operators if o.name == "self_gravity")
    assert op.field.h < 0.95 * sim.cfg.self_gravity.h          # it did follow the disc
    from gridisc.analysis.fragmentation import diagnostic_field
    field, _ = diagnostic_field(sim.solver.solution(s["t"]))
    assert field.h == op.field.h and field.eps_hat == op.field.eps_hat


def test_tracking_verdict_flags_a_coarse_output_cadence():
    """Bound candidates seen one output interval = 1.4 local orbits apart cannot be followed
    (the tracker predicts Keplerian motion and matches within 2 Hill radii): the verdict says
    so and how many outputs per outer orbit would do; a fine cadence passes."""
    from gridisc.analysis import fragmentation as scene
    from gridisc.scene import loader as problems
    params = problems.get("fragmentation").Params(detect_per_orbit=0.0)          # looks at the 4 snapshots only
    assert scene._tracking_verdict({}, params, False) == {"tracking_resolved": None}
    coarse = {"bound_seen": {"outputs": 7, "orbits_per_output": 1.4, "r": 8.0}}
    v = scene._tracking_verdict(coarse, params, False)
    assert v["tracking_resolved"] is False and v["bound_candidate_outputs"] == 7
    # 4 x 1.4 / 0.3 = 18.7 looks per outer orbit
    assert "detect_per_orbit >= 19" in v["tracking_note"] and "r = 8" in v["tracking_note"]
    fine = {"bound_seen": {"outputs": 3, "orbits_per_output": 0.2, "r": 8.0}}
    assert scene._tracking_verdict(fine, params, False)["tracking_resolved"] is True
    # a fragment confirmed at that cadence: kept, with a note of its own (since 2026-12-25)
    note = scene._tracking_verdict(coarse, params, True)["tracking_note"]
    assert note.startswith("the fragment was confirmed across looks too far apart")
    assert "detect_per_orbit >= 19" in note


def _fake_clump_at_r8(monkeypatch, moving=True):
    """The detector sees one bound clump at r = 8, on Keplerian motion phi = 1 + Omega t (or,
    not moving, always at phi = 1: never where the tracker predicts it)."""
    import dataclasses
    import gridisc.analysis.fragments as F
    fake = F.Clump(r=8.0, phi=1.0, mass=1e-4, peak_sigma=1e-3, energy_ratio=0.5, bound=True,
                   n_cells=9, hill_radius=0.26, size=0.2)
    monkeypatch.setattr(F, "find_clumps", lambda *a, **k: [fake])
    if not moving:
        return
    update = F.FragmentTracker.update

    def moving(self, t, clumps, gm, omega_frame=0.0):
        phi = (1.0 + math.sqrt(gm / 8.0 ** 3) * t) % (2 * math.pi)
        return update(self, t, [dataclasses.replace(c, phi=phi) for c in clumps], gm,
                      omega_frame=omega_frame)
    monkeypatch.setattr(F.FragmentTracker, "update", moving)


def test_sparse_outputs_with_bound_candidates_mark_the_verdict(run, monkeypatch):
    """Through a run, detector at snapshots only (detect_per_orbit=0), 4 per outer orbit: one
    interval is 1.38 local orbits at r = 8, the clump is never matched, and the verdict says
    the tracker could not follow it."""
    _fake_clump_at_r8(monkeypatch, moving=False)
    s, _ = run("problem=fragmentation", "res=16", "orbits=0.5", "outputs=4", "beta=5",
               "detect_per_orbit=0")
    res = s["results"]
    x = (785.398 / 4) * math.sqrt(1 / 8.0 ** 3) / (2 * math.pi)      # local orbits per look
    assert res["orbits_per_output_at_candidates"] == pytest.approx(x, rel=1e-5)
    assert res["bound_candidate_outputs"] >= 2 and res["tracking_resolved"] is False
    assert not res["fragmented"] and "could not be followed" in res["tracking_note"]


def test_detector_between_snapshots_confirms_and_stops(run, monkeypatch):
    """With the default cadence (150 looks per outer orbit between the 4 snapshots) the same
    clump is followed, confirmed after one local orbit at r = 8 (142 code units), and
    stop_on_fragment ends the run there with a final snapshot; a restart from a snapshot
    before the confirmation reaches the same verdict at the same time."""
    _fake_clump_at_r8(monkeypatch)
    words = ("problem=fragmentation", "res=16", "orbits=0.5", "outputs=4", "beta=5",
             "stop_on_fragment=true")
    s, sim = run(*words, name="full")
    res = s["results"]
    orbit8 = 2 * math.pi * 8.0 ** 1.5
    assert res["fragmented"] and res["tracking_resolved"] is True
    assert res["t_fragment"] == 0.0                # first seen bound (at the first output)
    # confirmed, and stopped, at the first look one local orbit later (looks: every 5.2)
    assert orbit8 <= s["t"] < orbit8 + 785.398 / 150 + 1e-9
    assert sim.stopped_early and "stop_on_fragment" in sim.stopped_early
    part, _ = run(*words, f"restart={s['snapshots'][0]}", name="part")
    assert part["results"]["t_fragment"] == res["t_fragment"]


def test_cooling_verdict_from_the_counters():
    """The cooling done against the nominal beta cooling, from the band totals of e_cooled
    and e_floor at the outputs of the settled interval (t >= 50 here)."""
    from gridisc.analysis.fragmentation import cooling_verdict
    gamma, beta = 5 / 3, 3.0
    # rows [t, cooled, withheld, floor mass fraction]: over t = 50..100, 6 units done and
    # 2 withheld: 75 % of the nominal cooling, beta_eff = 4
    memo = {"cooling": [[0.0, 0.0, 0.0, 0.0], [50.0, 4.0, 1.0, 0.2], [75.0, 7.0, 2.0, 0.3],
                        [100.0, 10.0, 3.0, 0.4]]}
    v = cooling_verdict(memo, 50.0, 100.0, beta, gamma)
    assert v["cooling_fraction"] == pytest.approx(0.75, rel=1e-14)
    assert v["beta_eff"] == pytest.approx(4.0, rel=1e-14)
    assert v["alpha_cooling"] == pytest.approx(4 / (9 * gamma * (gamma - 1) * 4.0), rel=1e-14)
    assert v["floor_mass_fraction"] == pytest.approx(0.3, rel=1e-14)
    assert v["cooling_limited"] is True and "withheld 25%" in v["cooling_note"]
    assert "in the alpha band" in v["cooling_note"] and "beta-cooled disc" in v["cooling_note"]
    # the sheet's note names its box (it has no alpha band: before 2026-12-25 it said one)
    sheet = cooling_verdict(memo, 50.0, 100.0, beta, gamma, body="sheet")["cooling_note"]
    assert "in the box" in sheet and "beta-cooled sheet" in sheet and "band" not in sheet
    # nothing withheld: the nominal beta, no note
    free = {"cooling": [[50.0, 4.0, 0.0, 0.0], [100.0, 10.0, 0.0, 0.0]]}
    v = cooling_verdict(free, 50.0, 100.0, beta, gamma)
    assert v["cooling_fraction"] == 1.0 and v["beta_eff"] == beta and not v["cooling_limited"]
    assert "cooling_note" not in v


def test_transient_verdict():
    """t_turbulent is the first output whose band alpha reaches alpha_cooling / 2; a fragment
    confirmed before it formed in the switch-on transient."""
    from gridisc.analysis.fragmentation import transient_verdict
    series = np.array([[0.0, 0.0, 0.0, 3.0, 1.0], [10.0, 0.01, 0.01, 1.5, 1.2],
                       [20.0, 0.03, 0.04, 1.1, 2.0], [30.0, 0.05, 0.05, 1.0, 3.0]])
    v = transient_verdict(series, 0.13, 15.0, True, 10.0)
    assert v["t_turbulent"] == 20.0 and v["t_turbulent_orbits"] == 2.0
    assert v["fragment_in_transient"] is True and "switch-on" in v["transient_note"]
    v = transient_verdict(series, 0.13, 25.0, True, 10.0)
    assert v["fragment_in_transient"] is False and "transient_note" not in v
    assert transient_verdict(series, 0.13, None, False, 10.0)["fragment_in_transient"] is None
    assert transient_verdict(series[:2], 0.13, 5.0, True, 10.0)["t_turbulent"] is None


def test_a_floor_that_binds_in_the_band_says_so(run):
    """The old default (a floor of 0.1 at every radius) withholds most of the cooling in the
    alpha band of a cooled disc: the verdict says so in one line. The default keeps the floor
    inside band_lo, and the band then cools by the nominal beta cooling to round-off."""
    words = ("problem=fragmentation", "res=16", "orbits=0.5", "outputs=8", "beta=1",
             "detect_per_orbit=0")
    s, sim = run(*words, "beta_cooling.floor_rmax=0", name="everywhere")
    r = s["results"]
    assert r["cooling_limited"] is True and r["cooling_fraction"] < 0.97
    assert r["beta_eff"] == pytest.approx(1.0 / r["cooling_fraction"], rel=1e-12)
    assert "floor withheld" in r["cooling_note"] and r["floor_mass_fraction"] > 0
    assert "e_floor" in sim.solver.state                 # declared with a floor only
    s, sim = run(*words, name="default")
    r = s["results"]
    assert sim.cfg.beta_cooling.floor_rmax == sim.cfg.fragmentation.band_lo
    # the band is outside the 0.1 floor: there only floor_outer = 1e-6 of the initial
    # temperature acts, in the rings that cool without gravito-turbulent heating (res 16
    # resolves none), and withholds a few 1e-4 of the cooling
    assert 0.999 < r["cooling_fraction"] <= 1.0 and not r["cooling_limited"]
    assert r["beta_eff"] == pytest.approx(1.0, rel=1e-3)
    s, sim = run(*words, "beta_cooling.floor=0", "beta_cooling.floor_outer=0", name="none")
    assert "e_floor" not in sim.solver.state and s["results"]["cooling_fraction"] == 1.0


def test_history_and_snapshot_alpha_grav_are_one(run):
    """The history's alpha_grav at an output time is the band mean of that snapshot's
    alpha_grav profile: one definition (the field at the cell centres, of the output's own
    Sigma), to round-off."""
    import gridisc
    from gridisc.analysis.disc_diagnostics import band_mean
    s, sim = run("problem=fragmentation", "res=32", "orbits=0.5", "outputs=8", "beta=3",
                 "noise=0.1", "io.history_every=1", "detect_per_orbit=0")
    import csv
    from pathlib import Path
    with open(Path(s["outdir"]) / "history.csv") as f:
        table = list(csv.DictReader(f))
    p = sim.cfg.fragmentation
    checked = 0
    for snap_path in sorted((Path(s["outdir"]) / "snapshots").glob("snap_*.h5"))[1:]:
        snap = gridisc.load(snap_path)
        row = next((r for r in table if float(r["t"]) == snap.time), None)
        if row is None:
            continue
        r_c, r_f = snap.grid["r_centres"], snap.grid["r_faces"]
        area = 0.5 * (r_f[1:] ** 2 - r_f[:-1] ** 2) * 2.0 * math.pi
        want = band_mean(r_c, area, snap["sigma"], snap.profiles["alpha_grav"], p.band_lo,
                         p.band_hi)
        assert abs(want) > 0
        # the two sum the same products in different orders (a kernel's ring loop, numpy's
        # pairwise mean) over terms of both signs: 1e-10 of the magnitude
        assert float(row["alpha_grav"]) == pytest.approx(want, rel=1e-10)
        checked += 1
    assert checked >= 3


def test_describe_lists_every_departure_from_mb12(capsys):
    """describe problem=fragmentation names each default that is not MB12's, with its value:
    every key of the scene's DEPARTURES is a key of its resolved configuration, and the
    floor's keys (the departure that changed the answer) are among them."""
    from gridisc.cli.main import main
    from gridisc.scene.loader import get
    dep = get("fragmentation").departures
    floor_keys = {"beta_cooling.floor", "beta_cooling.floor_rmax", "beta_cooling.floor_outer"}
    assert floor_keys <= set(dep)
    assert main(["describe", "problem=fragmentation"]) == 0
    out = capsys.readouterr().out
    cfg = resolve(parse_argv(["problem=fragmentation"]))
    for key in dep:
        sec, name = key.split(".")
        assert f"  {key} = {getattr(cfg.get(sec), name)!r}: " in out, key


def test_cooling_verdict_skips_the_jump_of_a_regrid():
    """A regrid splits the counters over finer cells, so the band's totals can jump where the
    band edge cuts a coarse cell: only differences between rows of one grid count."""
    from gridisc.analysis.fragmentation import cooling_verdict
    memo = {"cooling": [[50.0, 4.0, 0.0, 0.0, 32.0], [75.0, 7.0, 0.0, 0.0, 32.0],
                        # the regrid: withheld jumps by 5 (the inner disc's counter moved in)
                        [80.0, 7.5, 5.0, 0.0, 64.0], [100.0, 10.5, 5.0, 0.0, 64.0]]}
    v = cooling_verdict(memo, 50.0, 100.0, 3.0, 5 / 3)
    assert v["cooling_fraction"] == 1.0 and not v["cooling_limited"]


def test_a_floor_that_withholds_all_cooling_still_gives_a_verdict(run):
    """An irradiation floor above the disc's own temperature: nothing cools, the verdict says
    so (cooling_fraction 0, beta_eff inf) and the run ends ok, no division by zero."""
    s, _ = run("problem=fragmentation", "res=16", "orbits=0.5", "outputs=8", "beta=3",
               "detect_per_orbit=0", "beta_cooling.cs_irr=1.0", name="hot")
    r = s["results"]
    assert s["status"] == "ok"
    assert r["cooling_fraction"] == 0.0 and r["cooling_limited"] and r["beta_eff"] == math.inf
    assert math.isnan(r["alpha_over_cooling"]) and r["quasi_steady"] is False


@pytest.mark.parametrize("problem,words", [
    ("fragmentation", ("res=16", "orbits=0.01", "outputs=200")),
    ("sheet", ("n=16", "L=8", "orbits=0.1", "sg=true", "noise=0.01"))])
def test_a_restart_cannot_change_what_the_tracker_decided_with(run, problem, words):
    """The detector's keys (clump_*, bound_orbits; the global disc's band too) are refused on
    a restart, since the tracker in the memo keeps what it decided with them: a run restarted
    with bound_orbits=1 kept a fragment confirmed at bound_orbits=0 (a review's find). A key
    the verdict reads only at the end may change."""
    full, _ = run(f"problem={problem}", *words, name="full")
    snap = full["snapshots"][1]
    bad = ["bound_orbits=0.5", "clump_threshold=12", "clump_match_radius=3"]
    if problem == "fragmentation":
        bad.append("band_lo=3")
    for w in bad:
        with pytest.raises(ConfigError, match="start a new run"):
            resolve(parse_argv([f"restart={snap}", w, "overwrite=true"]))
    resolve(parse_argv([f"restart={snap}", "min_cells_per_h=8", "overwrite=true"]))


def test_a_snapshot_without_e_floor_restarts(run, tmp_path, caplog):
    """A snapshot made before e_floor existed: the restart starts the counter at 0 and says
    so, instead of refusing the snapshot."""
    import shutil
    from pathlib import Path
    import h5py
    s, _ = run("problem=fragmentation", "res=16", "orbits=0.2", "outputs=10",
               "detect_per_orbit=0", name="src")
    snap = sorted((Path(s["outdir"]) / "snapshots").glob("snap_*.h5"))[1]
    old = tmp_path / "old.h5"
    shutil.copy(snap, old)
    with h5py.File(old, "r+") as f:
        group = next(g for g in (f, f.get("fields")) if g is not None and "e_floor" in g)
        del group["e_floor"]
    assert "e_floor" not in gridisc.load(old).fields
    with caplog.at_level("WARNING", logger="gridisc"):
        s2, sim = run(f"restart={old}", name="cont")
    assert s2["status"] == "ok" and "lacks e_floor" in caplog.text


def test_the_centred_field_only_where_a_scene_asks_for_it(tmp_path):
    """The history's centred self-gravity field (one more convolution a row) is built for the
    fragmentation scene, which reads it, and not for the disc scene, whose history does not."""
    frag = Simulation(_cfg(tmp_path, "res=16"))
    assert "g_sg_r_c" in frag.solver.state and "g_sg_phi_c" in frag.solver.state
    disc = Simulation(resolve(parse_argv(["problem=disc", "sg=true", "nr=16", "nphi=32",
                                          f"outdir={tmp_path / 'd'}"])))
    assert "g_sg_r_c" not in disc.solver.state and "g_sg_phi_c" not in disc.solver.state
    with pytest.raises(ConfigError, match="centred_field"):
        _cfg(tmp_path, "res=16", "self_gravity.centred_field=false")


def test_an_unseeded_disc_says_round_off_is_its_seed(run):
    """noise=0 leaves the axisymmetric equilibrium with round-off as its only seed: the run
    warns at the start (listed in the summary) and its results carry seed_note; the default
    noise has neither."""
    words = ("problem=fragmentation", "res=16", "orbits=0.002", "outputs=1000")
    s, _ = run(*words, "noise=0", name="bare")
    assert s["status"] == "ok"
    assert any("noise=0" in w and "round-off" in w for w in s["warnings"]), s["warnings"]
    assert "round-off" in s["results"]["seed_note"]
    s, _ = run(*words, name="seeded")
    assert "seed_note" not in s["results"]
    assert not any("noise=0" in w for w in s["warnings"])


_SMALL = ("problem=fragmentation", "res=32", "r_in=1", "r_out=5", "q_out=0.6", "outputs=10",
          "orbits=1.5", "bound_orbits=0")


def test_a_fragment_of_the_relaxed_start_is_said_and_tests_no_beta(run):
    """beta = 20 after a relaxed start at relax_beta = 1 (15 orbits at r0, t = 94.2 of the
    run's 105.4; one longer than the run is refused, test_errors): the disc fragments at
    t = 81.5 inside the relax phase, as beta = 1 alone does. The
    verdict says relax_fragmented with a note, and a bracket takes the run as telling
    nothing of beta = 20. Before 2026-12-25 it was a plain fragmentation at beta = 20."""
    from gridisc.campaign.bracket import judged
    from gridisc.campaign.runner import RunResult, RunSpec
    s, _ = run(*_SMALL, "beta=20", "beta_cooling.relax=15", "beta_cooling.relax_beta=1")
    res = s["results"]
    assert res["fragmented"] is True and res["t_fragment"] < 2 * math.pi * 15
    assert res["relax_fragmented"] is True and "does not test beta" in res["relax_note"]
    why = judged(RunResult(RunSpec("r", ()), "ok", s, None, "", 0.0), "fragmented")[0]
    assert why == res["relax_note"]


def test_cooling_withheld_before_an_early_fragment_is_judged(run):
    """A floor over the band (floor=0.3 everywhere) and a fragment in the run's first half:
    the cooling is judged over the run before the fragment (cooling_interval): 59 % withheld,
    cooling_limited with its note. Before 2026-12-25 the empty settled interval left no
    cooling_limited key at all."""
    words = [w for w in _SMALL if w != "orbits=1.5"] + ["orbits=3"]   # fragment at 101 < 105
    s, _ = run(*words, "beta=1", "band_lo=1", "beta_cooling.floor_rmax=0",
               "beta_cooling.floor=0.3")
    res = s["results"]
    assert res["fragmented"] is True and res["n_settled_outputs"] == 0
    assert res["cooling_interval"].startswith("the whole run")
    assert res["cooling_limited"] is True and res["cooling_fraction"] < 0.97
    assert "withheld" in res["cooling_note"]


def test_a_beta_varying_with_radius_is_not_judged_quasi_steady(run):
    """With beta_slope != 0 alpha_cooling is Gammie's alpha at beta(r0), no yardstick for the
    band: quasi_steady (and the transient's keys) are None, with a quasi_note that a bracket
    takes as a caveat of "not fragmented"."""
    from gridisc.campaign.bracket import judged
    from gridisc.campaign.runner import RunResult, RunSpec
    s, _ = run("problem=fragmentation", "res=16", "orbits=0.1", "beta=3",
               "beta_cooling.beta_slope=1")
    res = s["results"]
    assert res["quasi_steady"] is None and res["t_turbulent"] is None
    assert res["fragmented"] is False and "not judged" in res["quasi_note"]
    assert res["quasi_note"] in judged(RunResult(RunSpec("r", ()), "ok", s, None, "", 0.0),
                                       "fragmented")[1]


def test_the_tracking_check_bridges_the_time_since_the_last_look():
    """Looks come at most once a step: where a step is longer than the cadence asks, the
    tracker bridged the longer time, and the tracking check takes it (before 2026-12-25 the
    nominal cadence, which understated a sheet's drift up to 14 times)."""
    from gridisc.analysis.fragmentation import look_interval
    memo = {}
    assert look_interval(memo, 0.0, 0.1) == 0.1              # the first look: the cadence
    assert look_interval(memo, 0.5, 0.1) == 0.5              # a long step
    assert look_interval(memo, 0.55, 0.1) == 0.1             # a short one: the cadence
    assert look_interval(memo, 0.55, 0.1) == 0.1 and memo["last_look_t"] == 0.55


def test_both_trackers_keep_the_time_of_their_last_look(run):
    """The polar and the sheet's tracking checks go through look_interval (its time of the
    last look in the memo, which a restart carries)."""
    _, sim = run(*_SMALL, "beta=3", name="polar")
    assert sim.memo["last_look_t"] > 0
    _, sim = run("problem=sheet", "n=16", "L=8", "sg=true", "cooling=true", "noise=0.01",
                 "orbits=0.2", name="sheet")
    assert sim.memo["last_look_t"] > 0


def test_a_small_disc_with_the_default_band_restarts_and_reruns_its_config(tmp_path):
    """band_hi beyond r_out is refused only when given away from its default: a disc of
    r_out = 5 with the default band (2-20, cut at the edge) runs, restarts, and re-runs its
    own config.toml, which writes every key (a check by the keys' sources alone refused the
    last two)."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    from gridisc.errors import ConfigError
    words = ["problem=fragmentation", "res=32", "r_out=5", "orbits=0.01", "outputs=3",
             "detect_per_orbit=0"]
    s = gridisc.run([*words, f"outdir={tmp_path / 'a'}"])
    assert s["status"] == "ok"
    snap = sorted((tmp_path / "a" / "snapshots").glob("snap_*.h5"))[-2]   # before tmax
    assert gridisc.run([f"restart={snap}", f"outdir={tmp_path / 'b'}"])["status"] == "ok"
    Simulation(resolve(parse_argv([f"config={tmp_path / 'a' / 'config.toml'}",
                                   f"outdir={tmp_path / 'c'}"])))
    with pytest.raises(ConfigError, match="give band_hi <= r_out"):
        Simulation(resolve(parse_argv([*words, "band_hi=6", f"outdir={tmp_path / 'd'}"])))
