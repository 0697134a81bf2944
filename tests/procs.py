"""Process helpers of the tests that kill sweeps and check nothing outlives them (from /proc;
Linux), a campaign stopped in a chosen round (:func:`stopping_in_round`) and a signal while a
function runs (:func:`signalled_in`)."""
from __future__ import annotations

from pathlib import Path


def descendants(pid: int) -> set[int]:
    """Every live process below pid (from /proc)."""
    parent: dict[int, int] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
                parent[int(d.name)] = int(stat.rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                pass
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parent.items() if pp in frontier} - out
        out |= frontier
    return out


def alive(pids) -> set[int]:
    live = set()
    for p in pids:
        try:
            stat = Path(f"/proc/{p}/stat").read_text()
        except OSError:
            continue
        if stat.rsplit(")", 1)[1].split()[0] != "Z":          # a zombie has exited
            live.add(p)
    return live


def stopping_in_round(n: int, real, rounds: list, message: str):
    """A stand-in for the runner's ``run_specs`` that runs rounds before ``n`` with ``real``
    and in round ``n`` runs the first spec, then raises CampaignInterrupted as a signal
    would (the others ``not run``); ``rounds`` gets each round's number of specs."""
    import math

    from gridisc.campaign.runner import CampaignInterrupted, RunResult

    def run_specs(specs, root, executor, **kw):
        rounds.append(len(specs))
        if len(rounds) < n:
            return real(specs, root, executor, **kw)
        first = real(specs[:1], root, executor, **kw)
        raise CampaignInterrupted(message, first + [
            RunResult(s, "not run", None, "the campaign was stopped", str(root / s.name),
                      math.nan) for s in specs[1:]])
    return run_specs


def signalled_in(fn, what: str, after: bool = False, when=lambda *a, **kw: True):
    """``fn`` that calls the SIGTERM handler in place, as the signal would (so that a
    regression, no handler there, fails the test instead of killing pytest): before ``fn``
    runs, or ``after`` it has returned, where ``when(*args)`` holds (after: of its result)."""
    import signal

    def term():
        handler = signal.getsignal(signal.SIGTERM)
        assert callable(handler), f"no SIGTERM handler {what}"
        handler(signal.SIGTERM, None)

    def call(*a, **kw):
        if not after and when(*a, **kw):
            term()
        out = fn(*a, **kw)
        if after and when(*a, **kw):
            term()
        return out
    return call


def die_at_start() -> None:
    """A pool initializer whose worker dies as it starts (a broken pool before any run)."""
    import os
    os._exit(3)
