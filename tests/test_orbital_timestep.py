"""The orbital time-step limit (point_mass.omega_dt): cold and coarse discs keep their exact
discrete equilibrium, where the sound-speed CFL alone let Omega dt grow past unity."""
import math

import pytest

ORBIT = 2 * math.pi


@pytest.mark.parametrize("words", [
    ["problem=disc", "h0=0.001", "nr=32", "nphi=64", "transport=orbital_advection"],
    ["problem=disc", "h0=0.001", "nr=32", "nphi=64", "transport=transport_phi"],
    ["problem=disc", "h0=0.002", "nr=128", "nphi=256"],       # the example
], ids=["2d-oa", "2d-phi", "2d-128x256"])
def test_cold_disc_stays_in_equilibrium(run, words):
    s, _ = run(*words, f"tmax={10 * ORBIT}", "io.history_every=100000")
    res = s["results"]
    # round-off accumulating over ~500-5000 steps; without the limit the h0 = 0.002 disc
    # changed by 0.5 (issue 12)
    assert res["max_rel_sigma_change"] < 1e-9
    assert res["max_vr_over_vk"] < 1e-12


def test_cold_ring_1d(run):
    s, _ = run("problem=linear", "amp=0", "cs0=0.001", "nr=200", f"tmax={10 * ORBIT}")
    # 1D: without the limit max |ds/s| reached 187 here; with it, round-off
    assert s["results"]["max_entropy_change"] < 1e-12
    assert s["results"]["max_abs_vr"] < 1e-12
    assert s["limiter_counts"].get("point_mass", 0) > 0.9 * s["steps"]   # the limit binds


def test_limit_value(run):
    s, sim = run("problem=linear", "amp=0", "cs0=0.001", "nr=200", "tmax=1", "omega_dt=0.25")
    dt, limiter = sim.solver.max_dt(0.0, 0)
    # Omega_K at the inner edge r = 0.5 (GM = 1): dt = 0.25 / sqrt(1 / 0.5^3)
    assert limiter == "point_mass" and dt == pytest.approx(0.25 / math.sqrt(8.0), rel=1e-15)
