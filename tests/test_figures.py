"""Figures a scientist can read (issue 23, item 8), checked on the matplotlib objects: every
history panel has its own time axis and a y label with its unit, one unit per axis, legends
within the axes' width, log scales for the energies and the heating/cooling rates; profiles
name Toomre's Q and carry units; the polar maps label r with its unit; one time unit per run
across its figures; a study draws only the figures it has data for; a bracketing sweep with no
boundary, or one point, says so, and boundary.csv says when every run was unresolved."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import gridisc

ORBITS = "outer orbits"


def capture(monkeypatch) -> dict:
    """{file name: figure} of every figure saved from now on (the figures of ``plot``, the
    study and the sweep are saved and closed inside; closed figures can still be inspected)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    figs = {}
    save = Figure.savefig

    def savefig(self, fname, *args, **kw):
        figs[Path(str(fname)).name] = self
        return save(self, fname, *args, **kw)
    monkeypatch.setattr(Figure, "savefig", savefig)
    return figs


@pytest.fixture
def captured(monkeypatch):
    return capture(monkeypatch)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny fragmentation run (2D, the scene's time unit, every history column the scene
    and its operators write) and a tiny 1D shock (orbits at r0)."""
    base = tmp_path_factory.mktemp("figure_runs")
    gridisc.run(["problem=fragmentation", "res=16", "orbits=0.2", f"outdir={base / 'frag'}"])
    gridisc.run(["problem=shock", "nr=100", "tmax=0.04", "dt_out=0.01",
                 f"outdir={base / 'shock'}"])
    return base


def plotted(run, out) -> dict:
    """{file name: figure} of ``plot RUN out=OUT``."""
    from gridisc.analysis.run_plots import plot_run
    with pytest.MonkeyPatch.context() as mp:
        figs = capture(mp)
        plot_run(run, out=out)
    return figs


@pytest.fixture(scope="module")
def frag_figs(runs):
    return plotted(runs / "frag", runs / "frag" / "plots")


def renderer(fig):
    """The figure drawn (again) on an Agg canvas: pyplot's close left it a bare one."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def data_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]


def colourbar_label(fig) -> str:
    (cb,) = [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]
    return cb.get_ylabel()


def has_unit(label: str) -> bool:
    return "[" in label and "]" in label or "(dimensionless)" in label


def test_history_panels_have_one_unit_per_axis():
    """'other' mixed a torque (energy units) and accretion rates (mass per time): each panel
    now holds columns of one unit, and the leftovers get one panel per unit."""
    from gridisc.analysis.run_plots import history_panels
    n = np.arange(3.0) + 1
    units = {"torque_sg": "M_star r0^2 t0^-2", "mdot_inner": "M_star t0^-1",
             "mdot_outer": "M_star t0^-1", "e_floor": "M_star r0^2 t0^-2",
             "e_cooled": "M_star r0^2 t0^-2", "e_int": "M_star r0^2 t0^-2",
             "weird_rate": "t0^-1", "weird_length": "r0"}
    h = {"t": n, "step": n, "dt": n, "limiter": np.array(["a"] * 3), "units": units,
         **{k: n for k in units}}
    panels = history_panels(h)
    for title, names in panels:
        assert len({units[k] for k in names}) == 1, (title, names)
    cols = [k for _, names in panels for k in names]
    assert sorted(cols) == sorted(units)                       # none lost, none twice
    # the cumulative floor term belongs with the budget it is part of
    budget = dict(panels)["heating and cooling per interval (mean rate)"]
    assert sorted(budget) == ["e_cooled", "e_floor"]


def test_history_png_is_readable(frag_figs):
    fig = frag_figs["history.png"]
    r = renderer(fig)
    axes = data_axes(fig)
    assert len(axes) >= 6
    titled = {}
    for ax in axes:
        name = ax.get_title(loc="left") or (ax.get_legend().get_title().get_text()
                                            if ax.get_legend() else "")
        titled[name] = ax
        # its own time axis: tick labels and the run's unit, on every panel
        ticks = [t for t in ax.get_xticklabels() if t.get_visible() and t.get_text()]
        assert len(ticks) >= 2, name
        assert ax.get_xlabel() == f"t [{ORBITS}]", name
        assert has_unit(ax.get_ylabel()), (name, ax.get_ylabel())
        leg = ax.get_legend()
        if leg is not None:        # above the axes and no wider than they are (1 px: rounding)
            lb, ab = leg.get_window_extent(r), ax.get_window_extent(r)
            assert lb.x0 >= ab.x0 - 1 and lb.x1 <= ab.x1 + 1, (name, lb, ab)
            assert lb.y0 >= ab.y1 - 1, (name, lb, ab)
        # no offset text ("1e-3") left above the axes, where the legend sits
        assert ax.yaxis.get_offset_text().get_text() == "", name
    # the energies span decades, the first interval of the budget dwarfs the rest: log
    assert titled["energies"].get_yscale() == "log"
    assert titled["heating and cooling per interval (mean rate)"].get_yscale() == "log"
    assert "torque" in titled["self-gravity torque on the disc"].get_ylabel()
    assert "M★ t₀⁻¹" in titled["mass outflow rate through the edges"].get_ylabel()
    assert "other" not in titled      # every column of the scene has its panel


def test_budget_rates_negative_intervals_are_dashed():
    """On a log axis a signed rate (the compression work) cannot show its negative
    intervals as they are: they are drawn dashed as -term, each interval exactly once."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from gridisc.analysis.history_plot import BUDGET, history_figure
    t = np.linspace(0.0, 4.0, 41)
    h = {"t": t, "e_pdv": np.sin(t), "e_cooled": 1e-3 * t,
         "units": {"e_pdv": "M_star r0^2 t0^-2", "e_cooled": "M_star r0^2 t0^-2"}}
    fig = history_figure(plt, h, ("t₀", 1.0))
    (ax,) = [a for a in data_axes(fig) if a.get_legend().get_title().get_text() == BUDGET]
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["e_pdv", "−e_pdv (< 0)", "e_cooled"]
    pos, neg = [np.asarray(s.get_data()[0]) for s in ax.patches[:2]]
    # each interval is in exactly one of the two (the rate is about cos t: negative for
    # pi/2 < t < 3 pi/2, positive elsewhere)
    assert np.all(np.isfinite(pos) ^ np.isfinite(neg))
    assert np.nanmin(pos) > 0 and np.nanmin(neg) > 0
    assert ax.get_yscale() == "log" and "M★ r₀² t₀⁻³" in ax.get_ylabel()
    plt.close(fig)


def test_profiles_png_names_toomre_q_and_has_units(frag_figs):
    fig = frag_figs["profiles.png"]
    axes = data_axes(fig)
    titles = [ax.get_title() for ax in axes]
    (q,) = [ax for ax in axes if "Toomre" in ax.get_title()]
    assert q.get_ylabel() == "Toomre Q (dimensionless)"
    for ax in axes:
        assert ax.get_xlabel() == "r [r₀]", titles
        assert has_unit(ax.get_ylabel()), ax.get_title()
    (sig,) = [ax for ax in axes if ax.get_title().startswith("⟨Σ⟩")]
    assert "[M★ r₀⁻²]" in sig.get_ylabel()
    assert colourbar_label(fig) == f"t [{ORBITS}]"


def test_polar_maps_label_r_with_its_unit(frag_figs):
    for name in ("sigma_maps.png", "sigma_last.png"):
        for ax in data_axes(frag_figs[name]):
            labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
            assert labels and all(lab.endswith(" r₀") for lab in labels), (name, labels)


def test_one_time_unit_per_run(runs, frag_figs, tmp_path):
    """The history's axis, the profiles' colour bar and the maps' titles all give times in
    the run's one unit (the scene's outer orbits; orbits at r0 for the 1D shock)."""
    figs = frag_figs
    said = [ax.get_xlabel() for ax in data_axes(figs["history.png"])]
    said.append(colourbar_label(figs["profiles.png"]))
    said += [ax.get_title().splitlines()[0] for ax in data_axes(figs["sigma_maps.png"])]
    assert all(s.rstrip("]").endswith(ORBITS) for s in said), said
    figs = plotted(runs / "shock", tmp_path)
    said = [ax.get_xlabel() for ax in data_axes(figs["history.png"])]
    said += [colourbar_label(figs["profiles.png"]), colourbar_label(figs["profiles_1d.png"])]
    assert set(said) == {"t [orbits at r₀]"}, said
    for ax in data_axes(figs["profiles_1d.png"]):
        assert ax.get_xlabel() == "r [r₀]" and has_unit(ax.get_ylabel()), ax.get_ylabel()


# ---- the entropy study ------------------------------------------------------------------
def zeus_only_rows():
    rows = []
    for q in (0.5, 1.41):
        for nr in (100, 200):
            rows.append({"problem": "shock", "solver": "zeus", "q": q, "nr": nr,
                         "max_entropy_change": 0.1 * q, "entropy_change_integral": 0.01 * q,
                         "entropy_change_at_r1.125": 0.05 * q, "shock_radius": 1.14,
                         "wall_time_s": 1e-3 * nr, "steps": nr})
    return rows


def test_zeus_only_study_draws_and_lists_what_exists(tmp_path, captured):
    """Without HLLC there is no reference, so no shock work-precision figure: it is neither
    drawn empty nor listed, and a stale one from an earlier run of the study is removed."""
    from gridisc.analysis.plots import entropy_figures
    (tmp_path / "work_precision_shock.png").write_bytes(b"stale")
    paths = entropy_figures(zeus_only_rows(), tmp_path)
    names = [p.name for p in paths]
    assert "work_precision_shock.png" not in names
    assert "fig6_shock_max_vs_q.png" in names and "fig7_shock_max_vs_nr.png" in names
    assert sorted(captured) == sorted(names)             # the ones listed are the ones drawn
    for name, fig in captured.items():
        for ax in fig.axes:        # every axes has a curve with points on it
            assert any(len(ln.get_xdata()) >= 2 for ln in ax.get_lines()), name
    assert sorted(p.name for p in tmp_path.glob("*.png")) == sorted(names)


# ---- the bracketing sweep ---------------------------------------------------------------
def point(outcomes: dict[float, bool], resolved, status="converged", note=""):
    from gridisc.campaign.bracket import Point
    from gridisc.campaign.runner import RunResult, RunSpec
    evals = {}
    for (v, frag), res in zip(outcomes.items(), resolved):
        results = {"fragmented": frag} | ({} if res is None else {"resolved": res})
        evals[v] = RunResult(RunSpec(f"beta{v}", (f"beta={v}",)), "ok", {"results": results},
                             None, "", 1.0)
    vals = sorted(outcomes)
    return Point({}, vals[0], vals[-1], evals, status=status, note=note, rounds=1)


def test_boundary_csv_says_when_every_run_was_unresolved():
    from gridisc.campaign.bracket import boundary_rows
    every = point({2.0: True, 20.0: False}, [False, False])
    some = point({2.0: True, 20.0: False}, [True, False])
    unknown = point({2.0: True, 20.0: False}, [None, None])     # a scene without `resolved`
    rows = boundary_rows([every, some, unknown], "beta", "fragmented")
    assert "every run unresolved" in rows[0]["note"] and "raise the resolution" in rows[0]["note"]
    assert rows[0]["unresolved_runs"] == 2
    assert rows[1]["note"] == "" and rows[1]["unresolved_runs"] == 1
    assert rows[2]["note"] == "" and rows[2]["unresolved_runs"] == ""


def texts(ax) -> str:
    return " ".join(t.get_text() for t in ax.texts) + " " + ax.get_title()


def test_boundary_png_without_a_bracket_says_so(tmp_path, captured):
    """One point, not bracketed, every run unresolved: the figure says there is no boundary,
    why, and what to do; its x axis names the one point instead of numbers around 0."""
    from gridisc.analysis.sweep_plot import boundary_figure
    from gridisc.campaign.bracket import boundary_rows
    p = point({2.0: False, 20.0: False}, [False, False], status="not bracketed",
              note="fragmented is False at every value")
    rows = boundary_rows([p], "beta", "fragmented")
    boundary_figure(rows, "beta", "fragmented", [], "", tmp_path / "boundary.png")
    top, cost = captured["boundary.png"].axes
    said = texts(top)
    assert "no boundary found" in said and "False at every value" in said
    assert "widen the bracket" in said and "every run unresolved" in said
    ticks = [t.get_text() for t in cost.get_xticklabels() if t.get_text()]
    assert len(ticks) == 1 and not any(c.isdigit() for c in ticks[0]), ticks


def test_boundary_png_of_one_converged_point(tmp_path, captured):
    from gridisc.analysis.sweep_plot import boundary_figure
    from gridisc.campaign.bracket import boundary_rows
    p = point({7.0: True, 7.5: False}, [True, True])
    rows = boundary_rows([p], "beta", "fragmented")
    boundary_figure(rows, "beta", "fragmented", [], "", tmp_path / "boundary.png")
    top, cost = captured["boundary.png"].axes
    lo, hi = top.get_ylim()
    assert lo < 7.0 and hi > 7.5 and hi - lo < 1.0      # the bracket fills the panel
    assert "no boundary" not in texts(top) and "unresolved" not in texts(top)
    assert len([t for t in cost.get_xticklabels() if t.get_text()]) == 1


def test_boundary_png_marks_caveats_and_draws_an_inconclusive_bracket(tmp_path, captured):
    """A converged point whose end runs carry caveats gets the red "!" and its legend entry;
    an inconclusive point with the bracket of its last whole round is a cross named by its
    status (not the whole range it searched)."""
    from gridisc.analysis.sweep_plot import boundary_figure
    from gridisc.campaign.bracket import boundary_rows
    p = point({7.0: True, 7.5: False}, [True, True])
    rows = boundary_rows([p], "beta", "fragmented")
    rows[0]["caveats"] = "beta=7.5: not quasi-steady in its settled half"
    boundary_figure(rows, "beta", "fragmented", [], "", tmp_path / "boundary.png")
    top, _ = captured["boundary.png"].axes
    assert "!" in [t.get_text() for t in top.texts]
    assert any("caveats" in t.get_text() for t in top.get_legend().get_texts())
    q = point({2.0: True, 20.0: False}, [True, True], status="inconclusive",
              note="the run at 11 cannot tell")
    rows = boundary_rows([q], "beta", "fragmented")
    assert rows[0]["beta"] == 11.0
    boundary_figure(rows, "beta", "fragmented", [], "", tmp_path / "boundary.png")
    top, _ = captured["boundary.png"].axes
    assert "inconclusive" in texts(top) and "no boundary found" not in texts(top)


def test_a_sheet_is_drawn_on_its_box_not_as_a_disc(tmp_path):
    """A shearing-sheet run's maps are Cartesian (x across, y up, in H0), with Sigma in
    Sigma0; before, the polar map drew its x in [-L/2, L/2] as a radius."""
    from gridisc.analysis.run_plots import run_figures
    from gridisc.cli.main import main
    out = tmp_path / "sheet"
    assert main(["problem=sheet", "noise=0.05", "n=16", "L=4", "orbits=0.1", "cooling=true",
                 f"outdir={out}"]) == 0
    figs = dict(run_figures(out))
    try:
        ax = figs["sigma_last.png"].axes[0]
        assert ax.name == "rectilinear"
        assert ax.get_xlabel() == "x [H₀]" and ax.get_ylabel() == "y [H₀]"
        assert ax.get_xlim() == pytest.approx((-2.0, 2.0))
        assert figs["sigma_last.png"].axes[1].get_ylabel() == "Σ [Σ₀]"
        assert figs["profiles.png"].axes[0].get_xscale() == "linear"
        # and its history in the sheet's units, not the disc's
        assert "sheet units" in figs["history.png"]._suptitle.get_text()
        cols = (out / "history.columns.json").read_text()
        assert "M_star" not in cols and "Sigma0 H0^2" in cols
    finally:
        import matplotlib.pyplot as plt
        for f in figs.values():
            plt.close(f)
