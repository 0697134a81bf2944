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
  anything (:mod:`gridisc.engine.restart`).

Around it: the run directory made ready (:mod:`gridisc.engine.outdir`), the output times and
the loop's cadence (:mod:`gridisc.engine.outputs`), signals as a stop request
(:mod:`gridisc.engine.signals`), and how a run ended, its summary.json and its error
(:mod:`gridisc.engine.ending`).

The time loop reads as the method: check the step budget, take a step (with its retries),
record it, write the outputs that are due, run the scene's analysis when due, stop if asked
or collapsed, report progress.
"""
from __future__ import annotations

import dataclasses
import json
import logging
import math
import time
from pathlib import Path
from typing import Any, Callable, NamedTuple

from gridisc.version import code_version
from gridisc.scene import loader as scenes
from gridisc.config.schema import Config
from gridisc.errors import OutputError, PhysicalStateError
from gridisc.io.history import History
from gridisc.io.snapshot import write_snapshot
from gridisc.io.files import atomic_write_text
from gridisc.engine.comm import world
from gridisc.engine.ending import Ending, raise_unless_ok, write_summary
from gridisc.engine.outdir import prepare_outdir
from gridisc.engine.outputs import Cadence, OutputFields, OutputTimes, check_output_plan
from gridisc.engine.restart import open_restart, resume_history, resumed
from gridisc.engine.signals import SignalStop, StopRequested
from gridisc.engine.solvers import make_solver

log = logging.getLogger("gridisc")

# keep a copy of the state before each step (for retries) up to this many cells; larger runs
# keep one only for their first steps, where a step that the time step could not foresee (the
# viscosity the first step creates) happens: the copy costs ~3 % of a 2D step
RETRY_COPY_CELLS = 1 << 17
RETRY_COPY_FIRST_STEPS = 20


class _Step(NamedTuple):
    """A step taken: its time step, whether it ended at an output time, the time it reached,
    what limited it, and the next time step (its check) with what limits that."""
    dt: float
    hit: bool
    t_end: float
    limiter: str
    dt_next: float
    lim_next: str


class _Warnings(logging.Handler):
    """The warnings a run logs (on the ``gridisc`` logger), for its summary."""

    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


class Simulation:
    def __init__(self, cfg: Config):
        # the version of the code this process imported, fixed now: the tree may change under
        # a long run, and its outputs must name the code that runs, not the code at the end
        code_version()
        # the warnings of the build (a self-gravity precision, a restart's missing field) and
        # of the run, for its summary; collected until run() ends
        self.warnings = _Warnings()
        log.addHandler(self.warnings)
        # the process's communicator: on many MPI ranks every rank builds the same run, and
        # an error on any rank is raised on all (gridisc.engine.ranks)
        self.comm = world()
        try:
            self.comm.agree(self._build, cfg)
        except BaseException:
            log.removeHandler(self.warnings)
            raise

    def _build(self, cfg: Config) -> None:
        self.cfg = cfg
        self.problem = scenes.get(cfg.problem)
        self.params = cfg.get(self.problem.name)
        self.solver = make_solver(cfg, self.problem)
        self.t, self.step, self.out_index = 0.0, 0, 0
        self.restart = None
        self.retries = 0
        self.memo: dict[str, Any] = {}          # the scene's memo (see gridisc.scene.loader)
        self.dt0: float | None = None           # the run's first time step (for run.dt_floor)
        self.stopped_early: str | None = None
        self.limiter_counts: dict[str, int] = {}
        if cfg.run.restart:
            self._continue_from(cfg.run.restart)
        self._set_time = getattr(self.solver, "set_time", None)   # a solver that needs t
        if self._set_time is not None:
            self._set_time(self.t)
        check_output_plan(cfg, self.solver, self.t, self.step, self.out_index,
                          Path(cfg.run.outdir or "runs").absolute(), dt0=self.dt0)
        # operators' output-only fields: not yet computed (a restart loads the evolved fields)
        self._outputs = OutputFields.UNSET

    def _continue_from(self, path: str) -> None:
        """A restart: the snapshot validated and loaded into the solver (everything is checked
        here, before run() deletes anything), and the run stands where it stood."""
        self.restart = open_restart(path, self.cfg, self.problem, self.solver)
        r = resumed(self.restart)
        self.t, self.step, self.out_index = r.t, r.step, r.out_index
        self.limiter_counts, self.retries = r.limiter_counts, r.retries
        self.memo, self.dt0 = r.memo, r.dt0
        if self.cfg.run.regrid > 1:          # the scene's verdict judges the finer grid apart
            # [t, k, step]: the step too, where the refined run's first steps start
            self.memo.setdefault("regrids", []).append([r.t, self.cfg.run.regrid, r.step])

    # -- outputs ---------------------------------------------------------------------------
    def _meta(self, checkpoint: bool = False) -> dict[str, Any]:
        return {"gridisc_version": code_version(), "problem": self.cfg.problem,
                "solver": self.cfg.run.solver, "physics": list(self.solver.physics),
                "config": self._recorded_config().to_json(), "output_index": self.out_index,
                "limiter_counts": json.dumps(self.limiter_counts), "retries": self.retries,
                "checkpoint": checkpoint, "scene_memo": json.dumps(self.memo),
                "dt0": self.dt0, **self._time_unit_attrs()}

    def _time_unit_attrs(self) -> dict[str, Any]:
        """The scene's time unit (e.g. outer orbits), for plots of its outputs; none for code
        time."""
        name, length = self.problem.time_unit(self.cfg)
        return {"time_unit_name": name, "time_unit": float(length)} if name else {}

    def _write_config(self) -> None:
        if self.comm.size > 1:
            from gridisc.engine.ranks import on_root
            return on_root(self.comm, self._write_config_files)
        self._write_config_files()

    def _write_config_files(self) -> None:
        # the code version beside the resolved configuration (before 2026-12-25 only the
        # snapshots and the summary said which code wrote a run)
        cfg = self._recorded_config()
        atomic_write_text(self.outdir / "config.json",
                          cfg.to_json(gridisc_version=code_version()) + "\n")
        atomic_write_text(self.outdir / "config.toml", cfg.to_toml())

    def _recorded_config(self):
        """The configuration the run's config files and snapshots record: on a continuation
        in its own directory (a restart with no outdir=) of a run that was given one, that
        directory (where it lies now: a moved run's new place), not the empty outdir of the
        restart's command; the snapshots carry it too, so that the next continuation finds
        it (before 2026-12-25 the files then said outdir = "", and re-run they started a new
        run under runs/ where the uninterrupted run's file is refused: the directory holds
        that run). A run in a default directory keeps its empty outdir."""
        cfg = self.cfg
        if self.restart is None or cfg.run.outdir:
            return cfg
        rec = (self.restart.config.get("run") or {}).get("outdir") or {}
        if not rec.get("value"):
            return cfg                                   # its run was in a default directory
        run = dataclasses.replace(cfg.run, outdir=str(Path(self.outdir).resolve()))
        return dataclasses.replace(cfg, sections={**cfg.sections, "run": run},
                                   sources={**cfg.sources,
                                            "run.outdir": rec.get("source", "restart")})

    def _write_snapshot(self, checkpoint: bool = False) -> Path:
        """The next numbered snapshot (``checkpoint``: a stop's final one, flagged so)."""
        self._fresh_outputs(snapshot=True)
        path = self.outdir / "snapshots" / f"snap_{self.out_index:05d}.h5"
        solver = self.solver
        # the scene's output hook: radial profiles saved beside the fields; it may update the
        # memo (saved with this snapshot) and ask the run to stop
        profiles = self._scene_hook(self.problem.on_output, solver.solution(self.t)) \
            if self.problem.has_output_hook else {}
        self._write_state(path, checkpoint, profiles)
        self.snapshots.append(str(path))
        self._snap_step = self.step
        return path

    def _write_state(self, path: Path, checkpoint: bool, profiles: dict) -> None:
        solver = self.solver
        sstate = solver.solver_state() if hasattr(solver, "solver_state") else None
        meta = self._meta(checkpoint)
        if hasattr(solver, "snapshot_attrs"):
            meta.update(solver.snapshot_attrs())
        meta["scene_memo"] = json.dumps(self.memo)
        fields = solver.fields()            # on many ranks: gathered onto the root
        if self.comm.size > 1:
            from gridisc.engine.ranks import on_root
            on_root(self.comm, lambda: write_snapshot(
                path, grid=solver.grid, fields=fields, time=self.t, step=self.step, meta=meta,
                solver_state=sstate, profiles=profiles))
            return
        write_snapshot(path, grid=solver.grid, fields=fields, time=self.t,
                       step=self.step, meta=meta, solver_state=sstate, profiles=profiles)

    def _scene_hook(self, hook, solution):
        """A scene hook (on_output, on_analysis) on the solution; on many ranks it runs on
        the root (the only rank with the gathered solution) and its memo goes to all."""
        if self.comm.size == 1:
            return hook(solution, self.params, self.memo)
        from gridisc.engine.ranks import on_root
        out = on_root(self.comm, hook, solution, self.params, self.memo, default={})
        self.memo = self.comm.bcast(self.memo)
        return out

    def _write_checkpoint(self) -> Path:
        """The reached state in ``checkpoints/checkpoint.h5``, outside the run's outputs: the
        scene's output hook does not see it, no history row is added, the snapshots' numbering
        does not move, and the one file is replaced (atomically) each time. A checkpoint (a
        wall-clock setting or a signal) changes how a run is computed, never its outputs,
        history or verdict; ``restart=`` from it continues them exactly."""
        self._fresh_outputs(snapshot=True)
        path = self.outdir / "checkpoints" / "checkpoint.h5"
        path.parent.mkdir(exist_ok=True)
        self._write_state(path, True, {})
        return path

    def _checkpoint(self, history) -> str | None:
        """Save the reached state (if it is physical) as the run's checkpoint (the history up
        to it is written first, so a restart from it continues the history)."""
        try:
            self.solver.check(self.t, self.step)
        except PhysicalStateError:
            return None
        if self._snap_step == self.step:
            # already written at this step: it is the checkpoint, and an older one of this
            # run (the wall clock's) goes, so that checkpoints/ never holds a state behind it
            if self.comm.root:
                (self.outdir / "checkpoints" / "checkpoint.h5").unlink(missing_ok=True)
            return self.snapshots[-1]
        history.write()
        return str(self._write_checkpoint())

    def _fresh_outputs(self, snapshot: bool = False) -> None:
        """Before an output: the operators' output-only fields up to date. ``_outputs`` (an
        :class:`OutputFields`) says what they hold. A history row takes ``TOLD`` as it is
        (refreshing ``UNTOLD`` and ``UNSET``); a snapshot (``snapshot``: also a checkpoint or a
        stop's) refreshes anything but ``FRESH``, so it holds the fields of its own state."""
        held = self._outputs
        if snapshot:
            need = held is not OutputFields.FRESH
        else:
            need = held in (OutputFields.UNTOLD, OutputFields.UNSET)
        if need and hasattr(self.solver, "refresh_outputs"):
            self.solver.refresh_outputs(stepped=held is not OutputFields.UNSET)
            self._outputs = OutputFields.FRESH

    def _outputs_due(self, due: bool) -> None:
        """Tell the solver, before a step, whether a history row follows it."""
        if hasattr(self.solver, "outputs_due"):
            self.solver.outputs_due(due)
        self._outputs = OutputFields.TOLD if due else OutputFields.UNTOLD

    def _history_row(self, dt: float, limiter: str) -> dict[str, Any]:
        self._fresh_outputs()
        row: dict[str, Any] = {"step": self.step, "t": self.t, "dt": dt, "limiter": limiter}
        row.update(self.solver.diagnostics())
        return row

    # -- the run -----------------------------------------------------------------------------
    def run(self, progress: Callable[[dict], None] | None = None) -> dict[str, Any]:
        """Start (or continue), step to tmax, and summarise; returns the summary, or raises
        (after writing it) if the run did not end ``ok``."""
        if self.warnings not in log.handlers:       # a second run() of this simulation
            log.addHandler(self.warnings)
        try:
            self.outdir, lock = self._prepare_outdir()
            try:
                return self._run_locked(progress)
            finally:
                lock.release()
        finally:
            log.removeHandler(self.warnings)

    def _prepare_outdir(self):
        """The run directory and its lock (on many ranks: the root's, its path sent to all)."""
        comm = self.comm
        if comm.size == 1:
            return prepare_outdir(self.cfg, self.restart, self.out_index)
        from gridisc.engine.ranks import NoLock, on_root
        out, lock = on_root(comm, prepare_outdir, self.cfg, self.restart, self.out_index,
                            default=(None, NoLock()))
        return Path(comm.bcast(str(out) if comm.root else None)), lock

    def _snapshots_before(self) -> list[str]:
        """A continuation in its own run directory: the run's snapshots up to the restart's
        (numbered up to its out_index), so that the summary lists every snapshot of the run,
        as the uninterrupted one's does (before 2026-12-25 only those since the restart);
        none for a new run or one continued into another directory."""
        if self.restart is None:
            return []
        from gridisc.engine.restart import source_run_dir
        source = source_run_dir(self.restart)
        if source is None or Path(source).resolve() != Path(self.outdir).resolve():
            return []
        from gridisc.io.snapshot import snapshot_number, snapshots_in
        return [str(Path(self.outdir) / "snapshots" / p.name) for p in snapshots_in(self.outdir)
                if 0 <= snapshot_number(p) <= self.out_index]

    def _run_locked(self, progress) -> dict[str, Any]:
        """The run, in its prepared and locked directory."""
        self.snapshots: list[str] = self._snapshots_before()
        self._snaps_before = len(self.snapshots)     # of those, written before this run
        self._snap_step: int | None = None           # the step of this run's last snapshot
        self._last_dt, self._last_limiter = 0.0, ""
        columns = getattr(self.solver, "history_columns", None)
        if self.comm.size > 1:
            from gridisc.engine.ranks import RankHistory
            history = RankHistory(self.outdir / "history.csv", self.cfg.io.history_every,
                                  columns, self.comm)
        else:
            history = History(self.outdir / "history.csv", self.cfg.io.history_every, columns)
        step_start = self.step
        # from here to the written summary a signal stops the run cleanly, not half-way, and
        # a second signal does not abort the checkpoint or the summary
        with SignalStop() as stop:
            end = self._start_and_step(history, progress, stop)
            checkpoint = self._checkpoint_if_stopped(end, history)
            summary = self._summary(end, step_start, checkpoint)
            last_good = self._last_good(checkpoint)
            if self.comm.size > 1:
                from gridisc.engine.ranks import write_summary_ranks
                summary_error = write_summary_ranks(self.comm, self.outdir, end, summary,
                                                    history, last_good)
            else:
                summary_error = write_summary(self.outdir, end, summary, history, last_good)
        self.summary = summary
        try:
            raise_unless_ok(end, last_good, summary_error)
        except BaseException as exc:
            exc.all_ranks = True            # the same ending on every rank
            raise
        return summary

    def _start_and_step(self, history, progress, stop: SignalStop) -> Ending:
        """The first outputs, the warm-up and the time loop, with SIGINT, SIGTERM and SIGHUP
        (noted by ``stop``) turned into a stop after the step in progress; says how the run
        ended."""
        end = Ending(t0=time.perf_counter())
        try:
            self._write_config()
            self._first_outputs(history)
            end.warmup_s = self._warmup()
            end.t0 = time.perf_counter()
            signal = self._signal(stop)
            if signal:
                raise StopRequested(f"stopped by {signal}")
            end.io_s = self._loop(history, progress, stop, end.t0)
        except PhysicalStateError as exc:
            end.status, end.error = "failed", str(exc)
        except OutputError as exc:
            end.status, end.error = "io_error", str(exc)
        except StopRequested as exc:
            end.status, end.error = "interrupted", f"{exc} at step {self.step}, t={self.t:.6g}"
            end.clean_stop = True
        except KeyboardInterrupt:
            # outside the handlers' protection (another thread, or the handlers replaced): the
            # state may be half a step, so no checkpoint is taken
            end.status = "interrupted"
            end.error = f"interrupted at step {self.step}, t={self.t:.6g}"
        return end

    def _first_outputs(self, history) -> None:
        """A restart continues the source run's history; a new run checks its initial state
        (a bad one is never written), then writes its first history row and snapshot."""
        solver = self.solver
        if self.restart is not None:
            resume_history(history, self.restart, self.step)
            return
        getattr(solver, "check_initial", lambda: solver.check(0.0, 0))()
        history.add(self._history_row(0.0, ""))
        history.write()
        self._write_snapshot()

    def _warmup(self) -> float:
        """Compile and touch everything once (the solver restores the state it stepped, but
        not the output-only fields it wrote); returns the seconds it took."""
        tw = time.perf_counter()
        self.solver.warmup()
        warmup_s = time.perf_counter() - tw
        self._outputs = OutputFields.UNSET
        return warmup_s

    def _checkpoint_if_stopped(self, end: Ending, history) -> str | None:
        """A clean stop (a signal) or run.max_steps saves the reached state."""
        at_max_steps = end.status == "failed" and (end.error or "").startswith("run.max_steps")
        if not (end.clean_stop or at_max_steps):
            return None
        try:
            return self._checkpoint(history)
        except OutputError as exc:
            end.status, end.error = "io_error", f"{end.error}; the checkpoint failed: {exc}"
            return None

    def _summary(self, end: Ending, step_start: int, checkpoint: str | None) -> dict[str, Any]:
        cfg, solver = self.cfg, self.solver
        wall = time.perf_counter() - end.t0
        step_s = max(wall - end.io_s, 1e-12)
        steps_done = self.step - step_start
        summary: dict[str, Any] = {
            "status": end.status, "error": end.error, "problem": cfg.problem,
            "solver": cfg.run.solver, "physics": list(solver.physics),
            "t": self.t, "steps": self.step, "steps_this_run": steps_done,
            "n_cells": solver.n_cells, "wall_time_s": wall, "step_time_s": step_s,
            "io_time_s": end.io_s, "warmup_s": end.warmup_s,
            "cell_updates_per_s": solver.n_cells * steps_done / step_s,
            "limiter_counts": self.limiter_counts, "retries": self.retries,
            "gridisc_version": code_version(), "seed": cfg.run.seed,
            "outdir": str(self.outdir), "snapshots": self.snapshots,
            "restarted_from": str(self.restart.path) if self.restart is not None else None,
            # how it was computed, as the threads: the outputs are the same on any count
            "ranks": self.comm.size,
        }
        if self.stopped_early:
            summary["stopped_early"] = self.stopped_early
        summary["warnings"] = list(getattr(self, "warnings", None) and self.warnings.messages or [])
        summary.update(self._results(end, checkpoint))
        return summary

    def _results(self, end: Ending, checkpoint: str | None) -> dict[str, Any]:
        """An ``ok`` run's results (the scene's analysis and the solver's own); a run that
        did not end ``ok`` has none, but its last good snapshot."""
        if end.status == "ok":
            solution = self.solver.solution(self.t)       # on many ranks: the root's
            if self.comm.size > 1:
                from gridisc.engine.ranks import on_root
                results = on_root(self.comm, self.problem.analyse, solution, self.params,
                                  self.memo, default={})
            else:
                results = self.problem.analyse(solution, self.params, self.memo)
            results.update(self.solver.extra_results())
            return {"results": results}
        return {"results": {}, "last_good_snapshot": self._last_good(checkpoint)}

    def _last_good(self, checkpoint: str | None) -> str | None:
        """The last snapshot of a good state: the stop's checkpoint, else the last snapshot
        this run wrote, else the snapshot a restart continued (not the last of the earlier
        ones the summary lists: a checkpoint continued is newer)."""
        if checkpoint:
            return checkpoint
        if len(self.snapshots) > self._snaps_before:
            return self.snapshots[-1]
        if self.restart is not None:
            return str(self.restart.path)
        return self.snapshots[-1] if self.snapshots else None

    # -- the time loop -------------------------------------------------------------------------
    def _loop(self, history, progress, stop, t0) -> float:
        """The time loop; returns the seconds spent writing outputs."""
        c = self._start_cadence(t0)
        while c.next_k < len(c.times):
            self._check_max_steps()
            s = self._step_with_retries(c, history.every)
            self._record_step(s, history)
            now = time.perf_counter()
            # the scene's look at this step first: a checkpoint written below (the wall
            # clock's, or a signal's) then holds it, and a restart's next look is the next
            # one (written before it, the look was lost: 2026-12-25)
            self._analyse_if_due(s, c)
            c.dt_max, c.limiter = s.dt_next, s.lim_next
            # a collapse is noted in the memo before this step's outputs, so that a snapshot
            # written at it carries its stop as a scene's stop does (a resume then never
            # continues from it: before 2026-12-25 it could, one step past the collapse)
            self._note_collapse(c)
            self._write_due_outputs(s, c, history, now)
            # a run that ends at this step (the scene's stop, a collapse) ends here as it
            # would uninterrupted, before a signal of the same step is heeded: a checkpoint
            # with the scene's stop would be continued past it (a restart drops the stop)
            reason = self.memo.get("stop")
            if reason is not None:
                self._stop_here(reason, s, history)
                break
            if c.next_k >= len(c.times):
                # the last output (tmax's) written: the run is done, and ends ok whatever
                # signal came meanwhile (before 2026-12-25 one that came while the final
                # snapshot was written made the run "interrupted", with no results, and a
                # restart of that snapshot was refused: not before tmax)
                break
            signal = self._signal(stop)
            if signal:
                raise StopRequested(f"stopped by {signal}")
            self._report_progress(progress, s, c, now)
        return c.io_s

    def _signal(self, stop) -> str | None:
        """The signal that stops the run, if one came (on many ranks: to any rank)."""
        if self.comm.size == 1:
            return stop.signal
        from gridisc.engine.ranks import stop_signal
        return stop_signal(self.comm, stop)

    def _start_cadence(self, t0: float) -> Cadence:
        """The loop's clocks at its start: the first time step (the run's dt0 if it is new),
        the next output and analysis times."""
        cfg, solver = self.cfg, self.solver
        times = OutputTimes(cfg.run.tmax, cfg.io.dt_out)
        # the next output is the first output time after t; files are numbered on from the
        # last one written, whatever the cadence (a restart may change io.dt_out or tmax)
        next_k = times.next_after(self.t)
        dt_max, limiter = solver.max_dt(self.t, self.step)
        if self.dt0 is None:
            self.dt0 = dt_max
        self._say_steps_beyond_max(dt_max, limiter)
        floor = cfg.run.dt_floor * self.dt0
        unit_name, unit = self.problem.time_unit(cfg)
        t_an = self.problem.analysis_interval(cfg)
        # the scene's analysis times are multiples of t_an, so a restart meets the same ones
        next_an = (math.floor(self.t / t_an) + 1) * t_an if t_an > 0 else math.inf
        return Cadence(times=times, next_k=next_k, dt_max=dt_max, limiter=limiter,
                        floor=floor, t_an=t_an, next_an=next_an,
                        ckpt_s=cfg.run.checkpoint_every * 60.0, t0=t0, last_ckpt=t0,
                        last_report=t0, t_start=self.t, step_start=self.step,
                        unit_name=unit_name, unit=unit)

    def _say_steps_beyond_max(self, dt: float, limiter: str) -> None:
        """A warning at the start when, at its first time step, the run would need more steps
        to tmax than run.max_steps leaves: unless the step grows it ends there, failed (a
        sheet of L=1e-30 H0 stepped at dt ~ 1e-32 for 40 minutes before 2026-12-25, its
        progress line the only sign). The step may grow, so it is no refusal."""
        cfg = self.cfg
        left = cfg.run.max_steps - self.step
        need = (cfg.run.tmax - self.t) / dt if dt > 0 else math.inf
        if need > left and self.comm.root:
            log.warning(f"at its first time step (dt = {dt:.3g}, {limiter}) the run needs "
                        f"about {need:.3g} steps to tmax={cfg.run.tmax:g}, beyond the {left} "
                        f"that run.max_steps={cfg.run.max_steps} leaves: unless the step "
                        f"grows it stops there, failed (raise run.max_steps, or coarsen the "
                        f"cells that set the step)")

    def _check_max_steps(self) -> None:
        cfg = self.cfg
        if self.step >= cfg.run.max_steps:
            raise PhysicalStateError(f"run.max_steps={cfg.run.max_steps} reached at "
                                     f"t={self.t:.6g} before tmax={cfg.run.tmax}")

    def _step_with_retries(self, c: Cadence, history_every: int) -> _Step:
        """One step, checked by the pass that computes the next time step; an unphysical
        state is retried from the state before the step with half the time step."""
        keep = self._keep_state(c)
        dt, tries = c.dt_max, 0
        while True:
            step_dt, hit, t_next = self._advance(c, dt, history_every)
            try:
                # the next time step's pass is also the check of this step
                dt_next, lim_next = self.solver.max_dt(self.t + step_dt, self.step + 1)
            except PhysicalStateError as exc:
                dt = self._retry(exc, c, keep, tries, dt)
                tries += 1
                continue
            return _Step(step_dt, hit, t_next if hit else self.t + step_dt,
                         _limiter_of(c.limiter, step_dt, c.dt_max, tries), dt_next, lim_next)

    def _keep_state(self, c: Cadence) -> bool:
        """Copy the state before the step, to retry it from: with run.retries, for runs up to
        RETRY_COPY_CELLS cells, and for larger ones in their first steps."""
        cfg, solver = self.cfg, self.solver
        # the run's first steps, counted from its start (or from its last regrid, a new
        # computation on the finer grid), not from a restart's: a restart opened a new
        # window of retries, so an interrupted run could succeed where the uninterrupted one
        # failed (before 2026-12-25)
        keep = cfg.run.retries > 0 and (
            solver.n_cells <= RETRY_COPY_CELLS or
            self.step - self._first_step() < RETRY_COPY_FIRST_STEPS)
        if keep and hasattr(solver, "copy_state"):
            c.saved = solver.copy_state(c.saved)
        return keep

    def _first_step(self) -> int:
        """The step the computation on this grid started at: 0, or that of the last regrid
        (recorded in the memo, so a restart of the refined run counts from it too)."""
        regrids = self.memo.get("regrids") or []
        last = regrids[-1] if regrids else None
        return int(last[2]) if isinstance(last, list) and len(last) > 2 else 0

    def _advance(self, c: Cadence, dt: float, history_every: int) -> tuple[float, bool, float]:
        """Advance by ``dt``, or to the next output time if that comes first; returns the
        step's time step, whether it hit the output time, and that time."""
        t_next = c.times[c.next_k]
        hit = self.t + dt >= t_next
        step_dt = t_next - self.t if hit else dt
        # a history row follows every history.every-th step: the step writes the
        # output-only fields it used (the field of the Sigma before it). A snapshot
        # follows a hit: it refreshes them to the field of its own Sigma (one more
        # evaluation per snapshot), as any other output (a checkpoint, a stop) does
        self._outputs_due(not hit and (self.step + 1) % history_every == 0)
        if self._set_time is not None:
            self._set_time(self.t)
        self.solver.advance(step_dt, self.step)
        return step_dt, hit, t_next

    def _retry(self, exc: PhysicalStateError, c: Cadence, keep: bool, tries: int,
               dt: float) -> float:
        """Back to the state before the step, to retry it with half the time step (returned);
        once run.retries are spent (or no copy was kept) the run fails, saying what to
        change."""
        cfg = self.cfg
        if not (keep and tries < cfg.run.retries and c.saved is not None):
            raise PhysicalStateError(_advice(str(exc), cfg, tries, kept=keep)) from None
        self.solver.restore_state(c.saved)
        self.retries += 1
        dt *= 0.5
        log.info("step %d: unphysical state; retrying with dt = %.3g (retry %d of "
                 "%d)", self.step, dt, tries + 1, cfg.run.retries)
        return dt

    def _record_step(self, s: _Step, history) -> None:
        """The step's clock and counters, and its history row if one is due."""
        self.step += 1
        self.t = s.t_end
        self._last_dt, self._last_limiter = s.dt, s.limiter
        self.limiter_counts[s.limiter] = self.limiter_counts.get(s.limiter, 0) + 1
        if s.hit or self.step % history.every == 0:
            history.add(self._history_row(s.dt, s.limiter))

    def _write_due_outputs(self, s: _Step, c: Cadence, history, now: float) -> None:
        """At an output time, the history and the next snapshot; every run.checkpoint_every
        minutes of wall clock, a checkpoint."""
        # the wall clock is the root's: every rank checkpoints at the same step
        if not (s.hit or (c.ckpt_s > 0 and self.comm.bcast(now - c.last_ckpt >= c.ckpt_s))):
            return
        ti = time.perf_counter()
        history.write()
        if s.hit:
            self.out_index += 1
            self._write_snapshot()
            c.next_k += 1
        else:
            self._write_checkpoint()
        c.last_ckpt = time.perf_counter()
        c.io_s += c.last_ckpt - ti

    def _analyse_if_due(self, s: _Step, c: Cadence) -> None:
        """The scene's analysis hook at its analysis times."""
        if self.t < c.next_an:
            return
        if not s.hit:             # at an output, on_output has just looked at it
            self._scene_hook(self.problem.on_analysis, self.solver.solution(self.t))
        c.next_an = (math.floor(self.t / c.t_an) + 1) * c.t_an

    def _note_collapse(self, c: Cadence) -> None:
        """A collapse as the memo's reason to stop (unless the scene has given one): the
        next time step fell below run.dt_floor of the run's first. The memo's ``stop`` is
        then why the run stops before tmax, the scene's (its hooks set it) or this one."""
        cfg = self.cfg
        if self.memo.get("stop") is None and c.dt_max < c.floor:
            self.memo["stop"] = (
                f"the time step fell below run.dt_floor={cfg.run.dt_floor:g} of its "
                f"initial value ({c.dt_max:.3g} < {c.floor:.3g}) at t={self.t:.6g}, step "
                f"{self.step} ({c.limiter}): a collapse")

    def _stop_here(self, reason, s: _Step, history) -> None:
        """Stop early: a final snapshot of the reached state (unless the step ended at an
        output time, which has just written one), and its history row (unless the step has
        just added it, every history.every-th step)."""
        if not s.hit:
            if self.step % history.every != 0:
                history.add(self._history_row(s.dt, self._last_limiter))
            history.write()
            self.out_index += 1
            self._write_snapshot(checkpoint=True)
        self.stopped_early = str(reason)

    def _report_progress(self, progress, s: _Step, c: Cadence, now: float) -> None:
        """The progress callback, at most four times a second."""
        if progress is None or now - c.last_report <= 0.25:
            return
        cfg = self.cfg
        c.last_report = now
        frac = (self.t - c.t_start) / max(cfg.run.tmax - c.t_start, 1e-300)
        el = now - c.t0
        progress({"t": self.t, "tmax": cfg.run.tmax, "step": self.step,
                  "unit": c.unit_name, "unit_length": c.unit,
                  "elapsed_s": el, "dt": s.dt, "limiter": self._last_limiter,
                  "eta_s": el * (1 - frac) / frac if frac > 0 else math.nan,
                  "steps_per_s": (self.step - c.step_start) / max(el, 1e-12)})


OUTPUT_TIME = "output_time"    # the limiter of a step cut short to land on an output time
RETRIED = "retry"              # ... of a step halved after an unphysical state


def _limiter_of(limiter: str, step_dt: float, dt_max: float, tries: int) -> str:
    """What set a step: the time-step term that bound ``dt_max``, unless the step was cut
    short to land on an output time (``output_time``) or halved by a retry (``retry``):
    before 2026-12-25 those steps carried the term's name, in the history and in
    ``limiter_counts``. A step that lands on the output time within round-off of its own
    time step (a run whose steps divide the output interval) keeps the term's name."""
    if tries:
        return RETRIED
    if step_dt < dt_max * (1.0 - 1e-9):
        return OUTPUT_TIME
    return limiter


def _advice(msg: str, cfg, tries: int | None = None, kept: bool = True) -> str:
    """What to change when a step stays unphysical; ``tries``: the retries made (default
    run.retries), ``kept``: whether the state before the step was kept to retry from."""
    hint = [f"lower run.cfl (now {cfg.run.cfl})"]
    av = cfg.get("artificial_viscosity")
    if av is not None and av.q > 2:
        hint.append(f"or artificial_viscosity.q (now {av.q})")
    tries = cfg.run.retries if tries is None else tries
    if cfg.run.retries and not kept:
        said = (f" (no retry: a run of over {RETRY_COPY_CELLS} cells keeps the state before "
                f"a step only in its first {RETRY_COPY_FIRST_STEPS} steps)")
    else:
        said = f" after {tries} retries with smaller steps" if tries else ""
    return f"{msg}{said}: {' '.join(hint)}"
