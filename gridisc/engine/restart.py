"""Continuing a run from one of its snapshots.

A restart is validated here, before the run deletes anything: the snapshot must be of this
scene, solver and physics, hold every evolved field, fit this grid and hold a physical state
before ``tmax``; if it sits in a run's ``snapshots/`` directory, that run's configuration must be
this one (but for what a restart may change) and its history must be readable. The run then
continues where the snapshot stood: time, step, output number, counters, the scene's memo and
the first time step, so ``restart=`` continues bit for bit.

What the command line may change on a restart is a configuration policy
(:func:`gridisc.config.layers.check_restart_changes`).
"""
from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path
from typing import Any

import numpy as np

from gridisc.config.convert import shown
from gridisc.config.schema import RESTART_MAY_CHANGE, Config
from gridisc.errors import ConfigError, GridiscError, PhysicalStateError
from gridisc.io.history import History, read_history
from gridisc.io.snapshot import Snapshot, load

log = logging.getLogger("gridisc")


@dataclasses.dataclass
class Resumed:
    """Where a run stood at its snapshot, and what it had counted up to there."""
    t: float
    step: int
    out_index: int                       # the number of the snapshot (files number on from it)
    limiter_counts: dict[str, int]
    retries: int
    memo: dict[str, Any]                 # the scene's memo, without its reason to stop
    dt0: float | None                    # the run's first time step (for run.dt_floor)


def open_restart(path: str, cfg: Config, problem, solver) -> Snapshot:
    """Read the snapshot at ``path``, check it belongs to this run and load its state into
    ``solver``; every failure is a :class:`ConfigError` and changes nothing on disk."""
    snap = load(path)
    check_same_setup(snap, cfg, solver)
    check_code_version(snap)
    source = source_run_dir(snap)
    if source is not None and (source / "config.json").exists():
        check_same_run(snap, source / "config.json", problem)
    if source is not None and (source / "history.csv").exists():
        check_history(source / "history.csv")
    if cfg.run.regrid > 1:
        load_refined(snap, cfg, solver)
    else:
        load_state(snap, solver)
    check_before_tmax(snap, cfg)
    return snap


def check_code_version(snap: Snapshot) -> None:
    """A snapshot written by another code version is continued, with a warning: a restart
    continues a run exactly only under the code that wrote it (a kernel's rounding, or a
    fix, may move the continued run's last bits or more)."""
    from gridisc.version import code_version
    theirs, mine = str(snap.attrs.get("gridisc_version", "")), code_version()
    if theirs and theirs != mine:
        log.warning("restart: %s was written by gridisc %s and continues under %s: the "
                    "continued run need not match one run through by either version",
                    snap.path, theirs, mine)


def check_same_setup(snap: Snapshot, cfg: Config, solver) -> None:
    """The snapshot is of this scene and solver, ran the same physics and holds every field
    the solver evolves."""
    if snap.problem != cfg.problem or snap.solver != cfg.run.solver:
        raise ConfigError(f"restart: {snap.path} is a {snap.problem}/{snap.solver} run, "
                          f"not {cfg.problem}/{cfg.run.solver}")
    if tuple(snap.physics) != tuple(solver.physics):
        raise ConfigError(f"restart: {snap.path} was run with the physics "
                          f"{', '.join(snap.physics)}, not {', '.join(solver.physics)}")
    missing = [k for k in solver.state.evolved if k not in snap.fields] \
        if hasattr(solver, "state") else []
    later = [k for k in missing if solver.state.specs[k].restart_default is not None]
    if later:
        log.warning(
            "restart: %s lacks %s (made before the field existed): it starts at %s here, so "
            "it counts from the restart on", snap.path, ", ".join(later),
            ", ".join(str(solver.state.specs[k].restart_default) for k in later))
        for k in later:
            solver.state[k][...] = solver.state.specs[k].restart_default
    missing = [k for k in missing if k not in later]
    if missing:
        raise ConfigError(f"restart: {snap.path} lacks the field(s) {', '.join(missing)}")


def check_same_run(snap: Snapshot, config_json: Path, problem) -> None:
    """A snapshot put into another run's directory is refused: its configuration must be
    the directory's, but for what a restart may change."""
    try:
        saved = json.loads(config_json.read_text())["config"]
    except (OSError, ValueError, KeyError):
        raise ConfigError(f"restart: {config_json} is unreadable; nothing was changed") \
            from None
    mine = snap.config_values()
    free = set(RESTART_MAY_CHANGE) | {f"{problem.name}.{a}" for a in problem.analysis_only}
    for sec, keys in saved.items():
        for k, d in keys.items():
            key = f"{sec}.{k}"
            if key in free or key.startswith("io.") or key not in mine:
                continue
            if mine[key] != d["value"]:
                raise ConfigError(f"restart: {snap.path} does not belong to the run in "
                                  f"{config_json.parent} ({key} is {shown(mine[key])} there, "
                                  f"{shown(d['value'])} in the snapshot); restart it into its own outdir=")


def check_history(history_csv: Path) -> None:
    """The continued run's history is readable (the restart rewrites it)."""
    try:
        read_history(history_csv)
    except GridiscError as exc:
        raise ConfigError(f"restart: {exc}; nothing was changed") from None


def load_state(snap: Snapshot, solver) -> None:
    """The snapshot's fields (and the solver's own state) into ``solver``, checked physical."""
    try:
        solver.load_fields(snap.fields)
        if snap.solver_state and hasattr(solver, "load_solver_state"):
            solver.load_solver_state(snap.solver_state)
        solver.check(snap.time, snap.step)
    except PhysicalStateError as exc:
        raise ConfigError(f"restart: {snap.path} holds an unphysical state ({exc}); "
                          f"restart from an earlier snapshot") from None
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"restart: {snap.path} does not fit this grid: {exc}") from None


def load_refined(snap: Snapshot, cfg: Config, solver) -> None:
    """``run.regrid`` = k: the snapshot's state prolonged onto the k-times finer grid of this
    run (conserving mass, angular momentum and energy, :mod:`gridisc.mesh.regrid`), with the
    operators' run state (cooling clock, softening, boundary fluxes) as it was. The solver's
    clock is set to the snapshot's time first, so a shearing sheet's ghost rows are filled at
    the snapshot's shift D(t) when the fields load (and the state check reads them)."""
    from gridisc.mesh.grid import Grid
    from gridisc.mesh.regrid import prolong
    v = snap.config_values()
    coarse = Grid(v["grid.nr"], v["grid.rmin"], v["grid.rmax"], nphi=v["grid.nphi"],
                  spacing=v["grid.spacing"], geometry=v["grid.geometry"],
                  omega_frame=v["grid.omega_frame"], ly=v.get("grid.ly", 0.0),
                  omega_sheet=v.get("grid.omega_sheet", 1.0),
                  q_shear=v.get("grid.shear_q", 1.5))
    try:
        fine, fields = prolong(snap.fields, snap.centring, coarse, cfg.run.regrid,
                               cfg.boundary.inner, cfg.boundary.outer, t=snap.time)
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"restart: {snap.path} cannot be refined: {exc}") from None
    g = solver.grid
    if (fine.nr, fine.nphi) != (g.nr, g.nphi) or not np.allclose(
            fine.r_f, g.r_f, rtol=1e-13, atol=0):
        raise ConfigError(f"restart: the refined grid of {snap.path} ({fine.nr} x {fine.nphi}) "
                          f"is not this run's ({g.nr} x {g.nphi})")
    if hasattr(solver, "set_time"):
        solver.set_time(snap.time)
    solver.load_fields(fields)
    if snap.solver_state and hasattr(solver, "load_solver_state"):
        solver.load_solver_state(snap.solver_state)
    try:
        solver.check(snap.time, snap.step)
    except PhysicalStateError as exc:
        raise ConfigError(f"restart: the refined state of {snap.path} is unphysical ({exc})") \
            from None


def check_before_tmax(snap: Snapshot, cfg: Config) -> None:
    if not snap.time < cfg.run.tmax:
        raise ConfigError(f"restart: {snap.path} is at t={snap.time:.6g}, not before "
                          f"tmax={cfg.run.tmax:.6g}; give a larger tmax")


def resumed(snap: Snapshot) -> Resumed:
    """Where the run stood at ``snap``: its clock, its counters, its memo."""
    attrs = snap.attrs
    limiter_counts: dict[str, int] = {}
    retries = 0
    if "limiter_counts" in attrs:
        limiter_counts = dict(json.loads(attrs["limiter_counts"]))
        retries = int(attrs.get("retries", 0))
    memo = json.loads(attrs.get("scene_memo", "{}"))
    # a restart continues: why the earlier run stopped is not a reason to stop now (a scene's
    # hook sets it again if it still holds, e.g. stop_on_fragment)
    memo.pop("stop", None)
    dt0 = attrs.get("dt0", None)
    return Resumed(t=snap.time, step=snap.step, out_index=int(attrs.get("output_index", 0)),
                   limiter_counts=limiter_counts, retries=retries, memo=memo,
                   dt0=float(dt0) if dt0 not in (None, "null") else None)


def source_run_dir(snap: Snapshot) -> Path | None:
    """The run directory a restart snapshot belongs to (None if it is a loose file); a path
    through a link with another name is followed to the file itself."""
    p = Path(snap.path).parent
    if p.name not in ("snapshots", "checkpoints"):
        p = Path(snap.path).resolve().parent
    return p.parent if p.name in ("snapshots", "checkpoints") else None


def own_run_dir(snap: Snapshot) -> Path:
    """Where the continued run writes when no outdir= is given: the snapshot's own run."""
    source = source_run_dir(snap)
    if source is None:
        raise ConfigError(f"restart: {snap.path} is not inside a run's snapshots/ or checkpoints/; "
                          f"give outdir= for the continued run")
    return source


def drop_later_snapshots(out: Path, out_index: int, overwrite: bool) -> None:
    """Continuing in the snapshot's own run directory: the snapshots after it are replaced
    (only with ``overwrite``), and the summary goes, which described the run before this
    continuation (an ``ok`` one stayed while the continuation ran, and after it if it was
    killed: before 2026-12-25 it went only with later snapshots)."""
    from gridisc.io.snapshot import snapshot_number, snapshots_in
    later = [p for p in snapshots_in(out) if snapshot_number(p) > out_index]
    if later and not overwrite:
        raise ConfigError(f"restart: {out} already has later snapshots ({later[0].name}"
                          f"{' ...' if len(later) > 1 else ''}); set overwrite=true to "
                          f"replace them, or continue into a new outdir=")
    for p in later:
        p.unlink()
    (out / "summary.json").unlink(missing_ok=True)


def resume_history(history: History, snap: Snapshot, step: int) -> None:
    """The history continues from the source run's rows up to ``step``. A run directory
    without its ``history.csv`` (deleted, or not copied with the snapshots) continues with a
    history that starts at the restart: one warning says so."""
    source = source_run_dir(snap)
    if source is not None and not (source / "history.csv").exists():
        log.warning("restart: %s is missing, so the continued run's history starts at the "
                    "restart (step %d, t=%.6g) and lacks the rows before it",
                    source / "history.csv", step, snap.time)
    history.resume(step, source / "history.csv" if source else None,
                   expect_row=snap.path.parent.name != "checkpoints")
