"""restart=SNAP regrid=k: a run continued on a grid refined k times in r and phi, by a
conservative prolongation (gridisc.mesh.regrid)."""
import json

import numpy as np
import pytest

import gridisc
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation
from gridisc.errors import ConfigError
from gridisc.mesh.grid import Grid
from gridisc.mesh.regrid import kinetic_energy, prolong, refined


def _totals(sigma, e, vphi, grid, omega=0.0):
    """Mass, internal energy and angular momentum of active arrays, as the history sums them
    (the angular momentum with the density of the vphi face)."""
    v = (grid.vol_c[grid.active] * grid.dphi)[:, None]
    r = grid.r_c_active[:, None]
    rho = 0.5 * (np.roll(sigma, 1, axis=1) + sigma)
    return (float(np.sum(sigma * v)), float(np.sum(e * v)),
            float(np.sum(rho * (vphi + omega * r) * r * v)))


@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("spacing", ["log", "uniform"])
def test_prolong_conserves_mass_energy_angular_momentum(k, spacing):
    g = Grid(12, 0.5, 3.0, nphi=16, spacing=spacing, omega_frame=0.2)
    rng = np.random.default_rng(4)
    r = g.r_c_active[:, None]
    sigma = r ** -1.0 * rng.uniform(0.3, 3.0, (12, 16))           # strongly structured
    f = {"sigma": sigma, "e": sigma * rng.uniform(0.5, 2.0, (12, 16)) * 1e-3,
         "vr": 0.01 * rng.standard_normal((12, 16)),
         "vphi": r ** -0.5 - 0.2 * r + 0.02 * rng.standard_normal((12, 16)),
         "e_cooled": rng.uniform(0, 1, (12, 16))}
    cent = {"sigma": "cell", "e": "cell", "vr": "r_face", "vphi": "phi_face", "e_cooled": "cell"}
    fine, p = prolong(f, cent, g, k, "open", "open")
    assert fine.nr == 12 * k and fine.nphi == 16 * k and p["sigma"].shape == (12 * k, 16 * k)
    # the coarse faces are faces of the fine grid (to round-off of the two grids' own faces)
    np.testing.assert_allclose(fine.r_f[fine.i0:fine.i1 + 1:k], g.r_f[g.i0:g.i1 + 1],
                               rtol=1e-14)
    before = _totals(f["sigma"], f["e"], f["vphi"], g, 0.2)
    after = _totals(p["sigma"], p["e"], p["vphi"], fine, 0.2)
    # round-off of sums over 192 to 1728 cells of like-signed terms: 1e-13
    for a, b, what in zip(after, before, ("mass", "internal energy", "angular momentum")):
        assert a == pytest.approx(b, rel=1e-13), what
    vol = lambda grid: (grid.vol_c[grid.active] * grid.dphi)[:, None]   # noqa: E731
    assert np.sum(p["e_cooled"] * vol(fine)) == pytest.approx(
        np.sum(f["e_cooled"] * vol(g)), rel=1e-13)                       # counters too
    assert p["sigma"].min() > 0 and p["e"].min() > 0    # minmod: no new extremum


def test_a_smooth_field_is_reconstructed_to_second_order():
    """Sigma = r^-1 cos-modulated: the fine cells differ from the exact profile by O(du^2)
    (linear reconstruction), not O(du) (piecewise constant): the error falls 4x per doubling."""
    errs = []
    for nr in (16, 32, 64):
        g = Grid(nr, 1.0, 4.0, nphi=nr, spacing="log")
        exact = lambda r, phi: r ** -1.0 * (1.5 + np.cos(phi))        # noqa: E731
        sig = exact(g.r_c_active[:, None], g.phi_c[None, :])
        zero = np.zeros_like(sig)
        fine, p = prolong({"sigma": sig, "e": sig, "vr": zero, "vphi": zero},
                          {"sigma": "cell", "e": "cell", "vr": "r_face", "vphi": "phi_face"},
                          g, 2, "open", "open")
        errs.append(np.mean(np.abs(p["sigma"] / exact(fine.r_c_active[:, None],
                                                      fine.phi_c[None, :]) - 1)))
    # the mean error: minmod clips the slope at the cos extrema (first order there, on an
    # O(du) share of the cells: O(du^2) in the mean), elsewhere second order; piecewise
    # constant would halve it per doubling, linear quarters it: at least 3x
    assert errs[0] / errs[1] > 3 and errs[1] / errs[2] > 3


@pytest.fixture(scope="module")
def coarse_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("regrid") / "coarse"
    gridisc.run(["problem=fragmentation", "res=32", "orbits=0.3", "outputs=8", "beta=3",
                 "noise=0.2", "detect_per_orbit=0", f"outdir={out}"])
    return out


def _sim(*words):
    return Simulation(resolve(parse_argv(list(words))))


def test_a_regridded_restart_conserves_and_continues(coarse_run, tmp_path):
    snap = sorted((coarse_run / "snapshots").glob("snap_*.h5"))[-2]
    same = _sim(f"restart={snap}", f"outdir={tmp_path / 'same'}")
    fine = _sim(f"restart={snap}", f"outdir={tmp_path / 'fine'}", "regrid=2")
    assert (fine.cfg.grid.nr, fine.cfg.grid.nphi) == (2 * same.cfg.grid.nr,
                                                      2 * same.cfg.grid.nphi)
    assert "refined x2 (run.regrid)" in fine.cfg.sources["grid.nr"]
    a, b = same.solver.diagnostics(), fine.solver.diagnostics()
    # the history's own sums over 6144 and 24576 cells: round-off, 1e-12
    for key in ("mass", "angular_momentum", "e_int"):
        assert b[key] == pytest.approx(a[key], rel=1e-12), key
    # the kinetic energy is not a conserved variable: O(du^2) = O(0.02) of its ~1e-4 change
    assert b["e_kin"] == pytest.approx(a["e_kin"], rel=1e-3)
    # the operators' run state goes on: the softening's h, the self-gravity's j_sg, the
    # boundary fluxes
    for op_a, op_b in zip(same.solver.operators, fine.solver.operators):
        assert op_a.run_state() == op_b.run_state(), op_a.name
    s = fine.run()
    assert s["status"] == "ok"
    cfg = json.loads((tmp_path / "fine" / "config.json").read_text())
    assert cfg["config"]["run"]["regrid"]["value"] == 2
    last = gridisc.load(tmp_path / "fine")
    assert last["sigma"].shape == (64, 2 * same.cfg.grid.nphi)
    assert last.attrs["output_index"] > gridisc.load(snap).attrs["output_index"]
    # a restart of the refined run continues on its own grid: regrid is not inherited
    again = _sim(f"restart={last.path}", f"outdir={tmp_path / 'again'}", "tmax=1e5")
    assert again.cfg.run.regrid == 1 and again.cfg.grid.nr == 64


def test_a_refined_equilibrium_stays_in_equilibrium(tmp_path):
    """The disc scene's exact discrete equilibrium, refined x2 and run one orbit: the radial
    velocity stays at the reconstruction's O(du^2) (du = 0.029: 8e-4) of v_K, where a state
    that is no equilibrium of the fine grid would ring at O(du) of it."""
    gridisc.run(["problem=disc", "nr=64", "nphi=64", "tmax=0.01", "dt_out=0.01",
                 f"outdir={tmp_path / 'c'}"])
    s = gridisc.run([f"restart={tmp_path / 'c' / 'snapshots' / 'snap_00001.h5'}",
                     f"outdir={tmp_path / 'f'}", "tmax=6.3", "dt_out=6.3", "regrid=2"])
    assert s["status"] == "ok"
    a = gridisc.load(tmp_path / "f")
    vk = np.sqrt(1.0 / a.grid["r_centres"])[:, None]
    assert np.max(np.abs(a["vr"]) / vk) < 1e-3


@pytest.mark.parametrize("words,msg", [
    (("problem=shock", "regrid=2"), "needs restart=SNAP"),
    (("problem=shock", "regrid=0"), "must be >= 1"),
])
def test_bad_regrids_are_one_line_errors(words, msg):
    with pytest.raises(ConfigError, match=msg) as exc:
        resolve(parse_argv(list(words)))
    assert "\n" not in str(exc.value)


def test_regrid_into_the_coarse_run_is_refused(coarse_run):
    snap = sorted((coarse_run / "snapshots").glob("snap_*.h5"))[-2]
    with pytest.raises(ConfigError, match="give a new outdir="):
        resolve(parse_argv([f"restart={snap}", "regrid=2"]))
    with pytest.raises(ConfigError, match="the snapshot's own run"):
        _sim(f"restart={snap}", f"outdir={coarse_run}", "regrid=2").run()


def test_refined_grid_subdivides_every_cell():
    for spacing in ("log", "uniform"):
        g = Grid(10, 0.5, 2.5, nphi=8, spacing=spacing)
        f = refined(g, 3)
        np.testing.assert_allclose(f.r_f[f.i0:f.i1 + 1:3], g.r_f[g.i0:g.i1 + 1], rtol=1e-14)
        assert f.nphi == 24


def test_kinetic_energy_matches_the_history():
    """kinetic_energy is the history's e_kin of the same state (the docs' measurements use it)."""
    sim = _sim("problem=disc", "nr=16", "nphi=32", "noise=0.1", "outdir=/tmp/gridisc-ke")
    s, g = sim.solver.state, sim.solver.grid
    a = g.active
    ke = kinetic_energy(s["sigma"][a], s["vr"][g.i0:g.i1 + 1], s["vphi"][a], g)
    assert ke == pytest.approx(sim.solver.diagnostics()["e_kin"], rel=1e-13)


def test_an_axisymmetric_run_regrids_in_r_only(tmp_path):
    """nphi = 1 stays 1: the shock ring refined x2 in r conserves mass, energy and angular
    momentum to round-off and runs on."""
    gridisc.run(["problem=shock", "nr=100", "tmax=0.2", "dt_out=0.1",
                 f"outdir={tmp_path / 'c'}"])
    snap = tmp_path / "c" / "snapshots" / "snap_00001.h5"
    same = _sim(f"restart={snap}", f"outdir={tmp_path / 'same'}")
    fine = _sim(f"restart={snap}", f"outdir={tmp_path / 'fine'}", "regrid=2")
    assert (fine.cfg.grid.nr, fine.cfg.grid.nphi) == (200, 1)
    a, b = same.solver.diagnostics(), fine.solver.diagnostics()
    for key in ("mass", "angular_momentum", "e_int"):       # round-off of 100-200 terms
        assert b[key] == pytest.approx(a[key], rel=1e-13), key
    assert fine.run()["status"] == "ok"


def test_after_a_regrid_the_verdict_is_the_fine_grids(coarse_run, tmp_path):
    """The settled alpha, the cooling and the resolution are judged on the outputs after the
    regrid only (the coarse outputs say nothing of the fine grid); t_regrid says when."""
    snap = sorted((coarse_run / "snapshots").glob("snap_*.h5"))[-2]
    t0 = gridisc.load(snap).time
    s = _sim(f"restart={snap}", f"outdir={tmp_path / 'fine'}", "regrid=2").run()
    r = s["results"]
    assert r["t_regrid"] == t0
    n_fine = sum(1 for p in (tmp_path / "fine" / "snapshots").glob("snap_*.h5")
                 if gridisc.load(p).time > t0)
    assert r["n_settled_outputs"] <= n_fine
    memo = json.loads(gridisc.load(tmp_path / "fine").attrs["scene_memo"])
    fine_res = [row for row in memo["resolution"] if row[0] > t0]
    assert r["cells_per_h_min"] == min(row[1] for row in fine_res)


def test_a_regridded_noisy_disc_says_its_reference_is_a_new_draw(tmp_path):
    """After a regrid the initial state the disc measures against is the scene's drawn on the
    fine grid (another pattern of the noise): with noise > 0 its results say so; a plain
    restart of the same snapshot does not."""
    gridisc.run(["problem=disc", "nr=32", "nphi=64", "noise=0.05", "tmax=0.5",
                 f"outdir={tmp_path / 'c'}"])
    snap = tmp_path / "c" / "snapshots" / "snap_00000.h5"
    s = gridisc.run([f"restart={snap}", f"outdir={tmp_path / 'f'}", "tmax=1e-5", "regrid=2"])
    assert "another pattern of the noise" in s["results"]["regrid_note"]
    s = gridisc.run([f"restart={snap}", f"outdir={tmp_path / 's'}", "tmax=1e-5"])
    assert "regrid_note" not in s["results"]
    # without noise the reference is still the fine grid's own start, not the prolonged one
    gridisc.run(["problem=disc", "nr=32", "nphi=64", "tmax=0.5", f"outdir={tmp_path / 'q'}"])
    s = gridisc.run([f"restart={tmp_path / 'q' / 'snapshots' / 'snap_00000.h5'}",
                     f"outdir={tmp_path / 'qf'}", "tmax=1e-5", "regrid=2"])
    assert "the prolongation's error" in s["results"]["regrid_note"]


def test_a_regridded_damped_fragmentation_run_says_its_targets_are_a_new_draw(tmp_path):
    """The fragmentation scene's damping zones relax towards the initial state, after a
    regrid a fresh draw of the noise on the fine grid: with damping its results say so (as
    the disc's do); without damping, or on a plain restart, they do not."""
    words = ["problem=fragmentation", "res=32", "orbits=0.02", "outputs=2", "beta=3",
             "detect_per_orbit=0"]
    for damped in ("true", "false"):
        c = tmp_path / f"c{damped}"
        gridisc.run([*words, f"damping={damped}", f"outdir={c}"])
        snap = c / "snapshots" / "snap_00001.h5"
        tmax = f"tmax={gridisc.load(snap).time + 1e-3}"          # a step or so on
        fine = gridisc.run([f"restart={snap}", f"outdir={tmp_path / ('f' + damped)}",
                            "regrid=2", tmax])
        assert ("regrid_note" in fine["results"]) == (damped == "true"), fine["results"]
        if damped == "true":
            assert "another pattern of the noise" in fine["results"]["regrid_note"]
            same = gridisc.run([f"restart={snap}", f"outdir={tmp_path / 's'}", tmax])
            assert "regrid_note" not in same["results"]
