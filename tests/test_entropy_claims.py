"""Rice et al. (2014) Sect. 4 claims as assertions, on gridisc's measured numbers.

Fast versions (nr <= 1000; the HLLC reference at 3000) run by default; the full versions
(nr up to 10000, HLLC at 30000) are marked slow. Where gridisc's numbers differ from the paper's
wording, the test encodes what was found and why (docs/entropy_study.md):
the ZEUS internal-energy scheme with von Neumann-Richtmyer viscosity converges to a shock
heating that depends on q and lies a little below the exact one; at q = 1.41 the post-shock
entropy s is ~2 % low, which is ~13 % of the entropy *change*.
"""
import pytest

from gridisc.analysis.entropy_report import INTEGRAL, PROBE, verdict
from gridisc.campaign.entropy_study import parse, plan, run_all, table_rows
from gridisc.analysis.plots import select


def study(tmp_path_factory, **kw):
    words = [f"{k}={v}" for k, v in kw.items()]
    opts = parse(words + ["workers=1", f"outdir={tmp_path_factory.mktemp('study')}"])
    return table_rows(run_all(opts, plan(opts), log=lambda m: None))


def value(rows, measure, **kw):
    (r,) = select(rows, **kw)
    return r[measure]


def holds(rows, key):
    v = verdict(rows, key)
    assert v.holds is True, (v.verdict, v.evidence)


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    lin = study(tmp_path_factory, problems="linear", q="0,0.5,1", nr="100,300,1000",
                solvers="zeus")
    sh = study(tmp_path_factory, problems="shock", q="0.5,1,1.41,2,3", nr="300,1000",
               hllc_nr="3000")
    return lin + sh


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    return study(tmp_path_factory, problems="linear,shock")


def shortfall_shrinks_with_q(rows, nr):
    """The heating converges on the exact one as q grows: q = 3 is closer than q = 1.41."""
    ref = value(rows, PROBE, problem="shock", solver="hllc",
                nr=max(r["nr"] for r in select(rows, problem="shock", solver="hllc")))
    z, z3 = (value(rows, PROBE, problem="shock", q=q, nr=nr) for q in (1.41, 3.0))
    assert abs(z3 - ref) < abs(z - ref)


def levels_rise_with_q(rows, nr):
    """More viscosity, more heating: monotone in q (no threshold)."""
    levels = [value(rows, INTEGRAL, problem="shock", q=q, nr=nr) for q in (1.0, 1.41, 2.0, 3.0)]
    assert all(x < y for x, y in zip(levels, levels[1:]))


def test_fast_linear_first_order(fast):
    holds(fast, "linear_first_order")


def test_fast_linear_q_irrelevant(fast):
    holds(fast, "linear_q_irrelevant")


def test_fast_q05_underheats(fast):
    holds(fast, "q05_underheats")


def test_fast_q_ge_1_converges(fast):
    # 300 -> 1000 is too coarse to judge convergence (the report needs a finest nr >= 3000),
    # so the report says so; what the fast runs do show is the ordering in q
    assert verdict(fast, "q_ge_1_converges").holds is None
    levels_rise_with_q(fast, 1000)


def test_fast_q141_close(fast):
    holds(fast, "q141_entropy")
    shortfall_shrinks_with_q(fast, 1000)


@pytest.mark.slow
def test_full_claims(full):
    for key in ("linear_first_order", "linear_q_irrelevant", "q05_underheats",
                "q_ge_1_converges", "q141_entropy", "reference_converged"):
        holds(full, key)
    # what was found (docs/entropy_study.md): the entropy *change* at q = 1.41 is 13 % short
    assert verdict(full, "q141_change").holds is False
    # and at r = 1.125 q = 0.5 under-heats by 4.7, more than "about 3"
    assert verdict(full, "q05_underheats_probe").holds is False
    shortfall_shrinks_with_q(full, 10000)


def test_every_row_carries_its_retries_and_code_version(fast):
    """table.csv's rows say how many time steps each run retried and which code ran it
    (every output carries its version; the table had neither before 2026-12-25)."""
    from gridisc.version import code_version
    assert fast and all(r["gridisc_version"] == code_version() and r["retries"] == 0
                        for r in fast)
