"""``python -m gridisc bench mpi``: the message costs of MPI here, for the scaling model of
docs/parallel.md ("Scaling to many ranks").

    python -m gridisc bench mpi                       # 2 ranks, under `mpiexec -n 2`
    python -m gridisc bench mpi ranks=4 launcher='srun -n {ranks}' outdir=runs/mpib

Started without a launcher it starts itself under one (``launcher=``, default
``mpiexec -n {ranks}``, the one beside this interpreter when there is one). It measures, with
mpi4py on buffers of float64:

- **point-to-point** between rank 0 and rank 1: a ping-pong of ``Send``/``Recv`` for each
  message size from 8 B to 16 MB; the one-way time t(n) is half the best round trip of
  ``repeat`` rounds (the best: the least disturbed by other jobs), and the fit
  t(n) = alpha + n / beta gives the latency alpha (the 8 B time) and the bandwidth beta (from
  the sizes of 1 MB and more);
- **Alltoallv** on all ranks, each rank sending an equal share of V bytes to every rank (V its
  whole send buffer, as in a slab transpose), for V from 8 kB to 64 MB: the time per call;
- **Allreduce** of one number (a time-step reduction) and **Allgatherv** of 3 numbers per ring
  of nr = 512 rings (the time step's gather, docs/parallel.md).

Rank 0 prints the table and, with ``outdir=``, writes ``mpi_bench.json``. The numbers are of
this machine and its load: on a shared machine the best of many rounds is the machine's cost,
the median what a run met.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from gridisc.errors import ConfigError

P2P_SIZES = [8 << k for k in range(0, 19, 3)] + [8 << 20, 16 << 20]   # 8 B .. 16 MB
A2A_SIZES = [8 << 10, 64 << 10, 512 << 10, 4 << 20, 16 << 20, 64 << 20]
FIT_FROM = 1 << 20          # bandwidth from the messages of 1 MB and more
SMALL = 64 << 10            # messages below this get 10 x the rounds


def _parse(argv: list[str]) -> dict:
    from gridisc.config.words import split_words
    opts = {"ranks": "2", "launcher": None, "repeat": "20", "outdir": ""}
    for k, v in split_words(argv, where="bench mpi"):
        if k not in opts:
            raise ConfigError(f"bench mpi: unknown key {k}= (keys: {', '.join(opts)})")
        opts[k] = v
    try:
        repeat = int(opts["repeat"])
    except ValueError:
        repeat = 0
    if repeat < 3:
        raise ConfigError(f"bench mpi: repeat={opts['repeat']} must be an integer >= 3")
    opts["repeat"] = repeat
    return opts


def _relaunch(argv: list[str], opts) -> int:
    """Started without a launcher: the same command under one."""
    import subprocess
    import sys
    from gridisc.campaign.launch import check_launcher, parse_launch
    launch = parse_launch(opts["ranks"], opts["launcher"], "bench mpi")
    if launch is None:
        raise ConfigError("bench mpi: ranks= must be at least 2 (messages need two ranks)")
    check_launcher(launch, "bench mpi", local=True)
    words = [w for w in argv if not w.startswith(("ranks=", "launcher="))]
    cmd = [*launch.prefix(), sys.executable, "-m", "gridisc", "bench", "mpi", *words]
    return subprocess.run(cmd, check=False).returncode


def _pingpong(c, rank: int, nbytes: int, repeat: int) -> list[float]:
    buf = np.zeros(max(1, nbytes // 8))
    if nbytes < SMALL:
        repeat *= 10            # cheap rounds: more of them, for a steadier best
    times = []
    for _ in range(repeat + 2):                 # two warm-up rounds
        c.Barrier()
        t = time.perf_counter()
        if rank == 0:
            c.Send(buf, dest=1, tag=7)
            c.Recv(buf, source=1, tag=7)
        elif rank == 1:
            c.Recv(buf, source=0, tag=7)
            c.Send(buf, dest=0, tag=7)
        times.append((time.perf_counter() - t) / 2)
    return times[2:]


def _timed(c, fn, repeat: int) -> list[float]:
    times = []
    for _ in range(repeat + 2):
        c.Barrier()
        t = time.perf_counter()
        fn()
        times.append(c.allreduce(time.perf_counter() - t, op=_max(c)))
    return times[2:]


def _max(c):
    from mpi4py import MPI
    return MPI.MAX


def measure(repeat: int) -> dict:
    from mpi4py import MPI
    c = MPI.COMM_WORLD
    rank, size = c.Get_rank(), c.Get_size()
    p2p = []
    for n in P2P_SIZES:
        t = c.bcast(_pingpong(c, rank, n, repeat), root=0)     # rank 0's clock
        p2p.append({"bytes": n, "best_s": min(t), "median_s": float(np.median(t))})
    big = [(e["bytes"], e["best_s"]) for e in p2p if e["bytes"] >= FIT_FROM]
    slope, icpt = np.polyfit([b for b, _ in big], [t for _, t in big], 1)
    a2a = []
    for v in A2A_SIZES:
        per = max(1, v // 8 // size)
        send, recv = np.ones(per * size), np.empty(per * size)
        counts = np.full(size, per)
        displs = np.arange(size) * per
        t = _timed(c, lambda: c.Alltoallv([send, counts, displs, MPI.DOUBLE],
                                          [recv, counts, displs, MPI.DOUBLE]), repeat)
        a2a.append({"bytes_per_rank": per * size * 8, "best_s": min(t),
                    "median_s": float(np.median(t))})
    x = np.ones(1)
    t_red = _timed(c, lambda: c.Allreduce(MPI.IN_PLACE, x, op=MPI.MAX), repeat * 10)
    nr = 512
    blocks = np.array_split(np.arange(nr), size)
    mine = np.ones(3 * len(blocks[rank]))
    out = np.empty(3 * nr)
    counts = np.array([3 * len(b) for b in blocks])
    displs = np.concatenate([[0], np.cumsum(counts)[:-1]])
    t_gat = _timed(c, lambda: c.Allgatherv(mine, [out, counts, displs, MPI.DOUBLE]), repeat * 10)
    return {"ranks": size, "repeat": repeat, "host": MPI.Get_processor_name(),
            "mpi": MPI.Get_library_version().splitlines()[0].strip(),
            "p2p": p2p, "latency_s": p2p[0]["best_s"], "bandwidth_Bps": 1.0 / slope,
            "fit_intercept_s": icpt, "alltoallv": a2a,
            "allreduce_s": {"best": min(t_red), "median": float(np.median(t_red))},
            "allgatherv_3x512_s": {"best": min(t_gat), "median": float(np.median(t_gat))}}


def _us(s: float) -> str:
    return f"{s * 1e6:.3g}"


def report(r: dict) -> str:
    lines = [f"MPI message costs on {r['ranks']} ranks ({r['host']}; {r['mpi']}); best and "
             f"median of {r['repeat']} rounds", "",
             "| ping-pong, one way | best us | median us | GB/s (best) |",
             "| --- | --- | --- | --- |"]
    for e in r["p2p"]:
        lines.append(f"| {e['bytes']} B | {_us(e['best_s'])} | {_us(e['median_s'])} | "
                     f"{e['bytes'] / e['best_s'] / 1e9:.3g} |")
    lines += ["", f"latency alpha = {_us(r['latency_s'])} us (8 B), bandwidth beta = "
                  f"{r['bandwidth_Bps'] / 1e9:.3g} GB/s (fit of the messages >= 1 MB)", "",
              "| Alltoallv, bytes per rank | best ms | median ms | GB/s per rank (best) |",
              "| --- | --- | --- | --- |"]
    for e in r["alltoallv"]:
        lines.append(f"| {e['bytes_per_rank']} | {e['best_s'] * 1e3:.3g} | "
                     f"{e['median_s'] * 1e3:.3g} | "
                     f"{e['bytes_per_rank'] / e['best_s'] / 1e9:.3g} |")
    lines += ["", f"Allreduce of 1 number: {_us(r['allreduce_s']['best'])} us best, "
                  f"{_us(r['allreduce_s']['median'])} us median",
              f"Allgatherv of 3 x 512 numbers: {_us(r['allgatherv_3x512_s']['best'])} us "
              f"best, {_us(r['allgatherv_3x512_s']['median'])} us median"]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    from gridisc.engine.comm import launched_size
    opts = _parse(argv)
    if launched_size() == 1:
        return _relaunch(argv, opts)
    r = measure(opts["repeat"])
    from mpi4py import MPI
    if MPI.COMM_WORLD.Get_rank() == 0:
        print(report(r), flush=True)
        if opts["outdir"]:
            out = Path(opts["outdir"])
            out.mkdir(parents=True, exist_ok=True)
            from gridisc.version import code_version
            (out / "mpi_bench.json").write_text(json.dumps(
                {"gridisc_version": code_version(), "argv": list(argv), **r}, indent=1) + "\n")
            print(f"written: {out / 'mpi_bench.json'}")
    return 0
