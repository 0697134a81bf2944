"""restart=SNAP regrid=k on the shearing sheet (gridisc.mesh.regrid_sheet): the prolongation's
conservation (mass, internal energy, each row's y momentum, the box's x momentum), a uniform sheet kept exactly, a smooth shearing wave across the shearing boundary
reconstructed to second order, and a regridded sheet run that continues to its end with the
fine grid's own verdict and its mass kept to round-off."""
import json
import math

import numpy as np
import pytest

import gridisc
from gridisc.cli.main import main
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation
from gridisc.mesh import regrid_sheet
from gridisc.mesh.grid import Grid
from gridisc.mesh.regrid import prolong
from gridisc.mesh.shearing import boundary_shift, fill_shearing_ghosts

CENT = {"sigma": "cell", "e": "cell", "vr": "r_face", "vphi": "phi_face", "e_cooled": "cell"}


def _sheet(nx, ny, L=8.0, q=1.5):
    return Grid(nx, -0.5 * L, 0.5 * L, nphi=ny, spacing="uniform", geometry="sheet", ly=L,
                omega_sheet=1.0, q_shear=q)


def _ghosted(a, grid, t):
    """``a`` (active rows) in a ghost-inclusive array with the run's own shearing fill at t."""
    full = np.zeros((grid.n, a.shape[1]))
    full[grid.active] = a
    s = boundary_shift(grid.shear, grid.lx, grid.ly, t) / grid.dphi
    fill_shearing_ghosts(s, 0.0, grid.i0, grid.i1, grid.ng, full, np.empty(grid.nphi + 1))
    return full


def _momenta(f, grid, t):
    """Per row the y momentum of vy' and per column the x momentum of vx, with the ZEUS face
    densities (the x face i0's from the image row below it), and dA."""
    da = grid.dr_c[grid.i0] * grid.dphi
    s = f["sigma"]
    j_rows = (0.5 * (np.roll(s, 1, axis=1) + s) * f["vphi"]).sum(axis=1) * da
    sg = _ghosted(s, grid, t)
    rho_x = 0.5 * (sg[grid.i0 - 1:grid.i1 - 1] + sg[grid.i0:grid.i1])
    p_cols = (rho_x * f["vr"]).sum(axis=0) * da
    return j_rows, p_cols, da


def _random_state(nx, ny, seed=3):
    rng = np.random.default_rng(seed)
    sh = (nx, ny)
    sigma = rng.uniform(0.3, 3.0, sh)                                      # strongly structured
    return {"sigma": sigma, "e": sigma * rng.uniform(0.5, 2.0, sh),
            "vr": 0.3 * rng.standard_normal(sh), "vphi": 0.3 * rng.standard_normal(sh),
            "e_cooled": rng.uniform(0.0, 1.0, sh)}


T_FRAC = 0.37          # D = S Lx t = 4.44 on an 8 x 8 box: 8.88 cells of 0.5, 17.76 of 0.25


@pytest.mark.parametrize("k", [2, 3])
def test_prolong_conserves_mass_energy_and_momenta(k):
    nx, ny = 12, 16
    g = _sheet(nx, ny)
    f = _random_state(nx, ny)
    fine, p = prolong(f, CENT, g, k, "shearing", "shearing", t=T_FRAC)
    assert (fine.nr, fine.nphi, fine.geometry) == (k * nx, k * ny, "sheet")
    assert p["sigma"].shape == p["vr"].shape == p["vphi"].shape == (k * nx, k * ny)
    da, da_f = g.dr_c[g.i0] * g.dphi, fine.dr_c[fine.i0] * fine.dphi
    # round-off of sums over 192 to 1728 like-signed terms: 1e-13
    for name in ("sigma", "e", "e_cooled"):
        assert np.sum(p[name]) * da_f == pytest.approx(np.sum(f[name]) * da, rel=1e-13), name
    assert p["sigma"].min() > 0 and p["e"].min() > 0          # minmod: no new extremum
    j_c, p_c, _ = _momenta(f, g, T_FRAC)
    j_f, p_f, _ = _momenta(p, fine, T_FRAC)
    # each coarse row's y momentum and the box's x momentum, to round-off of the sums of
    # |terms| (the momenta themselves have either sign and may nearly cancel)
    scale_j = np.sum(np.abs(f["sigma"] * f["vphi"])) * da / nx
    scale_p = np.sum(np.abs(f["sigma"] * f["vr"])) * da / ny
    np.testing.assert_allclose(j_f.reshape(nx, k).sum(axis=1), j_c, rtol=0,
                               atol=1e-13 * scale_j)
    assert abs(p_f.sum() - p_c.sum()) < 1e-13 * scale_p * ny      # the box's x momentum
    # without the corrections the momenta would move: the checks above can fail
    raw = {**p, "vr": regrid_sheet._vx(f["vr"], g, k, T_FRAC),
           "vphi": regrid_sheet._vy(f["vphi"], g, k, T_FRAC)}
    j_raw, p_raw, _ = _momenta(raw, fine, T_FRAC)
    assert abs(p_raw.sum() - p_c.sum()) > 1e-6 * scale_p * ny
    assert np.max(np.abs(j_raw.reshape(nx, k).sum(axis=1) - j_c)) > 1e-6 * scale_j
    # the shear flow's momentum is not kept: it moves by -S times the rows' mass dipole
    # (docs: the fine grid books the mass at its children's centres), to round-off
    x_c, x_f = g.r_c_active, fine.r_c_active

    def with_shear(s, j_rows, grid):          # sum Sigma_f (vy' - S x_c) dA
        return np.sum(j_rows) - grid.shear * np.sum(s.sum(axis=1) * grid.r_c_active) * \
            grid.dr_c[grid.i0] * grid.dphi
    dipole = np.sum(p["sigma"].sum(axis=1) * (x_f - np.repeat(x_c, k))) * da_f
    change = with_shear(p["sigma"], j_f, fine) - with_shear(f["sigma"], j_c, g)
    assert change == pytest.approx(-g.shear * dipole, rel=1e-9, abs=1e-13 * scale_j * nx)
    assert abs(dipole) > 1e-3              # the random state has x slopes: a real change


def test_a_uniform_sheet_prolongs_exactly():
    """Sigma0 = 1 and e uniform with the shear flow (vy' = 0, vx = 0) at a shift D that is no
    whole number of cells: every fine field is the uniform value bit for bit, and so the
    total vy = vy' - S x is the shear flow at the fine centres exactly; a uniform epicycle
    (vx, vy' uniform) is kept to the round-off of its momentum correction."""
    g = _sheet(8, 8)
    one = np.ones((8, 8))
    e0 = 1.0 / (2.0 * 1.0)              # c_s0 = 1 at gamma = 2: e = 1 / (gamma (gamma - 1))
    f = {"sigma": one, "e": e0 * one, "vr": 0 * one, "vphi": 0 * one}
    _, p = prolong(f, CENT, g, 2, "shearing", "shearing", t=T_FRAC)
    for name, v in (("sigma", 1.0), ("e", e0), ("vr", 0.0), ("vphi", 0.0)):
        assert np.array_equal(p[name], np.full((16, 16), v)), name
    f = {**f, "vr": 0.05 * one, "vphi": -0.03 * one}
    _, p = prolong(f, CENT, g, 2, "shearing", "shearing", t=T_FRAC)
    # the correction is a difference of two sums of 64 and 256 equal terms: a few ulp
    np.testing.assert_allclose(p["vr"], 0.05, rtol=1e-14)
    np.testing.assert_allclose(p["vphi"], -0.03, rtol=1e-14)


def _shearing_wave(grid, t, amp=0.3):
    """Sigma = 1 + amp cos(Kx(t) x + ky y) as exact cell averages, and vx, vy' = amp cos, amp
    sin of the phase at their faces: shearing-periodic (Kx0 = -2 ky, a whole wave number of
    the box), so it crosses x = +-Lx/2 at the fractional shift D smoothly."""
    ky = 2 * math.pi / grid.ly
    kx = -2 * ky + grid.shear * t * ky
    dx, dy = grid.dr_c[grid.i0], grid.dphi
    avg = np.sinc(kx * dx / 2 / math.pi) * np.sinc(ky * dy / 2 / math.pi)
    xc, xf = grid.r_c_active[:, None], grid.r_f[grid.i0:grid.i1][:, None]
    yc, yf = grid.phi_c[None, :], grid.phi_f[:-1][None, :]
    return {"sigma": 1 + amp * avg * np.cos(kx * xc + ky * yc),
            "e": 1 + amp * avg * np.cos(kx * xc + ky * yc),
            "vr": amp * np.cos(kx * xf + ky * yc), "vphi": amp * np.sin(kx * xc + ky * yf)}


def test_a_smooth_shearing_wave_prolongs_to_second_order():
    """The error of the fine fields against the exact wave falls about 4x per doubling (linear
    reconstruction), not 2x (piecewise constant), everywhere and in the rows next to the
    shearing boundary, whose slopes come from the image rows at the fractional shift D."""
    errs = {k: [] for k in ("sigma", "vr", "vphi", "edge")}
    for n in (16, 32, 64):
        g = _sheet(n, n)
        fine, p = prolong(_shearing_wave(g, T_FRAC), CENT, g, 2, "shearing", "shearing",
                          t=T_FRAC)
        exact = _shearing_wave(fine, T_FRAC)
        for k in ("sigma", "vr", "vphi"):
            errs[k].append(np.mean(np.abs(p[k] - exact[k])))
        rows = [0, 1, -2, -1]                           # the children of the two edge rows
        errs["edge"].append(np.mean(np.abs(p["sigma"][rows] - exact["sigma"][rows])))
    errs = {k: np.array(v) for k, v in errs.items()}
    # minmod clips the slopes at the wave's crests (first order on an O(dx) share of the
    # cells: O(dx^2) in the mean); elsewhere the error is second order. A zero slope at the
    # edges would leave the edge rows first order (2x); piecewise constant would be 2x: >3x
    for k, e in errs.items():
        assert np.all(e[:-1] / e[1:] > 3.0), (k, e)
    # and its size at n = 16 (|K| dx = 0.69): below the largest curvature term a linear
    # reconstruction leaves, amp |K|^2 (dx/2)^2 / 2 = amp (|K| dx)^2 / 8 at a cell's edge
    # (measured 0.45 of it)
    ky = 2 * math.pi / 8.0
    kdx = math.hypot(-2 * ky + 1.5 * T_FRAC * ky, ky) * 0.5
    assert errs["sigma"][0] < 0.3 * kdx ** 2 / 8, errs["sigma"]


# -- the regridded run -----------------------------------------------------------------------

def _sim(*words):
    return Simulation(resolve(parse_argv(list(words))))


@pytest.fixture(scope="module")
def turbulent(tmp_path_factory):
    """A noisy cooled self-gravitating 16^2 sheet, 0.6 orbits, a snapshot every 0.2 orbit
    (samples 4 per orbit); the regrid restarts from its snapshot at 0.4 orbit."""
    out = tmp_path_factory.mktemp("regrid_sheet") / "coarse"
    assert main(["problem=sheet", "n=16", "L=8", "orbits=0.6", "noise=0.05", "seed=2",
                 "sg=true", "cooling=true", "beta=3", f"io.dt_out={0.4 * math.pi}",
                 f"outdir={out}"]) == 0
    return out


def test_a_regridded_sheet_runs_on_with_its_own_verdict(turbulent, tmp_path):
    snap = turbulent / "snapshots" / "snap_00002.h5"
    t0 = gridisc.load(snap).time
    same = _sim(f"restart={snap}", f"outdir={tmp_path / 'same'}")
    fine = _sim(f"restart={snap}", f"outdir={tmp_path / 'x'}", "regrid=2")
    assert (fine.cfg.grid.nr, fine.cfg.grid.nphi) == (32, 32)
    # the refined run's first steps (its retry window) count from the regrid's step
    assert fine._first_step() == gridisc.load(snap).step > 0 == same._first_step()
    g = fine.solver.grid
    # the ghosts stand at the snapshot's time: the run's own shearing fill at D(t0)
    for name, a in fine.solver.state.evolved.items():
        assert np.array_equal(a, _ghosted(a[g.active], g, t0)), name
    a, b = same.solver.diagnostics(), fine.solver.diagnostics()
    # the history's own sums over 256 and 1024 cells: round-off, 1e-12 of the mass and
    # energy, and of the y momentum's sum of |terms| (vy' has either sign)
    for key in ("mass", "e_int"):
        assert b[key] == pytest.approx(a[key], rel=1e-12), key
    s = same.solver.state
    scale = np.sum(np.abs(s.active("sigma") * s.active("vphi"))) * 0.5 * 0.5
    assert abs(b["angular_momentum"] - a["angular_momentum"]) < 1e-12 * scale
    for op_a, op_b in zip(same.solver.operators, fine.solver.operators):
        assert op_a.run_state() == op_b.run_state(), op_a.name
    assert main([f"restart={snap}", f"outdir={tmp_path / 'fine'}", "regrid=2"]) == 0
    summary = json.loads((tmp_path / "fine" / "summary.json").read_text())
    assert summary["status"] == "ok"
    last = gridisc.load(tmp_path / "fine")
    assert last["sigma"].shape == (32, 32)
    assert last.time == pytest.approx(2 * math.pi * 0.6, rel=1e-12)
    memo = json.loads(last.attrs["scene_memo"])
    # [t, k, step]: where the refined run's first steps (its retry window) start
    assert memo["regrids"] == [[t0, 2, gridisc.load(snap).step]]
    # the verdict judges the fine grid apart: only its samples, and their resolution (a
    # coarse sample in the set would halve cells_per_h; c_s moves by a few % in 0.2 orbit)
    r, coarse = summary["results"], json.loads((turbulent / "summary.json").read_text())
    n_fine = sum(1 for row in memo["series"] if row[0] > t0)
    assert 1 <= r["n_settled_outputs"] <= n_fine
    assert r["cells_per_h"] > 1.7 * coarse["results"]["cells_per_h"]
    assert r["t_regrid"] == t0
    # the mass against the run's own t = 0 mass (the memo's), not the fine grid's fresh draw
    # of the noise (which was 3.2e-3 off): the round-off of the runs' sums, 1e-12
    assert abs(r["mass_change"]) < 1e-12


def test_a_fragment_bound_before_the_regrid_is_judged_on_the_coarse_grid_too(tmp_path):
    """beta = 1 fragments a 64^2 sheet of 16 H0 (about 0.7-4 cells per H once it cools): its
    first fragment is bound at t = 6.3 and, continued with regrid=2 from t = 10, confirmed on
    the fine grid (12 cells per H). The fragment formed on the coarse grid, so the verdict
    judges that grid's samples from its first binding on too: unresolved, with a
    regrid_fragment_note (before 2026-12-25 it read "fragmented, resolved")."""
    coarse = tmp_path / "c"
    words = ["problem=sheet", "sg=true", "cooling=true", "beta=1", "n=64", "L=16",
             "noise=0.01", "stop_on_fragment=true", "orbits=3", "io.dt_out=2"]
    assert main([*words, f"outdir={coarse}"]) == 0
    c = json.loads((coarse / "summary.json").read_text())["results"]
    assert c["fragmented"] and c["resolved"] is False
    snaps = sorted((coarse / "snapshots").glob("snap_*.h5"))
    snap = next(p for p in snaps if gridisc.load(p).time >= 10.0 - 1e-9)
    t_regrid = gridisc.load(snap).time
    assert c["t_fragment"] < t_regrid            # bound before the snapshot regridded
    fine = tmp_path / "f"
    assert main([f"restart={snap}", "regrid=2", f"outdir={fine}"]) == 0
    r = json.loads((fine / "summary.json").read_text())["results"]
    assert r["fragmented"] and r["t_fragment"] == c["t_fragment"]
    assert r["t_regrid"] == t_regrid
    assert r["cells_per_h"] >= 4               # the fine grid alone would be resolved
    assert r["resolved"] is False and "regrid_fragment_note" in r
    assert "resolution_note" in r


def test_a_fragment_bound_after_the_regrid_is_judged_on_the_fine_grid_alone():
    from gridisc.analysis.fragmentation import fragment_before_regrid
    t = np.array([0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0])
    assert fragment_before_regrid(t, True, 11.0, 10.0) == (None, {})
    assert fragment_before_regrid(t, False, 5.0, 10.0) == (None, {})
    assert fragment_before_regrid(t, True, 5.0, None) == (None, {})
    mask, note = fragment_before_regrid(t, True, 5.0, 10.0)
    # from the last sample at or before t_frag (4) up to the regrid (10)
    assert mask.tolist() == [False, False, True, True, True, True, False]
    assert "regrid_fragment_note" in note


def test_a_blob_regridded_at_a_fractional_shift_keeps_its_mass(tmp_path):
    """The blob on the shearing boundary, restarted at a time whose shift D is no whole number
    of cells (coarse or fine): the refined box has the snapshot's mass, and keeps it to the end,
    to round-off."""
    words = ["problem=sheet", "wave=blob", "amp=0.5", "n=16", "L=8", "orbits=0.2"]
    assert main([*words, f"io.dt_out={0.1 * 2 * math.pi}", f"outdir={tmp_path / 'c'}"]) == 0
    snap = gridisc.load(tmp_path / "c" / "snapshots" / "snap_00001.h5")
    d = boundary_shift(1.5, 8.0, 8.0, snap.time)
    for dy in (0.5, 0.25):                                          # coarse and fine cells
        assert 0.05 < (d / dy) % 1.0 < 0.95, d / dy
    assert main([f"restart={snap.path}", "regrid=2", f"outdir={tmp_path / 'f'}"]) == 0
    h = gridisc.load_history(tmp_path / "f", pandas=False)
    m = np.asarray(h["mass"])
    m_snap = float(np.sum(snap["sigma"])) * 0.5 * 0.5
    assert len(m) > 3 and np.asarray(h["t"])[-1] > snap.time
    # round-off of a sum over 256 to 1024 cells and of ~20 steps of transport: 1e-13
    assert np.max(np.abs(m / m_snap - 1)) < 1e-13
    assert gridisc.load(tmp_path / "f")["sigma"].shape == (32, 32)
