"""When a run writes, and what its output-only fields hold: the snapshot times of a cadence
(:class:`OutputTimes`, computed, never listed), the state machine of the operators'
output-only fields (:class:`OutputFields`), which :class:`~gridisc.engine.simulation.Simulation`
keeps so that every history row and snapshot holds the fields of its own state, and the time
loop's running state (:class:`Cadence`): when the next output, analysis, checkpoint and
progress report are due."""
from __future__ import annotations

import dataclasses
import enum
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
