"""How a run ended, and what that makes of it: the :class:`Ending` (status, error, whether it
stopped cleanly, its clocks), the last history rows and ``summary.json`` written
(:func:`write_summary`; a failed write turns an ``ok`` run into an ``io_error``), and the one
error a run that did not end ``ok`` raises after that (:func:`raise_unless_ok`), naming its
last good snapshot."""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from gridisc.errors import OutputError, PhysicalStateError
from gridisc.io.history import History
from gridisc.io.snapshot import write_json


@dataclasses.dataclass
class Ending:
    """How a run ended: its status and error, whether it stopped cleanly between two steps
    (the reached state is whole, so it is checkpointed), and its clocks."""
    t0: float                       # the start of the stepping (after the warm-up)
    status: str = "ok"
    error: str | None = None
    clean_stop: bool = False
    warmup_s: float = 0.0
    io_s: float = 0.0               # seconds spent writing outputs in the time loop


def write_summary(outdir: Path, end: Ending, summary: dict[str, Any], history: History,
                  last_good: str | None) -> OutputError | None:
    """The history's last rows and summary.json; returns the write's error, if any. An ``ok``
    run whose summary cannot be written becomes an ``io_error``, and so does its summary (in
    memory), with its last good snapshot."""
    try:
        if end.status != "io_error":
            history.write()
        write_json(outdir / "summary.json", summary)
    except OutputError as exc:
        if end.status == "ok":
            end.status, end.error = "io_error", str(exc)
            summary.update(status=end.status, error=end.error, last_good_snapshot=last_good)
        return exc
    return None


def raise_unless_ok(end: Ending, last_good: str | None,
                    summary_error: OutputError | None) -> None:
    """A run that did not end ``ok`` raises one error (a stop: KeyboardInterrupt), naming its
    last good snapshot, and a summary.json that could not be written (unless that is the
    error)."""
    status, error = end.status, end.error
    tail = f"; last good snapshot: {last_good}" if status != "ok" else ""
    if summary_error is not None and str(summary_error) != error:
        tail += f" (summary.json could not be written: {summary_error})"
    if status == "interrupted":
        raise KeyboardInterrupt(f"{error}{tail}")
    if status == "io_error":
        raise OutputError(f"{error}{tail}")
    if status != "ok":
        raise PhysicalStateError(f"{error}{tail}")
