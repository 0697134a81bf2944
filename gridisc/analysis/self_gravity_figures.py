"""Figures of the self-gravity docs page: a noisy disc's field against a direct sum, and what the
softening does to the axisymmetric dispersion relation.

``python -m gridisc.analysis.self_gravity_figures OUTDIR`` writes ``noisy_disc.png`` and
``dispersion.png`` (matplotlib imported only here, lazily, Agg backend).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gridisc.version import png_metadata


def noisy_disc(nr=64, nphi=128, noise=0.1, seed=1):
    """(grid, FFT g_r, g_phi, direct g_r, g_phi) at the centres for Sigma = 1e-3/r (1 + noise)."""
    from gridisc.gravity.fft import FFTProvider
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import Params, SelfGravityField
    from gridisc.analysis.self_gravity_accuracy import direct_sum
    g = Grid(nr, 1.0, 10.0, nphi=nphi, spacing="log")
    rng = np.random.default_rng(seed)
    sigma = 1e-3 / g.r_c[:, None] * (1 + noise * rng.uniform(-1, 1, (g.n, g.nphi)))
    p = Params()
    gr, gp = SelfGravityField(g, p, FFTProvider()).compute_centres(sigma)
    ref = direct_sum(g, sigma, p)
    return g, gr, gp, ref[0], ref[1]


def dispersion(x, q, eps_h):
    """omega^2/Omega^2 of an axisymmetric WKB wave with Plummer eps = eps_h H, x = k H, in a
    Keplerian disc (kappa = Omega) of Toomre Q = c_s Omega/(pi G Sigma), c_s = H Omega:
    omega^2 = kappa^2 - 2 pi G Sigma |k| e^{-|k| eps} + c_s^2 k^2 = 1 - (2/Q) x e^{-eps_h x} + x^2.
    """
    return 1 - (2 / q) * x * np.exp(-eps_h * x) + x * x


def plot(outdir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)

    g, gr, gp, rr, rp = noisy_disc()
    fig, ax = plt.subplots(1, 3, figsize=(12.5, 3.6), layout="constrained")
    phi_f = np.degrees(g.phi_f)
    r_f = g.r_f[g.i0:g.i1 + 1]
    for a, f, name in ((ax[0], gr, "g_r"), (ax[1], gp, "g_phi")):
        lim = np.abs(f).max()
        im = a.pcolormesh(phi_f, r_f, f, cmap="RdBu_r", vmin=-lim, vmax=lim)
        a.set_yscale("log")
        a.set_yticks([1, 2, 3, 5, 10], ["1", "2", "3", "5", "10"])
        a.minorticks_off()
        a.set_xlabel("phi [deg]")
        a.set_ylabel("r [r0]")
        a.set_title(f"FFT {name}, Sigma = 1e-3/r (1 +- 10 % noise)", fontsize=8)
        fig.colorbar(im, ax=a, label=f"{name} [r0 t0^-2]")
    k = g.nr // 2
    phi = np.degrees(g.phi_c)
    ax[2].plot(phi, gr[k], "-", label="FFT g_r")
    ax[2].plot(phi, rr[k], "k.", ms=3, label="direct g_r")
    ax[2].plot(phi, gp[k], "-", label="FFT g_phi")
    ax[2].plot(phi, rp[k], "k+", ms=3, label="direct g_phi")
    err = max(np.abs(gr - rr).max() / np.abs(rr).max(), np.abs(gp - rp).max() / np.abs(rp).max())
    ax[2].set_title(f"ring r = {g.r_c[g.i0 + k]:.2f}; max relative difference {err:.1e}",
                    fontsize=8)
    ax[2].set_xlabel("phi [deg]")
    ax[2].set_ylabel("g [r0 t0^-2]")
    ax[2].legend(fontsize=7)
    fig.savefig(out / "noisy_disc.png", dpi=110, metadata=png_metadata(out.resolve()))

    x = np.linspace(0, 6, 400)
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for q, ls in ((1.5, "-"), (1.0, "--")):
        for eps_h, c in ((0.0, "k"), (0.3, "C0"), (0.6, "C1"), (1.2, "C2")):
            lab = f"Q={q}, eps_h={eps_h}" if q == 1.5 or eps_h == 0 else None
            ax.plot(x, dispersion(x, q, eps_h), ls, color=c, label=lab, lw=1)
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("k H")
    ax.set_ylabel("omega^2 / Omega^2")
    ax.set_title("Axisymmetric WKB waves, Plummer eps = eps_h H (dashed: Q = 1)", fontsize=9)
    ax.set_ylim(-0.6, 3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "dispersion.png", dpi=120, metadata=png_metadata(out.resolve()))
    return err


if __name__ == "__main__":
    print("max relative difference FFT - direct:", plot(sys.argv[1]))
