"""The 1D ZEUS path against exact equilibria, conservation laws, symmetry and the paper's claims."""
import math

import numpy as np
import pytest


def test_linear_equilibrium(run):
    """amp = 0 is an exact discrete equilibrium (uniform P, Keplerian rotation)."""
    summary, sim = run("problem=linear", "amp=0", "nr=1000", "tmax=2.2")
    assert summary["t"] == 2.2
    # the acceptance limits of the issue; round-off growth over ~1000 steps is ~1e-14
    assert summary["results"]["max_entropy_change"] < 1e-10
    assert np.max(np.abs(sim.solver.state["vr"])) < 1e-12


def test_linear_equilibrium_with_a_smoothed_star(run):
    """With point_mass.smoothing = 0.1 the start rotates at the smoothed gravity's circular
    speed (before 2026-12-25 at sqrt(GM / r): max_entropy_change 0.57, |vr| 0.058 by t =
    2.2, for an equilibrium). What is left is the centring's: the star's g at the radial
    faces against the rotation at the centres, O(dr^2) of the smoothing's curvature
    (|vr| 4.8e-8 at nr = 1000: a bound of 1e-6, two decades below a flow anyone would
    read)."""
    summary, sim = run("problem=linear", "amp=0", "nr=1000", "tmax=2.2", "smoothing=0.1")
    assert summary["results"]["max_entropy_change"] < 1e-10
    assert np.max(np.abs(sim.solver.state["vr"])) < 1e-6


@pytest.mark.parametrize("spacing", ["uniform", "log"])
def test_conservation_reflecting(run, spacing):
    """Mass and angular momentum change only through the (closed) boundary faces."""
    summary, sim = run("problem=shock", "nr=200", "tmax=2.2", f"spacing={spacing}",
                       "history_every=1")
    rows = sim_history(summary)
    m = np.array([r["mass"] for r in rows])
    j = np.array([r["angular_momentum"] for r in rows])
    assert len(rows) > 80          # the run really took many steps
    # each step changes a sum of 200 terms by a few ulps; over ~100 steps that stays < 1e-13
    assert np.max(np.abs(m / m[0] - 1)) < 1e-13
    assert np.max(np.abs(j / j[0] - 1)) < 1e-13


def test_conservation_planar(run):
    summary, sim = run("problem=riemann", "case=sod", "inner=reflecting", "outer=reflecting",
                       "nr=200", "tmax=0.5", "history_every=1")
    m = np.array([r["mass"] for r in sim_history(summary)])
    assert np.max(np.abs(m / m[0] - 1)) < 1e-13     # as above


def sim_history(summary):
    import csv
    from pathlib import Path
    with open(Path(summary["outdir"]) / "history.csv") as fh:
        return [{k: float(v) for k, v in r.items() if k != "limiter"} for r in csv.DictReader(fh)]


def test_mirrored_riemann(run):
    """x -> 1 - x, u -> -u maps the solution onto itself mirrored."""
    states = ["problem=riemann", "case=custom", "nr=200", "tmax=0.1"]
    a, sa = run(*states, "rho_l=1", "u_l=0.3", "p_l=1", "rho_r=0.2", "u_r=-0.1", "p_r=0.15",
                "x0=0.4", name="a")
    b, sb = run(*states, "rho_l=0.2", "u_l=0.1", "p_l=0.15", "rho_r=1", "u_r=-0.3", "p_r=1",
                "x0=0.6", name="b")
    ga = sa.solver.grid
    sig_a = sa.solver.state.active("sigma")[:, 0]
    sig_b = sb.solver.state.active("sigma")[:, 0][::-1]
    # face/centre positions of the mirrored grid differ from the original in the last bit, and
    # the step sizes in round-off, so agreement is to ~1e-12, not bitwise
    np.testing.assert_allclose(sig_a, sig_b, rtol=1e-10)
    vr_a = sa.solver.state["vr"][ga.i0:ga.i1 + 1, 0]
    vr_b = sb.solver.state["vr"][ga.i0:ga.i1 + 1, 0][::-1]
    np.testing.assert_allclose(vr_a, -vr_b, rtol=1e-10, atol=1e-12)
    assert np.ptp(sig_a) > 0.5      # the problem really evolved something asymmetric


def test_linear_q0_converges(run):
    """With q = 0 the numerical entropy error falls as nr grows (about as dr, Rice et al.)."""
    err = [run("problem=linear", "q=0", f"nr={n}", name=f"n{n}")[0]["results"]
           ["max_entropy_change"] for n in (100, 300, 1000)]
    assert err[0] > err[1] > err[2]
    # first order predicts a factor 3.3 per factor 3.3 in nr; demand at least 2 so that a
    # scheme degraded to zeroth order (an error that does not fall) fails
    assert err[1] / err[2] > 2.0


def test_shock_q_heating(run):
    """q = 0.5 under-heats the shock compared with q = 1.41 (Rice et al.: about a factor 3)."""
    lo = run("problem=shock", "q=0.5", "nr=1000", name="lo")[0]["results"]
    hi = run("problem=shock", "q=1.41", "nr=1000", name="hi")[0]["results"]
    assert lo["entropy_change_integral"] < hi["entropy_change_integral"]
    # measured ratio ~3.1 at nr = 1000; the paper's claim is "about 3": require > 2
    assert hi["entropy_change_integral"] / lo["entropy_change_integral"] > 2.0
    # both runs put the shock in the same place to within a few cells
    assert abs(lo["shock_radius"] - hi["shock_radius"]) < 0.01


def test_below_q_1_the_shock_heating_depends_on_the_time_step_and_says_so(run):
    """At q = 0.5 the weak viscosity leaves much of the shock's heating to the scheme's own
    dissipation, which grows as the Courant number falls: the integral is 0.0033 at cfl = 0.5
    and 0.0065 at 0.1 (nr = 1000, measured 2026-12-25), while q = 1.41 moves 0.7 %. The
    q < 1 runs say so (timestep_note); q = 1.41 and HLLC do not."""
    r = {(q, c): run("problem=shock", f"q={q}", "nr=1000", f"cfl={c}",
                     name=f"q{q}-c{c}")[0]["results"]
         for q in (0.5, 1.41) for c in (0.5, 0.1)}
    lo = r[(0.5, 0.1)]["entropy_change_integral"] / r[(0.5, 0.5)]["entropy_change_integral"]
    hi = r[(1.41, 0.1)]["entropy_change_integral"] / r[(1.41, 0.5)]["entropy_change_integral"]
    # measured 1.94 and 1.007: a q = 0.5 heating converged in the step would move as
    # little as q = 1.41's; 1.5 and 2 % leave room for both to move a little with the code
    assert lo > 1.5 and abs(hi - 1.0) < 0.02, (lo, hi)
    for c in (0.5, 0.1):
        note = r[(0.5, c)]["timestep_note"]
        assert f"run.cfl (= {c:g} here)" in note and "q = 0.5" in note
        assert "timestep_note" not in r[(1.41, c)]
    ref = run("problem=shock", "solver=hllc", "nr=1000", name="hllc")[0]["results"]
    assert "timestep_note" not in ref


@pytest.mark.parametrize("case", ["sod", "toro1", "toro2", "toro3", "toro4", "toro5"])
def test_zeus_shock_tubes_stable_and_converging(run, case):
    """The hard cases (near vacuum: toro2; pressure ratio 1e5: toro3, toro5 collisions) run
    with the default q and cfl, stay physical, and approach the exact solution."""
    err = []
    for n in (200, 800):
        s, sim = run("problem=riemann", f"case={case}", f"nr={n}", name=f"{case}{n}")
        assert s["status"] == "ok"
        assert np.all(sim.solver.state.active("sigma") > 0)
        assert np.all(sim.solver.state.active("e") > 0)
        err.append(s["results"]["l1_density_avg"])
    # measured ratios 0.39 (sod) to 0.75 (toro5, whose contact and shock stay close): first
    # order at the discontinuities would give ~0.25-0.5; require a clear fall
    assert err[1] < 0.8 * err[0], err


def test_a_weak_shock_is_found_and_its_probes_checked(run):
    """sigma_out = 0.5: a pressure jump of about 1.65, below the old criterion's 2: the shock
    is the front's middle beyond the initial step (about 1.117 at nr = 500; the old measure
    found the rarefaction, 0.977, behind it), and the probes at 1.125 and 1.135, ahead of the
    shock, are said to measure no shocked gas."""
    s, _ = run("problem=shock", "nr=500", "sigma_out=0.5")
    res = s["results"]
    assert 1.10 < res["shock_radius"] < 1.13
    assert res["probes_resolved"] is False
    assert "r = 1.115, 1.125, 1.135" in res["probe_note"]
    s, _ = run("problem=shock", "nr=500", name="default")
    assert s["results"]["probes_resolved"] is True and 1.13 < s["results"]["shock_radius"] < 1.15


def test_a_nearly_acoustic_step_has_its_shock_at_the_sound_front(run):
    """sigma_out = 0.999: the whole pressure jump is 1.4e-3 of p_out, so the shocked shell's
    (about half of it) lay below the foot's fixed 1e-3 threshold, and the "shock" was a level
    in the rarefaction inside r_jump (0.972 before 2026-12-25). The foot now scales with the
    jump: the weak shock runs at the outer sound speed to O(jump) = 1e-3, so it is at
    r_jump + c_out t, within 3 cells (the front's middle on a front smeared over a few
    cells; measured 1.1 cells behind)."""
    s, sim = run("problem=shock", "sigma_out=0.999")
    res, gamma = s["results"], sim.solver.eos.gamma
    c_out = 0.05 * 0.999 ** (0.5 * (gamma - 1.0))        # cs0 = 0.05 at Sigma = 1
    assert res["shock_radius"] == pytest.approx(1.0 + c_out * 2.2, abs=3 * 1e-3)   # dr
    # by t = 12 even a sound wave from r_jump is past the wall (1 + 0.6 > 1.5): leaving
    # through an outflow edge, the weak shock's remains read 1.494 before 2026-12-25; its
    # whole wave is below the edge's fixed 1e-3 check, which now scales with the jump too
    s, _ = run("problem=shock", "sigma_out=0.999", "tmax=12", "boundary.outer=outflow",
               name="gone")
    res = s["results"]
    assert math.isnan(res["shock_radius"]) and "reached the outer edge" in res["shock_note"]
    assert res["probes_resolved"] is False


def test_no_viscosity_lowers_the_entropy_and_says_so(run):
    """q = 0 (no shock capturing): most of the |s - s0| integral is entropy that fell, which
    the signed integral shows (negative) and an entropy_note says; q = 1.41 heats (its signed
    integral within 1 % of the |.| one) and has no note."""
    s, _ = run("problem=shock", "nr=500", "q=0")
    res = s["results"]
    assert res["entropy_change_signed_integral"] < 0 < res["entropy_change_integral"]
    assert res["min_entropy_change"] < -0.01 and "entropy that fell" in res["entropy_note"]
    s, _ = run("problem=shock", "nr=500", "q=1.41", name="av")
    res = s["results"]
    assert res["entropy_change_signed_integral"] == pytest.approx(
        res["entropy_change_integral"], rel=0.01)
    assert "entropy_note" not in res


@pytest.mark.parametrize("case", ["sod", "toro1", "toro2", "toro3", "toro4", "toro5"])
def test_the_riemann_error_says_when_waves_have_left_the_domain(run, case):
    """At its standard end time every case's waves are inside [0, 1]; Sod run on to t = 0.6
    has its rarefaction and shock through both edges, and its l1 error (ten times the
    t = 0.2 one) comes with waves_in_domain false and a note."""
    s, _ = run("problem=riemann", f"case={case}", "nr=100")
    assert s["results"]["waves_in_domain"] is True and "waves_note" not in s["results"]
    if case == "sod":
        late, _ = run("problem=riemann", "case=sod", "nr=100", "tmax=0.6", name="late")
        assert late["results"]["waves_in_domain"] is False
        assert "beyond the grid" in late["results"]["waves_note"]


def test_the_shock_radius_of_a_monotone_profile_and_odd_cases(run):
    """A Sod-like profile with a flat post-shock plateau and then the rarefaction rising to
    the inner state (no maximum behind the shock): the shock is the front at 0.8, not a level
    in the rarefaction (0.33 when the walk went on to the inner state). A uniform gas has no
    wave to leave the Riemann domain; a band inside r_in is the whole disc."""
    from gridisc.scene import loader
    radius = loader.get("shock").module._shock_radius
    r = np.linspace(0.0, 1.0, 401)
    p = np.where(r < 0.3, 1.0, np.where(r < 0.5, 1.0 - (r - 0.3) * 3.5, 0.3))
    p = np.where(r < 0.8, p, 0.1)
    assert radius(r, p, 0.1, 0.5) == pytest.approx(0.8, abs=2.5e-3)
    s, _ = run("problem=riemann", "case=custom", "rho_l=1", "u_l=0", "p_l=1", "rho_r=1",
               "u_r=0", "p_r=1", "tmax=1", "nr=50")
    assert s["results"]["waves_in_domain"] is True
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    resolve(parse_argv(["problem=fragmentation", "r_in=3", "r_out=20"]))   # band_lo 2 < r_in


def test_a_shocked_shell_too_coarse_to_hold_has_no_shock_radius(run):
    """At nr = 50 the shocked shell (r = 1 to 1.14, seven cells) has no plateau: the front
    runs straight into the rarefaction, and the level walk went on to 0.97, ahead of which
    the probes were said to lie (review of 2026-12-25). Now the radius is NaN with a
    shock_note, and the probes unresolved; at nr = 100 the front levels off outside
    r_jump and the radius is the shock's (1.14 at nr = 1000)."""
    s, _ = run("problem=shock", "nr=50", "q=1.41")
    res = s["results"]
    assert math.isnan(res["shock_radius"]) and "not resolved at nr = 50" in res["shock_note"]
    assert res["probes_resolved"] is False
    s, _ = run("problem=shock", "nr=100", "q=1.41", name="fine")
    assert 1.13 < s["results"]["shock_radius"] < 1.15 and "shock_note" not in s["results"]
    # a grid of a few cells, its edge cells inside the step: unresolved, not "a wave has
    # reached the outer edge" (which nr = 5 and 6 read, with the last cell 0.99981 of the
    # undisturbed pressure: inside the 0.1 % of that test; an audit, 2026-12-25)
    for nr in (5, 6):
        for solver in ("zeus", "hllc"):
            note = run("problem=shock", f"nr={nr}", f"solver={solver}",
                       name=f"c{nr}{solver}")[0]["results"]["shock_note"]
            assert f"not resolved at nr = {nr}" in note, note


def test_probes_off_the_grid_are_refused_and_probes_inside_the_step_unresolved(run):
    """A probe outside the grid read the edge cell (2.4e-16 at r = 0.1 on [0.5, 1.5]) and a
    probe inside r_jump read gas the shock never crossed, both as probes_resolved true
    (review of 2026-12-25)."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import ConfigError
    with pytest.raises(ConfigError, match="outside the grid"):
        resolve(parse_argv(["problem=shock", "probe_radii=0.1,1.12"]))
    s, _ = run("problem=shock", "nr=200", "r_jump=1.2", "probe_radii=1.1,1.15")
    res = s["results"]
    assert res["probes_resolved"] is False and "inside the initial step" in res["probe_note"]


def test_probes_between_the_step_and_the_contact_are_unresolved(run):
    """r_jump = 1.07 with sigma_out = 0.01: the strong push carries the contact (the gas first
    inside r_jump) out to about 1.21, past all three default probes, which then sit in gas the
    shock never crossed; before 2026-12-25 only a probe <= r_jump was caught and these were
    called resolved. A probe on the contact's smeared zone is unresolved too, and the default
    set-up stays resolved."""
    s, _ = run("problem=shock", "r_jump=1.07", "sigma_out=0.01")
    res = s["results"]
    assert 1.135 < res["contact_radius"] < res["shock_radius"]
    assert res["probes_resolved"] is False and "inside the contact" in res["probe_note"]
    s, _ = run("problem=shock", "probe_radii=1.0712,1.125", name="smeared")
    res = s["results"]
    assert res["probes_resolved"] is False and "r = 1.0712 lie on the contact's smeared" \
        in res["probe_note"] and "1.125" not in res["probe_note"].split(":")[0]


def test_the_contact_is_where_both_solvers_put_it(run):
    """The contact from the mass coordinate (exact for the mass the scheme conserves) in
    ZEUS and in the HLLC reference agree to 0.5 cell at nr = 1000 (measured 1.0712 and
    1.0711: the contact moves with the flow, which both schemes carry to second order); the
    smeared zone holds it and spans a few to twenty cells (measured 15 and 13)."""
    z, _ = run("problem=shock", name="zeus")
    h, _ = run("problem=shock", "solver=hllc", name="hllc")
    dr = 1.0 / 1000
    rz, rh = z["results"]["contact_radius"], h["results"]["contact_radius"]
    assert abs(rz - rh) < 0.5 * dr and 1.0 < rz < z["results"]["shock_radius"]
    for res in (z["results"], h["results"]):
        assert 6 * dr <= res["contact_width"] < 20 * dr


def test_a_shock_at_the_wall_has_no_radius(run):
    """Run on to t = 12 the shock has reached r = 1.5 (the old measure gave the last cell
    centre, 1.4995, and at t = 20 a reflected wave, 1.439): NaN with a shock_note, and no
    probe is resolved."""
    s, _ = run("problem=shock", "nr=200", "tmax=12")
    res = s["results"]
    assert math.isnan(res["shock_radius"]) and "outer edge" in res["shock_note"]
    assert res["probes_resolved"] is False


def test_the_probes_are_signed(run):
    """q = 0 cools the shocked shell (s below s0 at r = 1.125, measured -0.029 at nr = 1000):
    the probe reads negative, where the |s - s0| probe read +0.029 as if it were heating;
    q = 1.41 reads the same magnitude heating."""
    cold, _ = run("problem=shock", "q=0", name="q0")
    hot, _ = run("problem=shock", "q=1.41", name="q141")
    assert cold["results"]["entropy_change_at_r1.125"] < -0.01
    assert hot["results"]["entropy_change_at_r1.125"] > 0.05


def test_a_weak_shells_contact_zone_stops_at_the_schemes_error(run):
    """sigma_out = 0.5: the shell's |Delta s| is so small that 1 % of it is below the
    scheme's own error inside the contact, and the zone's walk ran deep into the
    rarefaction (0.93 .. 1.119, wider than the shell, at nr = 1000: review of 2026-12-25).
    With the error floor the zone is a few cells (measured 6) inside the shell; at nr = 200,
    where it does reach the shock, contact_width is NaN with a note and no probe is
    resolved."""
    s, _ = run("problem=shock", "sigma_out=0.5")
    res = s["results"]
    assert 0 < res["contact_width"] < 0.5 * (res["shock_radius"] - res["contact_radius"])
    s, _ = run("problem=shock", "nr=200", "sigma_out=0.5", name="coarse")
    res = s["results"]
    assert math.isnan(res["contact_width"]) and "reaches the shock" in res["contact_note"]
    assert res["probes_resolved"] is False and "smeared zone" in res["probe_note"]


def test_the_entropy_note_of_a_run_without_a_viscosity_names_its_solver(run):
    """The note on entropy that fell names ZEUS's q; an HLLC run has no artificial_viscosity
    section, and its note names the solver (before 2026-12-25 the analysis raised an
    AttributeError there). HLLC rarely lowers s by 10 %, so the analysis is called on a
    state whose entropy is made to fall."""
    from gridisc.scene import loader
    shock = loader.get("shock")
    _, sim = run("problem=shock", "solver=hllc", "nr=200", "tmax=0.2")
    sol = sim.solver.solution(sim.t)
    sol.p[sol.r > 1.3] *= 0.5                    # s falls by half outside r = 1.3
    res = shock.module.analyse(sol, sim.params, {})
    assert "solver=hllc" in res["entropy_note"] and "q=" not in res["entropy_note"]


def test_a_shock_without_probes_has_none_to_resolve(run):
    """probe_radii= (none): probes_resolved is None, not a vacuous true (before
    2026-12-25)."""
    s, _ = run("problem=shock", "nr=300", "probe_radii=")
    res = s["results"]
    assert res["probes_resolved"] is None
    assert not [k for k in res if k.startswith("entropy_change_at_r")]


def test_the_linear_pulse_says_when_it_is_not_linear(run):
    # the defaults' pulse (amp 0.2 cs0, t_break 6.1 against t = 2.2; here a short run) gets no
    # note; amp = 2.2 cs0 carries 1.1 cs0 in each wave; a pulse 0.32 cells wide is not held
    ok = run("problem=linear", "nr=200", "tmax=0.05", name="ok")[0]["results"]
    assert "linear_note" not in ok and "pulse_note" not in ok
    fast = run("problem=linear", "nr=200", "tmax=0.05", "amp=0.11", name="fast")[0]["results"]
    assert "1.1 x the sound speed" in fast["linear_note"]
    # a narrow pulse at amp 0.01: w = 1e-5 breaks at t_break = 0.614 (the docstring's
    # formula), before t = 0.7 (3.2 cells over sqrt(w) at nr = 1000: held)
    steep = run("problem=linear", "nr=1000", "tmax=0.7", "width=1e-5",
                name="steep")[0]["results"]
    assert "steepens into shocks at about t = 0.614" in steep["linear_note"]
    assert "pulse_note" not in steep
    thin = run("problem=linear", "nr=10", "tmax=0.05", name="thin")[0]["results"]
    assert "spans 0.32 cells" in thin["pulse_note"]


def test_a_riemann_shock_without_viscosity_is_said(run):
    # toro1 has a right-running shock (p* 0.303 against 0.1 ahead); toro2 two rarefactions
    bare = run("problem=riemann", "case=toro1", "nr=100", "q=0", name="bare")[0]["results"]
    assert "nothing captures it" in bare["shock_note"]
    for words, name in ((("case=toro1",), "q"), (("case=toro2", "q=0"), "rare"),
                        (("case=toro1", "solver=hllc"), "hllc")):
        res = run("problem=riemann", "nr=100", *words, name=name)[0]["results"]
        assert "shock_note" not in res, name
