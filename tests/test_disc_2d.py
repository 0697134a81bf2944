"""The 2D polar solver: equilibrium, conservation, orbital advection, symmetry, threads."""
import csv
import math
from pathlib import Path

import numpy as np
import pytest

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation

HERE = Path(__file__).resolve().parent
ORBIT = 2 * math.pi


def history(summary):
    with open(Path(summary["outdir"]) / "history.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("bc", ["reflecting", "fixed", "open"])
def test_steady_disc_5_orbits(run, bc):
    """The fast variant: 32 x 64 for 5 orbits, with the same bounds as the 100-orbit test
    (fixed is the only test of that boundary; open, zero-gradient with no inflow, keeps the
    equilibrium too because vr = 0 at the edges and the ghosts copy the edge cells)."""
    s, sim = run("problem=disc", "nr=32", "nphi=64", f"inner={bc}", f"outer={bc}",
                 f"tmax={5 * ORBIT}", "io.history_every=1000")
    res = s["results"]
    assert s["t"] == pytest.approx(5 * ORBIT)
    assert res["max_rel_sigma_change"] < 1e-10
    assert res["max_vr_over_vk"] < 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("bc", ["reflecting", "fixed"])
def test_steady_disc_100_orbits(run, bc):
    """The power-law disc on a 128 x 256 log grid stays put for 100 orbits at r = 1."""
    s, sim = run("problem=disc", "nr=128", "nphi=256", f"inner={bc}", f"outer={bc}",
                 f"tmax={100 * ORBIT}", "io.history_every=1000")
    res = s["results"]
    assert s["t"] == pytest.approx(100 * ORBIT)
    # the acceptance limits; measured ~5e-13 and ~2e-14 (round-off accumulating
    # over ~20000 steps)
    assert res["max_rel_sigma_change"] < 1e-10
    assert res["max_vr_over_vk"] < 1e-10


@pytest.mark.parametrize("transport", ["orbital_advection", "transport_phi"])
def test_conservation_closed(run, transport):
    """Mass and angular momentum to round-off with reflecting walls, waves running."""
    s, _ = run("problem=blob", "isentropic=true", f"transport={transport}", "nphi=256",
               "tmax=1.0", "history_every=1")
    rows = history(s)
    m = np.array([float(r["mass"]) for r in rows])
    j = np.array([float(r["angular_momentum"]) for r in rows])
    assert len(rows) > 15            # the run took many steps
    # sums over 8000 cells, each step a few ulps: 1e-13 leaves a factor ~100 of margin
    assert np.max(np.abs(m / m[0] - 1)) < 1e-13
    assert np.max(np.abs(j / j[0] - 1)) < 1e-13


def test_orbital_advection_vs_standard(run):
    """Same passive advection within a stated tolerance; >= 5x fewer steps at nphi = 1024."""
    oa, _ = run("problem=blob", "transport=orbital_advection", "nphi=1024", name="oa")
    st, _ = run("problem=blob", "transport=transport_phi", "nphi=1024", name="st")
    assert st["steps"] >= 5 * oa["steps"]          # measured 381 vs 26
    e_oa, e_st = oa["results"]["l1_sigma_error"], st["results"]["l1_sigma_error"]
    # measured 5e-5 and 4.8e-4 (in units of the blob amplitude): van Leer diffusion over 381
    # steps versus 26; both must be accurate to 0.1 % of the amplitude
    assert e_oa < 1e-3 and e_st < 1e-3
    assert e_oa < e_st                            # the exact shift diffuses less
    assert abs(oa["results"]["max_sigma"] - st["results"]["max_sigma"]) < 0.15


def _build(words, tmp_path, name):
    cfg = resolve(parse_argv([*words, f"outdir={tmp_path / name}"]))
    return Simulation(cfg)


@pytest.mark.parametrize("transport", ["orbital_advection", "transport_phi"])
def test_rotation_by_k_cells(tmp_path, transport):
    """Rotating the initial state by k cells in phi rotates the result exactly (bitwise)."""
    words = ["problem=blob", "isentropic=true", f"transport={transport}", "nphi=128",
             "tmax=0.5"]
    a = _build(words, tmp_path, "a")
    b = _build(words, tmp_path, "b")
    k = 37
    for name, arr in b.solver.state.evolved.items():
        arr[...] = np.roll(a.solver.state[name], k, axis=1)
    b.solver.boundaries.hold(b.solver.state.evolved)
    a.run()
    b.run()
    for name, arr in a.solver.state.evolved.items():
        assert np.array_equal(np.roll(arr, k, axis=1), b.solver.state[name]), name


def test_axisymmetric_2d_equals_1d(run):
    """A 1D scene run with nphi > 1 gives the 1D answer (here bit for bit)."""
    one, s1 = run("problem=shock", "nr=200", "tmax=0.5", name="one")
    two, s2 = run("problem=shock", "nr=200", "nphi=8", "tmax=0.5", name="two")
    assert one["steps"] == two["steps"]
    for name, a in s1.solver.state.evolved.items():
        b = s2.solver.state[name]
        for j in range(8):
            np.testing.assert_array_equal(b[:, j], a[:, 0], err_msg=name)


def test_axisymmetric_2d_path_equals_1d(tmp_path, monkeypatch):
    """The full 2D step (azimuthal forces, viscosity, divergence, orbital advection) on
    axisymmetric data gives the 1D answer to round-off when driven with the same time steps
    (on its own it takes its own, shorter steps: the 2D CFL has c_s / (r dphi) terms)."""
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))
    one = _build(["problem=shock", "nr=200"], tmp_path, "one").solver
    two = _build(["problem=shock_oa", "nr=200", "nphi=8"], tmp_path, "two").solver
    assert "orbital_advection" in two.physics
    for step in range(60):
        dt, _ = one.max_dt(0.0, step)
        one.advance(dt, step)
        two.advance(dt, step)
    for name, a in one.state.evolved.items():
        b = two.state[name]
        # different summation order only (ring means, 2D kernels): a few ulps
        np.testing.assert_allclose(b, np.repeat(a, 8, axis=1), rtol=1e-13, atol=1e-15,
                                   err_msg=name)
    assert np.ptp(one.state.active("sigma")) > 0.5        # the shock is there


def _numba_threads() -> int:
    import numba
    return numba.config.NUMBA_NUM_THREADS


@pytest.mark.skipif(_numba_threads() < 2, reason="numba may use one thread here (a one-CPU "
                    "affinity, e.g. taskset -c 1): threads=2 is refused, nothing to compare")
def test_threads_equal_serial(run):
    """Rows run in parallel; each row's arithmetic is unchanged, so the result is bitwise."""
    import numba
    one, s1 = run("problem=blob", "isentropic=true", "nphi=256", "tmax=0.5", "threads=1",
                  name="t1")
    try:
        two, s2 = run("problem=blob", "isentropic=true", "nphi=256", "tmax=0.5", "threads=2",
                      name="t2")
        assert numba.get_num_threads() == 2          # the second run did run two threads
    finally:
        numba.set_num_threads(1)                     # later tests in this process run serial
    for name, a in s1.solver.state.evolved.items():
        assert np.array_equal(a, s2.solver.state[name]), name


def test_wave_damping_relaxes_at_its_rate(tmp_path):
    """In the zones x relaxes to x0 as exp(-R dt / tau) with tau in local orbits of the actual
    point mass; outside them, and on the boundary faces of vr, nothing changes."""
    sim = _build(["problem=disc", "damping=true", "nr=64", "nphi=16", "point_mass.gm=4",
                  "wave_damping.timescale=0.5"], tmp_path, "d")
    op = next(o for o in sim.solver.operators if o.name == "wave_damping")
    st, g = sim.solver.state, sim.solver.grid
    x0, v0 = st["sigma"].copy(), st["vr"].copy()
    st["sigma"][...] = 2 * x0
    st["vr"][...] = v0 + 0.01
    dt = 0.1
    op.apply(st, dt)

    def ramp(r):
        return np.where(r < op.r_in, ((op.r_in - r) / (op.r_in - g.rmin)) ** 2,
                        np.where(r > op.r_out, ((r - op.r_out) / (g.rmax - op.r_out)) ** 2, 0.0))

    def tau(r):
        return 0.5 * 2 * np.pi * np.sqrt(r ** 3 / 4.0)       # GM = 4

    r = g.r_c
    expect = x0 + x0 * np.exp(-ramp(r) * dt / tau(r))[:, None]
    a = g.active
    np.testing.assert_allclose(st["sigma"][a], expect[a], rtol=1e-14)
    middle = (r[a] > op.r_in) & (r[a] < op.r_out)
    assert np.all(st["sigma"][a][middle] == 2 * x0[a][middle])
    assert np.all(st["sigma"][a][~middle] < 2 * x0[a][~middle])
    rf = g.r_f[:-1]
    inner = slice(g.i0 + 1, g.i1)
    np.testing.assert_allclose(st["vr"][inner], (v0 + 0.01 * np.exp(
        -ramp(rf) * dt / tau(rf))[:, None])[inner], rtol=1e-13, atol=1e-16)
    # the boundary faces belong to the boundary conditions
    assert np.all(st["vr"][g.i0] == v0[g.i0] + 0.01)
    assert np.all(st["vr"][g.i1] == v0[g.i1] + 0.01)


def test_indirect_term(tmp_path):
    """An axisymmetric disc does not move the star; a lone blob pulls it toward itself."""
    sim = _build(["problem=disc", "indirect=true", "nr=64", "nphi=64"], tmp_path, "i")
    op = next(o for o in sim.solver.operators if o.name == "indirect_term")
    st, g = sim.solver.state, sim.solver.grid
    integ = sim.solver.integrator
    integ._reset_gravity()              # what the integrator does before the gravity slots
    op.apply(st, 0.0)
    ax, ay = op.last
    mass = np.sum(st.active("sigma") * g.cell_volumes())
    assert math.hypot(ax, ay) < 1e-15 * mass            # cancels to round-off
    st["sigma"][...] = 1e-12
    i, j = g.i0 + 30, 10
    st["sigma"][i, j] = 1.0
    integ._reset_gravity()
    op.apply(st, 0.0)
    m = g.vol_c[i] * g.dphi
    ax, ay = op.last
    np.testing.assert_allclose([ax, ay], m / g.r_c[i] ** 2 * np.array(
        [np.cos(g.phi_c[j]), np.sin(g.phi_c[j])]), rtol=1e-6)   # 1e-12 floor of the rest
    # every cell is pulled opposite to the star's acceleration
    np.testing.assert_allclose(st["gr"][g.i0 + 5, j] - integ.gravity_static["gr"][g.i0 + 5, j],
                               -(ax * np.cos(g.phi_c[j]) + ay * np.sin(g.phi_c[j])))


def test_2d_bad_input(capsys, monkeypatch):
    from gridisc.cli.main import main
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))
    for argv, msg in ((["problem=disc", "nphi=0"], "must be >= 1"),
                      (["problem=disc", "rmin=0"], "log grid needs grid.rmin > 0"),
                      (["problem=disc", "rmin=-1"], "log grid needs grid.rmin > 0"),
                      (["problem=both_transports"], "both claim the azimuthal_transport slot"),
                      (["problem=disc", "wave_damping.timescale=1"], "set disc.damping=true"),
                      (["problem=disc", "cfl=0.8"], "orbital_advection needs run.cfl <= 0.5"),
                      (["problem=disc", "threads=4096"], "exceeds")):
        assert main(argv + ["outdir=/nonexistent/never"]) == 2
        err = capsys.readouterr().err
        assert msg in err and "Traceback" not in err, (argv, err)


def test_rotating_frame(run):
    """In a frame rotating at Omega_f = 1: the disc stays in equilibrium, the blob is carried
    at Omega(r) - Omega_f (exact solution), and the inertial angular momentum is conserved."""
    d, _ = run("problem=disc", "nr=64", "nphi=128", "omega_frame=1", f"tmax={10 * ORBIT}",
               name="disc")
    assert d["results"]["max_rel_sigma_change"] < 1e-10      # as for the inertial frame
    assert d["results"]["max_vr_over_vk"] < 1e-10
    b, _ = run("problem=blob", "omega_frame=1", "nphi=1024", name="blob")
    ref, _ = run("problem=blob", "nphi=1024", name="ref")
    # the corotating blob barely moves, so its error is smaller than the inertial one (5e-5)
    assert b["results"]["l1_sigma_error"] < ref["results"]["l1_sigma_error"]
    w, _ = run("problem=blob", "isentropic=true", "omega_frame=1", "nphi=256",
               "history_every=1", name="waves")
    j = np.array([float(r["angular_momentum"]) for r in history(w)])
    assert np.max(np.abs(j / j[0] - 1)) < 1e-13              # round-off, as without rotation


def test_an_adaptive_softening_off_the_equilibriums_h_is_said(tmp_path, caplog):
    """s = 0.25: c_s / v_K = h0 r^(1/4) is not h0 over the disc, so adapt_every's first
    measure moves the field the equilibrium was built with; the run says so with the h to
    give, and with that h the disc stays in its equilibrium (to round-off: 1e-10 after one
    orbit, where the moved field gave 1e-4 and more)."""
    import logging

    import gridisc
    words = ["problem=disc", "nr=32", "nphi=64", "tmax=6.283", "p=1.5", "s=0.25", "sg=true",
             "sigma0=0.01", "self_gravity.adapt_every=5"]
    with caplog.at_level(logging.WARNING, logger="gridisc"):
        off = gridisc.run([*words, f"outdir={tmp_path / 'off'}"])
    (said,) = [r.getMessage() for r in caplog.records if "re-measures h" in r.getMessage()]
    h = said.split("give self_gravity.h=")[1].split()[0]
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="gridisc"):
        on = gridisc.run([*words, f"self_gravity.h={h}", f"outdir={tmp_path / 'on'}"])
    assert not [r for r in caplog.records if "re-measures h" in r.getMessage()]
    assert on["results"]["max_rel_sigma_change"] < 1e-10
    assert off["results"]["max_rel_sigma_change"] > 1e-4
