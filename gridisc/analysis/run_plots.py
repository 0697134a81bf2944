"""python -m gridisc plot RUN_DIR [movie=true] [out=DIR]: the pictures of one run, as PNGs.

What it writes into ``out`` (default RUN_DIR/plots):

- 2D runs: ``sigma_maps.png`` (Sigma in a polar projection, log colour scale, at up to six
  outputs from first to last; bound clumps found by the fragment detector circled, confirmed
  fragments of the scene's tracker in the snapshot's ``scene_memo`` labelled), ``sigma_last.png``
  (the last output, large);
- 1D runs: ``profiles_1d.png`` (Sigma, P, v_r and the entropy ln(P / Sigma^gamma) against r, one
  curve per output coloured by time);
- every run: ``profiles.png`` (the snapshots' radial profiles, ``profile_<name>`` such as
  ``sigma_mean``, ``q``, ``alpha_grav``, ``alpha_reyn``, over time; the ring-mean Sigma when a
  scene saves none) and ``history.png`` (the history columns that exist, grouped by name
  prefix: Q_min, max Sigma/<Sigma>, alpha, the heating and cooling budget as mean rates over
  intervals of the run (its columns are cumulative), the relative change of mass and angular
  momentum and of their accounted totals (with the boundary outflows and the self-gravity
  torque's integral, at round-off when the budget closes), energies);
- ``movie=true``: ``sigma.gif`` (Pillow, always) and ``sigma.mp4`` where ffmpeg is on the PATH.

matplotlib is imported here only, lazily (Agg backend). Python use::

    from gridisc.analysis.run_plots import plot_run
    paths = plot_run("runs/frag", movie=True)
"""
from __future__ import annotations

import json
import logging
import math
import shutil
from pathlib import Path

import numpy as np

from gridisc.errors import ConfigError, GridiscError

log = logging.getLogger(__name__)

# history panels: title -> name prefixes (a column belongs to the first panel it matches)
BUDGET = "heating and cooling per interval (mean rate)"
CONSERVED = "mass, angular momentum (relative change)"
HISTORY_PANELS = (
    ("Toomre Q_min", ("q_min",)),
    ("max Σ/⟨Σ⟩_φ", ("max_sigma", "sigma_max", "max_rel_sigma", "sigma_contrast")),
    ("α", ("alpha",)),
    (BUDGET, ("heat", "cool", "av_heat", "e_av", "e_pdv", "e_comp", "compression", "work",
              "budget", "e_cool")),
    (CONSERVED, ("mass", "angular_momentum", "j_out", "j_sg")),
    ("energies", ("e_int", "e_kin", "e_grav")),
)
# the budget's columns are cumulative (energy added or removed since t = 0): the panel shows
# their mean rate over this many intervals of the run (or over the snapshot intervals)
BUDGET_INTERVALS = 40


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def main(argv: list[str]) -> int:
    run_dir, opts = None, {}
    for a in argv:
        if "=" in a:
            k, v = a.split("=", 1)
            if k not in ("movie", "out"):
                raise ConfigError(f"plot: unknown key {k!r}; keys: movie=true|false, out=DIR")
            opts[k] = v
        elif run_dir is None:
            run_dir = a
        else:
            raise ConfigError(f"plot takes one RUN_DIR (got {run_dir!r} and {a!r})")
    if run_dir is None:
        raise ConfigError("usage: python -m gridisc plot RUN_DIR [movie=true] [out=DIR]")
    movie = opts.get("movie", "false").lower()
    if movie not in ("true", "false"):
        raise ConfigError(f"plot: movie={opts['movie']!r} must be true or false")
    for p in plot_run(run_dir, out=opts.get("out"), movie=movie == "true"):
        print(p)
    return 0


def plot_run(run_dir, out=None, movie: bool = False) -> list[Path]:
    """Write the run's PNGs (and the movie) into ``out``; returns the paths written."""
    from gridisc.io.snapshot import load, snapshots_in
    run_dir = Path(run_dir)
    paths = snapshots_in(run_dir)
    if not paths:
        raise ConfigError(f"plot: {run_dir} has no snapshots/snap_*.h5 (is it a run directory?)")
    out = Path(out) if out else run_dir / "plots"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"plot: out={out} cannot be created: {exc.strerror or exc}") \
            from None
    first = load(paths[0])
    plt = _plt()
    written = []
    two_d = first.fields["sigma"].shape[1] > 1 and first.grid.get("geometry") != "planar"
    if two_d:
        # one snapshot in memory at a time: keep only what the plots need of each
        lights, clumps = [], []
        for p in paths:
            snap = load(p)
            lights.append(_light(snap))
            clumps.append(_clumps(snap))
        norm = _sigma_norm(lights)
        written += _sigma_maps(plt, paths, lights, clumps, norm, out)
        written.append(_profiles(plt, lights, out))
    else:
        snaps = [load(p) for p in paths]      # 1D: small
        written.append(_profiles_1d(plt, snaps, out))
        written.append(_profiles(plt, [_light(s) for s in snaps], out))
    h = _history_plot(plt, run_dir, out, time_unit(first))
    if h:
        written.append(h)
    if movie:
        written += (_movie_2d(plt, paths, clumps, norm, out) if two_d else
                    _movie_1d(plt, snaps, out))
    return written


def time_unit(snap) -> tuple[str, float]:
    """(name, length) of the unit a run's times are shown in: the scene's (recorded in the
    snapshot, e.g. outer orbits), else orbits at r0 (2 pi code units)."""
    name = snap.attrs.get("time_unit_name")
    if name:
        return str(name), float(snap.attrs["time_unit"])
    return "orbits at r0", 2 * math.pi


def _light(snap):
    """What the summary plots need of a snapshot (so that a long run is not held in memory)."""
    from types import SimpleNamespace
    sig = snap["sigma"]
    return SimpleNamespace(time=snap.time, problem=snap.problem, profiles=dict(snap.profiles),
                           unit=time_unit(snap),
                           grid={"r_centres": snap.grid["r_centres"]},
                           sigma_mean=sig.mean(axis=1), sigma_max=float(np.nanmax(sig)),
                           sigma_lo=float(np.nanpercentile(sig, 0.5)))


# ------------------------------------------------------------------------------------------
def _clumps(snap) -> dict:
    """{'bound': [Clump], 'confirmed': [dict]} of a snapshot: the detector's bound clumps
    (none if the run has no self-gravity) and the confirmed fragments in its scene memo."""
    from gridisc.analysis.fragments import find_clumps_in_snapshot
    try:
        bound = [c for c in find_clumps_in_snapshot(snap) if c.bound]
    except (ConfigError, KeyError):
        bound = []
    confirmed = []
    try:
        memo = json.loads(snap.attrs.get("scene_memo", "{}") or "{}")
        for tr in (memo.get("tracker") or {}).get("tracks", []):
            if tr.get("confirmed") and tr.get("alive") and \
                    abs(float(tr.get("t_last", -1)) - snap.time) <= 1e-9 * max(1, snap.time):
                confirmed.append(tr)
    except (ValueError, TypeError, AttributeError):
        pass
    return {"bound": bound, "confirmed": confirmed}


def _sigma_norm(lights):
    from matplotlib.colors import LogNorm
    hi = max(s.sigma_max for s in lights)
    lo = min(s.sigma_lo for s in lights)
    lo = max(lo, hi * 1e-5, 1e-300)
    return LogNorm(vmin=lo, vmax=hi)


def _draw_map(ax, snap, norm, cl, cmap="viridis"):
    g = snap.grid
    m = ax.pcolormesh(g["phi_faces"], g["r_faces"], snap["sigma"], norm=norm, cmap=cmap,
                      shading="flat", rasterized=True)
    ax.set_ylim(0, g["r_faces"][-1])
    ax.set_rorigin(0)
    ax.grid(alpha=0.25, color="w", lw=0.5)
    ax.set_xticklabels([])
    rmax = g["r_faces"][-1]
    ticks = [t for t in _nice_ticks(rmax) if t < rmax]
    ax.set_yticks(ticks)
    ax.tick_params(axis="y", colors="w", labelsize=7)
    ax.set_rlabel_position(100)
    for c in cl["bound"]:
        _circle(ax, c.r, c.phi, max(2 * c.hill_radius, 2 * c.size, 0.04 * rmax), "r", "--")
    for d in cl["confirmed"]:
        _circle(ax, d["r"], d["phi"], max(3 * d["hill_radius"], 3 * d.get("size", 0),
                                          0.06 * rmax),
                "m", "-")
    n_b, n_c = len(cl["bound"]), len(cl["confirmed"])
    note = f"{n_b} bound clump{'s' * (n_b != 1)}" + (f", {n_c} confirmed" if n_c else "")
    name, length = time_unit(snap)
    ax.set_title(f"t = {snap.time:.4g} ({snap.time / length:.3g} {name})\n{note}",
                 fontsize=8)
    return m


def _nice_ticks(rmax):
    step = 10 ** math.floor(math.log10(rmax / 2))
    for f in (1, 2, 5, 10):
        if rmax / (f * step) <= 4:
            step *= f
            break
    return list(np.arange(step, rmax, step))


def _circle(ax, r, phi, radius, color, ls):
    a = np.linspace(0, 2 * math.pi, 60)
    x = r * math.cos(phi) + radius * np.cos(a)
    y = r * math.sin(phi) + radius * np.sin(a)
    ax.plot(np.arctan2(y, x), np.hypot(x, y), color=color, ls=ls, lw=1.6)


def _sigma_maps(plt, paths, lights, clumps, norm, out) -> list[Path]:
    from gridisc.io.snapshot import load
    k = len(paths)
    pick = sorted(set(np.linspace(0, k - 1, min(6, k)).round().astype(int)))
    ncol = min(3, len(pick))
    nrow = math.ceil(len(pick) / ncol)
    fig, axes = plt.subplots(nrow, ncol, subplot_kw={"projection": "polar"},
                             figsize=(3.3 * ncol + 1.2, 3.5 * nrow), squeeze=False,
                             layout="constrained")
    for ax in axes.flat[len(pick):]:
        ax.set_visible(False)
    for ax, n in zip(axes.flat, pick):
        m = _draw_map(ax, load(paths[n]), norm, clumps[n])
    fig.colorbar(m, ax=axes, label="Σ (code units: M★ r0⁻²)", shrink=0.8)
    fig.suptitle(f"{lights[0].problem}: surface density (dashed circles: bound clumps, "
                 f"2 Hill radii; solid: confirmed fragments)", fontsize=9)
    p1 = out / "sigma_maps.png"
    fig.savefig(p1, dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(6.4, 5.6),
                           layout="constrained")
    m = _draw_map(ax, load(paths[-1]), norm, clumps[-1])
    fig.colorbar(m, ax=ax, label="Σ (code units: M★ r0⁻²)", shrink=0.85)
    p2 = out / "sigma_last.png"
    fig.savefig(p2, dpi=120)
    plt.close(fig)
    return [p1, p2]


def _time_colours(plt, snaps):
    import matplotlib as mpl
    t = np.array([s.time for s in snaps])
    norm = mpl.colors.Normalize(vmin=t.min(), vmax=t.max() if t.max() > t.min() else t.min() + 1)
    cmap = plt.get_cmap("viridis")
    return [cmap(norm(x)) for x in t], mpl.cm.ScalarMappable(norm=norm, cmap=cmap)


def _profiles_1d(plt, snaps, out) -> Path:
    colours, sm = _time_colours(plt, snaps)
    fig, axes = plt.subplots(2, 2, figsize=(9, 6), sharex=True, layout="constrained")
    for s, c in zip(snaps, colours):
        r = s.grid["r_centres"]
        gamma = _gamma(s)
        sig = s["sigma"][:, 0]
        p = (gamma - 1) * s["e"][:, 0]
        vr = s["vr"][:, 0]
        rv = s.grid["r_inner_faces"] if s.centring.get("vr") == "r_face" else r
        axes[0, 0].plot(r, sig, color=c, lw=1)
        axes[0, 1].plot(r, p, color=c, lw=1)
        axes[1, 0].plot(rv, vr, color=c, lw=1)
        axes[1, 1].plot(r, np.log(p / sig ** gamma), color=c, lw=1)
    for ax, lab in zip(axes.flat, ("Σ", "P", "v_r", "entropy ln(P/Σ^γ)")):
        ax.set_ylabel(lab)
    axes[1, 0].set_xlabel("r")
    axes[1, 1].set_xlabel("r")
    fig.colorbar(sm, ax=axes, label="t (code units)")
    fig.suptitle(f"{snaps[0].problem}: profiles at {len(snaps)} outputs", fontsize=10)
    path = out / "profiles_1d.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _gamma(s) -> float:
    try:
        return float(s.config["eos"]["gamma"]["value"])
    except (KeyError, TypeError):
        return 1.4


def _profiles(plt, snaps, out) -> Path:
    names = []
    for s in snaps:
        names += [n for n in s.profiles if n not in names]
    if not names:
        names = ["sigma_mean (ring mean of Σ)"]
    colours, sm = _time_colours(plt, snaps)
    ncol = min(2, len(names))
    nrow = math.ceil(len(names) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol + 1, 3.2 * nrow), squeeze=False,
                             sharex=True, layout="constrained")
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        allpos, ymax = True, 0.0
        for s, c in zip(snaps, colours):
            y = s.profiles.get(name) if s.profiles else None
            if y is None and name.startswith("sigma_mean ("):
                y = s.sigma_mean
            if y is None:
                continue
            fin = np.asarray(y)[np.isfinite(y)]
            allpos &= bool(np.all(fin > 0))
            ymax = max(ymax, float(np.abs(fin).max()) if fin.size else 0.0)
            ax.plot(s.grid["r_centres"], y, color=c, lw=1)
        if name.lower() in ("q", "q_r", "toomre_q"):
            ax.axhline(1.0, color="k", ls=":", lw=1, label="Q = 1")
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        # symlog for signed profiles (stresses): linear within 1 % of the largest |value|
        ax.set_yscale("log" if allpos else "symlog", **({} if allpos else
                                                       {"linthresh": 0.01 * ymax or 1.0}))
        ax.set_xscale("log")
        ax.set_title(name, fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("r")
    fig.colorbar(sm, ax=axes, label="t (code units)")
    path = out / "profiles.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def history_panels(h: dict) -> list[tuple[str, list[str]]]:
    """(title, columns) of the history panels: each column in the first panel whose prefix
    it has (HISTORY_PANELS), all-empty columns left out, the rest (up to six) in 'other'."""
    cols = [k for k in h if k not in ("t", "step", "dt", "limiter", "units")]
    panels, used = [], set()
    for title, prefixes in HISTORY_PANELS:
        mine = [k for k in cols if k not in used and k.lower().startswith(prefixes)]
        mine = [k for k in mine if np.any(np.isfinite(np.asarray(h[k], dtype=float)))]
        used.update(mine)
        if mine:
            panels.append((title, mine))
    rest = [k for k in cols if k not in used
            and np.any(np.isfinite(np.asarray(h[k], dtype=float)))]
    if rest:
        panels.append(("other", rest[:6]))
    return panels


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
    are absent are shown as they are, relative to the first row's value (0 → absolute)."""
    def rel(y):
        y = np.asarray(y, dtype=float)
        ok = np.isfinite(y)
        y0 = y[ok][0] if np.any(ok) else 1.0
        return (y - y0) / (abs(y0) or 1.0)
    out, used = {}, set()
    for total, terms, sign in (("mass", ("mass_out_inner", "mass_out_outer"), {}),
                               ("angular_momentum", ("j_out_inner", "j_out_outer", "j_sg"),
                                {"j_sg": -1.0})):
        if total not in names:
            continue
        out[total] = rel(h[total])
        used.add(total)
        have = [k for k in terms if k in names]
        if have:
            acc = np.asarray(h[total], dtype=float).copy()
            for k in have:
                acc += sign.get(k, 1.0) * np.asarray(h[k], dtype=float)
            label = total + "".join((" - " if sign.get(k, 1.0) < 0 else " + ") + k
                                    for k in have)
            out[label] = rel(acc)
            used.update(have)
    for k in names:
        if k not in used:
            out[k] = rel(h[k])
    return out


def _history_plot(plt, run_dir, out, unit=("orbits at r0", 2 * math.pi)) -> Path | None:
    from gridisc.io.history import load_history
    try:
        h = load_history(run_dir, pandas=False)
    except GridiscError:
        return None
    t = np.asarray(h.get("t", []), dtype=float)
    if t.size < 2:
        return None
    panels = history_panels(h)
    if not panels:
        return None
    ncol = min(2, len(panels))
    nrow = math.ceil(len(panels) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.2 * ncol, 2.8 * nrow), squeeze=False,
                             sharex=True, layout="constrained")
    for ax in axes.flat[len(panels):]:
        ax.set_visible(False)
    orbits = t / unit[1]
    for ax, (title, names) in zip(axes.flat, panels):
        if title == BUDGET:
            for k, (edges, rate) in budget_rates(h, names).items():
                ax.stairs(rate, edges / unit[1], lw=1, label=k)
        elif title == CONSERVED:
            for k, y in conserved_changes(h, names).items():
                ax.plot(orbits, y, lw=1, label=k)
        else:
            for k in names:
                ax.plot(orbits, np.asarray(h[k], dtype=float), lw=1, label=k)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
    for ax in axes[-1]:
        ax.set_xlabel(f"t ({unit[0]}: {unit[1]:.4g} code units)")
    path = out / "history.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _writers():
    from matplotlib.animation import FFMpegWriter, PillowWriter
    w = [("sigma.gif", PillowWriter(fps=4))]
    if shutil.which("ffmpeg"):
        w.append(("sigma.mp4", FFMpegWriter(fps=4)))
    return w


def _movie_2d(plt, paths, clumps, norm, out) -> list[Path]:
    from gridisc.io.snapshot import load
    written = []
    for name, writer in _writers():
        fig = plt.figure(figsize=(6.0, 5.2), layout="constrained")
        with writer.saving(fig, str(out / name), dpi=90):
            for n, p in enumerate(paths):
                fig.clf()
                ax = fig.add_subplot(projection="polar")
                m = _draw_map(ax, load(p), norm, clumps[n])
                fig.colorbar(m, ax=ax, label="Σ (code units: M★ r0⁻²)", shrink=0.85)
                writer.grab_frame()
        plt.close(fig)
        written.append(out / name)
    return written


def _movie_1d(plt, snaps, out) -> list[Path]:
    lo = min(float(s["sigma"].min()) for s in snaps)
    hi = max(float(s["sigma"].max()) for s in snaps)
    written = []
    for name, writer in _writers():
        fig = plt.figure(figsize=(6.4, 4), layout="constrained")
        with writer.saving(fig, str(out / name), dpi=90):
            for s in snaps:
                fig.clf()
                ax = fig.add_subplot()
                ax.plot(s.grid["r_centres"], s["sigma"][:, 0], color="C0")
                ax.set_ylim(lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo))
                ax.set_xlabel("r")
                ax.set_ylabel("Σ")
                ax.set_title(f"{s.problem}: t = {s.time:.4g}", fontsize=9)
                writer.grab_frame()
        plt.close(fig)
        written.append(out / name)
    return written
