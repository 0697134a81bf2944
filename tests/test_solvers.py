"""Choosing a solver per run: the same scene, outputs and measures under zeus, hllc and exact."""
import numpy as np
import pytest

import gridisc

# Toro (2009), test 1 (Table 4.1, gamma = 1.4, x0 = 0.5, t = 0.25) and its star state from
# Table 4.2 (p*, u*, rho*_L, rho*_R), printed to 5 decimals: they agree with an exact
# solution to half a unit in the last digit
GAMMA = 1.4
TORO1_LEFT, TORO1_RIGHT, TORO1_T, TORO1_X0 = (1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.25, 0.5
TORO1_STAR = (0.30313, 0.92745, 0.42632, 0.26557)
TABLE = 0.5e-5


def _toro1_waves():
    """Where the waves of test 1 are at t (Toro ch. 4, from the table's star state): the
    left rarefaction's head and tail, the contact, the right shock."""
    (rl, ul, pl), (rr, ur, pr) = TORO1_LEFT, TORO1_RIGHT
    p_s, u_s, _, _ = TORO1_STAR
    a_l, a_r = np.sqrt(GAMMA * pl / rl), np.sqrt(GAMMA * pr / rr)
    a_sl = a_l * (p_s / pl) ** ((GAMMA - 1) / (2 * GAMMA))                 # Toro (4.54)
    s_r = ur + a_r * np.sqrt((GAMMA + 1) / (2 * GAMMA) * p_s / pr +
                             (GAMMA - 1) / (2 * GAMMA))                     # Toro (4.59)
    x0, t = TORO1_X0, TORO1_T
    return x0 + (ul - a_l) * t, x0 + (u_s - a_sl) * t, x0 + u_s * t, x0 + s_r * t


def _plateaux(x, dx):
    """Cell masks of the undisturbed left state, the two star regions and the undisturbed
    right state, each kept two cells clear of the waves that bound it."""
    head, tail, contact, shock = _toro1_waves()
    m = 2 * dx
    return {"left": x < head - m, "star_l": (x > tail + m) & (x < contact - m),
            "star_r": (x > contact + m) & (x < shock - m), "right": x > shock + m}


def test_exact_solver_gives_toro_star_states(run):
    """solver=exact, through the adapter, the snapshot and the scene's analysis: every cell
    of a plateau holds Toro's tabulated state, the undisturbed ones exactly; the reported
    p_star, u_star are the table's; and the centre samples differ from the exact cell
    averages only in the cells a discontinuity crosses, by at most the jump there."""
    nr = 400
    s, _ = run("problem=riemann", "case=toro1", f"nr={nr}", "solver=exact")
    snap = gridisc.load(s["outdir"])
    assert snap.time == TORO1_T and snap.solver == "exact"
    x, dx = snap.grid["r_centres"], 1.0 / nr
    rho, u, p = snap["sigma"][:, 0], snap["vr"][:, 0], (GAMMA - 1) * snap["e"][:, 0]
    regions = _plateaux(x, dx)
    p_s, u_s, rho_sl, rho_sr = TORO1_STAR
    for name, want in (("left", TORO1_LEFT), ("right", TORO1_RIGHT)):
        got = rho[regions[name]], u[regions[name]], p[regions[name]]
        assert all(np.all(g == w) for g, w in zip(got, want)), name       # untouched
    for name, rho_s in (("star_l", rho_sl), ("star_r", rho_sr)):
        mask = regions[name]
        assert mask.sum() > 20, name
        for got, want in ((rho[mask], rho_s), (u[mask], u_s), (p[mask], p_s)):
            assert np.abs(got - want).max() <= TABLE, name
    res = s["results"]
    assert abs(res["p_star"] - p_s) <= TABLE and abs(res["u_star"] - u_s) <= TABLE
    # a centre sample differs from its cell's average by at most the jump of a discontinuity
    # crossing the cell (contact: rho*_L - rho*_R; shock: rho*_R - rho_R), and by
    # O(dx^2 |rho''|) < dx^2 in the smooth fan (and at its two kinks)
    jumps = abs(rho_sl - rho_sr) + abs(rho_sr - TORO1_RIGHT[0])
    assert 0.0 < res["l1_density_avg"] <= jumps * dx + dx ** 2


def test_hllc_and_zeus_converge_to_the_exact_solution(run):
    """L1 distance to the exact cell averages as nr doubles: HLLC (MUSCL-Hancock, second order
    in smooth flow) converges at least as h^(2/3) where the contact smears and as h at the
    shock and the fan, so each doubling must gain more than a factor 2^(1/2); ZEUS must
    converge too, and less sharply than HLLC at every resolution (artificial viscosity
    spreads the contact more). The plateau a solver computes is Toro's rho* to within its
    own L1 error over the plateau's width (mean |rho - rho*| over the plateau cannot exceed
    the L1 sum over the grid)."""
    rho_sl, rho_sr = TORO1_STAR[2:]
    errors = {}
    for solver in ("hllc", "zeus"):
        errors[solver] = []
        for nr in (100, 200, 400, 800):
            s, _ = run("problem=riemann", "case=toro1", f"nr={nr}", f"solver={solver}",
                       name=f"{solver}{nr}")
            l1 = s["results"]["l1_density_avg"]
            errors[solver].append(l1)
            if nr == 400:
                snap = gridisc.load(s["outdir"])
                x, dx = snap.grid["r_centres"], 1.0 / nr
                rho = snap["sigma"][:, 0]
                for name, rho_s in (("star_l", rho_sl), ("star_r", rho_sr)):
                    mask = _plateaux(x, dx)[name]
                    width = mask.sum() * dx
                    assert abs(rho[mask].mean() - rho_s) <= l1 / width + TABLE, (solver, name)
    e = np.array(errors["hllc"])
    assert np.all(e[:-1] / e[1:] > 2 ** 0.5), e
    z = np.array(errors["zeus"])
    assert np.all(z[:-1] > z[1:]), z
    assert np.all(e < z), (e, z)
    # both are first order at the discontinuities: L1 ~ 1e-2 at nr = 100
    assert z[0] < 2e-2


def test_hllc_shock_same_measures(run):
    z, _ = run("problem=shock", "nr=1000", name="z")
    h, sim = run("problem=shock", "solver=hllc", "nr=1000", name="h")
    assert set(z["results"]) <= set(h["results"])
    assert h["results"]["hllc_first_order_fallbacks"] == 0
    # the shock sits in the same place under both solvers to within a few cells (dr = 1e-3)
    assert abs(h["results"]["shock_radius"] - z["results"]["shock_radius"]) < 5e-3
    snap = gridisc.load(h["outdir"])
    assert snap.solver == "hllc" and snap.centring["vr"] == "cell"


def test_hllc_linear_equilibrium_and_order(run):
    s, _ = run("problem=linear", "solver=hllc", "amp=0", "nr=400", name="eq")
    assert s["results"]["max_entropy_change"] < 1e-12      # round-off over ~600 steps
    assert s["results"]["max_abs_vr"] < 1e-12
    e = [run("problem=linear", "solver=hllc", f"nr={n}", name=f"n{n}")[0]["results"]
         ["max_entropy_change"] for n in (100, 200, 400)]
    order = np.log2(e[1] / e[2])
    assert order > 1.5              # second order; measured about 2.1


def test_hllc_restart_bitwise(run):
    full, sf = run("problem=shock", "solver=hllc", "nr=200", "tmax=0.4", "dt_out=0.2",
                   name="full")
    part, sp = run(f"restart={full['snapshots'][1]}", name="part")
    a, b = sf.solver.solver.primitives(), sp.solver.solver.primitives()
    for k in a:
        assert np.array_equal(a[k], b[k]), k


@pytest.mark.parametrize("solver", ["zeus", "hllc", "exact"])
def test_a_named_riemann_case_restarts_and_reruns_its_config(run, tmp_path, solver):
    """A named case's state keys are not given by its restart's snapshot, nor by its own
    config.toml re-run (every key written, at its default): before 2026-12-25 both were
    refused as "rho_l, ... given with case=sod". The restart continues bit for bit."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    full, sf = run("problem=riemann", "case=sod", f"solver={solver}", "nr=100", "dt_out=0.1",
                   name="full")
    part, sp = run(f"restart={full['snapshots'][1]}", name="part")
    assert part["status"] == "ok" and part["t"] == full["t"]
    a, b = sf.solver.fields(), sp.solver.fields()
    for k in a:
        assert np.array_equal(a[k][0], b[k][0]), k
    again = Simulation(resolve(parse_argv([f"config={tmp_path / 'full' / 'config.toml'}",
                                           f"outdir={tmp_path / 'again'}"])))
    assert again.cfg.get("riemann").case == "sod"


def test_hllc_shock_converges(run):
    """The reference itself settles as nr grows: its shock heating changes less and less."""
    vals = [run("problem=shock", "solver=hllc", f"nr={n}", name=f"s{n}")[0]["results"]
            for n in (250, 500, 1000, 2000)]
    integ = [v["entropy_change_integral"] for v in vals]
    radius = [v["shock_radius"] for v in vals]
    d = np.abs(np.diff(integ))
    assert d[2] < d[0]                      # successive changes shrink
    assert abs(integ[3] / integ[2] - 1) < 0.05
    assert abs(radius[3] - radius[2]) < 2e-3


def test_solver_errors(capsys):
    from gridisc.cli.main import main
    for argv, msg in ((["problem=linear", "nphi=8", "solver=hllc"], "1D scenes only"),
                      # (the disc's equilibrium is ZEUS's: HLLC drifted from it, status ok)
                      (["problem=disc", "nphi=1", "solver=hllc"], "cannot run problem disc"),
                      (["problem=shock", "solver=hllc", "q=1"], "solver=hllc does not use it"),
                      (["problem=shock", "solver=zeus", "limiter=mc"], "only with solver=hllc"),
                      (["problem=shock", "solver=hllc", "limiter=superbee"], "is not one of"),
                      (["problem=linear", "solver=exact"], "cannot run problem linear")):
        assert main(argv + ["outdir=/nonexistent/never"]) == 2
        err = capsys.readouterr().err
        assert msg in err and "Traceback" not in err, (argv, err)
