"""Accuracy and cost of the FFT self-gravity against the softened Kuzmin disc.

The Kuzmin disc Sigma = a M / (2 pi (r^2 + a^2)^{3/2}) has the potential
Pot(R, z) = -G M / sqrt(R^2 + (a + |z|)^2) off the plane. Plummer softening with eps = eps_hat r
at the field point is the potential at height z = eps, so the softened in-plane field is exact:

    Pot(r) = -G M / sqrt(r^2 + (a + eps_hat r)^2),
    g_r(r) = -dPot/dr = -G M (r + eps_hat (a + eps_hat r)) / (r^2 + (a + eps_hat r)^2)^{3/2}.

The grid holds only rmin < r < rmax. The missing inner mass, seen from r > rmin with the same
softening, is expanded in s/r (s <= rmin): with R^2 = (1 + eps_hat^2) r^2, the ring average of
1/sqrt(R^2 - 2 r s cos + s^2) is (1/R)(1 + c s^2/R^2 + O(s^4/R^4)), c = 3/(4(1 + eps_hat^2)) - 1/2,
so Pot_in = -G M_in / R - G c I_2 / R^3, exact up to O(M_in (rmin/r)^4), with
M_in = M (1 - a/sqrt(rmin^2 + a^2)) and I_2 = int_0^rmin s^2 dm
= a M (t^{1/2} + a^2 t^{-1/2} - 2a), t = rmin^2 + a^2. The missing outer mass (r' > rmax) is
summed as rings, by quadrature of the ring potential -G dm (2/pi) K(m)/sqrt((r + s)^2 + z^2),
m = 4 r s / ((r + s)^2 + z^2), z = eps_hat r, and its g_r is a central difference (relative
step 1e-4: error ~1e-8 of a term that is itself < 1e-4 of g_r inside r < 3a).

``python -m gridisc.analysis.self_gravity_accuracy [out.png]`` prints the table of the docs page
and draws the figure (matplotlib imported only there); ``... timing 512x1024 [threads]`` times
one ``compute`` (and reports the planning time: run it twice to see the wisdom work).
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from gridisc.version import png_metadata

A, M = 1.0, 1.0


def kuzmin_sigma(r, a=A, m=M):
    return a * m / (2 * np.pi * (r * r + a * a) ** 1.5)


def kuzmin_exact(r, eps_hat, a=A, m=M):
    """(Pot, g_r) of the whole softened disc in the plane."""
    b = a + eps_hat * r
    d2 = r * r + b * b
    return -m / np.sqrt(d2), -m * (r + eps_hat * b) / d2 ** 1.5


def inner_hole(r, eps_hat, rmin, a=A, m=M):
    """(Pot, g_r) of the mass inside rmin: softened point mass plus its second moment."""
    t = rmin * rmin + a * a
    m_in = m * (1 - a / math.sqrt(t))
    i2 = a * m * (math.sqrt(t) + a * a / math.sqrt(t) - 2 * a)
    q = 1 + eps_hat * eps_hat
    c = 0.75 / q - 0.5
    big_r = r * math.sqrt(q)
    pot = -m_in / big_r - c * i2 / big_r ** 3
    g = -m_in / (r * r * math.sqrt(q)) - 3 * c * i2 / (r ** 4 * q ** 1.5)
    return pot, g


def _outer_pot(r, eps_hat, rmax, a, m):
    from scipy import integrate, special
    z2 = (eps_hat * r) ** 2

    def ring(s):
        d = (r + s) ** 2 + z2
        return -4 * s * kuzmin_sigma(s, a, m) * special.ellipk(4 * r * s / d) / math.sqrt(d)
    return integrate.quad(ring, rmax, np.inf, limit=200, epsabs=0, epsrel=1e-12)[0]


def outer_hole(r, eps_hat, rmax, a=A, m=M):
    """(Pot, g_r) of the mass outside rmax, by ring quadrature (arrays of r)."""
    r = np.atleast_1d(r)
    pot = np.array([_outer_pot(x, eps_hat, rmax, a, m) for x in r])
    g = np.array([-(_outer_pot(x * (1 + 1e-4), eps_hat, rmax, a, m)
                    - _outer_pot(x * (1 - 1e-4), eps_hat, rmax, a, m)) / (2e-4 * x) for x in r])
    return pot, g


def direct_sum(grid, sigma, params, *, mass=None, rows=None, cols=None, self_cell=False):
    """O(N^2) sum at the active centres over all other cells (or all, with ``self_cell``).

    Plummer: g = -grad_i of -sum m/sqrt(d^2 + eps_i^2), eps_i = eps_hat r_i (field point);
    symmetric: the force -m (x_i - x_s)/(d^2 + eps^2)^{3/2}, eps^2 = lam^2 dr^2 + chi^2 r r'.
    ``mass`` defaults to the FFT quadrature Sigma r_c^2 du dphi. Returns (g_r, g_phi, pot).
    """
    from gridisc.gravity.field import symmetric_coefficients
    i0, i1 = grid.i0, grid.i1
    du = math.log(grid.rmax / grid.rmin) / grid.nr
    rc = grid.r_c[i0:i1]
    if mass is None:
        mass = sigma[i0:i1] * (rc ** 2 * du * grid.dphi)[:, None]
    rs = np.repeat(rc, grid.nphi)
    ps = np.tile(grid.phi_c, grid.nr)
    ms = mass.ravel()
    rows = range(grid.nr) if rows is None else rows
    cols = np.arange(grid.nphi) if cols is None else np.asarray(cols)
    out = np.zeros((3, len(rows), len(cols)))
    for a, k in enumerate(rows):
        r = rc[k]
        dp = grid.phi_c[cols][:, None] - ps[None, :]
        d2 = (r - rs) ** 2 + 4 * r * rs * np.sin(0.5 * dp) ** 2
        if params.kernel == "plummer":
            e2 = (params.eps_h * params.h * r) ** 2
            num_r = r * (1 + (params.eps_h * params.h) ** 2) - rs * np.cos(dp)
        else:
            lam, chi = symmetric_coefficients(params.h)
            e2 = lam ** 2 * (r - rs) ** 2 + chi ** 2 * r * rs
            num_r = r - rs * np.cos(dp)
        q = 1.0 / np.sqrt(d2 + e2)
        if not self_cell:
            q[np.arange(len(cols)), k * grid.nphi + cols] = 0.0
        out[0, a] = -(ms * num_r * q ** 3).sum(axis=1)
        out[1, a] = -(ms * rs * np.sin(dp) * q ** 3).sum(axis=1)
        out[2, a] = -(ms * q).sum(axis=1)
    return out


def kuzmin_errors(nr, *, eps_h=1.2, h=0.1, rmin=0.02, rmax=20.0, band=(0.1, 3.0),
                  fft=None, n_eval=48, timing=False, precision="double"):
    """Max relative errors of Pot and g_r at the centres with band[0] < r < band[1].

    Returns dict(nr, nphi, du, err_pot, err_gr, seconds, gr) (``seconds`` = the fastest of 7
    ``compute`` calls after a warm-up, if ``timing``; ``gr`` the g_r profile compared). nphi =
    nr (cells about square for rmax/rmin = 1000). ``precision`` is self_gravity's: it changes
    g_r (the convolution), not Pot (a float64 numpy diagnostic).
    """
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import Params, SelfGravityField
    g = Grid(nr, rmin, rmax, nphi=nr, spacing="log")
    f = SelfGravityField(g, Params(eps_h=eps_h, h=h, precision=precision), fft)
    sigma = np.repeat(kuzmin_sigma(g.r_c)[:, None], g.nphi, axis=1)
    gr, _ = f.compute_centres(sigma)
    pot = f.potential(sigma)
    rc = g.r_c_active
    idx = np.nonzero((rc > band[0]) & (rc < band[1]))[0]
    idx = idx[np.linspace(0, idx.size - 1, min(n_eval, idx.size)).astype(int)]
    r = rc[idx]
    p_ex, g_ex = kuzmin_exact(r, f.eps_hat)
    p_in, g_in = inner_hole(r, f.eps_hat, rmin)
    p_out, g_out = outer_hole(r, f.eps_hat, rmax)
    err_pot = np.abs(pot[idx, 0] + p_in + p_out - p_ex).max() / np.abs(p_ex).max()
    err_gr = np.abs(gr[idx, 0] + g_in + g_out - g_ex).max() / np.abs(g_ex).max()
    seconds = float("nan")
    if timing:
        a, b = np.zeros((g.n, g.nphi)), np.zeros((g.n, g.nphi))
        f.compute(sigma, a, b)
        ts = []
        for _ in range(7):          # the minimum: the machines are shared and noisy
            t0 = time.perf_counter()
            f.compute(sigma, a, b)
            ts.append(time.perf_counter() - t0)
        seconds = min(ts)
    return dict(nr=nr, nphi=g.nphi, du=f.du, err_pot=float(err_pot), err_gr=float(err_gr),
                seconds=seconds, gr=gr[idx, 0] + g_in + g_out)


def precision_table(sizes=(128, 256, 512, 1024), fft=None):
    """Rows of (nr, the Kuzmin g_r error in double and in single, the largest difference of
    the two g_r profiles relative to the largest |g_r|, and one ``compute`` in each): what
    ``precision=single`` costs in accuracy against what the discretisation already costs."""
    rows = []
    for n in sizes:
        d, s = (kuzmin_errors(n, fft=fft, timing=True, precision=p)
                for p in ("double", "single"))
        diff = float(np.abs(s["gr"] - d["gr"]).max() / np.abs(d["gr"]).max())
        rows.append(dict(nr=n, err_double=d["err_gr"], err_single=s["err_gr"], diff=diff,
                         ms_double=1e3 * d["seconds"], ms_single=1e3 * s["seconds"]))
    return rows


def orders(rows, key):
    return [math.log(a[key] / b[key]) / math.log(b["nr"] / a["nr"])
            for a, b in zip(rows, rows[1:])]


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.6))
    n = np.array([r["nr"] for r in rows], float)
    ax.loglog(n, [r["err_gr"] for r in rows], "o-", label="g_r")
    ax.loglog(n, [r["err_pot"] for r in rows], "s-", label="potential")
    ax.loglog(n, rows[0]["err_gr"] * (n / n[0]) ** -2, "k:", label="second order")
    for r in rows:
        ax.annotate(f"{1e3 * r['seconds']:.1f} ms", (r["nr"], r["err_gr"]),
                    textcoords="offset points", xytext=(4, 6), fontsize=7)
    ax.set_xticks(n, [str(int(x)) for x in n])
    ax.minorticks_off()
    ax.set_xlabel("nr (= nphi), r = 0.02-20 a")
    ax.set_ylabel("max relative error, 0.1 a < r < 3 a")
    ax.set_title("Softened Kuzmin disc, plummer eps_hat = 0.12", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    from pathlib import Path
    fig.savefig(path, dpi=120, metadata=png_metadata(Path(path).resolve().parent))


def time_compute(nr, nphi, *, threads=1, mode="full", wisdom=None, reps=10):
    """(planning seconds, fastest of ``reps`` compute calls in seconds) on a random Sigma."""
    from gridisc.gravity.fft import FFTProvider
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import Params, SelfGravityField
    g = Grid(nr, 0.5, 10.0, nphi=nphi, spacing="log")
    f = SelfGravityField(g, Params(mode=mode), FFTProvider(threads=threads, wisdom=wisdom))
    sigma = np.random.default_rng(0).uniform(0.5, 1.5, (g.n, g.nphi))
    a, b = np.zeros_like(sigma), np.zeros_like(sigma)
    f.compute(sigma, a, b)
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        f.compute(sigma, a, b)
        ts.append(time.perf_counter() - t0)
    return f.planning_time, min(ts)


def main(argv=None):
    """``[out.png]``: the Kuzmin table (and figure); ``timing NRxNPHI [threads]``: the cost;
    ``precision``: double against single (:func:`precision_table`)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["precision"]:
        print("| nr x nphi | error g_r, double | error g_r, single | single - double | "
              "one compute, double | single |")
        print("| --- | --- | --- | --- | --- | --- |")
        for r in precision_table():
            print(f"| {r['nr']}x{r['nr']} | {r['err_double']:.3e} | {r['err_single']:.3e} | "
                  f"{r['diff']:.1e} | {r['ms_double']:.1f} ms | {r['ms_single']:.1f} ms |")
        return
    if argv[:1] == ["timing"]:
        nr, nphi = (int(x) for x in argv[1].split("x"))
        threads = int(argv[2]) if len(argv) > 2 else 1
        plan, sec = time_compute(nr, nphi, threads=threads)
        print(f"{nr}x{nphi} threads={threads}: planning {plan:.2f} s, "
              f"one compute {1e3 * sec:.1f} ms")
        return
    from gridisc.gravity.fft import FFTProvider
    fft = FFTProvider()
    rows = [kuzmin_errors(n, fft=fft, timing=True) for n in (128, 256, 512, 1024)]
    print("| nr x nphi | du | error Pot | error g_r | one compute |")
    print("| --- | --- | --- | --- | --- |")
    for r in rows:
        print(f"| {r['nr']}x{r['nphi']} | {r['du']:.4f} | {r['err_pot']:.2e} | "
              f"{r['err_gr']:.2e} | {1e3 * r['seconds']:.1f} ms |")
    print("orders g_r:", " ".join(f"{o:.2f}" for o in orders(rows, "err_gr")),
          " Pot:", " ".join(f"{o:.2f}" for o in orders(rows, "err_pot")))
    if argv:
        plot(rows, argv[0])


if __name__ == "__main__":
    main()
