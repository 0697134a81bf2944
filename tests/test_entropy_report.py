"""The study report's verdict logic, its markdown and its figures, on synthetic tables built
here (no stored results): a claim holds or fails by the thresholds of entropy_report's one
definition, and is judged only when the table holds the data it needs."""
import re

import pytest

from gridisc.analysis import entropy_report as er
from gridisc.campaign.entropy_study import parse

# converged levels by q (shaped like the measured ones: q = 0.5 a factor ~3.6 low, q >= 1
# rising with q); the runs approach them as 1 + C / nr
LEVEL = {0.0: 0.00146, 0.5: 0.00325, 1.0: 0.0089, 1.41: 0.0102, 2.0: 0.0109, 3.0: 0.0114}
PROBE = {0.0: 0.0275, 0.5: 0.0267, 1.0: 0.0925, 1.41: 0.108, 2.0: 0.117, 3.0: 0.122}
REF_LEVEL, REF_PROBE = 0.0117, 0.126
NRS = (100, 300, 1000, 3000, 10000)


def run_row(problem, solver, q, nr, **measures):
    return {"problem": problem, "solver": solver, "q": q, "nr": nr, "steps": nr,
            "wall_time_s": 1e-5 * nr * (1 + (q or 0) ** 2), "step_time_s": 1e-5 * nr,
            "cell_updates_per_s": 1e7, **measures}


def table(nrs=NRS, qs=tuple(LEVEL), hllc_nrs=NRS + (30000,), order=1.0, conv=5.0,
          level=None, probe=None, problems=("linear", "shock", "riemann")):
    level = {**LEVEL, **(level or {})}
    probe = {**PROBE, **(probe or {})}
    rows = []
    for nr in nrs:
        for q in qs:
            if "linear" in problems:
                rows.append(run_row("linear", "zeus", q, nr, max_entropy_change=0.16 / nr ** order,
                                    entropy_change_integral=0.01 / nr ** order))
            if "shock" in problems:
                f = 1 + conv / nr
                rows.append(run_row("shock", "zeus", q, nr, max_entropy_change=0.2 * f,
                                    entropy_change_integral=level[q] * f,
                                    **{er.PROBE: probe[q] * f}, shock_radius=1.14))
            if "riemann" in problems:
                rows.append(run_row("riemann", "zeus", q, nr, l1_density_avg=0.4 / nr))
    for nr in hllc_nrs:
        if "linear" in problems:
            rows.append(run_row("linear", "hllc", "", nr, max_entropy_change=1.0 / nr ** 2,
                                entropy_change_integral=0.1 / nr ** 2))
        if "shock" in problems:
            rows.append(run_row("shock", "hllc", "", nr, max_entropy_change=0.25,
                                entropy_change_integral=REF_LEVEL * (1 + 5 / nr),
                                **{er.PROBE: REF_PROBE * (1 + 1 / nr)}, shock_radius=1.1428))
    return rows


def verdicts(rows):
    return {v.key: v.holds for v in er.judge(rows)}


FULL = {"linear_first_order": True, "linear_q_irrelevant": True, "q05_underheats": True,
        "q05_underheats_probe": False,          # 4.72 at r = 1.125, as the full study found
        "q_ge_1_converges": True, "q141_entropy": True, "q141_change": False,
        "reference_converged": True}


def test_full_table_verdicts():
    assert verdicts(table()) == FULL
    assert {c.key for c in er.CLAIMS} == set(FULL)       # every claim is exercised


def test_small_tables_are_not_judged():
    none = {k: None for k in FULL}
    assert verdicts([]) == none
    # two coarse nr: nothing can be judged at all (each claim needs finer or more runs)
    assert verdicts(table(nrs=(100, 300), hllc_nrs=(100, 300))) == none
    # the fast test's shape: fine enough for some claims, not for convergence or the reference
    fast = verdicts(table(nrs=(100, 300, 1000), hllc_nrs=(3000,)))
    assert fast == {**FULL, "q_ge_1_converges": None, "reference_converged": None}
    # the brief's small study (HLLC at 100, 300 and 30000): the reference's two finest are a
    # factor 100 apart, which is no convergence test (it was judged "does not hold")
    small = verdicts(table(nrs=(100, 300), hllc_nrs=(100, 300, 30000)))
    assert small["reference_converged"] is None
    assert verdicts(table(hllc_nrs=(3000, 30000)))["reference_converged"] is None
    assert verdicts(table(hllc_nrs=(10000, 30000)))["reference_converged"] is True
    # a q = 1.41 probe its run says measures no shocked gas judges neither probe claim
    rows = table()
    for r in rows:
        if r["problem"] == "shock" and r["solver"] == "zeus" and r["q"] in (0.5, 1.41):
            r["probes_resolved"] = False
    unres = verdicts(rows)
    assert unres["q141_entropy"] is None and unres["q05_underheats_probe"] is None
    # the order is fitted only at nr >= MIN_ORDER_NR: coarser runs are not asymptotic (nr =
    # 10, 30, 100 read "does not hold" before 2026-12-25), and do not count towards it
    assert verdicts(table(nrs=(10, 30, 100)))["linear_first_order"] is None
    assert verdicts(table(nrs=(10, 30, 100, 300, 1000)))["linear_first_order"] is True
    # a study without shock runs judges only the linear claims
    lin = verdicts(table(problems=("linear",)))
    assert lin == {**none, "linear_first_order": True, "linear_q_irrelevant": True}
    for v in er.judge([]):
        assert v.verdict.startswith("not enough data (needs ") and v.verdict.endswith(")")


@pytest.mark.parametrize("key,inside,outside", [
    # each claim flips where its threshold (from entropy_report) says it does
    ("linear_first_order", dict(order=0.5 * sum(er.ORDER_RANGE)),
     dict(order=er.ORDER_RANGE[1] + 0.05)),
    ("q05_underheats", dict(level={0.5: REF_LEVEL / (0.99 * er.UNDERHEAT_RANGE[1])}),
     dict(level={0.5: REF_LEVEL / (1.01 * er.UNDERHEAT_RANGE[1])})),
    ("q05_underheats_probe", dict(probe={0.5: REF_PROBE / (0.5 * sum(er.UNDERHEAT_RANGE))}),
     dict(probe={0.5: REF_PROBE / (1.01 * er.UNDERHEAT_RANGE[1])})),
    ("q_ge_1_converges", dict(conv=0.5 * er.CONVERGED_CHANGE / (1 / 3000 - 1 / 10000)),
     dict(conv=1.5 * er.CONVERGED_CHANGE / (1 / 3000 - 1 / 10000))),
    ("q_ge_1_converges", dict(), dict(level={2.0: LEVEL[3.0] * 1.001})),   # not monotone in q
    ("q141_entropy", dict(probe={1.41: (1 + REF_PROBE) * (1 - 0.9 * er.S_DEFICIT) - 1}),
     dict(probe={1.41: (1 + REF_PROBE) * (1 - 1.1 * er.S_DEFICIT) - 1})),
    ("q141_entropy", dict(), dict(probe={1.41: REF_PROBE * 1.01})),     # over-heating fails
    ("q141_change", dict(level={1.41: REF_LEVEL * (1 - 0.9 * er.DS_CLOSE)}),
     dict(level={1.41: REF_LEVEL * (1 - 1.1 * er.DS_CLOSE)})),
])
def test_thresholds(key, inside, outside):
    # the synthetic runs sit within 1 + C/nr of their levels: at nr = 10000 (C = 5) that is
    # 0.05 %, far inside the 10 % margins used here
    assert er.verdict(table(**inside), key).holds is True
    assert er.verdict(table(**outside), key).holds is False


def test_linear_q_irrelevant_threshold():
    rows = table()
    for r in rows:
        if r["problem"] == "linear" and r["solver"] == "zeus" and r["q"] == 1.0:
            r["max_entropy_change"] *= er.Q_IRRELEVANT_RATIO * 1.01
    assert er.verdict(rows, "linear_q_irrelevant").holds is False


def table_rows_ok(text):
    """Every markdown table row has as many unescaped '|' as its header."""
    rows = [line for line in text.splitlines() if line.startswith("|")]
    assert rows
    count = None
    for line in rows:
        n = len(re.findall(r"(?<!\\)\|", line))
        if line.startswith("| claim") or line.startswith("| q \\ nr"):
            count = n
        assert n == count, line


@pytest.mark.parametrize("kw", [{}, dict(nrs=(100, 300), hllc_nrs=(100,)),
                                dict(problems=("riemann",)), dict(qs=(1.41,))])
def test_report_renders(tmp_path, kw):
    rows = table(**kw)
    words = ["q=0,0.5,1.41", "nr=100,300", "hllc_nr=100", "problems=shock,riemann",
             "solvers=zeus,hllc", "riemann_nr=100", "workers=1", f"outdir={tmp_path}"]
    opts = parse(words)
    text = er.write_report(rows, opts, [], 1.0).read_text()
    table_rows_ok(text)
    assert "\\|Δs/s\\|" in text or "problems=shock,riemann" in text
    # the Regenerate line runs the same study: every list, parsed back, is the one run
    (cmd,) = re.findall(r"Regenerate[^`]*`([^`]*)`", text)
    assert cmd.startswith("python -m gridisc study entropy ")
    assert parse(cmd.split()[5:]) == opts
    for v in er.judge(rows):
        assert v.verdict in text


def test_regenerate_keeps_exact_values(tmp_path):
    opts = parse(["q=0.123456789,1e-7,2", "nr=128", f"outdir={tmp_path / 'a b'}"])
    cmd = er.regenerate_command(opts)
    import shlex
    assert parse(shlex.split(cmd)[5:]) == opts


def test_figures_are_readable():
    from gridisc.analysis.plots import build_figures, layout_problems
    import matplotlib.pyplot as plt
    figs = build_figures(table())
    assert len(figs) == 8
    for name, fig in figs:
        assert layout_problems(fig) == [], name
        for ax in fig.axes:
            curves = [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]
            for a, b in zip(curves, curves[1:]):
                if a.get_color() != "k" and b.get_color() != "k":
                    # neighbours differ in marker and line style, not only in colour
                    assert a.get_marker() != b.get_marker(), name
        if name.startswith("work_precision"):
            texts = [t.get_text() for ax in fig.axes for t in ax.texts]
            assert "100" in texts and "10k" in texts      # every point carries its nr
        plt.close(fig)


def test_neighbouring_styles_differ_in_all_three():
    from gridisc.analysis.plots import style
    st = [style(k, 9, "plasma") for k in range(9)]
    for a, b in zip(st, st[1:]):
        assert a["color"] != b["color"] and a["marker"] != b["marker"] and a["ls"] != b["ls"]


def test_the_study_table_is_written_atomically(tmp_path, monkeypatch):
    """A study whose table.csv cannot be written (a full disk) says so in one line and leaves
    no temporary file, and an earlier table stays as it was."""
    from gridisc.campaign import entropy_study
    from gridisc.errors import OutputError
    from gridisc.io import files
    path = tmp_path / "table.csv"
    entropy_study.write_csv(path, [{"a": 1}])
    before = path.read_text()

    def full(*a, **k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(files.os, "replace", full)
    with pytest.raises(OutputError, match="study entropy: .*rerun the same command"):
        entropy_study.write_csv(path, [{"a": 2}])
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["table.csv"]


def test_a_probe_its_run_calls_unresolved_is_marked_and_left_out():
    """A run whose probe measures no shocked gas (probes_resolved false, as every nr = 100
    run's are at the defaults) shows its probe value in parentheses with a dagger in the report's table, and
    neither the "beyond the paper" sentence nor the figures use it (before 2026-12-25 an
    nr = 100 probe 25 % off made the sentence, and was plotted as any other)."""
    from gridisc.analysis.plots import usable
    rows = table(nrs=(100, 1000))
    for r in rows:
        if r["problem"] == "shock" and r["nr"] == 100:
            r["probes_resolved"] = False
            if r["solver"] == "zeus" and r["q"] == 1.41:
                r[er.PROBE] *= 1.25                     # far off, as unresolved probes read
    md = er._grid_table(rows, "shock", er.PROBE, sorted(LEVEL), [100, 1000])
    assert md.count("†") == len(LEVEL) + 1 + 1          # each q's cell, HLLC's, the footnote
    assert "(0.108" not in md and "probe_resolved_at_r" in md
    (sentence,) = [b for b in er.beyond(rows) if b.startswith("The grid maximum")]
    assert "r = 1.125 is left out: at nr = 100" in sentence and "by 25" not in sentence
    # a probe resolved on its own while another of its run's is not (probes_resolved
    # false): kept
    one = {er.PROBE: 0.1, "probes_resolved": False, "probe_resolved_at_r1.125": True}
    assert usable(one, er.PROBE)
    assert not usable({**one, "probe_resolved_at_r1.125": False}, er.PROBE)
    # a study without that probe: the sentence does not blame its resolution
    bare = [{k: v for k, v in r.items() if k != er.PROBE} for r in rows]
    (sentence,) = [b for b in er.beyond(bare) if b.startswith("The grid maximum")]
    assert "left out" not in sentence and "than the integral" in sentence
    resolved = [r for r in rows if r["problem"] == "shock" and r["nr"] == 1000][0]
    assert usable(resolved, er.PROBE)
    assert not usable({er.PROBE: 0.1, "probes_resolved": False}, er.PROBE)
    assert usable({"entropy_change_integral": 0.1, "probes_resolved": False},
                  "entropy_change_integral")           # only the probes are the shell's
    md = er._grid_table(rows, "shock", er.INTEGRAL, sorted(LEVEL), [100, 1000])
    assert "†" not in md


def test_a_run_that_says_its_measures_are_not_the_tests_is_marked():
    """A run with a pulse_note (a pulse under two cells: nr = 5 printed a linear max of
    3.8e-13, as if perfect) or a shock_note has its values marked ‡, with the note named
    below the table; runs without one are not marked (before 2026-12-25 only unresolved
    probes were)."""
    rows = table(nrs=(100, 1000))
    for r in rows:
        if r["nr"] == 100 and r["problem"] in ("linear", "shock"):
            r["pulse_note" if r["problem"] == "linear" else "shock_note"] = "said"
    lin = er._grid_table(rows, "linear", "max_entropy_change", sorted(LEVEL), [100, 1000])
    # each q's cell at nr = 100, HLLC's, and the footnote's
    assert lin.count("‡") == len(LEVEL) + 1 + 1 and "`pulse_note`" in lin
    assert "`shock_note`" not in lin
    sh = er._grid_table(rows, "shock", er.INTEGRAL, sorted(LEVEL), [100, 1000])
    assert sh.count("‡") == len(LEVEL) + 1 + 1 and "`shock_note`" in sh
    clean = er._grid_table(table(nrs=(100, 1000)), "shock", er.INTEGRAL, sorted(LEVEL),
                           [100, 1000])
    assert "‡" not in clean


def test_the_shock_radius_table_keeps_five_figures():
    """The radius's q dependence lies in its fourth and fifth figures (1.1357 at q = 0,
    1.1428 HLLC): at three every cell read 1.14 (an audit, 2026-12-25)."""
    rows = [run_row("shock", "zeus", 0.0, 1000, shock_radius=1.13571),
            run_row("shock", "zeus", 0.75, 1000, shock_radius=1.13998),
            run_row("shock", "hllc", None, 1000, shock_radius=1.14283)]
    md = er._grid_table(rows, "shock", "shock_radius", [0.0, 0.75], [1000])
    # trailing zeros kept: 1.1400, not 1.14 (a review found %g dropping them)
    assert "1.1357" in md and "1.1428" in md and "| 1.1400 |" in md


def test_report_times_keep_three_figures():
    # a small study's runs add up to 0.143 s: not "0 s" (before 2026-12-25); long ones whole
    assert er._secs(0.143) == "0.143" and er._secs(0.0129) == "0.0129"
    assert er._secs(29.4) == "29.4" and er._secs(187.6) == "188"


def test_a_relative_error_axis_has_no_unit():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from gridisc.analysis import plots
    rows = [{"problem": "shock", "solver": "zeus", "q": 1.41, "nr": n, "wall_time_s": 0.1 * n,
             "entropy_change_integral": 0.9 + 1e-3 * n} for n in (1, 3)]
    fig, ax = plt.subplots()
    plots._work_precision(ax, rows, "shock", "entropy_change_integral", 1.0, "t")
    assert ax.get_ylabel() == "relative error of ∫|Δs/s| dr", ax.get_ylabel()
    plt.close(fig)
