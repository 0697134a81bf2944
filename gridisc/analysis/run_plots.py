"""python -m gridisc plot RUN_DIR [movie=true] [out=DIR]: the pictures of one run, as PNGs.

What it writes into ``out`` (default RUN_DIR/plots):

- 2D runs: ``sigma_maps.png`` (Sigma in a polar projection, or on the shearing sheet's
  Cartesian box in H0, log colour scale, at up to six
  outputs from first to last; bound clumps found by the fragment detector circled, confirmed
  fragments of the scene's tracker in the snapshot's ``scene_memo`` labelled; each radial tick
  labelled with its unit, r0), ``sigma_last.png`` (the last output, large);
- 1D runs: ``profiles_1d.png`` (Sigma, P, v_r and the entropy ln(P / Sigma^gamma) against r, one
  curve per output coloured by time);
- every run: ``profiles.png`` (the snapshots' radial profiles, ``profile_<name>`` such as
  ``sigma_mean``, ``q`` (Toomre's Q), ``alpha_grav``, ``alpha_reyn``, over time; the ring-mean
  Sigma when a scene saves none) and ``history.png`` (:mod:`gridisc.analysis.history_plot`);
- ``movie=true``: ``sigma.gif`` (Pillow, always) and ``sigma.mp4`` where ffmpeg is on the PATH.

Every axis carries its unit (code units: G = M_star = r0 = 1, t0 = 1/Omega(r0)), and a run's
times are in one unit in all its figures (:func:`time_unit`), named on each time axis, colour
bar and map title.

matplotlib is imported here only, lazily (Agg backend). Python use::

    from gridisc.analysis.run_plots import plot_run, run_figures
    paths = plot_run("runs/frag", movie=True)
    figs = run_figures("runs/frag")          # [(file name, figure)], not saved
"""
from __future__ import annotations

import json
import logging
import math
import shutil
from pathlib import Path

import numpy as np

# the history panels' helpers, re-exported here (their home before history_plot)
from gridisc.analysis.history_plot import (  # noqa: F401
    BUDGET,
    CONSERVED,
    HISTORY_PANELS,
    budget_rates,
    conserved_changes,
    history_figure,
    history_panels,
    pretty_units,
)
from gridisc.errors import ConfigError, GridiscError
from gridisc.io.snapshot import FIELD_ATTRS

log = logging.getLogger(__name__)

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
    run_dir = Path(run_dir)
    data = _read(run_dir)
    out = Path(out) if out else run_dir / "plots"
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"plot: out={out} cannot be created: {exc.strerror or exc}") \
            from None
    plt = _plt()
    written = []
    from gridisc.version import png_metadata
    try:
        config = (run_dir / "config.toml").read_text()
    except OSError:
        config = ""
    meta = png_metadata(run_dir.resolve(), config)
    for name, fig in _figures(plt, data):
        fig.savefig(out / name, dpi=DPI.get(name, 110), metadata=meta)
        plt.close(fig)
        written.append(out / name)
    if out == run_dir / "plots" and not any(p.name == "history.png" for p in written):
        # the run's own plots/: an earlier plot's history.png is not of this history (an
        # out= given is left as it is: its files may be anyone's)
        (out / "history.png").unlink(missing_ok=True)
    if movie:
        written += (_movie_2d(plt, data, out) if data.two_d else _movie_1d(plt, data, out))
    return written


def run_figures(run_dir) -> list[tuple[str, object]]:
    """(file name, matplotlib figure) of every PNG :func:`plot_run` writes, not saved (the
    caller closes them)."""
    return _figures(_plt(), _read(Path(run_dir)))


DPI = {"sigma_last.png": 120}


def _read(run_dir: Path):
    """What the figures need of a run: every snapshot's summary (one 2D snapshot in memory
    at a time), its clumps, and the run's one time unit."""
    from types import SimpleNamespace

    from gridisc.io.snapshot import load, snapshots_in
    if not run_dir.is_dir():
        raise ConfigError(f"plot: {run_dir} does not exist" if not run_dir.exists() else
                          f"plot: {run_dir} is not a directory (give a run's directory)")
    paths = snapshots_in(run_dir)
    if not paths:
        raise ConfigError(f"plot: {run_dir} has no snapshots/snap_*.h5 (is it a run directory?)")
    first = load(paths[0])
    d = SimpleNamespace(run_dir=run_dir, paths=paths, unit=time_unit(first),
                        planar=first.grid.get("geometry") == "planar", problem=first.problem,
                        sheet=first.grid.get("geometry") == "sheet")
    d.two_d = first.fields["sigma"].shape[1] > 1 and not d.planar
    if d.two_d:
        d.lights, d.clumps = [], []
        for p in paths:
            snap = load(p)
            d.lights.append(_light(snap, d.unit))
            # the clump detector works on the polar grid only (the sheet's is not wired)
            d.clumps.append(None if d.sheet else _clumps(snap))
        d.norm = _sigma_norm(d.lights)
    else:
        d.snaps = [load(p) for p in paths]      # 1D: small
        d.lights = [_light(s, d.unit) for s in d.snaps]
    return d


def _figures(plt, d) -> list[tuple[str, object]]:
    figs = []
    if d.two_d:
        figs += _sigma_maps(plt, d)
    else:
        figs.append(("profiles_1d.png", _profiles_1d(plt, d)))
    figs.append(("profiles.png", _profiles(plt, d)))
    from gridisc.io.history import load_history
    try:
        h = load_history(d.run_dir, pandas=False)
    except GridiscError:
        h = {}
    fig = history_figure(plt, h, d.unit, d.problem,
                         **({"units_note": "sheet units: Ω = Σ₀ = c_s0 = H₀ = 1, t₀ = 1/Ω"}
                            if getattr(d, "sheet", False) else {}))
    if fig is not None:
        figs.append(("history.png", fig))
    else:
        # said, not silent (before 2026-12-25 history.png was left out without a word)
        log.warning("plot: no history.png: %s has no history.csv with two rows or more "
                    "(io.history_every=0, a run of one step, or the file was removed)",
                    d.run_dir)
    return figs


def time_unit(snap) -> tuple[str, float]:
    """(name, length in t0) of the one unit a run's times are shown in, in all its figures:
    the scene's (recorded in the snapshot, e.g. outer orbits), else orbits at r0 (2 pi t0),
    and t0 itself for a planar run (no orbit)."""
    name = snap.attrs.get("time_unit_name")
    if name:
        return str(name), float(snap.attrs["time_unit"])
    if snap.grid.get("geometry") == "planar":
        return "t₀", 1.0
    return "orbits at r₀", 2 * math.pi


def t_label(unit) -> str:
    """The time axis label (and colour bar label) of a run's figures."""
    return f"t [{unit[0]}]"


def r_label(planar: bool = False) -> str:
    return "x [r₀]" if planar else "r [r₀]"


def _light(snap, unit):
    """What the summary plots need of a snapshot (so that a long run is not held in memory)."""
    from types import SimpleNamespace
    sig = snap["sigma"]
    return SimpleNamespace(time=snap.time, problem=snap.problem, profiles=dict(snap.profiles),
                           unit=unit, grid={"r_centres": snap.grid["r_centres"]},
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


def _draw_sheet(ax, snap, norm, unit, cmap="viridis"):
    """The shearing sheet's Sigma on its Cartesian box: x (radial) across, y up, in H0."""
    g = snap.grid
    m = ax.pcolormesh(g["r_faces"], g["phi_faces"], snap["sigma"].T, norm=norm, cmap=cmap,
                      shading="flat", rasterized=True)
    ax.set_aspect("equal")
    ax.set_xlabel("x [H₀]", fontsize=8)
    ax.set_ylabel("y [H₀]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(f"t = {snap.time / unit[1]:.3g} {unit[0]}\n(the sheet's clumps are in its "
                 f"summary, not drawn)", fontsize=8)
    return m


def _draw_map(ax, snap, norm, cl, unit, cmap="viridis"):
    if cl is None:
        return _draw_sheet(ax, snap, norm, unit, cmap)
    g = snap.grid
    m = ax.pcolormesh(g["phi_faces"], g["r_faces"], snap["sigma"], norm=norm, cmap=cmap,
                      shading="flat", rasterized=True)
    ax.set_ylim(0, g["r_faces"][-1])
    ax.set_rorigin(0)
    ax.grid(alpha=0.25, color="w", lw=0.5)
    ax.set_xticklabels([])
    rmax = g["r_faces"][-1]
    ticks = [t for t in _nice_ticks(rmax) if t < rmax]
    # each radial tick carries its unit: a polar axes has no room for an r label of its own
    ax.set_yticks(ticks, [f"{t:g} r₀" for t in ticks])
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
    ax.set_title(f"t = {snap.time / unit[1]:.3g} {unit[0]}\n{note}", fontsize=8)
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


def _sigma_label(sheet: bool = False) -> str:
    """Sigma's colour-bar label: the disc's code units, or the sheet's Sigma0."""
    return "Σ [Σ₀]" if sheet else f"Σ {pretty_units(FIELD_ATTRS['sigma']['units'])}"


def _sigma_maps(plt, d) -> list[tuple[str, object]]:
    from gridisc.io.snapshot import load
    k = len(d.paths)
    pick = sorted(set(np.linspace(0, k - 1, min(6, k)).round().astype(int)))
    ncol = min(3, len(pick))
    nrow = math.ceil(len(pick) / ncol)
    proj = {} if d.sheet else {"projection": "polar"}
    fig, axes = plt.subplots(nrow, ncol, subplot_kw=proj,
                             figsize=(3.3 * ncol + 1.2, 3.5 * nrow), squeeze=False,
                             layout="constrained")
    for ax in axes.flat[len(pick):]:
        ax.set_visible(False)
    for ax, n in zip(axes.flat, pick):
        m = _draw_map(ax, load(d.paths[n]), d.norm, d.clumps[n], d.unit)
    fig.colorbar(m, ax=axes, label=_sigma_label(d.sheet), shrink=0.8)
    fig.suptitle(f"{d.problem}: surface density" + ("" if d.sheet else
                 " (dashed circles: bound clumps, 2 Hill radii; solid: confirmed fragments)"),
                 fontsize=9)
    fig2, ax = plt.subplots(subplot_kw=proj, figsize=(6.4, 5.6),
                            layout="constrained")
    m = _draw_map(ax, load(d.paths[-1]), d.norm, d.clumps[-1], d.unit)
    fig2.colorbar(m, ax=ax, label=_sigma_label(d.sheet), shrink=0.85)
    return [("sigma_maps.png", fig), ("sigma_last.png", fig2)]


def _time_colours(plt, snaps, unit):
    """Each snapshot's colour by its time in the run's unit, and the colour bar's mappable."""
    import matplotlib as mpl
    t = np.array([s.time for s in snaps]) / unit[1]
    norm = mpl.colors.Normalize(vmin=t.min(), vmax=t.max() if t.max() > t.min() else t.min() + 1)
    cmap = plt.get_cmap("viridis")
    return [cmap(norm(x)) for x in t], mpl.cm.ScalarMappable(norm=norm, cmap=cmap)


def _profiles_1d(plt, d):
    snaps = d.snaps
    colours, sm = _time_colours(plt, snaps, d.unit)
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
    u = {k: pretty_units(FIELD_ATTRS[k]["units"]) for k in ("sigma", "e", "vr")}
    for ax, lab in zip(axes.flat, (f"Σ {u['sigma']}", f"P = (γ − 1) e {u['e']}",
                                   f"v_r {u['vr']}", "entropy ln(P/Σ^γ) (dimensionless)")):
        ax.set_ylabel(lab)
        ax.set_xlabel(r_label(d.planar))
        ax.tick_params(labelbottom=True)
    fig.colorbar(sm, ax=axes, label=t_label(d.unit))
    fig.suptitle(f"{snaps[0].problem}: profiles at {len(snaps)} outputs", fontsize=10)
    return fig


def _gamma(s) -> float:
    try:
        return float(s.config["eos"]["gamma"]["value"])
    except (KeyError, TypeError):
        return 1.4


# the saved profiles a scene is known to write: name -> (title, unit); others: their name
PROFILES = {
    "sigma_mean": ("⟨Σ⟩_φ, the ring mean of Σ", FIELD_ATTRS["sigma"]["units"]),
    "q": ("Toomre Q = c_s κ / (π G Σ) of the ring means (dotted: Q = 1)", "1"),
    "toomre_q": ("Toomre Q = c_s κ / (π G Σ) (dotted: Q = 1)", "1"),
    "alpha_reyn": ("α_Reynolds, the Reynolds stress over ⟨Σ c_s²⟩", "1"),
    "alpha_grav": ("α_grav, the gravitational stress over ⟨Σ c_s²⟩", "1"),
}
RING_MEAN = "sigma_mean (ring mean of Σ)"


def _profiles(plt, d):
    snaps = d.lights
    names = []
    for s in snaps:
        names += [n for n in s.profiles if n not in names]
    if not names:
        names = [RING_MEAN]
    colours, sm = _time_colours(plt, snaps, d.unit)
    ncol = min(2, len(names))
    nrow = math.ceil(len(names) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.8 * ncol + 1, 3.3 * nrow), squeeze=False,
                             sharex=True, layout="constrained")
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, names):
        allpos, ymax = True, 0.0
        for s, c in zip(snaps, colours):
            y = s.profiles.get(name) if s.profiles else None
            if y is None and name == RING_MEAN:
                y = s.sigma_mean
            if y is None:
                continue
            fin = np.asarray(y)[np.isfinite(y)]
            allpos &= bool(np.all(fin > 0))
            ymax = max(ymax, float(np.abs(fin).max()) if fin.size else 0.0)
            ax.plot(s.grid["r_centres"], y, color=c, lw=1)
        title, unit = PROFILES.get("sigma_mean" if name == RING_MEAN else name.lower(),
                                   (name, ""))
        if name.lower() in ("q", "q_r", "toomre_q"):
            ax.axhline(1.0, color="k", ls=":", lw=1)
        # symlog for signed profiles (stresses): linear within 1 % of the largest |value|
        ax.set_yscale("log" if allpos else "symlog", **({} if allpos else
                                                       {"linthresh": 0.01 * ymax or 1.0}))
        ax.set_xscale("linear" if d.planar or d.sheet else "log")
        ax.set_title(title, fontsize=8)
        short = title.split(" = ")[0].split(",")[0]
        if d.sheet and name == RING_MEAN:        # the mean over y of the sheet, in Sigma0
            title, short, unit = "⟨Σ⟩_y", "⟨Σ⟩_y", ""
            ax.set_title(title, fontsize=8)
        ax.set_ylabel(f"{short} {pretty_units(unit) if unit else '[Σ₀]' if d.sheet else ''}",
                      fontsize=8)
        ax.set_xlabel("x [H₀]" if d.sheet else r_label(d.planar), fontsize=8)
        ax.tick_params(which="both", labelbottom=True, labelsize=7)
    fig.colorbar(sm, ax=axes, label=t_label(d.unit))
    return fig


def _writers():
    from matplotlib.animation import FFMpegWriter, PillowWriter
    w = [("sigma.gif", PillowWriter(fps=4))]
    if shutil.which("ffmpeg"):
        w.append(("sigma.mp4", FFMpegWriter(fps=4)))
    return w


def _movie_2d(plt, d, out) -> list[Path]:
    from gridisc.io.snapshot import load
    written = []
    for name, writer in _writers():
        fig = plt.figure(figsize=(6.0, 5.2), layout="constrained")
        with writer.saving(fig, str(out / name), dpi=90):
            for n, p in enumerate(d.paths):
                fig.clf()
                ax = fig.add_subplot(**({} if d.sheet else {"projection": "polar"}))
                m = _draw_map(ax, load(p), d.norm, d.clumps[n], d.unit)
                fig.colorbar(m, ax=ax, label=_sigma_label(d.sheet), shrink=0.85)
                writer.grab_frame()
        plt.close(fig)
        written.append(out / name)
    return written


def _movie_1d(plt, d, out) -> list[Path]:
    snaps = d.snaps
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
                ax.set_xlabel(r_label(d.planar))
                ax.set_ylabel(_sigma_label())
                ax.set_title(f"{s.problem}: t = {s.time / d.unit[1]:.4g} {d.unit[0]}",
                             fontsize=9)
                writer.grab_frame()
        plt.close(fig)
        written.append(out / name)
    return written
