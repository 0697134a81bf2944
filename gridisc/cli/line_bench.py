"""The 1D rows of ``python -m gridisc bench`` (``sizes=1d:10000``): the speed of a 1D run.

A 1D step is short (microseconds at nr = 100), so what a run pays around it counts: the time
step, the copy kept for a retried step, the history row every ``io.history_every`` steps, the
loop's checks. The 1D rows therefore time whole runs of ``problem=shock`` (``Simulation.run``
as ``python -m gridisc`` runs it, one thread, outputs at the start and the end only) and read
the step time of their summaries (``step_time_s``: the loop after the warm-up, without the
snapshot writes). Each size runs to the time that takes about ``steps1d`` steps from its first
time step; the median of ``repeat1d`` runs is reported.

Two figures per solver (``solvers1d=zeus,hllc``):

- cell updates per second at each size (nr x steps / step time);
- the fixed cost of a step, from a line t(nr) = a + b nr through the step times at the
  smallest and the largest size timed (nr = 100, ``FIXED_NR``, is always timed): a, in
  microseconds (with only nr = 100, a = t(100)).

The measuring function uses only the run's public interface (config, ``Simulation``), so it
times another checkout as well: ``PYTHONPATH=<checkout> python <this file> 10000``, from a
directory outside this tree, prints the table of that checkout (zeus and hllc).
"""
from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

FIXED_NR = 100          # the small size the fixed per-step cost is read from
SCENE = "shock"


def time_run(nr: int, solver: str, steps: int, outdir: str) -> dict:
    """One ``problem=shock`` run at nr cells to about ``steps`` steps: its summary's figures."""
    from gridisc.config import parse_argv, resolve
    from gridisc.engine.simulation import Simulation
    words = [f"problem={SCENE}", f"nr={nr}", f"solver={solver}", "threads=1",
             f"outdir={outdir}", "overwrite=true"]
    probe = Simulation(resolve(parse_argv(words)))
    dt0, _ = probe.solver.max_dt(0.0, 0)
    fast = getattr(probe.solver, "fast_path", None) if solver == "zeus" else None
    sim = Simulation(resolve(parse_argv(words + [f"tmax={steps * dt0!r}"])))
    s = sim.run()
    return {"nr": nr, "solver": solver, "steps": s["steps"], "step_time_s": s["step_time_s"],
            "seconds_per_step": s["step_time_s"] / s["steps"], "fast_path": fast}


def bench_line(sizes: list[int], solvers: list[str], steps: int, repeat: int,
               outdir: str | None = None) -> list[dict]:
    """The 1D entries: per solver and size the median of ``repeat`` runs (the solvers and
    sizes alternating within each round, so load on a shared machine hits them alike), with
    the fixed per-step cost of each solver."""
    all_sizes = sorted(set(sizes) | {FIXED_NR})
    runs: dict[tuple[str, int], list[dict]] = {(sv, n): [] for sv in solvers for n in all_sizes}
    with tempfile.TemporaryDirectory(prefix="gridisc-bench1d-", dir=outdir) as tmp:
        for k in range(repeat):
            for n in all_sizes:
                for sv in solvers:
                    runs[(sv, n)].append(time_run(n, sv, steps, f"{tmp}/{sv}-{n}-{k}"))
    out = []
    for sv in solvers:
        med = {n: statistics.median(r["seconds_per_step"] for r in runs[(sv, n)])
               for n in all_sizes}
        # the line through the smallest and the largest size timed (nr = 100 and the
        # largest asked, unless a smaller one was asked: before 2026-12-25 the line ran from
        # nr = 100 whatever, so at sizes=1d:5 the "fixed cost" was t(100), over t(5))
        small, big = min(all_sizes), max(all_sizes)
        if big > small:
            fixed = med[small] - (med[big] - med[small]) / (big - small) * small
        else:
            fixed = med[small]                 # only nr = 100 timed
        for n in sorted(set(sizes)):
            rs = runs[(sv, n)]
            out.append({"scene": SCENE, "solver": sv, "nr": n, "nphi": 1, "threads": 1,
                        "steps": int(statistics.median(r["steps"] for r in rs)),
                        "runs": len(rs), "seconds_per_step": med[n],
                        "cell_updates_per_s": n / med[n],
                        "fixed_step_seconds": fixed, "fixed_from_nr": [small, big],
                        "fast_path": rs[0]["fast_path"]})
    return out


def print_line(entries: list[dict]) -> None:
    print(f"1D runs (problem={SCENE}, one thread; a run's whole loop: steps, time step, "
          f"retry copies, history rows)")
    print(f"{'solver':>8} {'nr':>7} {'steps':>6} {'Mcell/s':>8} {'us/step':>8} "
          f"{'fixed us/step':>13} {'fast path':>9}")
    for e in entries:
        print(f"{e['solver']:>8} {e['nr']:>7} {e['steps']:>6} "
              f"{e['cell_updates_per_s'] / 1e6:8.1f} {e['seconds_per_step'] * 1e6:8.1f} "
              f"{e['fixed_step_seconds'] * 1e6:13.1f} "
              f"{ {True: 'yes', False: 'no'}.get(e['fast_path'], '-'):>9}")


if __name__ == "__main__":      # another checkout: PYTHONPATH=<it> python <this file> NR ...
    import gridisc
    print(f"gridisc from {Path(gridisc.__file__).parent}")
    print_line(bench_line([int(a) for a in sys.argv[1:]] or [10000], ["zeus", "hllc"],
                          2000, 3))
