"""Build a run from a Config and drive it: time loop, output cadence, progress, summary.

Numerics live in the solvers and operators; this module only decides when things happen.
"""
from __future__ import annotations

import bisect
import json
import logging
import math
import time
from pathlib import Path
from typing import Any, Callable


from . import code_version
from . import problems as problem_registry
from .config import Config, default_outdir
from .errors import ConfigError, PhysicalStateError
from .io import History, load, write_json, write_snapshot, atomic_write_text
from .solvers import make_solver

log = logging.getLogger("gridisc")


def output_times(tmax: float, dt_out: float) -> list[float]:
    """Snapshot times: 0, dt_out, 2 dt_out, ... (< tmax), then tmax."""
    times = [0.0]
    if dt_out > 0:
        k = 1
        while k * dt_out < tmax * (1 - 1e-12):
            times.append(k * dt_out)
            k += 1
    times.append(tmax)
    return times


class Simulation:
    def __init__(self, cfg: Config):
        self.cfg = cfg
        self.problem = problem_registry.get(cfg.problem)
        self.params = cfg.get(self.problem.name)
        self.solver = make_solver(cfg, self.problem)
        self.t, self.step, self.out_index = 0.0, 0, 0
        self.restart = None
        if cfg.run.restart:
            snap = load(cfg.run.restart)
            if snap.problem != cfg.problem or snap.solver != cfg.run.solver:
                raise ConfigError(f"restart: {snap.path} is a {snap.problem}/{snap.solver} run, "
                                  f"not {cfg.problem}/{cfg.run.solver}")
            self.solver.load_fields(snap.fields)
            if snap.solver_state and hasattr(self.solver, "load_solver_state"):
                self.solver.load_solver_state(snap.solver_state)
            self.t, self.step = snap.time, snap.step
            self.out_index = int(snap.attrs.get("output_index", 0))
            self.restart = snap
            if not self.t < cfg.run.tmax:
                raise ConfigError(f"restart: {snap.path} is at t={self.t:.6g}, not before "
                                  f"tmax={cfg.run.tmax:.6g}; give a larger tmax")
        self.limiter_counts: dict[str, int] = {}
        if self.restart is not None and "limiter_counts" in self.restart.attrs:
            self.limiter_counts = dict(json.loads(self.restart.attrs["limiter_counts"]))

    # -- outputs ---------------------------------------------------------------------------
    def _source_run_dir(self) -> Path | None:
        """The run directory a restart snapshot belongs to (None if it is a loose file)."""
        p = self.restart.path.parent
        return p.parent if p.name == "snapshots" else None

    def _prepare_outdir(self) -> Path:
        cfg = self.cfg
        source = self._source_run_dir() if self.restart is not None else None
        if cfg.run.outdir:
            out = Path(cfg.run.outdir)
        elif self.restart is not None:
            if source is None:
                raise ConfigError(f"restart: {self.restart.path} is not inside a run's "
                                  f"snapshots/ directory; give outdir= for the continued run")
            out = source
        else:
            try:
                out = default_outdir(cfg)
            except OSError as exc:
                raise ConfigError(f"cannot create a run directory under runs/: "
                                  f"{exc.strerror or exc}") from None
        continuing = source is not None and out.resolve() == source.resolve()
        if out.exists() and not out.is_dir():
            raise ConfigError(f"outdir {out} exists and is not a directory")
        if continuing:
            later = [p for p in sorted((out / "snapshots").glob("snap_*.h5"))
                     if int(p.stem.split("_")[1]) > self.out_index]
            if later and not cfg.run.overwrite:
                raise ConfigError(f"restart: {out} already has later snapshots ({later[0].name}"
                                  f"{' ...' if len(later) > 1 else ''}); set overwrite=true to "
                                  f"replace them, or continue into a new outdir=")
            for p in later:
                p.unlink()
            if later and (out / "summary.json").exists():
                (out / "summary.json").unlink()      # it described the replaced outputs
        elif out.exists() and any(out.iterdir()) and not cfg.run.overwrite:
            raise ConfigError(f"outdir {out} already holds a run; choose another outdir or set "
                              f"overwrite=true")
        try:
            (out / "snapshots").mkdir(parents=True, exist_ok=True)
            probe = out / ".gridisc-write-test"
            probe.write_text("ok")
            probe.unlink()
            from .io import clean_stale_temporaries     # what a killed write (kill -9) left
            clean_stale_temporaries(out)
        except OSError as exc:
            raise ConfigError(f"outdir {out} cannot be written: {exc.strerror or exc}") from None
        if cfg.run.overwrite and not continuing:
            for f in (out / "snapshots").glob("snap_*.h5"):
                f.unlink()
            for name in ("summary.json", "history.csv"):
                if (out / name).exists():
                    (out / name).unlink()
        return out

    def _meta(self) -> dict[str, Any]:
        return {"gridisc_version": code_version(), "problem": self.cfg.problem,
                "solver": self.cfg.run.solver, "physics": list(self.solver.physics),
                "config": self.cfg.to_json(), "output_index": self.out_index,
                "limiter_counts": json.dumps(self.limiter_counts)}

    def _write_snapshot(self) -> Path:
        path = self.outdir / "snapshots" / f"snap_{self.out_index:05d}.h5"
        solver = self.solver
        sstate = solver.solver_state() if hasattr(solver, "solver_state") else None
        meta = self._meta()
        if hasattr(solver, "snapshot_attrs"):
            meta.update(solver.snapshot_attrs())
        # the scene's output hook: radial profiles saved beside the fields
        profiles = self.problem.on_output(solver.solution(self.t), self.params) \
            if self.problem.has_output_hook else {}
        write_snapshot(path, grid=solver.grid, fields=solver.fields(), time=self.t,
                       step=self.step, meta=meta, solver_state=sstate, profiles=profiles)
        self.snapshots.append(str(path))
        return path

    def _history_row(self, dt: float, limiter: str) -> dict[str, Any]:
        row: dict[str, Any] = {"step": self.step, "t": self.t, "dt": dt, "limiter": limiter}
        row.update(self.solver.diagnostics())
        return row

    # -- the run -----------------------------------------------------------------------------
    def run(self, progress: Callable[[dict], None] | None = None) -> dict[str, Any]:
        cfg, solver = self.cfg, self.solver
        self.outdir = self._prepare_outdir()
        atomic_write_text(self.outdir / "config.json", cfg.to_json() + "\n")
        atomic_write_text(self.outdir / "config.toml", cfg.to_toml())
        self.snapshots: list[str] = []
        history = History(self.outdir / "history.csv", cfg.io.history_every)
        times = output_times(cfg.run.tmax, cfg.io.dt_out)
        if self.restart is not None:
            source = self._source_run_dir()
            history.resume(self.step, source / "history.csv" if source else None)
        else:
            history.add(self._history_row(0.0, ""))
            self._write_snapshot()
        # the next output is the first output time after t; files are numbered on from the
        # last one written, whatever the cadence (a restart may change io.dt_out or tmax)
        next_k = bisect.bisect_right(times, self.t)

        tw = time.perf_counter()
        solver.warmup()
        warmup_s = time.perf_counter() - tw
        t_start, step_start = self.t, self.step
        io_s = 0.0
        status, error = "ok", None
        t0 = time.perf_counter()
        last_report = t0
        try:
            while next_k < len(times):
                if self.step >= cfg.run.max_steps:
                    raise PhysicalStateError(f"run.max_steps={cfg.run.max_steps} reached at "
                                             f"t={self.t:.6g} before tmax={cfg.run.tmax}")
                dt, limiter = solver.max_dt(self.t, self.step)
                t_next = times[next_k]
                hit = self.t + dt >= t_next
                if hit:
                    dt = t_next - self.t
                solver.advance(dt, self.step)
                self.step += 1
                self.t = t_next if hit else self.t + dt
                self.limiter_counts[limiter] = self.limiter_counts.get(limiter, 0) + 1
                if hit or self.step % history.every == 0:
                    history.add(self._history_row(dt, limiter))
                if hit:
                    ti = time.perf_counter()
                    solver.check(self.t, self.step)
                    self.out_index += 1
                    self._write_snapshot()
                    history.write()
                    next_k += 1
                    io_s += time.perf_counter() - ti
                now = time.perf_counter()
                if progress is not None and now - last_report > 0.25:
                    last_report = now
                    frac = (self.t - t_start) / max(cfg.run.tmax - t_start, 1e-300)
                    el = now - t0
                    progress({"t": self.t, "tmax": cfg.run.tmax, "step": self.step,
                              "elapsed_s": el, "dt": dt, "limiter": limiter,
                              "eta_s": el * (1 - frac) / frac if frac > 0 else math.nan})
        except PhysicalStateError as exc:
            status, error = "failed", str(exc)
        except KeyboardInterrupt:
            # keep what there is: the history so far and a summary saying where it stopped
            status, error = "interrupted", f"interrupted at step {self.step}, t={self.t:.6g}"
        wall = time.perf_counter() - t0
        step_s = max(wall - io_s, 1e-12)
        steps_done = self.step - step_start
        summary: dict[str, Any] = {
            "status": status, "error": error, "problem": cfg.problem,
            "solver": cfg.run.solver, "physics": list(solver.physics),
            "t": self.t, "steps": self.step, "steps_this_run": steps_done,
            "n_cells": solver.n_cells, "wall_time_s": wall, "step_time_s": step_s,
            "io_time_s": io_s, "warmup_s": warmup_s,
            "cell_updates_per_s": solver.n_cells * steps_done / step_s,
            "limiter_counts": self.limiter_counts,
            "gridisc_version": code_version(), "outdir": str(self.outdir),
            "snapshots": self.snapshots,
            "restarted_from": str(self.restart.path) if self.restart is not None else None,
        }
        if status == "ok":
            results = self.problem.analyse(solver.solution(self.t), self.params)
            results.update(solver.extra_results())
            summary["results"] = results
        else:
            summary["results"] = {}
            summary["last_good_snapshot"] = self.snapshots[-1] if self.snapshots else \
                (str(self.restart.path) if self.restart else None)
        history.write()
        write_json(self.outdir / "summary.json", summary)
        self.summary = summary
        if status == "interrupted":
            raise KeyboardInterrupt(f"{error}; last snapshot: {summary['last_good_snapshot']}")
        if status != "ok":
            raise PhysicalStateError(f"{error}; last good snapshot: "
                                     f"{summary['last_good_snapshot']}")
        return summary
