"""``history.png`` of ``python -m gridisc plot``: the history columns of one run, one unit per axis.

The columns are grouped into panels by name prefix (:data:`HISTORY_PANELS`); a panel keeps only
the columns that share the unit of its first one (the units come from ``history.columns.json``),
and whatever is left goes to one panel per unit. Every panel has its own time axis (ticks and
label, in the run's one time unit), a y label with the unit, and its legend above the axes,
within their width. Log scales where a quantity spans decades:

- the energies (``e_int``, ``e_kin``, and ``-e_grav``, which is negative), always;
- the heating and cooling budget, always: its columns are cumulative, so the panel shows their
  mean rate over :data:`BUDGET_INTERVALS` intervals (the first interval, with the initial
  transient, often dwarfs the rest); the intervals of a signed term where it is negative are
  drawn dashed as ``-term``;
- any other panel whose values are all >= 0 and whose positive values span more than
  :data:`LOG_SPAN` (e.g. the outflow rates, a density contrast once a clump forms).

The relative changes of mass and angular momentum stay linear: the accounted totals sit at
round-off on a linear axis around 0, which is the point of that panel.
"""
from __future__ import annotations

import math
import re

import numpy as np

# history panels: title -> name prefixes (a column belongs to the first panel it matches)
BUDGET = "heating and cooling per interval (mean rate)"
CONSERVED = "mass, angular momentum (relative change)"
ENERGIES = "energies"
Q_MIN = "Toomre Q_min"
HISTORY_PANELS = (
    (Q_MIN, ("q_min",)),
    # the sheet's contrast is over the box mean, not a ring's (one panel for both before
    # 2026-12-25, under the ring mean's name)
    ("max Σ / box mean Σ", ("sigma_contrast",)),
    ("max Σ/⟨Σ⟩_φ", ("max_sigma", "sigma_max", "max_rel_sigma")),
    ("α", ("alpha",)),
    (BUDGET, ("heat", "cool", "av_heat", "e_av", "e_pdv", "e_comp", "compression", "work",
              "budget", "e_cool", "e_floor")),
    (CONSERVED, ("mass", "angular_momentum", "j_out", "j_sg")),
    (ENERGIES, ("e_int", "e_kin", "e_grav")),
    ("mass outflow rate through the edges", ("mdot",)),
    ("self-gravity torque on the disc", ("torque",)),
)
# the y label of a panel (its unit is appended)
QUANTITY = {Q_MIN: "Q_min", "max Σ/⟨Σ⟩_φ": "max Σ/⟨Σ⟩_φ",
            "max Σ / box mean Σ": "max Σ / ⟨Σ⟩_box", "α": "α", BUDGET: "mean rate",
            CONSERVED: "ΔX / X(t=0)", ENERGIES: "energy",
            "mass outflow rate through the edges": "dM/dt (> 0: out)",
            "self-gravity torque on the disc": "torque"}
# the legend's short names of the conservation panel's curves
SHORT = {"angular_momentum": "J", "mass_out_inner": "out_in", "mass_out_outer": "out_out",
         "j_out_inner": "out_in", "j_out_outer": "out_out"}
# the budget's columns are cumulative (energy added or removed since t = 0): the panel shows
# their mean rate over this many intervals of the run (or over the snapshot intervals)
BUDGET_INTERVALS = 40
LOG_SPAN = 100.0          # max / min of positive values beyond which a panel is logarithmic
LOG_FLOOR = 1e-8          # a log axis shows at most this many decades below its largest value
SKIP = ("t", "step", "dt", "limiter", "units")

_SYMBOL = {"M_star": "M★", "r0": "r₀", "t0": "t₀", "Omega0": "Ω₀", "rad": "rad"}
_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def unit_powers(u: str) -> dict[str, int]:
    """'M_star r0^2 t0^-2' -> {'M_star': 1, 'r0': 2, 't0': -2}; '1' and '' -> {}."""
    out: dict[str, int] = {}
    for tok in (u or "").split():
        if tok == "1":
            continue
        m = re.fullmatch(r"([A-Za-z_]\w*)(?:\^(-?\d+))?", tok)
        if m is None:
            raise ValueError(f"not a unit: {tok!r} in {u!r}")
        out[m[1]] = out.get(m[1], 0) + int(m[2] or 1)
    return {k: v for k, v in out.items() if v}


def pretty_units(u: str | None, per_time: bool = False) -> str:
    """The unit as a label shows it: '[M★ r₀² t₀⁻²]', '(dimensionless)' for '1', '[code units]'
    when unknown (an old history without its columns file). ``per_time``: the unit over t0."""
    if not u:
        return "[code units" + (" / t₀]" if per_time else "]")
    try:
        p = unit_powers(u)
    except ValueError:
        return f"[{u}" + (" / t₀]" if per_time else "]")
    if per_time:
        p["t0"] = p.get("t0", 0) - 1
        p = {k: v for k, v in p.items() if v}
    if not p:
        return "(dimensionless)"
    return "[" + " ".join(_SYMBOL.get(k, k) + (str(v).translate(_SUP) if v != 1 else "")
                          for k, v in p.items()) + "]"


def _finite(h, k):
    return np.any(np.isfinite(np.asarray(h[k], dtype=float)))


def history_panels(h: dict) -> list[tuple[str, list[str]]]:
    """(title, columns) of the history panels: each column in the first panel whose prefix it
    has (HISTORY_PANELS) if it shares the unit of that panel's first column (the conservation
    panel shows relative changes and takes any); all-empty columns left out; the rest in one
    panel per unit, 'other' (with the unit in the title when it is known; six at most)."""
    units = h.get("units") or {}
    cols = [k for k in h if k not in SKIP and _finite(h, k)]
    panels, used = [], set()
    for title, prefixes in HISTORY_PANELS:
        mine = [k for k in cols if k not in used and k.lower().startswith(prefixes)]
        if title != CONSERVED and mine:
            mine = [k for k in mine if units.get(k, "") == units.get(mine[0], "")]
        used.update(mine)
        if mine:
            panels.append((title, mine))
    rest: dict[str, list[str]] = {}
    for k in cols:
        if k not in used and sum(map(len, rest.values())) < 6:
            rest.setdefault(units.get(k, ""), []).append(k)
    for u, names in rest.items():
        panels.append(("other" if not u else f"other {pretty_units(u)}", names))
    return panels


def panel_unit(h: dict, title: str, names: list[str]) -> str:
    """The y label's unit of a panel (one unit per axis: see :func:`history_panels`)."""
    units = h.get("units") or {}
    if title == CONSERVED:
        return "(dimensionless)"
    return pretty_units(units.get(names[0], ""), per_time=title == BUDGET)


def budget_rates(h: dict, names, intervals: int = BUDGET_INTERVALS) -> dict:
    """{name: (edges, rate)} of cumulative history columns: the mean rate
    (c(t_b) - c(t_a)) / (t_b - t_a) over ``intervals`` intervals of about equal length in t
    (each edge the first history row at or after it, repeated times dropped, so the intervals
    tile the run exactly), the energy a term adds (or a cooling removes) per unit time,
    interval by interval. Empty with fewer than two distinct times."""
    t = np.asarray(h["t"], dtype=float)
    want = np.linspace(t[0], t[-1], max(1, int(intervals)) + 1)
    idx = np.unique(np.clip(np.searchsorted(t, want), 0, t.size - 1))
    idx = idx[np.r_[True, np.diff(t[idx]) > 0]]
    out = {}
    if idx.size < 2:
        return out
    edges = t[idx]
    for k in names:
        c = np.asarray(h[k], dtype=float)[idx]
        out[k] = (edges, np.diff(c) / np.diff(edges))
    return out


def conserved_changes(h: dict, names) -> dict:
    """{label: relative change since the first row} of mass and angular momentum, and, where
    the history has the boundary and self-gravity terms (transport_r's ``mass_out_*``,
    ``j_out_*``, self_gravity's ``j_sg``), of the accounted totals mass + mass_out_* and
    J + j_out_* - j_sg, which stay at round-off when the budget closes. Terms whose totals
    are absent are shown as they are, relative to the first row's value; a quantity whose
    first value is 0 (the sheet's angular momentum) is its absolute change, and its label
    says so (it was drawn as a relative one before 2026-12-25)."""
    out, used = {}, set()

    def put(label, y):
        y = np.asarray(y, dtype=float)
        ok = np.isfinite(y)
        y0 = y[ok][0] if np.any(ok) else 1.0
        out[label if y0 != 0 else f"{label} (absolute change: X(0) = 0)"] = \
            (y - y0) / (abs(y0) or 1.0)

    for total, terms, sign in (("mass", ("mass_out_inner", "mass_out_outer"), {}),
                               ("angular_momentum", ("j_out_inner", "j_out_outer", "j_sg"),
                                {"j_sg": -1.0})):
        if total not in names:
            continue
        put(total, h[total])
        used.add(total)
        have = [k for k in terms if k in names]
        if have:
            acc = np.asarray(h[total], dtype=float).copy()
            for k in have:
                acc += sign.get(k, 1.0) * np.asarray(h[k], dtype=float)
            label = total + "".join((" - " if sign.get(k, 1.0) < 0 else " + ") + k
                                    for k in have)
            put(label, acc)
            used.update(have)
    for k in names:
        if k not in used:
            put(k, h[k])
    return out


def short_label(label: str) -> str:
    """A legend's name of a conservation curve: 'angular_momentum + j_out_inner + j_out_outer
    - j_sg' -> 'J + out_in + out_out − j_sg' (the columns' full names are in the docs)."""
    return " ".join(SHORT.get(w, "−" if w == "-" else w) for w in label.split())


def _log_wanted(ys) -> bool:
    v = np.concatenate([np.asarray(y, dtype=float).ravel() for y in ys] or [np.zeros(0)])
    v = v[np.isfinite(v)]
    pos = v[v > 0]
    return bool(v.size and np.all(v >= 0) and pos.size and pos.max() > LOG_SPAN * pos.min())


def _log_limits(ax, ys) -> None:
    """A log axis from the smallest positive value (at most LOG_FLOOR below the largest)."""
    v = np.concatenate([np.asarray(y, dtype=float).ravel() for y in ys])
    pos = v[np.isfinite(v) & (v > 0)]
    if pos.size:
        top = pos.max()
        ax.set_ylim(max(pos.min(), LOG_FLOOR * top) / 1.5, top * 1.5)


def _budget(ax, h, names, length) -> list:
    """The budget panel: each term's mean rate per interval, the negative intervals of a signed
    term dashed as -term; returns the plotted values."""
    drawn = []
    for n, (k, (edges, rate)) in enumerate(budget_rates(h, names).items()):
        c = f"C{n % 10}"
        pos = np.where(rate > 0, rate, np.nan)
        ax.stairs(pos, edges / length, lw=1.2, color=c, label=k, baseline=None)
        drawn.append(pos)
        if np.any(rate < 0):
            neg = np.where(rate < 0, -rate, np.nan)
            ax.stairs(neg, edges / length, lw=1.2, color=c, ls="--", label=f"−{k} (< 0)",
                      baseline=None)
            drawn.append(neg)
    return drawn


def _scale_ticks(ax, ys) -> str:
    """A linear axis whose values are all below 1e-2 or above 1e4 in size gets tick labels
    in units of 10^k, and the factor goes into the y label (no offset text over the legend);
    returns the factor ('' for none)."""
    from matplotlib.ticker import FuncFormatter
    v = np.concatenate([np.asarray(y, dtype=float).ravel() for y in ys] or [np.zeros(0)])
    v = np.abs(v[np.isfinite(v)])
    top = float(v.max()) if v.size else 0.0
    if top == 0.0 or 1e-2 <= top < 1e4:
        ax.ticklabel_format(axis="y", useOffset=False)
        return ""
    k = math.floor(math.log10(top))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y / 10.0 ** k:.3g}"))
    return "10" + str(k).translate(_SUP)


def _with_scale(unit: str, scale: str) -> str:
    """'[M★]' with 10⁻³ -> '[10⁻³ M★]'; '(dimensionless)' -> '[10⁻³] (dimensionless)'."""
    if not scale:
        return unit
    if unit.startswith("["):
        return f"[{scale} {unit[1:]}"
    return f"[{scale}] {unit}"


def _legend_above(ax, title: str, ncol: int):
    """The legend, titled by the panel, just above the axes and within their width."""
    handles, labels = ax.get_legend_handles_labels()
    return ax.legend(handles, labels, title=title, loc="lower left", bbox_to_anchor=(0, 1.0),
                     ncol=max(1, min(ncol, len(labels))), fontsize=7, title_fontsize=9,
                     frameon=False, borderaxespad=0.2, handlelength=1.8, columnspacing=1.0,
                     alignment="left")


def history_figure(plt, h: dict, unit=("orbits at r₀", 2 * math.pi), problem: str = "",
                   units_note: str = "code units: G = M★ = r₀ = 1, t₀ = 1/Ω(r₀)"):
    """The figure of ``history.png`` (or None when the history has nothing to draw)."""
    t = np.asarray(h.get("t", []), dtype=float)
    panels = history_panels(h) if t.size >= 2 else []
    if not panels:
        return None
    name, length = unit
    ncol = min(2, len(panels))
    nrow = math.ceil(len(panels) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.6 * ncol, 3.1 * nrow), squeeze=False,
                             sharex=True, layout="constrained")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    x = t / length
    for ax, (title, names) in zip(axes.flat, panels):
        if title == BUDGET:
            drawn, log = _budget(ax, h, names, length), True
        elif title == CONSERVED:
            drawn = []
            for k, y in conserved_changes(h, names).items():
                ax.plot(x, y, lw=1, label=short_label(k))
                drawn.append(y)
            log = False
        else:
            drawn, labels = [], []
            for k in names:
                y = np.asarray(h[k], dtype=float)
                if title == ENERGIES and np.nanmax(y) <= 0:      # e_grav: drawn as -e_grav
                    y, k = -y, "−" + k
                drawn.append(y)
                labels.append(k)
            log = title == ENERGIES or _log_wanted(drawn)
            for y, k in zip(drawn, labels):
                ax.plot(x, np.where(y > 0, y, np.nan) if log else y, lw=1, label=k)
        if title == Q_MIN:
            ax.axhline(1.0, color="k", ls=":", lw=1, label="Q = 1")
        scale = ""
        if log:
            ax.set_yscale("log")
            _log_limits(ax, drawn)
        else:
            scale = _scale_ticks(ax, drawn)
        ax.set_ylabel(f"{QUANTITY.get(title, names[0] if len(names) == 1 else 'value')} "
                      f"{_with_scale(panel_unit(h, title, names), scale)}", fontsize=8)
        ax.set_xlabel(f"t [{name}]", fontsize=8)
        ax.tick_params(which="both", labelbottom=True, labelsize=7)
        if len(ax.get_legend_handles_labels()[1]) > 1:
            _legend_above(ax, title, ncol=3 if title != CONSERVED else 2)
        else:
            ax.set_title(title + (f": {names[0]}" if title.startswith("other") else ""),
                         fontsize=9, loc="left")
    fig.suptitle(f"{problem + ': ' if problem else ''}history. t in {name}"
                 + (f" ({length:.4g} t₀ each)" if length != 1 else "")
                 + f"; {units_note}", fontsize=9)
    return fig
