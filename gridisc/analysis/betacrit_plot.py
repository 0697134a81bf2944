"""The figure of ``study sheet``, ``betacrit.png`` (matplotlib, imported here only, lazily).

Top: beta_crit against the resolution in cells per H0 (log x, n beside each value), the
error bar [beta_lo, beta_hi] of ``table.csv`` (a red "!" above it when the runs at the
brackets' ends carry caveats, its ``caveats`` column); each seed's own bracket as a thin bar
beside it, dotted and named when it is no boundary (``non-monotonic``, ``interrupted``,
``stopped``, or inverted: fragmented above and not below);
a resolution without beta_crit as the range searched, dotted, with its status; Gammie's
(2001) beta_crit ~ 3 for his 2D gamma = 2 as a dashed line. Bottom: the cost per resolution,
its CPU-hours, labelled with the mean seconds per run.
"""
from __future__ import annotations

import io
from pathlib import Path
from typing import Any

GAMMIE_BETA_CRIT = 3.0        # Gammie (2001), 2D shearing sheet, gamma = 2


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def build_betacrit_figure(rows: list[dict], seeds: list[dict], bracket: tuple[float, float],
                          title: str = ""):
    """The figure (not saved). ``rows``: table.csv's rows; ``seeds``: one dict per
    (resolution, seed) with ``n``, ``seed``, ``frag``, ``not_frag`` (None without a bracket)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(7.0, 6.4), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]}, layout="constrained")
    xs = [_num(r["cells_per_h"]) for r in rows]
    by_n = {int(r["n"]): x for r, x in zip(rows, xs)}
    found = [(x, r) for x, r in zip(xs, rows) if r["beta_crit"] != ""]
    if found:
        mid = [_num(r["beta_crit"]) for _, r in found]
        ax.errorbar([x for x, _ in found], mid,
                    yerr=[[m - _num(r["beta_lo"]) for m, (_, r) in zip(mid, found)],
                          [_num(r["beta_hi"]) - m for m, (_, r) in zip(mid, found)]],
                    marker="o", capsize=5, color="C0", ls="-", lw=1.5,
                    label="beta_crit (bar: every seed's bracket)")
        from gridisc.analysis.sweep_plot import caveat_legend, mark_caveat
        warned = [(x, r) for x, r in found if r.get("caveats")]
        for x, r in warned:
            mark_caveat(ax, x, _num(r["beta_hi"]))
        if warned:
            caveat_legend(ax, "caveats from the brackets' end runs (table.csv)")
    seed_ids = sorted({s["seed"] for s in seeds})
    labelled: set[int] = set()
    for s in sorted(seeds, key=lambda t: (t["seed"], t["n"])):
        if s["frag"] is None or s["not_frag"] is None or s["n"] not in by_n:
            continue
        k = seed_ids.index(s["seed"])
        x = by_n[s["n"]] * 1.06 ** (k + 1)        # beside the combined bar, one per seed
        whole = s["status"] == "converged" and s["frag"] < s["not_frag"]
        ax.plot([x, x], [s["frag"], s["not_frag"]], "-" if whole else ":", color=f"C{k + 1}",
                lw=1, alpha=0.8 if whole else 0.6, marker="_", ms=6,
                label=None if k in labelled else f"seed {s['seed']}")
        if not whole:       # a bracket that is not a boundary: named, so it is not read as one
            what = s["status"] if s["status"] != "converged" else "inverted"
            ax.annotate(what, (x, max(s["frag"], s["not_frag"])), textcoords="offset points",
                        xytext=(2, 2), fontsize=6, color=f"C{k + 1}", rotation=90)
        labelled.add(k)
    searched = False
    for x, r in zip(xs, rows):
        if r["beta_crit"] != "":
            continue
        ax.plot([x, x], bracket, ":", color="0.4", marker="_", ms=12,
                label=None if searched else "range searched, no beta_crit")
        searched = True
        ax.annotate(str(r["status"])[:60], (x, sum(bracket) / 2), textcoords="offset points",
                    xytext=(-4, 0), rotation=90, ha="right", va="center", fontsize=7,
                    color="0.3")
    ax.axhline(GAMMIE_BETA_CRIT, ls="--", color="0.5", lw=1,
               label="Gammie (2001), gamma = 2: beta_crit ~ 3")
    # room for the legend; the whole range searched only where a resolution has no beta_crit
    top = bracket[1] if searched or not found else \
        max(max(_num(r["beta_hi"]) for _, r in found), max(s["not_frag"] or 0 for s in seeds))
    ax.set_ylim(0, 1.6 * max(top, GAMMIE_BETA_CRIT))
    ax.set_ylabel("beta_crit = t_cool Omega")
    ax.set_title("beta_crit of the self-gravitating shearing sheet" +
                 (f"\n{title}" if title else ""), fontsize=9)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.9)
    cpu = [_num(r["cpu_hours"]) for r in rows]
    axc.plot(xs, cpu, "s-", color="C0")
    for x, r, c in zip(xs, rows, cpu):
        axc.annotate(f"{_num(r['wall_time_per_run_s']):.2g} s/run, {r['runs']} runs", (x, c),
                     textcoords="offset points", xytext=(4, 4), fontsize=7)
    positive = [c for c in cpu if c > 0]
    if positive:
        axc.set_yscale("log")
        axc.set_ylim(min(positive) / 3, max(positive) * 5)
        axc.yaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axc.set_ylabel("CPU-hours per resolution")
    if xs and all(x > 0 for x in xs):
        ax.set_xscale("log")
        ticks = sorted(set(xs))
        n_of = {x: int(r["n"]) for x, r in zip(xs, rows)}
        axc.set_xticks(ticks, [f"{t:g}\n(n = {n_of[t]})" for t in ticks])
        axc.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        axc.set_xlim(min(ticks) / 1.5, max(ticks) * 1.5)
    axc.set_xlabel("cells per initial scale height H0 (n = cells per side)")
    return fig


def betacrit_png(rows: list[dict], seeds: list[dict], bracket: tuple[float, float],
                 title: str = "", source="") -> bytes:
    """``betacrit.png``'s bytes (the study writes them with its other files); ``source``:
    the study's directory, in the PNG's text (:func:`gridisc.version.png_metadata`)."""
    import matplotlib.pyplot as plt
    from gridisc.version import png_metadata
    fig = build_betacrit_figure(rows, seeds, tuple(bracket), title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, metadata=png_metadata(source))
    plt.close(fig)
    return buf.getvalue()


def betacrit_figure(rows: list[dict], seeds: list[dict], path: Path,
                    bracket: tuple[float, float], title: str = "") -> Path:
    """Draw and write ``betacrit.png`` atomically; returns its path."""
    from gridisc.io.files import atomic_write_bytes
    atomic_write_bytes(Path(path), betacrit_png(rows, seeds, bracket, title,
                                                source=Path(path).resolve().parent))
    return Path(path)
