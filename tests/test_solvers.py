"""Choosing a solver per run: the same scene, outputs and measures under zeus, hllc and exact."""
import numpy as np
import pytest

import gridisc


def test_riemann_reports_exact_star_and_l1_under_every_solver(run):
    out = {}
    for solver in ("zeus", "hllc", "exact"):
        s, _ = run("problem=riemann", "case=toro1", "nr=200", f"solver={solver}", name=solver)
        out[solver] = s["results"]
        # Toro Table 4.2, test 1
        assert s["results"]["p_star"] == pytest.approx(0.30313, rel=1e-5)
        assert s["results"]["u_star"] == pytest.approx(0.92745, rel=1e-5)
    assert out["exact"]["l1_density"] == 0.0               # sampled where it is compared
    # exact cell averages vs centre samples differ only in the cells a wave crosses
    assert out["exact"]["l1_density_avg"] < 2e-3
    # both solvers are first order at discontinuities: L1 ~ 1e-2 at nr = 200; HLLC resolves
    # the contact more sharply than ZEUS with artificial viscosity
    for solver in ("zeus", "hllc"):
        assert out[solver]["l1_density_avg"] < 2e-2
    assert out["hllc"]["l1_density_avg"] < out["zeus"]["l1_density_avg"]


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
    for argv, msg in ((["problem=disc", "solver=hllc"], "1D scenes only"),
                      (["problem=shock", "solver=hllc", "q=1"], "solver=hllc does not use it"),
                      (["problem=shock", "solver=zeus", "limiter=mc"], "only with solver=hllc"),
                      (["problem=shock", "solver=hllc", "limiter=superbee"], "is not one of"),
                      (["problem=linear", "solver=exact"], "cannot run problem linear")):
        assert main(argv + ["outdir=/nonexistent/never"]) == 2
        err = capsys.readouterr().err
        assert msg in err and "Traceback" not in err, (argv, err)
