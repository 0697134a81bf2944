"""Figures of the studies (the only matplotlib user; imported lazily, Agg backend).

Every curve is told apart by colour, marker and line style together (nearby q differ in all
three); every reference line has its own legend entry; legends sit outside the axes, so they
never cover data; tick labels that would overlap are thinned (:func:`layout_problems` checks
all of this, and the tests run it on every figure); work-precision points carry their nr.
"""
from __future__ import annotations

from pathlib import Path

SHOCK_MEASURES = ("max_entropy_change", "entropy_change_integral",
                  "entropy_change_at_r1.125", "shock_radius")
LABELS = {"max_entropy_change": "max |Δs/s|", "entropy_change_integral": "∫|Δs/s| dr [r₀]",
          "entropy_change_at_r1.125": "Δs/s at r = 1.125 r₀",
          "shock_radius": "shock radius [r₀]", "l1_density_avg": "L1 density error vs exact"}
MARKERS = ("o", "s", "^", "v", "D", "P", "X", "<", ">", "h")
LINESTYLES = ("-", "--", "-.", (0, (5, 1, 1, 1, 1, 1)), (0, (8, 2)))
REF = {"color": "k", "lw": 1.5}          # the reference (HLLC at its finest nr): solid black


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def select(rows, **kw):
    return [r for r in rows if all(r.get(k) == v for k, v in kw.items())]


def usable(r, measure) -> bool:
    """Whether row ``r`` has ``measure`` to show: present, and for a probe of the shocked
    shell (``entropy_change_at_r<rp>``) one its run says measures shocked gas (its
    ``probe_resolved_at_r<rp>``, or for a run before that key ``probes_resolved``, not false:
    a probe outside the shell reads unshocked gas; before 2026-12-25 the figures and the
    report used such values as any other)."""
    if measure not in r:
        return False
    if not measure.startswith("entropy_change_at_r"):
        return True
    own = r.get("probe_resolved_at_r" + measure[len("entropy_change_at_r"):])
    return own is not False if own is not None else r.get("probes_resolved") is not False


def reference(rows, problem, measure):
    """(value, nr) of the HLLC run at the highest nr, or (None, None)."""
    h = sorted(select(rows, problem=problem, solver="hllc"), key=lambda r: r["nr"])
    h = [r for r in h if usable(r, measure)]
    return (h[-1][measure], h[-1]["nr"]) if h else (None, None)


def style(k: int, n: int, cmap: str) -> dict:
    """Colour, marker and line style of series k of n: neighbours differ in all three."""
    c = _plt().get_cmap(cmap)(0.9 * k / max(n - 1, 1))
    return {"color": c, "marker": MARKERS[k % len(MARKERS)],
            "ls": LINESTYLES[k % len(LINESTYLES)], "ms": 4.5, "lw": 1.3}


def _nr_label(nr: int) -> str:
    return f"{nr // 1000}k" if nr >= 1000 and nr % 1000 == 0 else str(nr)


def _logscale(ax, axis, values):
    if values and all(v > 0 for v in values):
        (ax.set_yscale if axis == "y" else ax.set_xscale)("log")


def _vs_q(ax, rows, problem, measure, hllc_lines=True, log=True):
    """One curve per nr against q; HLLC at each nr dotted in that colour, and the reference
    (HLLC at its finest nr) solid black."""
    nrs = sorted({r["nr"] for r in select(rows, problem=problem, solver="zeus")})
    vals = []
    for k, nr in enumerate(nrs):
        pts = sorted((r["q"], r[measure]) for r in select(rows, problem=problem, solver="zeus",
                                                          nr=nr) if usable(r, measure))
        if not pts:
            continue
        st = style(k, len(nrs), "viridis")
        ax.plot(*zip(*pts), label=f"ZEUS nr={nr}", **st)
        vals += [p[1] for p in pts]
        h = select(rows, problem=problem, solver="hllc", nr=nr)
        ref_nr = reference(rows, problem, measure)[1]
        if hllc_lines and h and measure in h[0] and nr != ref_nr:
            ax.axhline(h[0][measure], color=st["color"], ls=":", lw=1.2,
                       label=f"HLLC nr={nr} (dotted)")
            vals.append(h[0][measure])
    ref, rnr = reference(rows, problem, measure)
    if hllc_lines and ref is not None:
        ax.axhline(ref, label=f"HLLC nr={rnr} (reference)", **REF)
        vals.append(ref)
    ax.set_xlabel("q")
    ax.set_ylabel(LABELS.get(measure, measure))
    if log:
        _logscale(ax, "y", vals)


def _vs_nr(ax, rows, problem, measure, log=True):
    qs = sorted({r["q"] for r in select(rows, problem=problem, solver="zeus")})
    vals = []
    for k, q in enumerate(qs):
        pts = sorted((r["nr"], r[measure]) for r in select(rows, problem=problem, solver="zeus",
                                                           q=q) if usable(r, measure))
        if pts:
            ax.plot(*zip(*pts), label=f"ZEUS q={q:g}", **style(k, len(qs), "plasma"))
            vals += [p[1] for p in pts]
    h = sorted((r["nr"], r[measure]) for r in select(rows, problem=problem, solver="hllc")
               if usable(r, measure))
    if h:
        ax.plot(*zip(*h), "ks--", label="HLLC", ms=5)
        vals += [p[1] for p in h]
    ax.set_xscale("log")
    if log:
        _logscale(ax, "y", vals)
    ax.set_xlabel("nr")
    ax.set_ylabel(LABELS.get(measure, measure))


def _err(r, measure, ref_value):
    return abs(r[measure] - ref_value) / abs(ref_value) if ref_value else r[measure]


def _work_precision(ax, rows, problem, measure, ref_value, title):
    """Error against wall time, one curve per solver and q; each point labelled by its nr."""
    qs = sorted({r["q"] for r in select(rows, problem=problem, solver="zeus")})
    series = []
    for k, q in enumerate(qs):
        pts = sorted((r["wall_time_s"], _err(r, measure, ref_value), r["nr"])
                     for r in select(rows, problem=problem, solver="zeus", q=q)
                     if usable(r, measure))
        if pts:
            series.append((pts, f"ZEUS q={q:g}", style(k, len(qs), "plasma")))
    h = sorted((r["wall_time_s"], _err(r, measure, ref_value), r["nr"])
               for r in select(rows, problem=problem, solver="hllc") if usable(r, measure))
    if ref_value:      # the reference run itself has zero error by definition: drop it
        h = [p for p in h if p[1] > 0]
    if h:
        series.append((h, "HLLC", {"color": "k", "marker": "s", "ls": "--", "ms": 5}))
    for pts, label, st in series:
        x, y = [p[0] for p in pts], [p[1] for p in pts]
        ax.plot(x, y, label=label, **st)
        for xi, yi, nr in pts:
            ax.annotate(_nr_label(nr), (xi, yi), xytext=(2, 2), textcoords="offset points",
                        fontsize=5.5, color=st["color"], alpha=0.9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per run [s] (compilation excluded, outputs included)")
    label = LABELS.get(measure, measure)
    # a relative error has no unit, whatever its measure's (before 2026-12-25 the axis read
    # "relative error of ∫|Δs/s| dr [r₀]")
    ax.set_ylabel(f"relative error of {label.split(' [')[0]}" if ref_value else label)
    ax.set_title(title + " (labels: nr)", fontsize=9)


def _legend_outside(fig, ax, ncol=1):
    """The legend of ``ax`` to the right of the axes (it never covers data)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0, fontsize=7, ncol=ncol, frameon=False)


def _thin_ticks(fig) -> None:
    """Hide every other tick label on any axis whose labels overlap, until none do."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for _ in range(4):
                labels = [t for t in axis.get_ticklabels(which="both")
                          if t.get_visible() and t.get_text()]
                boxes = [t.get_window_extent(r) for t in labels]
                if not any(a.overlaps(b) for a, b in zip(boxes, boxes[1:])):
                    break
                for t in labels[1::2]:
                    t.set_visible(False)
                fig.canvas.draw()


def layout_problems(fig) -> list[str]:
    """What a reader would trip over: overlapping tick labels, a legend over an axes' data
    area, an unlabelled horizontal reference line."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    out = []
    for n, ax in enumerate(fig.axes):
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            boxes = sorted((t.get_window_extent(r) for t in axis.get_ticklabels(which="both")
                            if t.get_visible() and t.get_text()),
                           key=lambda b: b.x0 if name == "x" else b.y0)
            if any(a.overlaps(b) for a, b in zip(boxes, boxes[1:])):
                out.append(f"axes {n}: {name} tick labels overlap")
        for line in ax.get_lines():
            xd = line.get_xdata()
            if len(xd) == 2 and line.get_label().startswith("_"):
                out.append(f"axes {n}: a reference line without a legend entry")
        for other in fig.axes:
            leg = other.get_legend()
            if leg is not None and leg.get_window_extent(r).overlaps(ax.get_window_extent(r)):
                out.append(f"axes {n}: a legend covers the data area")
    return out


def _has(rows, problem, measure, solver=None) -> bool:
    """Whether any row of ``problem`` (of ``solver``, if given) has ``measure``."""
    return any(usable(r, measure) for r in select(rows, problem=problem)
               if solver is None or r["solver"] == solver)


def _wp_shock_panels(rows) -> list[tuple[str, float, int]]:
    """(measure, reference value, its nr) of each shock work-precision panel that has
    something to show: a reference (HLLC at its finest nr, non-zero) and a run other than it."""
    out = []
    for m in ("entropy_change_integral", "entropy_change_at_r1.125"):
        ref, rnr = reference(rows, "shock", m)
        if ref and any(usable(r, m) and (r["solver"] != "hllc" or r["nr"] != rnr)
                       for r in select(rows, problem="shock")):
            out.append((m, ref, rnr))
    return out


# every figure the study can draw, in the order of the report
FIGURE_NAMES = ("fig5_linear_max_vs_q.png", "linear_integral_vs_q_and_max_vs_nr.png",
                "fig6_shock_max_vs_q.png", "fig7_shock_max_vs_nr.png",
                "shock_converging_measures_vs_q.png", "shock_converging_measures_vs_nr.png",
                "work_precision_shock.png", "work_precision_riemann.png")


def build_figures(rows) -> list[tuple[str, object]]:
    """(file name, figure) of every figure the rows can make: a figure is drawn only where it
    has data (a curve against q needs ZEUS runs, a work-precision panel of the shock needs
    the HLLC reference and a run to compare with it), so none is listed empty."""
    plt = _plt()
    made = []
    if _has(rows, "linear", "max_entropy_change", "zeus"):
        fig, ax = plt.subplots(figsize=(7.2, 4))
        _vs_q(ax, rows, "linear", "max_entropy_change")
        ax.set_title("linear (cf. Rice et al. Fig. 5)", fontsize=9)
        _legend_outside(fig, ax)
        made.append(("fig5_linear_max_vs_q.png", fig))
        fig, axs = plt.subplots(1, 2, figsize=(13, 4))
        _vs_q(axs[0], rows, "linear", "entropy_change_integral")
        _legend_outside(fig, axs[0])
        _vs_nr(axs[1], rows, "linear", "max_entropy_change")
        _legend_outside(fig, axs[1])
        made.append(("linear_integral_vs_q_and_max_vs_nr.png", fig))
    if _has(rows, "shock", "max_entropy_change", "zeus"):
        fig, ax = plt.subplots(figsize=(7.2, 4))
        _vs_q(ax, rows, "shock", "max_entropy_change")
        ax.set_title("shock (cf. Rice et al. Fig. 6)", fontsize=9)
        _legend_outside(fig, ax)
        made.append(("fig6_shock_max_vs_q.png", fig))
    if _has(rows, "shock", "max_entropy_change"):
        fig, ax = plt.subplots(figsize=(7.2, 4))
        _vs_nr(ax, rows, "shock", "max_entropy_change")
        ax.set_title("shock (cf. Rice et al. Fig. 7)", fontsize=9)
        _legend_outside(fig, ax)
        made.append(("fig7_shock_max_vs_nr.png", fig))
    for name, fn, solver in (("shock_converging_measures_vs_q.png", _vs_q, "zeus"),
                             ("shock_converging_measures_vs_nr.png", _vs_nr, None)):
        if not _has(rows, "shock", SHOCK_MEASURES[1], solver):
            continue
        fig, axs = plt.subplots(1, 3, figsize=(16, 4))
        for ax, m in zip(axs, SHOCK_MEASURES[1:]):
            fn(ax, rows, "shock", m, log=m != "shock_radius")
            if m == "shock_radius":        # plain numbers, not an offset
                ax.ticklabel_format(axis="y", useOffset=False)
        _legend_outside(fig, axs[-1])        # the panels share their series
        made.append((name, fig))
    wp = _wp_shock_panels(rows)
    if wp:
        fig, axs = plt.subplots(1, len(wp), figsize=(6.5 * len(wp), 4.6), squeeze=False)
        for ax, (m, ref, rnr) in zip(axs[0], wp):
            _work_precision(ax, rows, "shock", m, ref, f"shock: error vs HLLC nr={rnr}")
        _legend_outside(fig, axs[0][-1])
        made.append(("work_precision_shock.png", fig))
    if _has(rows, "riemann", "l1_density_avg"):
        fig, ax = plt.subplots(figsize=(7.5, 4.6))
        _work_precision(ax, rows, "riemann", "l1_density_avg", None,
                        "Sod: L1 density error vs the exact solution")
        _legend_outside(fig, ax)
        made.append(("work_precision_riemann.png", fig))
    for _, fig in made:
        fig.tight_layout()
        _thin_ticks(fig)
    return made


def entropy_figures(rows, outdir: Path, description: str = "") -> list[Path]:
    """Write the figures the rows can make; a figure of :data:`FIGURE_NAMES` left in
    ``outdir`` by an earlier run of the study, which these rows no longer make (say HLLC was
    left out this time), is removed, so the directory holds what the report lists."""
    plt = _plt()
    outdir = Path(outdir)
    paths = []
    from gridisc.version import png_metadata
    meta = png_metadata(outdir.resolve(), description)
    for name, fig in build_figures(rows):
        p = outdir / name
        fig.savefig(p, dpi=110, bbox_inches="tight", metadata=meta)
        plt.close(fig)
        paths.append(p)
    for name in set(FIGURE_NAMES) - {p.name for p in paths}:
        (outdir / name).unlink(missing_ok=True)
    return paths
