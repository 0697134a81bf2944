"""When a run writes, and what its output-only fields hold: the snapshot times of a cadence
(:class:`OutputTimes`, computed, never listed), the state machine of the operators'
output-only fields (:class:`OutputFields`), which :class:`~gridisc.engine.simulation.Simulation`
keeps so that every history row and snapshot holds the fields of its own state, and the time
loop's running state (:class:`Cadence`): when the next output, analysis, checkpoint and
progress report are due."""
from __future__ import annotations

import dataclasses
import enum
from pathlib import Path
import math
from typing import Any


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


class OutputFields(enum.Enum):
    """What the operators' output-only fields hold (the output state machine):

    - ``FRESH``: refreshed from this state;
    - ``TOLD``: written by a step told a history row follows it (the field of the state
      before that step);
    - ``UNTOLD``: written by a step not told so: stale;
    - ``UNSET``: no step since they were set (a restart, the warm-up).

    A step makes them ``TOLD`` or ``UNTOLD`` (:meth:`Simulation._outputs_due`), a refresh
    ``FRESH`` (:meth:`Simulation._fresh_outputs`), the warm-up ``UNSET``."""
    FRESH = "fresh"
    TOLD = "told"
    UNTOLD = "untold"
    UNSET = "unset"


@dataclasses.dataclass
class Cadence:
    """The time loop's running state: the next time step, when the next output, analysis,
    checkpoint and progress report are due, and the seconds spent writing."""
    times: OutputTimes
    next_k: int                     # the index of the next output time
    dt_max: float                   # the next step's time step, and what limits it
    limiter: str
    floor: float                    # run.dt_floor times the first time step
    t_an: float                     # the scene's analysis interval (0: none)
    next_an: float                  # its next analysis time
    ckpt_s: float                   # wall-clock seconds between checkpoints (0: none)
    t0: float
    last_ckpt: float
    last_report: float
    t_start: float                  # where this run's stepping started
    step_start: int
    unit_name: str                  # the scene's time unit, for the progress line
    unit: float
    saved: Any = None               # the state before the step, to retry it from
    io_s: float = 0.0


#: io.dt_out more than this many times below the first time step is refused (unless
#: io.dense_outputs): the outputs would then cut every step short, forcing the run's step down
#: by that factor (the issue's case: 80 times); a short test run with a coarser dt_out than
#: its step only ends its steps on the outputs
DENSE_OUTPUTS = 10.0


def check_output_plan(cfg, solver, t: float, step: int, out_index: int, where: Path,
                      dt0: float | None = None) -> None:
    """Before a run writes anything: refuse an output plan that would flood the disk or set
    the time step. The snapshots still to come, times the bytes of one, must stay within
    ``io.max_output_gb`` and the free disk at ``where``; and ``io.dt_out`` must not be below
    the first time step by more than DENSE_OUTPUTS (each output would then end a step early,
    forcing the steps down; ``io.dense_outputs=true`` allows it). On a restart ``dt0`` is the
    run's own first time step: the smaller of it and the step at the restart is the one
    judged (a sheet's step grows as it cools, and its restart was refused the io.dt_out its
    start had been given: before 2026-12-25). One-line ConfigErrors with the numbers."""
    import shutil
    from gridisc.errors import ConfigError, PhysicalStateError
    io = cfg.io
    times = OutputTimes(cfg.run.tmax, io.dt_out)
    n = max(len(times) - times.next_after(t), 0) + 1          # the rest, and a final one
    one = sum(a.nbytes for a, *_ in solver.fields().values()) + 65536
    need = n * one
    limit = io.max_output_gb * 1e9 if io.max_output_gb > 0 else float("inf")
    probe = where
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    free = shutil.disk_usage(probe).free if io.max_output_gb > 0 else float("inf")
    if need > min(limit, free):
        if free < one:
            # not even one snapshot fits (a full disk, or /proc): io.dt_out is no remedy
            # (before 2026-12-25 the error said to raise it, at io.dt_out=0 too)
            raise ConfigError(f"outdir {where} cannot be written: {free / 1e9:.3g} GB free at "
                              f"{probe}, less than one snapshot of {one / 1e6:.3g} MB; give "
                              f"another outdir=")
        which = (f"io.max_output_gb={io.max_output_gb:g}" if limit <= free
                 else f"the {free / 1e9:.3g} GB free at {probe}")
        if io.dt_out > 0:
            fix = "raise io.dt_out (or io.max_output_gb)"
        else:                   # the initial and final snapshots only: fewer is none
            fix = ("raise io.max_output_gb" if limit <= free else
                   "give another outdir=, on a disk with room for them")
        raise ConfigError(f"io.dt_out={io.dt_out:g} would write {n} snapshots of "
                          f"{one / 1e6:.3g} MB, {need / 1e9:.3g} GB, beyond {which}: {fix}")
    if io.dt_out > 0 and not io.dense_outputs:
        try:
            dt, _ = solver.max_dt(t, step)
        except PhysicalStateError:
            return                    # the run's own check of the state reports it
        if dt0 is not None:
            dt = min(dt, dt0)
        # (an exact solution has no step to set: solver=exact's is infinite, and its
        # snapshots at io.dt_out were refused before 2026-12-25)
        if math.isfinite(dt) and io.dt_out < dt / DENSE_OUTPUTS:
            raise ConfigError(f"io.dt_out={io.dt_out:g} is {dt / io.dt_out:.3g} times below the "
                              f"first time step {dt:.3g}: the output times would set the time "
                              f"step; give io.dt_out >= {dt / DENSE_OUTPUTS:.3g}, or "
                              f"io.dense_outputs=true to allow it")
