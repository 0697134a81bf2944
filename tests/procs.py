"""Process helpers of the tests that kill sweeps and check nothing outlives them (from /proc;
Linux)."""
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
