"""The scaling model of docs/parallel.md ("Scaling to many ranks"): the predicted step time of
a decomposed run from the measured costs here and stated network assumptions.

    python -m gridisc.cli.mpi_model [mpi_bench.json] [rate=23e6] [nr=2048] [nphi=3072]

Per step, on the slowest rank of N (rows r = nr / N, the spectrum's m = nphi / 2 + 1 modes):

- compute: nr nphi (1 + 1/r) / (N R1): the cells of the rank's block and its redundant ring at
  the single-core rate R1 (cell updates/s of the fragmentation step, ``bench``);
- halo: X exchanges of a message of 3 rings of k fields up (2 down, at the same time), each
  alpha + 3 k nphi 8 / beta, plus packing and unpacking 5 rings at the copy rate (the triad's);
- reductions: the time step's Allgatherv of 3 nr numbers and the stop's Allreduce, each
  log2(N) alpha + bytes / beta;
- the self-gravity slab transpose: the rank's rows of the spectrum (r x m complex) to the
  owners of each slice of m / N modes, and the two outputs back: 2 Alltoallv per step, each
  (N - 1) alpha, moving 3 r m 16 (N - 1) / N bytes per rank; the part for ranks on other nodes
  crosses the node's one link, shared by its p ranks.

Messages between ranks on one node cost the measured alpha and beta here (shared memory);
between nodes the assumed ones (``NET``). Prints the table for N = 2, 16, 64, 256 and the
rank count where the transpose's latency term overtakes its bandwidth term.
"""
from __future__ import annotations

import json
import math
import sys

# assumptions for a cluster (docs/parallel.md): InfiniBand HDR100 (100 Gb/s per link, one
# link per node), MPI latency between nodes 1.5 us; 16 ranks per node (nodes of 64 cores
# stay below their memory bandwidth: see the docs)
NET = {"alpha": 1.5e-6, "beta": 12.5e9, "per_node": 16}
K_FIELDS = 8                 # the fragmentation step's evolved fields (sigma, e, vr, vphi, 4 budgets)
EXCHANGES = 9                # per step: 5 between its 6 sources, 4 boundary passes
COMPLEX = 16


def predict(n: int, nr: int, nphi: int, rate: float, shm: dict, copy_bps: float,
            net=NET, k: int = K_FIELDS, exchanges: int = EXCHANGES, sg: bool = True) -> dict:
    p = min(n, net["per_node"])
    rows = nr / n
    m = nphi // 2 + 1
    redundant = 0 if n == 1 else 1
    comp = nr * nphi * (1 + redundant / rows) / (n * rate)
    # halo: the worst rank's neighbours are on its node (shared memory); at a node's edge the
    # link is no slower (alpha, beta of NET are better than those measured here)
    up = 3 * k * nphi * 8
    halo = 0.0 if n == 1 else exchanges * (
        shm["alpha"] + up / shm["beta"] + 2 * 5 * k * nphi * 8 / copy_bps)
    lat = shm["alpha"] if n <= p else net["alpha"]
    red = 0.0 if n == 1 else 2 * math.log2(n) * lat + 3 * nr * 8 / shm["beta"]
    if n == 1 or not sg:
        sg = 0.0
    else:
        vol = 3 * rows * m * COMPLEX * (n - 1) / n             # per rank per step
        off = (n - p) / n                                       # the part to other nodes
        t_lat = 2 * (n - 1) * lat
        t_on = vol * (1 - off) / shm["beta"]
        t_off = p * vol * off / net["beta"]                     # the node's link, shared
        sg = t_lat + max(t_on, t_off)
    return {"ranks": n, "rows": rows, "compute_s": comp, "halo_s": halo, "reduce_s": red,
            "transpose_s": sg, "step_s": comp + halo + red + sg,
            "transpose_bytes": 0 if n == 1 else 3 * rows * m * COMPLEX * (n - 1) / n,
            "transpose_msg": 0 if n == 1 else rows * (m / n) * COMPLEX}


def crossover(nr: int, nphi: int, net=NET) -> float:
    """N where the transpose's latency, 2 N alpha, equals its bandwidth term across nodes,
    p 3 nr m 16 / (N beta) (for N >> p)."""
    m = nphi // 2 + 1
    return math.sqrt(net["per_node"] * 3 * nr * m * COMPLEX / (2 * net["alpha"] * net["beta"]))


def main(argv: list[str]) -> int:
    words = dict(w.split("=", 1) for w in argv if "=" in w)
    files = [w for w in argv if "=" not in w]
    shm = {"alpha": 1.84e-6, "beta": 9.0e9}        # bench mpi here (docs/parallel.md)
    if files:
        b = json.loads(open(files[0]).read())
        shm = {"alpha": b["latency_s"], "beta": b["bandwidth_Bps"]}
    rate = float(words.get("rate", 23e6))
    copy = float(words.get("copy", 23.3e9))        # the triad here, 1 thread
    nr, nphi = int(words.get("nr", 2048)), int(words.get("nphi", 3072))
    # k= fields, x= exchanges per step, sg=false: another step (the disc: k=4 x=6 sg=false)
    kw = {"k": int(words.get("k", K_FIELDS)), "exchanges": int(words.get("x", EXCHANGES)),
          "sg": words.get("sg", "true") == "true"}
    serial = predict(1, nr, nphi, rate, shm, copy, **kw)["step_s"]
    print(f"{nr} x {nphi}, R1 = {rate / 1e6:.3g} M cell updates/s, shared memory alpha = "
          f"{shm['alpha'] * 1e6:.3g} us beta = {shm['beta'] / 1e9:.3g} GB/s, network alpha = "
          f"{NET['alpha'] * 1e6:.3g} us beta = {NET['beta'] / 1e9:.3g} GB/s, "
          f"{NET['per_node']} ranks per node\n")
    print("| ranks | rings per rank | compute ms | halo ms | reductions ms | transpose ms | "
          "step ms | speed-up | efficiency | transpose MB per rank | its message |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for n in (1, 2, 16, 64, 256):
        r = predict(n, nr, nphi, rate, shm, copy, **kw)
        su = serial / r["step_s"]
        print(f"| {n} | {r['rows']:.0f} | {r['compute_s'] * 1e3:.3g} | {r['halo_s'] * 1e3:.2g} | "
              f"{r['reduce_s'] * 1e3:.2g} | {r['transpose_s'] * 1e3:.2g} | "
              f"{r['step_s'] * 1e3:.3g} | {su:.3g} | {su / n:.0%} | "
              f"{r['transpose_bytes'] / 1e6:.3g} | {r['transpose_msg'] / 1e3:.3g} kB |")
    print(f"\ntranspose latency = bandwidth at N = {crossover(nr, nphi):.0f}; "
          f"hard limit N = nr / 4 = {nr // 4}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
