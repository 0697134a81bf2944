"""The boundary figure of a bracketing sweep (matplotlib, imported here only, lazily).

Top: the boundary value against the x key (by default the resolution ``nr`` when it is swept),
the bracket as an error bar, one series per combination of the remaining keys (e.g. per q).
Bottom: what each point cost: its total CPU-hours, labelled with the mean wall time per run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any


def pick_x(others: list[str], x: str) -> str | None:
    if x:
        return x
    for k in ("nr", "grid.nr"):
        if k in others:
            return k
    return others[0] if others else None


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def boundary_figure(rows: list[dict], key: str, predicate: str, others: list[str], x: str,
                    path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    xk = pick_x(others, x)
    series_keys = [k for k in others if k != xk]
    groups: dict[str, list[dict]] = {}
    for r in rows:
        label = ", ".join(f"{k}={r[k]}" for k in series_keys) or "boundary"
        groups.setdefault(label, []).append(r)
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    n = max(len(groups), 1)
    for s, (label, rs) in enumerate(groups.items()):
        rs = sorted(rs, key=lambda r: _num(r[xk]) if xk else 0.0)
        xs = [_num(r[xk]) if xk else float(i) for i, r in enumerate(rs)]
        # side by side within a factor 1.03 per series, so overlapping error bars stay visible
        shift = 1.03 ** (s - (n - 1) / 2)
        xs_s = [v * shift for v in xs]
        ok = [r["status"] == "converged" and r[key] != "" for r in rs]
        mid = [_num(r[key]) for r in rs]
        lo = [min(_num(r[f"{key}_{predicate}"]), _num(r[f"{key}_not_{predicate}"]))
              for r in rs]
        hi = [max(_num(r[f"{key}_{predicate}"]), _num(r[f"{key}_not_{predicate}"]))
              for r in rs]
        sel = [i for i, g in enumerate(ok) if g]
        line = ax.errorbar([xs_s[i] for i in sel], [mid[i] for i in sel],
                           yerr=[[mid[i] - lo[i] for i in sel], [hi[i] - mid[i] for i in sel]],
                           marker="o", capsize=4, label=label)
        color = line[0].get_color()
        axc.plot(xs_s, [_num(r["cpu_hours"]) for r in rs], "s-", color=color)
        for xv, r in zip(xs_s, rs):
            axc.annotate(f"{_num(r['wall_time_per_run_s']):.2g} s/run", (xv, _num(r["cpu_hours"])),
                         textcoords="offset points", xytext=(4, 4 - 9 * s), fontsize=7,
                         color=color)
            if r["status"] != "converged":
                ax.annotate(r["status"], (xv, ax.get_ylim()[0]), fontsize=7, color=color)
    ax.set_ylabel(f"{key} at the {predicate} boundary")
    ax.set_title(f"{key} where {predicate} flips (error bar: the bracket)")
    ax.legend(fontsize=8)
    axc.set_ylabel("CPU-hours per point")
    axc.set_xlabel(xk or "point")
    if xk and all(_num(r[xk]) > 0 for r in rows):
        ax.set_xscale("log")
        ticks = sorted({_num(r[xk]) for r in rows})
        axc.set_xticks(ticks, [f"{t:g}" for t in ticks])
        axc.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
