"""Writing output files safely: atomically, with the user's umask, one error type on failure.

Every output file is written to a temporary file in the same directory
(``.<name>.<8 random characters>.tmp``) and renamed over the target when complete, so a
reader never sees a partial file and a failed write leaves the old file, if any, as it was.

- The permissions are those of an ordinary file, ``0o666`` minus the process umask
  (``mkstemp`` alone would leave ``0o600``).
- Any ``OSError`` while writing (disk full, directory removed or unwritable) becomes an
  :class:`~gridisc.errors.OutputError` naming the file; the temporary file is removed.
- A process killed during a write (``kill -9``) leaves its temporary file behind;
  :func:`clean_stale_temporaries` removes such files from a run directory, and a new run or a
  restart in that directory calls it.
"""
from __future__ import annotations

import logging
import os
import re
import tempfile
from pathlib import Path

from gridisc.errors import OutputError

log = logging.getLogger("gridisc")

# ".<target name>.<mkstemp's 8 characters>.tmp": what new_temporary creates, nothing else
_TEMPORARY = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp$")


def umask() -> int:
    """The process umask, read without changing it where the OS allows (Linux)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    old = os.umask(0o022)       # elsewhere: set and restore (not thread-safe, but brief)
    os.umask(old)
    return old


def new_temporary(path: Path) -> tuple[int, str]:
    """An open descriptor and name of a fresh temporary file beside ``path``, with the mode
    an ordinary ``open(path, "w")`` would give it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, 0o666 & ~umask())
    except OSError:
        os.close(fd)
        _remove(tmp)
        raise
    return fd, tmp


def output_error(path: Path, exc: BaseException) -> OutputError:
    """The one-line error for a failed write of ``path``."""
    reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
    return OutputError(f"cannot write {path}: {reason}")


def _remove(tmp: str) -> None:
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass
    except OSError as exc:      # nothing more can be done; the next run removes it
        log.warning("could not remove the temporary file %s: %s", tmp, exc)


def write_all(fd: int, data: bytes | memoryview) -> None:
    """``os.write`` until everything is written (a short write is not an error)."""
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def atomic_write_bytes(path: Path, data: bytes | memoryview) -> None:
    """Write ``data`` to ``path`` atomically; raises OutputError if it cannot."""
    path = Path(path)
    tmp = None
    try:
        fd, tmp = new_temporary(path)
        try:
            write_all(fd, data)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            _remove(tmp)
        raise output_error(path, exc) from None
    except BaseException:
        if tmp is not None:
            _remove(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_set(files: dict[Path, bytes | str]) -> None:
    """Write a set of files that describe one thing (a study's tables, figure and summary) so
    that a failure leaves the old set whole: every file goes to its temporary first, and only
    when all are written are they renamed over their targets (a rename in its own directory
    does not fail for want of space). A failed write raises OutputError naming its file and
    removes every temporary; before 2026-12-25 a study's files were written one by one, and
    a full disk left the first ones new and the rest old."""
    done: list[tuple[str, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            tmp = None
            try:
                fd, tmp = new_temporary(path)
                try:
                    write_all(fd, data.encode() if isinstance(data, str) else data)
                finally:
                    os.close(fd)
            except OSError as exc:
                if tmp is not None:
                    _remove(tmp)
                raise output_error(path, exc) from None
            done.append((tmp, path))
        for tmp, path in done:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise output_error(path, exc) from None
        done = []
    finally:
        for tmp, _ in done:
            _remove(tmp)


def clean_stale_temporaries(run_dir: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that an interrupted write (``kill -9``) left in a run
    directory and its ``snapshots/``; returns the removed paths.

    Only names of the form ``.<name>.<8 characters>.tmp`` are touched, which is what
    :func:`new_temporary` makes. Call it before a run starts writing into ``run_dir``: a
    temporary file of a writer that is still running would be removed too.
    """
    removed = []
    run_dir = Path(run_dir)
    for d in (run_dir, run_dir / "snapshots"):
        if not d.is_dir():
            continue
        for p in d.iterdir():
            if _TEMPORARY.match(p.name) and p.is_file():
                _remove(str(p))
                if not p.exists():
                    removed.append(p)
    if removed:
        log.info("removed %d stale temporary file(s) from %s", len(removed), run_dir)
    return removed
