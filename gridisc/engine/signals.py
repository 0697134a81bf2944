"""SIGINT, SIGTERM and SIGHUP (what ``timeout`` and batch schedulers send) as a request to stop
after the step in progress, so that a run is never interrupted half a step done: while a
:class:`SignalStop` is active the signal is only noted, and the time loop raises
:class:`StopRequested` between two steps."""
from __future__ import annotations

import signal
import threading
from typing import Any


class StopRequested(Exception):
    """A signal asked the run to stop after the step in progress."""


class SignalStop:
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
