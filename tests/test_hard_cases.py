"""The stress suite: hard cases stay finite and positive, conserve what they must, and report
the retries (ZEUS) or first-order fallbacks (HLLC) they needed.

Fast by default; the longer versions are marked slow. The rotating-frame matrix (every scene
in a rotating frame gives the inertial answer, or a one-line refusal) is
tests/test_rotating_frame.py; the orbital time-step limit's equilibria for h0 down to 1e-3
are tests/test_orbital_timestep.py.
"""
import numpy as np
import pytest

import gridisc

NOH = ["case=custom", "rho_l=1", "rho_r=1", "u_l=1", "u_r=-1", "p_l=1e-6", "p_r=1e-6",
       "tmax=0.2"]
PRATIO = ["case=custom", "rho_l=1", "rho_r=1", "u_l=0", "u_r=0", "p_l=1", "p_r=1e-10",
          "tmax=0.1"]
RIEMANN = {"toro1": ["case=toro1"], "toro2 (123, near vacuum)": ["case=toro2"],
           "toro3": ["case=toro3"], "toro4": ["case=toro4"], "toro5": ["case=toro5"],
           "noh": NOH, "pressure ratio 1e10": PRATIO}


def inflow(sim, summary):
    """The mass a Riemann problem gains through its two (zero-gradient) ends while the end
    states are undisturbed there: (rho_l u_l - rho_r u_r) t (Noh: 2 t; the 123 problem loses
    0.6; Toro 5's streams bring in 5.4)."""
    (rl, ul, _), (rr, ur, _), _ = sim.problem.module.states(sim.params)
    return (rl * ul - rr * ur) * summary["t"]


# Toro's end times keep the waves inside the domain, but Toro 3's rarefaction head reaches
# x = 0.05 and Toro 4's right shock x = 0.95 at tmax: their numerically spread feet touch the
# boundary cells and move ~1e-7 of the mass through the ends (measured 1.6e-7 at nr = 200);
# everything else is round-off
MASS_TOL = 1e-6


def check(summary, sim, mass_tol, mass_inflow=0.0, ang_tol=None):
    """Finite and positive final fields; the history's mass changed only by the inflow (and
    the angular momentum by at most ang_tol); returns what it needed (retries, fallbacks)."""
    snap = gridisc.load(summary["outdir"])
    for k, a in snap.fields.items():
        assert np.isfinite(a).all(), k
    assert (snap["sigma"] > 0).all() and (snap["e"] >= 0).all()
    h = gridisc.load_history(summary["outdir"], pandas=False)
    m0, m1 = h["mass"][0], h["mass"][-1]
    assert abs(m1 - m0 - mass_inflow) <= mass_tol * m0, (m0, m1, mass_inflow)
    if ang_tol is not None:
        j0, j1 = h["angular_momentum"][0], h["angular_momentum"][-1]
        assert abs(j1 - j0) <= ang_tol * abs(j0), (j0, j1)
    needed = {"retries": summary["retries"],
              "hllc_first_order_fallbacks": summary["results"].get(
                  "hllc_first_order_fallbacks", 0)}
    assert all(isinstance(v, int) and v >= 0 for v in needed.values())
    return needed


@pytest.mark.parametrize("solver", ["zeus", "hllc"])
@pytest.mark.parametrize("name", list(RIEMANN))
def test_riemann_problems(run, name, solver, record_property):
    summary, sim = run("problem=riemann", f"solver={solver}", "nr=200", *RIEMANN[name])
    assert summary["status"] == "ok"
    needed = check(summary, sim, mass_tol=MASS_TOL, mass_inflow=inflow(sim, summary))
    record_property("needed", needed)
    print(name, solver, needed)


@pytest.mark.parametrize("q", [0.0, 0.5, 1.0, 1.41, 2.0, 4.0, 6.0, 8.0, 10.0])
def test_shock_scene_q_range_at_the_default_cfl(run, q, record_property):
    """q = 0 to 10: accepted values work (retrying steps with half dt where needed)."""
    summary, sim = run("problem=shock", "nr=100", f"q={q}")
    assert summary["status"] == "ok"
    assert sim.cfg.run.cfl == 0.5            # the default
    # reflecting walls: mass conserved to round-off; the angular momentum too (the
    # curvature and point-mass terms are radial, transport is conservative)
    needed = check(summary, sim, mass_tol=1e-12, ang_tol=1e-12)
    record_property("needed", needed)
    print("q", q, needed)


@pytest.mark.parametrize("solver", ["zeus", "hllc"])
@pytest.mark.parametrize("cfl", [0.9, 1.0])
def test_high_cfl_on_toro3(run, cfl, solver, record_property):
    summary, sim = run("problem=riemann", "case=toro3", f"solver={solver}", "nr=200",
                       f"cfl={cfl}")
    assert summary["status"] == "ok"
    needed = check(summary, sim, mass_tol=MASS_TOL)
    record_property("needed", needed)
    print("toro3 cfl", cfl, solver, needed)


@pytest.mark.parametrize("transport", ["orbital_advection", "transport_phi"])
def test_mach_300_cold_disc_stays_steady(run, transport):
    """h0 = 1/300: the sound-speed CFL alone would let Omega dt grow past 1; the orbital
    limit keeps the discrete equilibrium (to round-off: 1e-11 relative over a few hundred
    steps of O(1e-16) each)."""
    summary, sim = run("problem=disc", f"h0={1 / 300}", "nr=32", "nphi=64", "tmax=6.3",
                       f"transport={transport}")
    assert summary["status"] == "ok"
    assert summary["results"]["max_rel_sigma_change"] < 1e-11
    check(summary, sim, mass_tol=1e-12, ang_tol=1e-12)


@pytest.mark.slow
def test_a_1000_orbit_disc_stays_steady(run):
    summary, sim = run("problem=disc", "nr=32", "nphi=64", f"tmax={1000 * 2 * np.pi}",
                       "dt_out=1000")
    assert summary["status"] == "ok"
    # round-off accumulating over ~1e5 steps as a random walk: ~1e-13, bound 1e-10
    assert summary["results"]["max_rel_sigma_change"] < 1e-10
    check(summary, sim, mass_tol=1e-11, ang_tol=1e-11)


@pytest.mark.slow
@pytest.mark.parametrize("solver", ["zeus", "hllc"])
@pytest.mark.parametrize("name", list(RIEMANN))
def test_riemann_problems_fine(run, name, solver):
    summary, sim = run("problem=riemann", f"solver={solver}", "nr=2000", *RIEMANN[name])
    check(summary, sim, mass_tol=MASS_TOL, mass_inflow=inflow(sim, summary))


@pytest.mark.slow
@pytest.mark.parametrize("q", [0.0, 1.41, 4.0, 10.0])
def test_shock_scene_q_range_fine(run, q):
    summary, sim = run("problem=shock", "nr=1000", f"q={q}")
    check(summary, sim, mass_tol=1e-11, ang_tol=1e-11)


def _oa_minus_std(tmp_path, nr, isentropic):
    """L1 of Sigma(orbital advection) - Sigma(transport_phi) at t = 1, over the amplitude."""
    from conftest import run_scene
    snaps = []
    for tr in ("orbital_advection", "transport_phi"):
        s, _ = run_scene(tmp_path, "problem=blob", f"nr={nr}", f"nphi={32 * (nr - 1)}",
                         f"isentropic={isentropic}", f"transport={tr}", "blob.width=0.06",
                         name=f"{tr}-{nr}-{isentropic}")
        snaps.append(gridisc.load(s["outdir"]))
    a, b = snaps
    vol = np.diff(a.grid["r_faces"] ** 2)[:, None] * np.ones((1, a["sigma"].shape[1]))
    return np.sum(abs(a["sigma"] - b["sigma"]) * vol) / np.sum(vol) / 0.5


@pytest.mark.slow
def test_orbital_advection_time_error_is_first_order_with_waves(tmp_path):
    """docs/disc_2d.md: the passive-blob difference between the transports converges at
    second order; with waves (isentropic) the longer orbital-advection steps make the
    first-order time error dominate (measured orders 1.98 and 1.05)."""
    passive = np.log2(_oa_minus_std(tmp_path, 33, "false") / _oa_minus_std(tmp_path, 65, "false"))
    waves = np.log2(_oa_minus_std(tmp_path, 65, "true") / _oa_minus_std(tmp_path, 129, "true"))
    assert passive > 1.7            # second order, with the margin of a 2-point estimate
    assert 0.7 < waves < 1.4        # first order, not second
