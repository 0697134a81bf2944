"""A run's outputs on many MPI ranks: the root (rank 0) writes, and every rank learns how each
write went, so that all ranks take the same branch (an ``io_error`` on the root stops every
rank, never leaves the others waiting in a collective).

On one process every helper here reduces to the plain call (``SerialComm.agree`` is a call).
"""
from __future__ import annotations

from pathlib import Path

from gridisc.errors import OutputError
from gridisc.io.history import History
from gridisc.io.snapshot import write_json


class NoLock:
    """The run directory's lock as a non-root rank holds it: the root holds the real one."""

    def release(self) -> None:
        pass


class RankHistory(History):
    """The history of a decomposed run: rows are added on every rank (they are the same),
    the root writes them, and every rank raises the root's write error, if any."""

    def __init__(self, path: Path, every: int, columns, comm):
        super().__init__(path, every, columns)
        self.comm = comm

    def write(self) -> None:
        if self.comm.root:
            self.comm.agree(super().write)
        else:
            self.rows = []
            self.comm.agree(lambda: None)

    def resume(self, step: int, source: Path | None = None, expect_row: bool = True) -> None:
        mine = super().resume if self.comm.root else (lambda *a, **k: None)
        self.comm.agree(mine, step, source, expect_row)


def on_root(comm, fn, *args, default=None):
    """``fn(*args)`` on the root, ``default`` elsewhere; an error on the root is raised on
    every rank."""
    return comm.agree(lambda: fn(*args) if comm.root else default)


def write_summary_ranks(comm, outdir: Path, end, summary: dict, history,
                        last_good: str | None) -> OutputError | None:
    """:func:`gridisc.engine.ending.write_summary` with the root writing summary.json: the
    same outcome (and the same change of an ``ok`` run to ``io_error``) on every rank."""
    error = None
    try:
        if end.status != "io_error":
            history.write()
        on_root(comm, write_json, outdir / "summary.json", summary)
    except OutputError as exc:
        if end.status == "ok":
            end.status, end.error = "io_error", str(exc)
            summary.update(status=end.status, error=end.error, last_good_snapshot=last_good)
        error = exc
    return error


def stop_signal(comm, stop) -> str | None:
    """The signal any rank has noted (the lowest rank's), on every rank; one reduction per
    call on many ranks. ``stop.signal`` is read once: a signal that comes during the
    reduction waits for the next call on every rank alike (read again after it, the rank that
    took it would stop alone and leave the others waiting in the next step's collective)."""
    mine = stop.signal
    if comm.size == 1:
        return mine
    if not comm.any(mine is not None):
        return None
    names = comm.comm.allgather(mine)
    return next(n for n in names if n is not None)
