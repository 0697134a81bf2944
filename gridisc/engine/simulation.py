"""Build a run from a Config and drive it: time loop, output cadence, progress, summary.

Numerics live in the solvers and operators; this module only decides when things happen, and
makes sure no run reports ``ok`` when it is not:

- the initial state is checked before anything is written (a bad one names the field, the
  cell and the value, and leaves a ``failed`` summary, no snapshot);
- every step is checked in the pass that computes the next time step; a step that produced an
  unphysical state is retried from the state before it with half the time step, at most
  ``run.retries`` times (counted in ``summary.json`` ``retries``); then the run fails with a
  message saying what to change;
- SIGINT, SIGTERM and SIGHUP (what ``timeout`` and batch schedulers send) stop the run after
  the step in progress: a checkpoint snapshot of the reached state, an ``interrupted``
  summary, and ``restart=`` from the checkpoint continues bit for bit. ``run.checkpoint_every``
  (wall-clock minutes) also writes checkpoints, and reaching ``run.max_steps`` saves the
  reached state;
- a write that fails (disk full, directory gone) stops the run with status ``io_error``;
  earlier snapshots and the history stay intact;
- a restart validates the snapshot (its state, its run, the history) before it deletes
  anything.
"""
from __future__ import annotations

import json
import logging
import math
import signal
import threading
import time
from pathlib import Path
from typing import Any, Callable

from gridisc.version import code_version
from gridisc.scene import loader as problem_registry
from gridisc.config.schema import RESTART_MAY_CHANGE, Config
from gridisc.config.layers import default_outdir
from gridisc.errors import ConfigError, GridiscError, OutputError, PhysicalStateError
from gridisc.io.history import History, read_history
from gridisc.io.snapshot import load, write_json, write_snapshot
from gridisc.io.files import atomic_write_text
from gridisc.engine.solvers import make_solver

log = logging.getLogger("gridisc")

# keep a copy of the state before each step (for retries) up to this many cells; larger runs
# keep one only for their first steps, where a step that the time step could not foresee (the
# viscosity the first step creates) happens: the copy costs ~3 % of a 2D step
RETRY_COPY_CELLS = 1 << 17
RETRY_COPY_FIRST_STEPS = 20


class OutputTimes:
    """Snapshot times 0, dt_out, 2 dt_out, ... (< tmax), then tmax: computed, never listed, so
    any cadence costs no memory."""

    def __init__(self, tmax: float, dt_out: float):
        self.tmax, self.dt_out = tmax, dt_out
        n = 0
        if dt_out > 0:
            n = max(math.ceil(tmax * (1 - 1e-12) / dt_out) - 1, 0)
            while (n + 1) * dt_out < tmax * (1 - 1e-12):
                n += 1
            while n > 0 and n * dt_out >= tmax * (1 - 1e-12):
                n -= 1
        self.n_inner = n                   # outputs strictly between 0 and tmax

    def __len__(self) -> int:
        return self.n_inner + 2

    def __getitem__(self, k: int) -> float:
        if k < 0 or k >= len(self):
            raise IndexError(k)
        return self.tmax if k == len(self) - 1 else k * self.dt_out

    def next_after(self, t: float) -> int:
        """The index of the first output time > t."""
        if t >= self.tmax:
            return len(self)
        if self.n_inner == 0:
            return 1 if t >= 0.0 else 0
        k = min(int(math.floor(t / self.dt_out)), self.n_inner)
        while k < len(self) and self[k] <= t:
            k += 1
        while k > 0 and self[k - 1] > t:
            k -= 1
        return k


def output_times(tmax: float, dt_out: float) -> list[float]:
    """The snapshot times as a list (for small cadences and tests)."""
    return list(OutputTimes(tmax, dt_out))


class _Stop(Exception):
    """A signal asked the run to stop after the step in progress."""


class Simulation:
    def __init__(self, cfg: Config):
        # the version of the code this process imported, fixed now: the tree may change under
        # a long run, and its outputs must name the code that runs, not the code at the end
        code_version()
        self.cfg = cfg
        self.problem = problem_registry.get(cfg.problem)
        self.params = cfg.get(self.problem.name)
        self.solver = make_solver(cfg, self.problem)
        self.t, self.step, self.out_index = 0.0, 0, 0
        self.restart = None
        self.retries = 0
        self.memo: dict[str, Any] = {}          # the scene's memo (see gridisc.scene.loader)
        self.dt0: float | None = None           # the run's first time step (for run.dt_floor)
        self.stopped_early: str | None = None
        if cfg.run.restart:
            self._load_restart(cfg.run.restart)
        self.limiter_counts: dict[str, int] = {}
        if self.restart is not None and "limiter_counts" in self.restart.attrs:
            self.limiter_counts = dict(json.loads(self.restart.attrs["limiter_counts"]))
            self.retries = int(self.restart.attrs.get("retries", 0))
        if self.restart is not None:
            self.memo = json.loads(self.restart.attrs.get("scene_memo", "{}"))
            # a restart continues: why the earlier run stopped is not a reason to stop now (a
            # scene's hook sets it again if it still holds, e.g. stop_on_fragment)
            self.memo.pop("stop", None)
            dt0 = self.restart.attrs.get("dt0", None)
            self.dt0 = float(dt0) if dt0 not in (None, "null") else None
        # operators' output-only fields: not yet computed (a restart loads the evolved fields)
        self._outputs = "unset"

    # -- restart: everything is validated here, before run() deletes anything ---------------
    def _load_restart(self, path: str) -> None:
        cfg = self.cfg
        snap = load(path)
        if snap.problem != cfg.problem or snap.solver != cfg.run.solver:
            raise ConfigError(f"restart: {snap.path} is a {snap.problem}/{snap.solver} run, "
                              f"not {cfg.problem}/{cfg.run.solver}")
        if tuple(snap.physics) != tuple(self.solver.physics):
            raise ConfigError(f"restart: {snap.path} was run with the physics "
                              f"{', '.join(snap.physics)}, not {', '.join(self.solver.physics)}")
        missing = [k for k in self.solver.state.evolved if k not in snap.fields] \
            if hasattr(self.solver, "state") else []
        if missing:
            raise ConfigError(f"restart: {snap.path} lacks the field(s) {', '.join(missing)}")
        self.restart = snap
        source = self._source_run_dir()
        if source is not None and (source / "config.json").exists():
            self._check_same_run(snap, source / "config.json")
        if source is not None and (source / "history.csv").exists():
            try:
                read_history(source / "history.csv")
            except GridiscError as exc:
                raise ConfigError(f"restart: {exc}; nothing was changed") from None
        try:
            self.solver.load_fields(snap.fields)
            if snap.solver_state and hasattr(self.solver, "load_solver_state"):
                self.solver.load_solver_state(snap.solver_state)
            self.solver.check(snap.time, snap.step)
        except PhysicalStateError as exc:
            raise ConfigError(f"restart: {snap.path} holds an unphysical state ({exc}); "
                              f"restart from an earlier snapshot") from None
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"restart: {snap.path} does not fit this grid: {exc}") from None
        self.t, self.step = snap.time, snap.step
        self.out_index = int(snap.attrs.get("output_index", 0))
        if not self.t < cfg.run.tmax:
            raise ConfigError(f"restart: {snap.path} is at t={self.t:.6g}, not before "
                              f"tmax={cfg.run.tmax:.6g}; give a larger tmax")

    def _check_same_run(self, snap, config_json: Path) -> None:
        """A snapshot put into another run's directory is refused: its configuration must be
        the directory's, but for what a restart may change."""
        try:
            saved = json.loads(config_json.read_text())["config"]
        except (OSError, ValueError, KeyError):
            raise ConfigError(f"restart: {config_json} is unreadable; nothing was changed") \
                from None
        mine = snap.config_values()
        free = set(RESTART_MAY_CHANGE) | {f"{self.problem.name}.{a}"
                                          for a in self.problem.analysis_only}
        for sec, keys in saved.items():
            for k, d in keys.items():
                key = f"{sec}.{k}"
                if key in free or key.startswith("io.") or key not in mine:
                    continue
                if mine[key] != d["value"]:
                    raise ConfigError(f"restart: {snap.path} does not belong to the run in "
                                      f"{config_json.parent} ({key} is {mine[key]!r} there "
                                      f"{d['value']!r}); restart it into its own outdir=")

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
        elif out.exists() and any(out.iterdir()) and not cfg.run.overwrite \
                and not _failed_before_start(out):
            raise ConfigError(f"outdir {out} already holds a run; choose another outdir or set "
                              f"overwrite=true")
        try:
            (out / "snapshots").mkdir(parents=True, exist_ok=True)
            probe = out / ".gridisc-write-test"
            probe.write_text("ok")
            probe.unlink()
            from gridisc.io.files import clean_stale_temporaries
            clean_stale_temporaries(out)
        except OSError as exc:
            raise ConfigError(f"outdir {out} cannot be written: {exc.strerror or exc}") from None
        if (cfg.run.overwrite and not continuing) or _failed_before_start(out):
            for f in (out / "snapshots").glob("snap_*.h5"):
                f.unlink()
            for name in ("summary.json", "history.csv", "history.columns.json"):
                if (out / name).exists():
                    (out / name).unlink()
        return out

    def _meta(self, checkpoint: bool = False) -> dict[str, Any]:
        return {"gridisc_version": code_version(), "problem": self.cfg.problem,
                "solver": self.cfg.run.solver, "physics": list(self.solver.physics),
                "config": self.cfg.to_json(), "output_index": self.out_index,
                "limiter_counts": json.dumps(self.limiter_counts), "retries": self.retries,
                "checkpoint": checkpoint, "scene_memo": json.dumps(self.memo),
                "dt0": self.dt0, **self._time_unit_attrs()}

    def _time_unit_attrs(self) -> dict[str, Any]:
        """The scene's time unit (e.g. outer orbits), for plots of its outputs; none for code
        time."""
        name, length = self.problem.time_unit(self.cfg)
        return {"time_unit_name": name, "time_unit": float(length)} if name else {}

    def _write_snapshot(self, checkpoint: bool = False) -> Path:
        self._fresh_outputs(snapshot=True)
        path = self.outdir / "snapshots" / f"snap_{self.out_index:05d}.h5"
        solver = self.solver
        sstate = solver.solver_state() if hasattr(solver, "solver_state") else None
        meta = self._meta(checkpoint)
        if hasattr(solver, "snapshot_attrs"):
            meta.update(solver.snapshot_attrs())
        # the scene's output hook: radial profiles saved beside the fields; it may update the
        # memo (saved with this snapshot) and ask the run to stop
        profiles = self.problem.on_output(solver.solution(self.t), self.params, self.memo) \
            if self.problem.has_output_hook else {}
        meta["scene_memo"] = json.dumps(self.memo)
        write_snapshot(path, grid=solver.grid, fields=solver.fields(), time=self.t,
                       step=self.step, meta=meta, solver_state=sstate, profiles=profiles)
        self.snapshots.append(str(path))
        self._snap_step = self.step
        return path

    def _checkpoint(self, history) -> str | None:
        """Save the reached state (if it is physical) as the next numbered snapshot."""
        try:
            self.solver.check(self.t, self.step)
        except PhysicalStateError:
            return None
        if self.snapshots and self._snap_step == self.step:
            return self.snapshots[-1]                 # already written at this step
        history.add(self._history_row(self._last_dt, self._last_limiter))
        history.write()
        self.out_index += 1
        return str(self._write_snapshot(checkpoint=True))

    def _fresh_outputs(self, snapshot: bool = False) -> None:
        """Before an output: the operators' output-only fields up to date. ``_outputs`` says
        what they hold: "fresh" (refreshed from this state), "told" (written by a step told a
        history row follows it: the field of the state before that step), "untold" (a step
        not told: stale) or "unset" (no step since they were set: a restart, the warm-up). A
        history row takes "told" as it is; a snapshot (``snapshot``: also a checkpoint or a
        stop's) refreshes anything but "fresh", so it holds the fields of its own state."""
        need = self._outputs != "fresh" if snapshot else self._outputs in ("untold", "unset")
        if need and hasattr(self.solver, "refresh_outputs"):
            self.solver.refresh_outputs(stepped=self._outputs != "unset")
            self._outputs = "fresh"

    def _outputs_due(self, due: bool) -> None:
        """Tell the solver, before a step, whether a history row follows it."""
        if hasattr(self.solver, "outputs_due"):
            self.solver.outputs_due(due)
        self._outputs = "told" if due else "untold"

    def _history_row(self, dt: float, limiter: str) -> dict[str, Any]:
        self._fresh_outputs()
        row: dict[str, Any] = {"step": self.step, "t": self.t, "dt": dt, "limiter": limiter}
        row.update(self.solver.diagnostics())
        return row

    # -- the run -----------------------------------------------------------------------------
    def run(self, progress: Callable[[dict], None] | None = None) -> dict[str, Any]:
        cfg, solver = self.cfg, self.solver
        self.outdir = self._prepare_outdir()
        self.snapshots: list[str] = []
        self._last_dt, self._last_limiter = 0.0, ""
        history = History(self.outdir / "history.csv", cfg.io.history_every,
                          getattr(solver, "history_columns", None))
        status, error = "ok", None
        warmup_s, io_s = 0.0, 0.0
        step_start = self.step
        t0 = time.perf_counter()
        stop = _SignalStop()
        clean_stop = False
        try:
            stop.__enter__()            # from here a signal stops the run cleanly, not half-way
            atomic_write_text(self.outdir / "config.json", cfg.to_json() + "\n")
            atomic_write_text(self.outdir / "config.toml", cfg.to_toml())
            if self.restart is not None:
                source = self._source_run_dir()
                history.resume(self.step, source / "history.csv" if source else None)
            else:
                # never write a bad initial state
                getattr(solver, "check_initial", lambda: solver.check(0.0, 0))()
                history.add(self._history_row(0.0, ""))
                history.write()
                self._write_snapshot()
            tw = time.perf_counter()
            solver.warmup()                 # restores the state it stepped
            warmup_s = time.perf_counter() - tw
            self._outputs = "unset"         # but not the output-only fields it wrote
            t0 = time.perf_counter()
            if stop.signal:
                raise _Stop(f"stopped by {stop.signal}")
            io_s = self._loop(history, progress, stop, t0)
        except PhysicalStateError as exc:
            status, error = "failed", str(exc)
        except OutputError as exc:
            status, error = "io_error", str(exc)
        except _Stop as exc:
            status, error = "interrupted", f"{exc} at step {self.step}, t={self.t:.6g}"
            clean_stop = True
        except KeyboardInterrupt:
            # outside the handlers' protection (another thread, or the handlers replaced): the
            # state may be half a step, so no checkpoint is taken
            status, error = "interrupted", f"interrupted at step {self.step}, t={self.t:.6g}"
        finally:
            stop.__exit__(None, None, None)
        checkpoint = None
        if clean_stop or (status == "failed" and (error or "").startswith("run.max_steps")):
            try:
                checkpoint = self._checkpoint(history)
            except OutputError as exc:
                status, error = "io_error", f"{error}; the checkpoint failed: {exc}"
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
            "limiter_counts": self.limiter_counts, "retries": self.retries,
            "gridisc_version": code_version(), "seed": cfg.run.seed,
            "outdir": str(self.outdir), "snapshots": self.snapshots,
            "restarted_from": str(self.restart.path) if self.restart is not None else None,
        }
        if self.stopped_early:
            summary["stopped_early"] = self.stopped_early
        if status == "ok":
            results = self.problem.analyse(solver.solution(self.t), self.params, self.memo)
            results.update(solver.extra_results())
            summary["results"] = results
        else:
            summary["results"] = {}
            summary["last_good_snapshot"] = checkpoint or (
                self.snapshots[-1] if self.snapshots else
                (str(self.restart.path) if self.restart else None))
        summary_error = None
        try:
            if status != "io_error":
                history.write()
            write_json(self.outdir / "summary.json", summary)
        except OutputError as exc:
            summary_error = exc
            if status == "ok":
                status, error = "io_error", str(exc)
        self.summary = summary
        tail = f"; last good snapshot: {summary['last_good_snapshot']}" \
            if status != "ok" else ""
        if summary_error is not None:
            tail += f" (summary.json could not be written: {summary_error})"
        if status == "interrupted":
            raise KeyboardInterrupt(f"{error}{tail}")
        if status == "io_error":
            raise OutputError(f"{error}{tail}")
        if status != "ok":
            raise PhysicalStateError(f"{error}{tail}")
        return summary

    def _loop(self, history, progress, stop, t0) -> float:
        """The time loop; returns the seconds spent writing outputs."""
        cfg, solver = self.cfg, self.solver
        times = OutputTimes(cfg.run.tmax, cfg.io.dt_out)
        # the next output is the first output time after t; files are numbered on from the
        # last one written, whatever the cadence (a restart may change io.dt_out or tmax)
        next_k = times.next_after(self.t)
        io_s = 0.0
        last_report = last_ckpt = t0
        t_start = self.t
        step_start = self.step
        ckpt_s = cfg.run.checkpoint_every * 60.0
        dt_max, limiter = solver.max_dt(self.t, self.step)
        if self.dt0 is None:
            self.dt0 = dt_max
        floor = cfg.run.dt_floor * self.dt0
        unit_name, unit = self.problem.time_unit(cfg)
        t_an = self.problem.analysis_interval(cfg)
        # the scene's analysis times are multiples of t_an, so a restart meets the same ones
        next_an = (math.floor(self.t / t_an) + 1) * t_an if t_an > 0 else math.inf
        saved = None
        while next_k < len(times):
            if self.step >= cfg.run.max_steps:
                raise PhysicalStateError(f"run.max_steps={cfg.run.max_steps} reached at "
                                         f"t={self.t:.6g} before tmax={cfg.run.tmax}")
            keep = cfg.run.retries > 0 and (
                solver.n_cells <= RETRY_COPY_CELLS or
                self.step - step_start < RETRY_COPY_FIRST_STEPS)
            if keep and hasattr(solver, "copy_state"):
                saved = solver.copy_state(saved)
            dt, tries = dt_max, 0
            while True:
                t_next = times[next_k]
                hit = self.t + dt >= t_next
                step_dt = t_next - self.t if hit else dt
                # a history row follows every history.every-th step: the step writes the
                # output-only fields it used (the field of the Sigma before it). A snapshot
                # follows a hit: it refreshes them to the field of its own Sigma (one more
                # evaluation per snapshot), as any other output (a checkpoint, a stop) does
                self._outputs_due(not hit and (self.step + 1) % history.every == 0)
                solver.advance(step_dt, self.step)
                try:
                    # the next time step's pass is also the check of this step
                    dt_next, lim_next = solver.max_dt(self.t + step_dt, self.step + 1)
                    break
                except PhysicalStateError as exc:
                    if not (keep and tries < cfg.run.retries and saved is not None):
                        raise PhysicalStateError(_advice(str(exc), cfg)) from None
                    solver.restore_state(saved)
                    tries += 1
                    self.retries += 1
                    dt *= 0.5
                    log.info("step %d: unphysical state; retrying with dt = %.3g (retry %d of "
                             "%d)", self.step, dt, tries, cfg.run.retries)
            self.step += 1
            self.t = t_next if hit else self.t + step_dt
            self._last_dt, self._last_limiter = step_dt, limiter
            self.limiter_counts[limiter] = self.limiter_counts.get(limiter, 0) + 1
            if hit or self.step % history.every == 0:
                history.add(self._history_row(step_dt, limiter))
            now = time.perf_counter()
            if hit or (ckpt_s > 0 and now - last_ckpt >= ckpt_s):
                ti = time.perf_counter()
                history.write()
                self.out_index += 1
                self._write_snapshot(checkpoint=not hit)
                if hit:
                    next_k += 1
                last_ckpt = time.perf_counter()
                io_s += last_ckpt - ti
            dt_max, limiter = dt_next, lim_next
            if stop.signal:
                raise _Stop(f"stopped by {stop.signal}")
            if self.t >= next_an:
                if not hit:             # at an output, on_output has just looked at it
                    self.problem.on_analysis(solver.solution(self.t), self.params, self.memo)
                next_an = (math.floor(self.t / t_an) + 1) * t_an
            reason = self.memo.get("stop")
            if reason is None and dt_max < floor:
                reason = (f"the time step fell below run.dt_floor={cfg.run.dt_floor:g} of its "
                          f"initial value ({dt_max:.3g} < {floor:.3g}) at t={self.t:.6g}, step "
                          f"{self.step} ({limiter}): a collapse")
                self.memo["stop"] = reason
            if reason is not None and not hit:      # a final snapshot of the reached state
                history.add(self._history_row(step_dt, self._last_limiter))
                history.write()
                self.out_index += 1
                self._write_snapshot(checkpoint=True)
            if reason is not None:
                self.stopped_early = str(reason)
                break
            if progress is not None and now - last_report > 0.25:
                last_report = now
                frac = (self.t - t_start) / max(cfg.run.tmax - t_start, 1e-300)
                el = now - t0
                progress({"t": self.t, "tmax": cfg.run.tmax, "step": self.step,
                          "unit": unit_name, "unit_length": unit,
                          "elapsed_s": el, "dt": step_dt, "limiter": self._last_limiter,
                          "eta_s": el * (1 - frac) / frac if frac > 0 else math.nan,
                          "steps_per_s": (self.step - step_start) / max(el, 1e-12)})
        return io_s


def _advice(msg: str, cfg) -> str:
    """What to change when a step stays unphysical."""
    hint = [f"lower run.cfl (now {cfg.run.cfl})"]
    av = cfg.get("artificial_viscosity")
    if av is not None and av.q > 2:
        hint.append(f"or artificial_viscosity.q (now {av.q})")
    tries = f" after {cfg.run.retries} retries with smaller steps" if cfg.run.retries else ""
    return f"{msg}{tries}: {' '.join(hint)}"


def _failed_before_start(out: Path) -> bool:
    """A run directory whose run failed before its first snapshot: it blocks no rerun."""
    if any((out / "snapshots").glob("snap_*.h5")) if (out / "snapshots").exists() else False:
        return False
    try:
        s = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return s.get("status") == "failed" and not s.get("snapshots")


class _SignalStop:
    """While active (in the main thread), SIGINT, SIGTERM and SIGHUP set ``signal`` instead of
    interrupting a step half done; the loop stops after the step."""
    SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")

    def __init__(self):
        self.signal: str | None = None
        self._old: dict[int, Any] = {}

    def _handler(self, signum, frame):
        self.signal = signal.Signals(signum).name

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for name in self.SIGNALS:
                sig = getattr(signal, name, None)
                if sig is not None:
                    self._old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}
        return False
