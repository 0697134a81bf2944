"""The gravito-turbulent shearing sheet (issue 25): beta cooling in the scene, its heating and
cooling budget, the stresses as alpha, and the verdict.

- the gravitational stress of a single shearing wave, in both forms (the razor-thin sheet's
  vertical integral and the fragmentation scene's 2H form on the centred field), against the
  analytic values at a time when the boundary image is a fractional shift;
- the Reynolds alpha: over the box's actual <Sigma c_s^2>, and zero for a uniform epicycle
  (the deviations from each x row's mean);
- a short cooled self-gravitating run: the history's columns, the budget closing on e_int,
  the history's alpha_grav the same as the verdict's sample of the same state, the results;
- the bound-clump detector's verdict (gridisc/analysis/sheet_fragments.py): beta = 1
  fragments, beta = 10 does not, stop_on_fragment ends the run at the confirmation; the
  contrast criterion kept beside it;
- (slow) a sheet at beta = 10, gamma = 2 settles into gravito-turbulence with Gammie's alpha
  and heating balancing cooling.
"""
import json
import math

import numpy as np
import pytest

import gridisc
from gridisc.cli.main import main
from gridisc.gravity.sheet import SheetGravity
from gridisc.physics.sheet_gravity import alpha_grav, centred_field, razor_thin_stress


def _wave(field, amp, kx0, ky, t):
    """Sigma = 1 + amp cos(K_x(t) x + k_y y) at the centres, K_x(t) = kx0 + S t k_y."""
    kx = kx0 + field.shear * t * ky
    y = (np.arange(field.ny) + 0.5) * field.dy
    theta = kx * field.x_c[:, None] + ky * y[None, :]
    return 1.0 + amp * np.cos(theta), kx


@pytest.mark.parametrize("t", [0.0, 1.37])
def test_the_stress_of_a_shearing_wave(t):
    """Phi = -2 pi G A cos(theta) / |K| at round-off (tests/test_sheet_gravity.py), so:
    razor-thin, <int g_x g_y dz> / (4 pi G) = pi G A^2 K_x k_y / (2 |K|^3) (each side of the
    plane decays as exp(-|K| |z|)); centred differences, <g_x,c g_y,c> = (2 pi G A / |K|)^2
    sin(K_x dx) sin(k_y dy) / (2 dx dy). At t = 1.37 the image shift is a fraction of a cell
    (the face x = +Lx/2 comes from the spectral shift) and the wave trails (K_x k_y > 0: an
    outward stress, positive). Tolerance 1e-12: round-off of the transforms."""
    nx, ny, lx, ly, g = 32, 48, 8.0, 12.0, 0.3
    f = SheetGravity(nx, ny, lx, ly, 1.5, g=g)
    amp, ky = 0.02, 2 * math.pi * 2 / ly
    sigma, kx = _wave(f, amp, 2 * math.pi * 1 / lx, ky, t)
    assert abs(kx) < math.pi / f.dx
    k = math.hypot(kx, ky)
    pot = f.potential(sigma, t)
    thin = razor_thin_stress(f, pot, t)
    want = math.pi * g * amp ** 2 * kx * ky / (2 * k ** 3)
    assert want > 0
    assert thin == pytest.approx(want, rel=1e-12)
    gx, gy = centred_field(f, sigma, t)
    mid = (2 * math.pi * g * amp / k) ** 2 * math.sin(kx * f.dx) * math.sin(ky * f.dy) / \
        (2 * f.dx * f.dy)
    assert float(np.mean(gx * gy)) == pytest.approx(mid, rel=1e-12)
    # as alphas: over q <Sigma c_s^2> = q gamma (gamma-1) <e>, and the 2H form with
    # H = c_s / Omega from the same mean
    gamma, e = 2.0, np.full((nx, ny), 0.7)
    a_thin, a_2h = alpha_grav(f, sigma, e, t, gamma, 1.5, 1.0)
    pe = gamma * (gamma - 1) * 0.7
    h = math.sqrt(pe / np.mean(sigma))
    assert a_thin == pytest.approx(want / (1.5 * pe), rel=1e-12)
    assert a_2h == pytest.approx(mid * 2 * h / (4 * math.pi * g) / (1.5 * pe), rel=1e-12)


@pytest.mark.parametrize("soft", ["none", "rational", "exponential"])
def test_the_stress_is_the_shear_work_on_the_field_energy(soft):
    """A shearing wave carried by the shear alone (K_x(t) = K_x0 + S t k_y) changes its field
    energy at the rate the stress says: dW/dt = S T_grav Lx Ly. This holds for the razor-thin
    field and, with the softened kernel's own stress (w = (F - u F') / F^2), for a softened
    one too (the softened Phi's razor-thin formula misses 1 + 2u of it: 0.8 here, rational).
    dW/dt by a centred difference of SheetGravity.energy over +-1e-4: tolerance 1e-6, its
    error ~(K_x' dt)^2 and round-off."""
    nx, ny, lx, ly, g, eps = 32, 48, 8.0, 12.0, 0.3, 0.6
    f = SheetGravity(nx, ny, lx, ly, 1.5, g=g, softening=soft,
                     eps=0.0 if soft == "none" else eps)
    amp, ky, t, dt = 0.02, 2 * math.pi * 2 / ly, 1.37, 1e-4
    sigma, kx = _wave(f, amp, 2 * math.pi * 1 / lx, ky, t)
    thin = razor_thin_stress(f, f.potential(sigma, t), t)
    w = [f.energy(_wave(f, amp, 2 * math.pi * 1 / lx, ky, t + s)[0], t + s) for s in (dt, -dt)]
    rate = (w[0] - w[1]) / (2 * dt)
    assert thin > 0
    assert thin == pytest.approx(rate / (f.shear * lx * ly), rel=1e-6)


def _solver(words):
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.zeus import ZeusSolver
    from gridisc.scene import loader
    cfg = resolve(parse_argv(["problem=sheet", *words, "outdir=unused"]))
    return ZeusSolver(cfg, loader.get("sheet"))


@pytest.mark.parametrize("cs2", [1.0, 3.0])
def test_the_reynolds_alpha_is_over_the_actual_pressure(cs2):
    """vx = A cos(k y) and vy' = B cos(k y) at the centres (x-independent): T = A B / 2, and
    alpha = T / (q <Sigma c_s^2>) with the state's c_s^2, not c_s0^2 = 1 (the code before
    divided by <Sigma>: it gave A B / 2 whatever the temperature). Round-off tolerance."""
    s = _solver(["n=16", "L=4"])
    g, st = s.grid, s.state
    a, b, gamma = 0.03, 0.02, 2.0
    k = 2 * math.pi * 2 / g.ly
    y_f = np.arange(g.nphi) * g.dphi
    st["vr"][...] = a * np.cos(k * (y_f + 0.5 * g.dphi))[None, :]
    # on the y faces, so that the mean of each cell's two faces is B cos(k y_c)
    st["vphi"][...] = b * np.cos(k * y_f)[None, :] / math.cos(0.5 * k * g.dphi)
    st["e"][...] = cs2 / (gamma * (gamma - 1))
    alpha = s.diagnostics()["alpha_reyn"]
    assert alpha == pytest.approx(a * b / 2 / (1.5 * cs2), rel=1e-12)


def test_a_uniform_epicycle_has_no_reynolds_stress(tmp_path):
    """The box's mean flow (an epicycle) is not turbulence: the deviations are from each x
    row's mass-weighted mean, so alpha_reyn is 0 to round-off while vx and vy' turn (the code
    before, <Sigma vx vy'>, gave amp^2 (2-q)/kappa sin cos, here up to 1.2e-3)."""
    out = tmp_path / "epi"
    assert main(["problem=sheet", "wave=epicycle", "amp=0.05", "n=8", "L=4", "orbits=0.3",
                 "io.history_every=1", f"outdir={out}"]) == 0
    h = gridisc.load_history(out, pandas=False)
    assert np.max(np.abs(h["vx_mean"])) > 0.01
    assert np.max(np.abs(h["alpha_reyn"])) < 1e-15


@pytest.fixture(scope="module")
def cooled(tmp_path_factory):
    """A short cooled, self-gravitating, noisy sheet: 2 orbits at 32^2, Q = 1."""
    out = tmp_path_factory.mktemp("cooled") / "run"
    assert main(["problem=sheet", "n=32", "L=16", "Q=1", "orbits=2", "cooling=true",
                 "sg=true", "noise=0.02", "seed=3", "io.dt_out=6.283185307179586",
                 f"outdir={out}"]) == 0
    res = json.loads((out / "summary.json").read_text())["results"]
    return out, gridisc.load_history(out, pandas=False), res


def test_the_cooled_sheet_history_and_budget(cooled):
    out, h, _ = cooled
    cols = json.loads((out / "history.columns.json").read_text())
    for name in ("alpha_reyn", "alpha_grav", "alpha_grav_2h", "sigma_contrast", "q_toomre",
                 "e_av_heat", "e_pdv", "e_cooled"):
        assert name in h and name in cols["columns"], name
    e = np.asarray(h["e_int"])
    heat = np.asarray(h["e_av_heat"]) + np.asarray(h["e_pdv"])
    cool = np.asarray(h["e_cooled"])
    assert cool[-1] > 0.3 * e[0]        # two orbits at beta = 10 remove most of e_int(0)
    # the budget closes: e_int changes only by the viscosity's and compression's heating and
    # the cooling. Transport conserves e in the box but not through the shearing boundary,
    # where the e fluxes of the two x edges are not matched (only the mass flux is; docs/
    # sheet.md): measured 1.5e-4 of the cooled energy here (9e-5 at 64^2), 1e-6 over 40
    # orbits at 128^2; a missing heating term would be a third of the heating or more
    assert np.max(np.abs((e - e[0]) - (heat - cool))) < 1e-3 * cool[-1]
    # Q of the box means starts at Q (c_s0 = Sigma0 = 1)
    assert h["q_toomre"][0] == pytest.approx(1.0, rel=0.02)     # the noise's 2 % in e


def test_the_history_alpha_grav_is_the_verdicts(cooled):
    """The history row at the end and the verdict's last sample (at the final snapshot) see
    the same state at the same time: the same alpha_grav, and the same Reynolds alpha (the
    state's own vs the snapshot's centred velocities), to round-off."""
    out, h, _ = cooled
    snap = gridisc.load(out)
    memo = json.loads(snap.attrs["scene_memo"])
    last = memo["series"][-1]
    assert last[0] == pytest.approx(h["t"][-1], abs=1e-12)
    assert last[1] == pytest.approx(h["alpha_reyn"][-1], rel=1e-9, abs=1e-15)
    assert last[2] == pytest.approx(h["alpha_grav"][-1], rel=1e-9, abs=1e-15)
    assert last[3] == pytest.approx(h["alpha_grav_2h"][-1], rel=1e-9, abs=1e-15)
    assert last[4] == pytest.approx(h["sigma_contrast"][-1], rel=1e-12)


def test_the_cooled_sheet_verdict_keys(cooled):
    res = cooled[2]
    assert res["alpha_gammie"] == pytest.approx(4 / (9 * 2 * 1 * 10), rel=1e-15)
    assert res["cooling_fraction"] == 1.0 and res["alpha_cooling"] == res["alpha_gammie"]
    # 2 orbits at 4 samples per orbit: the second half holds 5 samples, too few to settle
    assert res["n_settled_outputs"] == 5
    # the switch-on transient: the instability heats the sheet faster than it cools (e_int
    # rises), so it is not in balance and not quasi-steady
    assert np.isfinite(res["alpha_mean"])
    assert res["heating"] > res["cooling_done"] and res["quasi_steady"] is False
    assert res["fragmented"] is False and res["t_fragment"] is None
    assert res["n_clumps"] == 0 and res["contrast_fragmented"] is False
    # H = c_s / Omega over dx = L / n = 0.5 H0, at the settled samples
    assert 0 < res["cells_per_h"] < 2 / 0.5 * 1.1
    for k in ("heating", "cooling_done", "e_int_change"):
        assert np.isfinite(res[k])
    assert res["heating"] - res["cooling_done"] == pytest.approx(res["e_int_change"],
                                                                 rel=1e-4)


def test_the_verdict_survives_a_restart(cooled, tmp_path):
    """The series is the scene's memo, saved in every snapshot: a run restarted from its
    first-orbit snapshot meets the same sample times and gives the same verdict, key for
    key (the state itself continues bit for bit: tests/test_sheet.py)."""
    out, _, res = cooled
    snap = sorted((out / "snapshots").glob("snap_*.h5"))[1]
    assert main([f"restart={snap}", f"outdir={tmp_path / 'cont'}"]) == 0
    again = json.loads((tmp_path / "cont" / "summary.json").read_text())["results"]
    assert again == res


def test_the_contrast_criterion():
    """contrast_fragmented (kept beside the detector's verdict): the contrast above the
    threshold at every sample from t_contrast_fragment to the last, for at least ``persist``
    (or until a collapse)."""
    from gridisc.scene import loader
    frag = loader.get("sheet").module._fragment_time
    t = np.arange(6.0)
    assert frag(t, np.array([1, 12, 3, 11, 15, 40.0]), 10.0, 2.0, False) == 3.0
    assert frag(t, np.array([1, 12, 3, 11, 15, 40.0]), 10.0, 2.5, False) is None
    assert frag(t, np.array([1, 12, 3, 11, 15, 40.0]), 10.0, 2.5, True) == 3.0
    assert frag(t, np.array([1, 12, 30, 11, 15, 4.0]), 10.0, 0.0, True) is None
    assert frag(t, np.full(6, 20.0), 10.0, 1.0, False) == 0.0


_SG_SHEET = ["problem=sheet", "n=64", "L=16", "Q=1", "orbits=3", "cooling=true", "sg=true",
             "noise=0.01", "seed=1"]


@pytest.mark.parametrize("beta,fragments", [(1.0, True), (10.0, False)])
def test_fast_cooling_fragments_the_sheet(tmp_path, beta, fragments):
    """Far on either side of Gammie's beta_crit ~ 3 (64^2, L = 16 H0, 3 orbits, 40 looks of
    the bound-clump detector per orbit, 2-3 s each): beta = 1 collapses into dozens of bound
    clumps within its first orbit, and some stay bound for the orbit that confirms them
    (t_fragment, when the first confirmed one became bound, 1.1 orbits); beta = 10 only
    heats, and its bound candidates are transient (the longest stayed bound 0.45 orbits,
    0.53 and 0.57 with seeds 2 and 3): not fragmented."""
    out = tmp_path / f"b{beta:g}"
    assert main([*_SG_SHEET, f"beta={beta}", f"outdir={out}"]) == 0
    res = json.loads((out / "summary.json").read_text())["results"]
    assert res["fragmented"] is fragments, res
    assert res["n_clumps"] == len(res["clumps"])
    # the detector saw bound candidates, and its looks were close enough to follow them:
    # their own drift between looks stayed within the tracker's reach (0.64 and 0.23 of it)
    assert res["bound_candidate_looks"] > 10 and res["tracking_resolved"] is True
    if fragments:
        assert res["n_clumps"] >= 1 and 0 < res["t_fragment_orbits"] < 2
        for c in res["clumps"]:
            assert c["bound"] and c["energy_ratio"] < 1 and c["confirmed"]
            assert c["t_confirmed"] - c["t_first_bound"] >= 2 * math.pi * (1 - 1e-12)
            assert -8 <= c["x"] < 8 and 0 <= c["y"] < 16
        assert res["quasi_steady"] is False
        assert res["contrast_fragmented"] is True and res["sigma_contrast_max"] > 30
        # the cooled sheet's H falls to about one cell (4 per H0 at the start): the verdict
        # says its fragments may be grid artefacts (before 2026-12-25 it said nothing)
        assert res["cells_per_h"] < res_min(out) and res["resolved"] is False
        assert "may be grid artefacts" in res["resolution_note"]
    else:
        assert res["t_fragment"] is None and res["clumps"] == []
        assert res["contrast_fragmented"] is False
        assert (res["resolved"] is True) == (res["cells_per_h"] >= res_min(out))
    # the box holds the sheet's most unstable wavelength 2 pi <H> (1.43 and 1.30 of them)
    assert res["box_wavelengths"] > 1 and "box_note" not in res


def res_min(out) -> float:
    """The run's min_cells_per_h, as its resolved configuration gives it."""
    cfg = json.loads((out / "config.json").read_text())
    return cfg["config"]["sheet"]["min_cells_per_h"]["value"]


def test_a_box_smaller_than_the_unstable_wavelength_says_so(tmp_path):
    """Q = 0.05 (a strongly self-gravitating sheet, G 20 times Q = 1's) heats to H of about
    14 H0 in a box of 16 H0: the box holds 0.18 of its most unstable wavelength, and the
    verdict's "not fragmented" comes with a box_note (which a bracket takes as a caveat)."""
    out = tmp_path / "q005"
    assert main(["problem=sheet", "n=32", "L=16", "Q=0.05", "sg=true", "cooling=true",
                 "noise=0.01", "orbits=1", f"outdir={out}"]) == 0
    res = json.loads((out / "summary.json").read_text())["results"]
    assert res["fragmented"] is False and res["box_wavelengths"] < 0.5
    assert "raise L" in res["box_note"]
    assert "over the settled samples" in res["box_note"] or \
        (res["n_settled_outputs"] == 0 and "over the run (no settled sample)" in res["box_note"])
    # without a settled sample the note says whose mean H it took
    from gridisc.scene.loader import get
    sheet_scene = get("sheet").module
    note = sheet_scene._box_verdict([40.0, 50.0], 16, False, settled=False)["box_note"]
    assert "H its mean over the run (no settled sample)" in note
    from gridisc.campaign.bracket import judged
    from gridisc.campaign.runner import RunResult, RunSpec
    r = RunResult(RunSpec("r", ()), "ok", {"results": res}, None, "", 0.0)
    assert res["box_note"] in judged(r, "fragmented")[1]


def test_stop_on_fragment_ends_the_run(tmp_path):
    """The same beta = 1 sheet with stop_on_fragment=true ends at the look that confirms its
    first fragment, about 2 of its 3 orbits, with that fragment in the verdict."""
    out = tmp_path / "stop"
    assert main([*_SG_SHEET, "beta=1", "stop_on_fragment=true", f"outdir={out}"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    res = summary["results"]
    assert "stop_on_fragment" in summary["stopped_early"]
    t_end = gridisc.load(out).time
    assert res["fragmented"] is True and res["n_clumps"] >= 1
    assert min(c["t_confirmed"] for c in res["clumps"]) == pytest.approx(t_end, abs=1e-9)
    assert t_end < 0.8 * 3 * 2 * math.pi


def test_the_detector_thresholds_are_checked(capsys):
    assert main(["problem=sheet", "sg=true", "clump_threshold=4", "outdir=unused"]) == 2
    err = capsys.readouterr().err
    assert "clump_bound_threshold" in err and len(err.strip().splitlines()) == 1
    # without sg the detector's keys do nothing, and say so
    assert main(["problem=sheet", "clump_threshold=4", "outdir=unused"]) == 2
    assert "read only with sg=true" in capsys.readouterr().err


def test_cooling_is_switched_on_by_the_scene(capsys):
    """beta= is beta_cooling.beta: refused without cooling=true, with the switch named."""
    assert main(["problem=sheet", "beta=5", "outdir=unused"]) == 2
    err = capsys.readouterr().err
    assert "sheet.cooling=true" in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
@pytest.mark.parametrize("n,orbits", [(128, 40), (256, 30)])
def test_a_gravito_turbulent_sheet_reaches_gammies_balance(tmp_path, n, orbits):
    """beta = 10, gamma = 2 (Gammie 2001's 2D gamma), Q = 1 from 1 % noise, L = 32 H0 at 4
    and 8 cells per H0 (the sheet heats to Q ~ 2.3: about 8 and 17 cells per settled H),
    40 and 30 orbits: about 25 s and 100 s on one core. Over the settled half, four seeds
    at 128^2 gave alpha_mean / alpha_gammie 0.98-1.04 and heating / cooling 0.983-1.003,
    and one at 256^2 1.02 and 0.999 (docs/sheet.md, with Hill's rotation split around the
    kicks; 0.97-1.02 and 0.990-0.999 before). The issue's tolerances: alpha within a factor
    1.5 of Gammie's, heating and cooling within 10 %."""
    out = tmp_path / "gt"
    assert main(["problem=sheet", f"n={n}", "L=32", "Q=1", f"orbits={orbits}",
                 "cooling=true", "sg=true", "noise=0.01", "seed=1", f"outdir={out}"]) == 0
    res = json.loads((out / "summary.json").read_text())["results"]
    assert res["quasi_steady"] is True and res["fragmented"] is False, res
    assert res["n_settled_outputs"] >= 4 * orbits / 2       # 4 samples per orbit
    ratio = res["alpha_mean"] / res["alpha_gammie"]
    assert 1 / 1.5 <= ratio <= 1.5, res
    assert abs(res["heating_over_cooling"] - 1) < 0.1, res
    # both stresses carry it (Gammie 2001: comparable shares), and the resolution is what
    # the docstring says
    assert res["alpha_reyn_mean"] > 0.2 * res["alpha_mean"]
    assert res["alpha_grav_mean"] > 0.2 * res["alpha_mean"]
    assert res["cells_per_h"] > 1.5 * n / 32


def test_a_box_still_heating_is_said_not_in_balance(tmp_path):
    """A 32^2 box of 8 H0 at beta = 3 over 3 orbits: quasi_steady (alpha against the cooling)
    holds, but it heats at 1.5 times its cooling in the settled interval; the verdict says
    so (balance_note, beyond the 20 % of _BALANCE_TOL) and a bracket lists it as its end's
    caveat (before 2026-12-25 nothing did)."""
    from gridisc.campaign.bracket import judged
    from gridisc.campaign.runner import RunResult, RunSpec
    s = gridisc.run(["problem=sheet", "n=32", "L=8", "sg=true", "cooling=true", "noise=0.01",
                     "beta=3", "orbits=3", f"outdir={tmp_path / 'b'}"])
    res = s["results"]
    assert res["fragmented"] is False
    assert abs(res["heating_over_cooling"] - 1.0) > 0.2
    assert "not in thermal balance" in res["balance_note"]
    assert res["balance_note"] in judged(RunResult(RunSpec("r", ()), "ok", s, None, "", 0.0),
                                         "fragmented")[1]
