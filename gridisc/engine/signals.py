"""SIGINT, SIGTERM and SIGHUP (what ``timeout`` and batch schedulers send) as a request to stop
after the step in progress, so that a run is never interrupted half a step done: while a
:class:`SignalStop` is active the signal is only noted, and the time loop raises
:class:`StopRequested` between two steps.

The handlers stay in place until the run's checkpoint and ``summary.json`` are written: a
second signal (a double Ctrl-C, a scheduler's repeated SIGTERM) is noted, said on stderr in
one line, and does not abort them. Only SIGKILL stops a run without its checkpoint."""
from __future__ import annotations

import contextlib
import os
import signal
import threading
from typing import Any, Iterator


#: set by ``python -m gridisc`` (the process ends with the run): after a stop, further signals
#: are ignored rather than restored to their defaults, so a late SIGTERM of a burst cannot kill
#: the process between its written summary and its exit status (130). A library caller's
#: handlers are restored as they were.
EXIT_AFTER_STOP = False

#: a signal this process took before a run's handlers were in place (a sweep worker's run
#: still building when its campaign was stopped): the run stops as soon as it may
NOTED: str | None = None


class StopRequested(Exception):
    """A signal asked the run to stop after the step in progress."""


class SignalStop:
    """While active (in the main thread), SIGINT, SIGTERM and SIGHUP set ``signal`` instead of
    interrupting a step half done; the loop stops after the step."""
    SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")

    def __init__(self, what: str = "the run",
                 doing: str = "is saving its checkpoint and summary",
                 propagate: bool = False):
        self.signal: str | None = None
        self.count = 0
        self.what, self.doing = what, doing
        # a campaign's stop (propagate=True) also marks the signal NOTED while it is active,
        # so that a run of its own process still building (before its handlers are in place)
        # stops as soon as it may
        self.propagate = propagate
        self._old: dict[int, Any] = {}
        self._outer: SignalStop | None = None

    def _handler(self, signum, frame):
        global NOTED
        name = signal.Signals(signum).name
        self.count += 1
        if self.signal is None:
            self.signal = name
            if self.propagate:
                NOTED = NOTED or name
            return
        # a further signal: said at once (os.write: a handler must not re-enter a buffered
        # stream the main thread may be writing), and otherwise ignored
        os.write(2, f"gridisc: {name} again: {self.what} {self.doing} and stops then "
                    f"(kill -9 forces an exit without them)\n".encode())

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for name in self.SIGNALS:
                sig = getattr(signal, name, None)
                if sig is not None:
                    self._old[sig] = signal.signal(sig, self._handler)
            outer = [getattr(h, "__self__", None) for h in self._old.values()]
            self._outer = next((o for o in outer if isinstance(o, SignalStop)), None)
        if NOTED is not None and self.signal is None:
            self.signal = NOTED
        return self

    def __exit__(self, *exc):
        global NOTED
        outer = self._outer
        for sig, old in self._old.items():
            if outer is not None:
                signal.signal(sig, old)           # nested (a run inside a campaign)
            else:
                signal.signal(sig, signal.SIG_IGN if self.signal and EXIT_AFTER_STOP
                              else old)
        self._old = {}
        if outer is not None and self.signal and outer.signal is None:
            # the signal that stopped (or reached) this one stops the one around it too
            outer._handler(signal.Signals[self.signal], None)
        if self.propagate:
            NOTED = None
        return False


@contextlib.contextmanager
def campaign_stop(what: str) -> Iterator[SignalStop]:
    """Around a whole campaign (a sweep's or a study's engine, runs and outputs): SIGINT,
    SIGTERM and SIGHUP are held from start to end, so that a signal the runs' own stops do
    not act on cannot kill the command half done or be forgotten: one during the engine's
    start (the campaign's stop then sees it and starts no run), one after the last run
    finished, one while the outputs (tables, figures, summary) or the engine's shutdown are
    written. The outputs are then complete, and the command exits 130 (KeyboardInterrupt)
    saying so. A stop the campaign acted on (CampaignInterrupted, with its partial tables)
    passes through as it is; a further signal while those are written is held too."""
    with SignalStop(what=what, doing="is writing its outputs", propagate=True) as stop:
        yield stop
    if stop.signal:
        raise KeyboardInterrupt(f"{what} was stopped by {stop.signal} after its runs had "
                                f"finished; its outputs are complete")
