"""One writer per directory: an exclusive advisory lock (``flock``) on a file inside it.

A run holds ``<outdir>/.gridisc.lock`` from choosing its directory to its written summary; a
campaign (``sweep``, ``study``) holds ``<root>/.campaign.lock`` while it runs. The kernel
drops a ``flock`` when its process ends, however it ends (``kill -9`` included), so a lock
left by a dead process is no lock: the next process takes it over without a stale-lock
heuristic. The file itself stays (removing a lock file races with its next taker); it holds
the holder's pid, host and start time, for the message another process gets.

Within one process the lock is re-entrant by path (a sweep worker holds its run's lock and the
run it starts takes it again). On a file system without ``flock`` (some network mounts) the
lock is skipped with one warning: the run goes on, unprotected, rather than not at all.
"""
from __future__ import annotations

import errno
import logging
import os
import socket
import time
from pathlib import Path

from gridisc.errors import ConfigError

log = logging.getLogger("gridisc")

RUN_LOCK = ".gridisc.lock"
CAMPAIGN_LOCK = ".campaign.lock"
_HELD: dict[str, list] = {}   # resolved lock path -> [fd, depth, announced] (this process's)
_WARNED: set[str] = set()


class DirectoryInUse(ConfigError):
    """Another live process holds the directory's lock."""


def _holder(path: Path) -> str:
    try:
        text = path.read_text().strip()
    except OSError:
        text = ""
    return text or "another process"


class DirLock:
    """``with DirLock(dir, what="run directory", wait_s=0):`` the exclusive lock of ``dir``
    (created if missing), waiting up to ``wait_s`` seconds for another holder to let go; then
    :class:`DirectoryInUse` names the holder."""

    def __init__(self, directory: Path | str, name: str = RUN_LOCK, what: str = "outdir",
                 wait_s: float = 0.0, announce: bool = True):
        self.path = Path(directory) / name
        self.what, self.wait_s = what, wait_s
        # announce=False: take the lock without writing this process into the file until
        # :meth:`announce` (a command that then refuses the directory leaves it as it was)
        self._announce = announce
        self._key: str | None = None

    def __enter__(self) -> "DirLock":
        import fcntl
        self.path.parent.mkdir(parents=True, exist_ok=True)
        key = str(self.path.resolve())
        if key in _HELD:
            _HELD[key][1] += 1
            self._key = key
            return self
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)   # the umask applies
        deadline = time.monotonic() + self.wait_s
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    os.close(fd)
                    raise DirectoryInUse(
                        f"{self.what} {self.path.parent} is being written by {_holder(self.path)}"
                        f" (its lock {self.path.name}); wait for it to end, or stop it"
                        ) from None
                time.sleep(0.1)
            except OSError as exc:
                if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS,
                                     errno.EINVAL):
                    os.close(fd)
                    raise
                if key not in _WARNED:
                    _WARNED.add(key)
                    log.warning(f"warning: {self.path.parent}: the file system does not lock "
                                f"files; nothing stops two processes writing it at once")
                break
        _HELD[key] = [fd, 1, False]
        self._key = key
        if self._announce:
            self.announce()
        return self

    def announce(self) -> None:
        """Write this process (pid, host, start time) into the held lock file, for the
        message another process gets; once per lock (a re-entrant hold's outer holder has)."""
        held = _HELD.get(self._key) if self._key is not None else None
        if held is None or held[2]:
            return
        fd = held[0]
        os.ftruncate(fd, 0)
        os.write(fd, f"process {os.getpid()} on {socket.gethostname()} since "
                     f"{time.strftime('%Y-%m-%d %H:%M:%S')}\n".encode())
        held[2] = True

    def __exit__(self, *exc) -> bool:
        self.release()
        return False

    def release(self) -> None:
        if self._key is None:
            return
        held = _HELD[self._key]
        held[1] -= 1
        if held[1] == 0:
            del _HELD[self._key]
            os.close(held[0])            # closing the descriptor drops the flock
        self._key = None
