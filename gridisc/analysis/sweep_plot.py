"""The boundary figure of a bracketing sweep (matplotlib, imported here only, lazily).

Top: the boundary value against the x key (by default the resolution ``nr`` when it is swept),
the bracket as an error bar, one series per combination of the remaining keys (e.g. per q).
Only converged points are joined; a bracket that is not one yet (``non-monotonic``,
``stopped``) is a faint cross with its status beside it, and a converged point
whose end runs carry caveats (boundary.csv's ``caveats``) a red "!" above it. A point without a
boundary (``not bracketed``, ``failed``, ``inconclusive``) is drawn as the range it searched,
dotted, with its status; when no point has one, the panel says so in words (and what to do).
A point whose every run was unresolved (``boundary.csv``'s note) has a hollow marker, and the
title says when that holds for every point. With one point and no x key, the x axis has the one
point, labelled. Bottom: what each point cost: its total CPU-hours, labelled with the mean wall
time per run.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

UNRESOLVED = "every run unresolved"       # boundary.csv's note of such a point (bracket.py)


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


def _has_boundary(r: dict, key: str) -> bool:
    """A bracket to draw: a converged point's boundary, or the bracket a non-monotonic,
    stopped or inconclusive point ended with (a faint cross beside its status)."""
    return r["status"] in ("converged", "non-monotonic", "stopped", "inconclusive") and \
        r[key] != ""


def _no_boundary_text(rows: list[dict], bracket) -> str:
    """What the top panel says when no point found a boundary: where it looked, each
    status with its note (the unresolved part is in the title), and what to do."""
    import textwrap
    where = f" in [{bracket[0]:g}, {bracket[1]:g}]" if bracket else ""
    notes = []
    for r in rows:
        note = "; ".join(p for p in str(r.get("note", "")).split("; ")
                         if p and not p.startswith(UNRESOLVED))
        text = f"{r['status']}: {note}" if note else r["status"]
        if text not in notes:
            notes.append(text)
    hint = ("widen the bracket" if any(r["status"] == "not bracketed" for r in rows)
            else "see the note column of boundary.csv")
    lines = [f"no boundary found{where}"] + [w for n in notes for w in textwrap.wrap(n, 50)]
    return "\n".join(lines + [f"({hint})"])


def mark_caveat(ax, x: float, y: float) -> None:
    """The red "!" above a boundary whose end runs carry caveats (also betacrit_plot's)."""
    ax.annotate("!", (x, y), textcoords="offset points", xytext=(0, 3), ha="center",
                fontsize=9, fontweight="bold", color="C3")


def caveat_legend(ax, label: str) -> None:
    """The legend entry of :func:`mark_caveat`'s marks."""
    ax.plot([], [], ls="", marker="$!$", color="C3", label=label)


def build_boundary_figure(rows: list[dict], key: str, predicate: str, others: list[str],
                          x: str, bracket: tuple[float, float] | None = None):
    """The figure of ``boundary.png`` (not saved). ``bracket``: the (lo, hi) the sweep
    started from, the range a point without a boundary searched."""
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
    fig, (ax, axc) = plt.subplots(2, 1, figsize=(7.4, 6.4), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]}, layout="constrained")
    n = max(len(groups), 1)
    log_x = bool(xk) and all(_num(r[xk]) > 0 for r in rows)
    ys: list[float] = []
    searched = caveated = False
    for s, (label, rs) in enumerate(groups.items()):
        rs = sorted(rs, key=lambda r: _num(r[xk]) if xk else 0.0)
        xs = [_num(r[xk]) if xk else float(i) for i, r in enumerate(rs)]
        # side by side within a factor 1.03 per series, so overlapping error bars stay visible
        shift = 1.03 ** (s - (n - 1) / 2)
        xs_s = [v * shift if log_x else v + 0.03 * (s - (n - 1) / 2) for v in xs]
        color = f"C{s % 10}"
        sel = [i for i, r in enumerate(rs) if _has_boundary(r, key)]
        mid = [_num(r[key]) for r in rs]
        lo = [min(_num(r[f"{key}_{predicate}"]), _num(r[f"{key}_not_{predicate}"])) for r in rs]
        hi = [max(_num(r[f"{key}_{predicate}"]), _num(r[f"{key}_not_{predicate}"])) for r in rs]
        conv = [i for i in sel if rs[i]["status"] == "converged"]
        if conv:
            ax.errorbar([xs_s[i] for i in conv], [mid[i] for i in conv],
                        yerr=[[mid[i] - lo[i] for i in conv], [hi[i] - mid[i] for i in conv]],
                        marker="o", capsize=4, color=color, label=label, ls="-")
        for i in sel:
            if i not in conv:   # a bracket that is no boundary yet: apart, named by its status
                ax.errorbar([xs_s[i]], [mid[i]], yerr=[[mid[i] - lo[i]], [hi[i] - mid[i]]],
                            marker="x", capsize=4, color=color, ls="none", alpha=0.6,
                            **({} if conv else {"label": label}))
                ax.annotate(rs[i]["status"], (xs_s[i], mid[i]), textcoords="offset points",
                            xytext=(6, -3), fontsize=7, color=color)
            elif rs[i].get("caveats"):
                mark_caveat(ax, xs_s[i], hi[i])
                caveated = True
        if sel:
            ys += [lo[i] for i in sel] + [hi[i] for i in sel]
            for i in sel:
                if UNRESOLVED in str(rs[i].get("note", "")):
                    ax.plot(xs_s[i], mid[i], "o", ms=9, mfc="w", mec=color, zorder=3)
        for i, r in enumerate(rs):
            if i in sel:
                continue
            y = 0.0
            if bracket is not None:       # the range it searched, and what it found there
                ax.plot([xs_s[i]] * 2, bracket, ":", color=color, marker="_", ms=12)
                ys += list(bracket)
                y = sum(bracket) / 2
                searched = True
            ax.annotate(r["status"], (xs_s[i], y), textcoords="offset points", xytext=(-4, 0),
                        rotation=90, ha="right", va="center", fontsize=7, color=color)
        axc.plot(xs_s, [_num(r["cpu_hours"]) for r in rs], "s-", color=color)
        for xv, r in zip(xs_s, rs):
            axc.annotate(f"{_num(r['wall_time_per_run_s']):.2g} s/run", (xv, _num(r["cpu_hours"])),
                         textcoords="offset points", xytext=(4, 4 - 9 * s), fontsize=7,
                         color=color)
    found = [r for r in rows if _has_boundary(r, key)]
    unresolved = rows and all(UNRESOLVED in str(r.get("note", "")) for r in rows)
    title = f"{key} where {predicate} flips (error bar: the bracket)"
    if unresolved:
        title += (f"\n{UNRESOLVED} (results.resolved false), at every point: the {predicate} "
                  f"verdicts are not evidence\nabout the physics (raise the resolution)")
    ax.set_title(title, fontsize=9, color="C3" if unresolved else "k")
    if not found:
        # right of the middle, where the one point of a one-point sweep does not sit
        ax.text(0.55, 0.5, _no_boundary_text(rows, bracket), transform=ax.transAxes,
                ha="left", va="center", fontsize=8,
                bbox={"boxstyle": "round", "fc": "w", "ec": "0.6"})
    if ys:
        pad = 0.08 * (max(ys) - min(ys) or abs(max(ys)) or 1.0)
        ax.set_ylim(min(ys) - pad, max(ys) + pad)
    ax.set_ylabel(f"{key} at the {predicate} boundary")
    hollow = any(UNRESOLVED in str(r.get("note", "")) for r in found)
    if searched and found:
        ax.plot([], [], ":", color="0.4", label="range searched,\nno boundary in it")
    if hollow:
        ax.plot([], [], "o", ms=9, mfc="w", mec="0.4", ls="",
                label="every run of the\npoint unresolved")
    if caveated:
        caveat_legend(ax, "caveats from the runs at\nits ends (boundary.csv)")
    if len(groups) > 1 or hollow or caveated or (searched and found):
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    axc.set_ylabel("CPU-hours per point")
    axc.set_ylim(0, 1.3 * max([_num(r["cpu_hours"]) for r in rows] + [1e-9]))
    if log_x:
        ax.set_xscale("log")
        ticks = sorted({_num(r[xk]) for r in rows})
        axc.set_xticks(ticks, [f"{t:g}" for t in ticks])
        axc.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        axc.set_xlabel(xk)
    elif not xk:                      # no other key swept: the one point, named
        k = max(len(rs) for rs in groups.values()) if groups else 1
        one = f"{key} in [{bracket[0]:g}, {bracket[1]:g}]" if bracket else "the bracket"
        axc.set_xticks(range(k), [one if k == 1 else f"point {i + 1}" for i in range(k)])
        axc.set_xlim(-1, k)
        axc.set_xlabel("the one point of the sweep" if k == 1 else "point")
    else:
        axc.set_xlabel(xk)
    return fig


def boundary_figure(rows: list[dict], key: str, predicate: str, others: list[str], x: str,
                    path: Path, bracket: tuple[float, float] | None = None,
                    description: str = "") -> Path:
    """The figure at ``path``; its PNG carries the code version, the sweep's directory and
    ``description`` (the sweep's command, from :mod:`gridisc.campaign.bracket`)."""
    fig = build_boundary_figure(rows, key, predicate, others, x, bracket)
    import matplotlib.pyplot as plt
    from gridisc.version import png_metadata
    fig.savefig(path, dpi=120,
                metadata=png_metadata(Path(path).resolve().parent, description))
    plt.close(fig)
    return path
