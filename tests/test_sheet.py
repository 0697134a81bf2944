"""The shearing sheet as a scene (issue 25): each check against an exact or analytic solution.

- a free epicycle (uniform vx): the box's mean velocity turns at kappa = sqrt(2 (2 - q)) Omega,
  with the epicyclic invariant kept, for two shear parameters;
- a blob carried by the shear across the shearing boundary keeps its mass to round-off and its
  shape (against the exact advected field);
- an axisymmetric standing density wave oscillates at the discrete dispersion relation, without
  and with self-gravity, and grows where Q < 1;
- a noisy sheet restarted from a snapshot continues bit for bit (the ghosts depend on time);
- a softening that follows H (sheet.follow_h): the length in use is eps H of the state each
  measured step starts from, a restart continues with it bit for bit, and a snapshot carries
  it for the diagnostics' field;
- a self-gravitating, cooled sheet gives the same bits on one and on two threads.
"""
import json
import math

import numpy as np
import pytest

import gridisc
from gridisc.cli.main import main


def _run(tmp_path, name, *words):
    out = tmp_path / name
    assert main(["problem=sheet", *words, f"outdir={out}"]) == 0
    return out, gridisc.load_history(out, pandas=False)


@pytest.mark.parametrize("q", [1.5, 1.0])
def test_a_free_epicycle_turns_at_kappa(tmp_path, q):
    amp = 0.05
    out, h = _run(tmp_path, f"epi{q}", "wave=epicycle", f"amp={amp}", f"q_shear={q}",
                  "n=8", "L=4", "orbits=1.2", "io.history_every=1")
    t, vx, vy = np.asarray(h["t"]), np.asarray(h["vx_mean"]), np.asarray(h["vy_mean"])
    kappa = math.sqrt(2 * (2 - q))
    # uniform fields: transport, pressure and viscosity do nothing, and Hill's map is the exact
    # rotation, so the box mean is the analytic epicycle to round-off (1e-12 of amp allows
    # ~1e4 steps of double-precision rounding)
    assert np.max(np.abs(vx - amp * np.cos(kappa * t))) < 1e-12 * amp * len(t)
    assert np.max(np.abs(vy + amp * (2 - q) / kappa * np.sin(kappa * t))) < \
        1e-12 * amp * len(t)
    inv = (2 - q) * vx ** 2 + 2 * vy ** 2
    assert np.max(np.abs(inv / inv[0] - 1)) < 1e-12 * len(t)


def test_a_blob_crosses_the_shearing_boundary_intact(tmp_path):
    out, h = _run(tmp_path, "blob", "wave=blob", "amp=0.5", "width=1", "n=64", "L=8",
                  "orbits=0.5")
    s = gridisc.load(out)
    res = json.loads((out / "summary.json").read_text())["results"]
    # mass: the edge fluxes are matched by the same remap, so the box keeps it to round-off
    # (1e-13 relative: a few thousand steps of sums over 4096 cells)
    assert abs(res["mass_change"]) < 1e-13
    # shape: half an orbit of shear at 8 cells per width; van Leer's diffusion keeps the mean
    # error a few per cent of the amplitude and the peak within 10 %
    assert res["l1_sigma_error"] < 0.03, res
    assert res["max_sigma"] > 1 + 0.9 * 0.5, res
    assert s.time == pytest.approx(math.pi)


def _discrete_w2(k, dx, g, sg):
    """omega^2 = kappa^2 cos^2(k dx / 2) + K^2 A of the linear axisymmetric wave on the grid:
    A = c_s^2 - 2 pi G Sigma0 / |k| (c_s = Sigma0 = Omega = kappa = 1), K = (2/dx) sin(k dx / 2)
    the wave number of the centred differences, and cos(k dx / 2) twice, the two-point means
    by which Hill's rotation reads vy' on the x faces and vx on the y faces (the four-point
    means of a y-independent field). From rest the wave is dSigma(t) = c0 + c1 C(t) (+ a
    phase term of order omega dt, the staggering of the step), C = cos(omega t) (cosh where
    omega^2 < 0): the initial bump is part steady (geostrophic) and part wave."""
    kd = 2 / dx * math.sin(k * dx / 2)
    return math.cos(k * dx / 2) ** 2 + kd ** 2 * (1.0 - (2 * math.pi * g / k if sg else 0.0))


def _continuum_w2(k, g, sg):
    """omega^2 = kappa^2 - 2 pi G Sigma0 |k| + c_s^2 k^2 (the issue's relation)."""
    return 1.0 + k * k - (2 * math.pi * g * k if sg else 0.0)


def _fit_rate(t, a, unstable, guess):
    """The rate w of the best least-squares fit a = c0 + c1 C(w t) + c2 S(w t) over a fine
    grid of w (S = sin, or sinh where unstable)."""
    best = (math.inf, 0.0)
    for w in np.linspace(0.8 * guess, 1.2 * guess, 4001):
        basis = np.c_[np.ones_like(t), np.cosh(w * t) if unstable else np.cos(w * t),
                      np.sinh(w * t) if unstable else np.sin(w * t)]
        c, *_ = np.linalg.lstsq(basis, a, rcond=None)
        r = float(np.sum((basis @ c - a) ** 2))
        if r < best[0]:
            best = (r, w)
    return best[1]


@pytest.mark.parametrize("sg,Q,n", [(False, 1.5, 64), (True, 1.5, 64), (True, 1.5, 128),
                                    (True, 0.5, 64)])
def test_a_density_wave_follows_the_dispersion_relation(tmp_path, sg, Q, n):
    """Stable without and with self-gravity at Q = 1.5 (omega^2 = 1.61 and 0.56 here), and
    growing at Q = 0.5 (omega^2 = -1.5), at the default cfl: the measured rate against the
    discrete relation, and against the continuum one at 128 cells (16 per wavelength).

    Tolerances. Discrete: 0.1 % for the waves, for the time error of the second-order split
    step (measured 0.025 % without and 0.005 % with self-gravity at Q = 1.5) and the fit's grid
    of w (1e-4); 0.5 % for the growth, whose time error is larger (omega dt = 0.15 here) and
    second order (0.36, 0.09, 0.02 % slow at cfl 0.5, 0.25, 0.125).
    Continuum: 1 %, the issue's; the grid's own relation is 0.18 % from it at 128 cells
    (0.73 % at 64). Before Hill's rotation was split around the kicks (Strang), the balanced
    part grew at a rate of order dt where gravity beats pressure, and the wave measured 1.7 %
    slow at cfl 0.1 against this relation."""
    L, mode, amp = 16.0, 2, 1e-6
    words = ["wave=density", f"amp={amp}", f"n={n}", "ny=4", f"L={L}", f"mode={mode}",
             "orbits=4" if sg and Q > 1 else ("orbits=1.5" if Q > 1 else "orbits=0.6"),
             "io.history_every=1", f"Q={Q}", "artificial_viscosity.q=0"]
    if sg:
        words += ["sg=true"]
    out, h = _run(tmp_path, f"dw{sg}{Q}{n}", *words)
    t, a = np.asarray(h["t"]), np.asarray(h["mode_amp"])
    k, g = 2 * math.pi * mode / L, 1.0 / (math.pi * Q)
    w2 = _discrete_w2(k, L / n, g, sg)
    assert (w2 < 0) == (Q < 1)
    w = _fit_rate(t, a, w2 < 0, math.sqrt(abs(w2)))
    assert w == pytest.approx(math.sqrt(abs(w2)), rel=5e-3 if w2 < 0 else 1e-3)
    if n >= 128:
        assert w == pytest.approx(math.sqrt(abs(_continuum_w2(k, g, sg))), rel=0.01)


def _restarted_continues_bitwise(tmp_path, *words):
    """A run, and the same continued from its second snapshot: the same final fields, bit
    for bit; returns the full run's final snapshot and history."""
    full, h = _run(tmp_path, "full", *words)
    snap = sorted((full / "snapshots").glob("snap_*.h5"))[1]
    assert main([f"restart={snap}", f"outdir={tmp_path / 'cont'}"]) == 0
    a, b = gridisc.load(full), gridisc.load(tmp_path / "cont")
    assert a.step == b.step and a.time == b.time
    for k in a.fields:
        assert np.array_equal(a[k], b[k]), k
    return a, h


def test_a_sheet_restarted_continues_bitwise(tmp_path):
    _restarted_continues_bitwise(tmp_path, "noise=0.05", "n=32", "L=8", "orbits=0.3",
                                 "io.dt_out=0.5", "seed=4")


def test_a_relaxed_start_cools_at_relax_beta_then_at_beta(tmp_path):
    """A uniform sheet at rest only cools (no gradient, no shear stress): e(t) = e0 exp(-t /
    relax_beta) until the switch at relax_orbits, then exp(-t / beta) from there, step by
    step exact (each step multiplies e by exp(-dt / beta) of its mid-time). The run's length is
    relax_orbits + orbits, and the verdict's settled interval is the second half of the time
    after the switch."""
    relax, rb, beta, orbits = 0.5, 20.0, 2.0, 1.0
    out, h = _run(tmp_path, "relax", "n=8", "L=4", f"orbits={orbits}", "cooling=true",
                  f"relax_orbits={relax}", f"relax_beta={rb}", f"beta={beta}",
                  "io.history_every=1")
    t, e = np.asarray(h["t"]), np.asarray(h["e_int"])
    tx = 2 * math.pi * relax
    assert t[-1] == pytest.approx(2 * math.pi * (relax + orbits), rel=1e-12)
    # the step that straddles the switch cools with the rate of its mid-time: rebuild it
    dt = np.diff(t)
    mid = t[:-1] + 0.5 * dt
    expect = e[0] * np.exp(-np.cumsum(dt / np.where(mid < tx, rb, beta)))
    # 1e-12: the round-off of a few hundred exponentials and box sums
    assert np.max(np.abs(e[1:] / expect - 1)) < 1e-12
    assert e[-1] < e[0] * math.exp(-(2 * math.pi * orbits) / beta) * 1.5   # beta did act
    res = json.loads((out / "summary.json").read_text())["results"]
    # samples 4 per orbit over 1.5 orbits; the settled ones are those after tx + orbit/2
    assert res["n_settled_outputs"] == 3


def test_a_relaxed_start_needs_cooling(tmp_path):
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import ConfigError
    with pytest.raises(ConfigError, match="relax_orbits needs cooling=true"):
        resolve(parse_argv(["problem=sheet", "n=8", "L=4", "relax_orbits=1",
                            f"outdir={tmp_path / 'x'}"]))


_FOLLOW = ["sg=true", "cooling=true", "beta=2", "noise=0.01", "Q=1", "n=32", "L=8",
           "sheet.softening=rational", "sheet.eps=0.5", "sheet.follow_h=true", "seed=3"]


def test_a_softening_that_follows_h_is_eps_h_of_each_measured_step(tmp_path):
    """With adapt_every = 1 and a history row every step, the length of row k is eps H of the
    state of row k - 1 (the state the step starts from), H = sqrt(gamma (gamma-1) <e> /
    <Sigma>) / Omega = sqrt(gamma (gamma-1) e_int / mass) (the box's cell area cancels), and
    row 0's that of its own state (the length step 0 uses); with adapt_every = 4 it is held
    for 4 steps. The sheet cools (beta = 2), so H falls."""
    gam = 2.0
    out, h = _run(tmp_path, "every1", *_FOLLOW, "orbits=0.3", "io.history_every=1",
                  "sheet_gravity.adapt_every=1")
    eps = np.asarray(h["sg_eps"])
    hh = np.sqrt(gam * (gam - 1) * np.asarray(h["e_int"]) / np.asarray(h["mass"]))
    # 1e-13: the box sums and the area product in e_int / mass, against the operator's
    # sum(e) / sum(Sigma)
    assert np.max(np.abs(eps[1:] / (0.5 * hh[:-1]) - 1)) < 1e-13
    assert eps[0] == eps[1]                            # t = 0 and step 0: the same state
    assert eps[-1] < 0.97 * eps[1]                     # it did follow a cooling sheet
    _, h4 = _run(tmp_path, "every4", *_FOLLOW, "orbits=0.3", "io.history_every=1",
                 "sheet_gravity.adapt_every=4")
    e4 = np.asarray(h4["sg_eps"])
    hh4 = np.sqrt(gam * (gam - 1) * np.asarray(h4["e_int"]) / np.asarray(h4["mass"]))
    for k in range(1, len(e4)):          # row k follows step k - 1; measured on steps 0, 4, ..
        m = 4 * ((k - 1) // 4)           # the row before the measured step's start
        assert e4[k] == pytest.approx(0.5 * hh4[m], rel=1e-13), k


def test_a_softening_that_follows_h_restarts_bitwise_and_is_in_the_snapshot(tmp_path):
    a, h = _restarted_continues_bitwise(tmp_path, *_FOLLOW, "orbits=0.4", "io.dt_out=0.5",
                                        "sheet_gravity.adapt_every=3")
    hb = gridisc.load_history(tmp_path / "cont", pandas=False)
    assert hb["sg_eps"][-1] == h["sg_eps"][-1]
    # the snapshot carries the length the step used, for the detector's field
    assert a.attrs["sheet_gravity_eps_now"] == h["sg_eps"][-1]
    assert a.attrs["sheet_gravity_follow_h"]


@pytest.mark.parametrize("words, match", [
    (["sg=true", "sheet.follow_h=true"], "follow_h needs a softening"),
    (["sheet.follow_h=true"], "follow_h needs sg=true")])
def test_a_softening_that_follows_h_needs_one_to_follow(tmp_path, words, match):
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import ConfigError
    with pytest.raises(ConfigError, match=match):
        resolve(parse_argv(["problem=sheet", "n=8", "L=4", *words, f"outdir={tmp_path / 'x'}"]))


@pytest.mark.parametrize("words, match", [
    (["grid.omega_sheet=2"], "the scene's units are Omega = 1"),
    (["sheet.softening=rational", "sheet.eps=1"], "they need sg=true"),
    (["wave=density", "noise=0.01"], "leave noise out"),
    # a set-up's key given for another set-up did nothing (2026-12-25)
    (["amp=0.1"], r"sheet.amp=0.1 \(command line\) is read only with wave=epicycle"),
    (["wave=density", "width=2"], "read only with wave=blob"),
    (["clump_min_cells=8"], "read only with sg=true"),
    # the verdict's and the detector's keys with a wave set, and a wave the grid aliases
    # (2026-12-25: accepted, and the wave=density n=32 mode=16 sheet started unperturbed)
    (["wave=epicycle", "samples=8"], "read only with wave=none"),
    (["wave=density", "sg=true", "clump_threshold=5"], "read only with sg=true with wave=none"),
    (["wave=density", "mode=4"], "needs at least 2 cells per wavelength: with nx=8"),
    (["cooling=true", "beta_cooling.cs_irr=0.5"], "x is no radius"),
    (["cooling=true", "beta_cooling.floor_rmax=1", "beta_cooling.floor=0.1"],
     "x is no radius")])
def test_keys_that_do_not_fit_the_sheet_are_refused(tmp_path, words, match):
    """Keys a run accepted and then answered wrongly: grid.omega_sheet (the scene's G, kappa,
    H0 and orbits take Omega = 1: Q would be 2 where it said 1), and a floor over the radius
    (the sheet's r is its signed x: the irradiation floor was NaN for x < 0). One line
    before the run starts (the cooling's at its build)."""
    from gridisc.errors import ConfigError
    with pytest.raises(ConfigError, match=match):
        gridisc.run(["problem=sheet", "n=8", "L=4", "orbits=0.01", *words,
                     f"outdir={tmp_path / 'x'}"])
    # a uniform irradiation floor (irr_slope=0) is the sheet's, and runs; so does a
    # set-up's key at its default, or with its set-up
    # (mode: the history's mode_amp reads it for every wave)
    gridisc.run(["problem=sheet", "n=8", "L=4", "orbits=0.01", "mode=2", "amp=0.01",
                 f"outdir={tmp_path / 'dflt'}"])
    gridisc.run(["problem=sheet", "n=8", "L=4", "orbits=0.01", "wave=density", "mode=2",
                 f"outdir={tmp_path / 'set'}"])
    gridisc.run(["problem=sheet", "n=8", "L=4", "orbits=0.01", "cooling=true",
                 "beta_cooling.cs_irr=0.1", "beta_cooling.irr_slope=0",
                 f"outdir={tmp_path / 'ok'}"])


def test_a_sheet_without_shear_runs_and_has_no_alpha(tmp_path):
    """q_shear = 0 (lo of its range): a rigidly rotating sheet with self-gravity and cooling
    runs to its end (it raised ZeroDivisionError in its alpha, with no summary): alpha is
    NaN, Gammie's balance infinite, and nothing is quasi-steady."""
    s = gridisc.run(["problem=sheet", "n=16", "L=8", "orbits=0.2", "q_shear=0", "sg=true",
                     "cooling=true", "noise=0.01", f"outdir={tmp_path}"])
    r = s["results"]
    assert s["status"] == "ok" and math.isnan(r["alpha_mean"])
    assert r["alpha_gammie"] == math.inf and r["quasi_steady"] is False


def test_a_restart_with_fewer_samples_keeps_sampling(tmp_path):
    """samples (an analysis key, free on a restart) lowered on a restart: the run samples on
    at the new cadence, and its settled half (after the restart) holds the samples of a run
    made at that cadence throughout, the same states bit for bit. Before 2026-12-25 the
    memo's index of the old cadence held the new one back: 6 settled samples against 9, and
    alpha_mean 0.022 against 0.018, with no note."""
    base = ["problem=sheet", "n=32", "L=16", "Q=1", "sg=true", "cooling=true", "beta=10",
            "noise=0.01", "seed=1", f"io.dt_out={2 * math.pi!r}", "orbits=4"]
    gridisc.run([*base, "samples=16", f"outdir={tmp_path / 'a'}"])
    cut = gridisc.run([f"restart={tmp_path / 'a' / 'snapshots' / 'snap_00002.h5'}",
                       "samples=4", f"outdir={tmp_path / 'c'}"])["results"]
    fresh = gridisc.run([*base, "samples=4", f"outdir={tmp_path / 'b'}"])["results"]
    assert cut["n_settled_outputs"] == fresh["n_settled_outputs"] >= 8
    for k in ("alpha_mean", "alpha_reyn_mean", "alpha_grav_mean", "cells_per_h"):
        assert cut[k] == fresh[k], k


def _numba_threads() -> int:
    import numba
    return numba.config.NUMBA_NUM_THREADS


@pytest.mark.skipif(_numba_threads() < 2, reason="numba may use one thread here (a one-CPU "
                    "affinity, e.g. taskset -c 1): threads=2 is refused, nothing to compare")
def test_a_self_gravitating_sheet_has_the_same_bits_on_two_threads(tmp_path):
    """run.threads changes how the step is computed, never its numbers: the sheet's transforms
    run on one FFT thread (FFTW's threaded plans gave other bits, 1e-17 of the velocities, on
    the code before 2026-12-24) and its kernels' threads split rows."""
    words = ["problem=sheet", "sg=true", "cooling=true", "wave=none", "noise=0.01", "seed=3",
             "n=32", "L=8", "orbits=0.3", "io.history_every=5", "io.dt_out=0.9"]
    runs = []
    for th in (1, 2):
        out = tmp_path / f"t{th}"
        assert main([*words, f"threads={th}", f"outdir={out}"]) == 0
        runs.append(out)
    h1, h2 = (gridisc.load_history(o, pandas=False) for o in runs)
    assert len(h1["t"]) > 5
    for k in h1:           # the history holds no wall-clock column
        np.testing.assert_array_equal(np.asarray(h1[k]), np.asarray(h2[k]), err_msg=k)
    s1, s2 = gridisc.load(runs[0]), gridisc.load(runs[1])
    assert s1.step == s2.step and s1.time == s2.time and math.isfinite(s1.time)
    assert {"sigma", "e", "vr", "vphi"} <= set(s1.fields)
    for k in s1.fields:
        np.testing.assert_array_equal(s1[k], s2[k], err_msg=k)


def test_an_unseeded_turbulence_run_says_it_tests_nothing(tmp_path):
    """wave=none with self-gravity and cooling but noise=0 is an exact equilibrium that never
    fragments: the run's summary lists the warning it logged at the start, and its results
    carry seed_note; a seeded run has neither."""
    words = ["sg=true", "cooling=true", "beta=5", "n=16", "L=8", "orbits=0.1"]
    out, _ = _run(tmp_path, "bare", *words)
    summary = json.loads((out / "summary.json").read_text())
    assert any("noise=0" in w for w in summary["warnings"]), summary["warnings"]
    assert "tests no beta" in summary["results"]["seed_note"]
    assert summary["results"]["fragmented"] is False
    out, _ = _run(tmp_path, "seeded", *words, "noise=0.01")
    summary = json.loads((out / "summary.json").read_text())
    assert "seed_note" not in summary["results"]
    assert not any("noise=0" in w for w in summary["warnings"])


def test_a_cooled_sheets_own_config_toml_runs_again(tmp_path):
    """A run's config.toml writes every key, beta_cooling.relax_beta = 20 at its default:
    re-running it is no relax_beta without a relaxed start (the check is by value; a first
    form by source refused every cooled run's own file, 2026-12-25)."""
    first = tmp_path / "a"
    gridisc.run(["problem=sheet", "n=16", "L=8", "cooling=true", "noise=0.01", "beta=3",
                 "orbits=0.02", f"outdir={first}"])
    assert "relax_beta = 20.0" in (first / "config.toml").read_text()
    s = gridisc.run([f"config={first / 'config.toml'}", f"outdir={tmp_path / 'b'}"])
    assert s["status"] == "ok"


def test_a_sheet_planned_by_estimate_has_the_same_bits_on_any_wisdom_cache(tmp_path,
                                                                          monkeypatch):
    """sheet_gravity.planning=estimate (since 2026-12-25; the sheet had no such key): every
    plan of the field, the operator's and the diagnostics', is made without timing, so two
    runs on two fresh FFTW wisdom caches give the same bits. With measure (the default) a
    fresh cache may time another plan: an audit found fields 3e-15 apart after 22 steps.
    The two runs are separate processes: in one, pyfftw keeps the first run's wisdom in
    memory whatever XDG_CACHE_HOME says, and the second would reuse its plans (a review
    found the in-process form passing under measure too)."""
    pytest.importorskip("pyfftw")
    import os
    import subprocess
    import sys

    import gridisc.kernels._compile  # noqa: F401  (sets NUMBA_CACHE_DIR: no recompilation)
    from gridisc.gravity import sheet
    efforts = []
    real_init = sheet.SheetGravity.__init__

    def init(self, *a, **kw):
        efforts.append(kw.get("effort"))
        real_init(self, *a, **kw)
    monkeypatch.setattr(sheet.SheetGravity, "__init__", init)
    words = ["problem=sheet", "sg=true", "cooling=true", "beta=3", "noise=0.01", "seed=3",
             "n=32", "L=8", "orbits=0.2", "io.history_every=5",
             "sheet_gravity.planning=estimate"]
    _run(tmp_path, "here", *words[1:])
    # the operator's field and the diagnostics' (problems/sheet.py _field), both estimated
    assert len(efforts) >= 2 and set(efforts) == {"FFTW_ESTIMATE"}
    outs = []
    for k in (1, 2):
        out = tmp_path / f"e{k}"
        env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / f"cache{k}")}
        subprocess.run([sys.executable, "-m", "gridisc", *words, f"outdir={out}"], env=env,
                       check=True, capture_output=True, timeout=300)
        # each planned afresh: its own cache's wisdom file is the one it wrote
        assert (tmp_path / f"cache{k}" / "gridisc" / "fftw_wisdom.json").exists()
        outs.append(out)
    h1, h2 = (gridisc.load_history(o, pandas=False) for o in outs)
    for k in h1:
        np.testing.assert_array_equal(np.asarray(h1[k]), np.asarray(h2[k]), err_msg=k)
    s1, s2 = gridisc.load(outs[0]), gridisc.load(outs[1])
    assert s1.step == s2.step > 5
    for k in s1.fields:
        np.testing.assert_array_equal(s1[k], s2[k], err_msg=k)


def test_a_short_sheets_settled_note_names_the_sheets_own_key(tmp_path):
    """Too few settled samples: the note's advice is a key the sheet has (``samples``), not
    the global disc's ``outputs`` (an audit found "raise outputs", then "unknown key
    'outputs'", 2026-12-25)."""
    out, _ = _run(tmp_path, "short", "n=32", "L=8", "orbits=0.5")
    note = json.loads((out / "summary.json").read_text())["results"]["settled_note"]
    assert "raise samples" in note and "outputs" not in note.split(";")[-1]
