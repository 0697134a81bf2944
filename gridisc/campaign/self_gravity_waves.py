"""Axisymmetric ring waves in a self-gravitating disc: the measurement behind the dynamics tests.

    omega^2 = kappa^2 - 2 pi G Sigma |k| e^{-|k| eps} + c_s^2 k^2      (eps = eps_hat r)

The disc: the ``disc`` scene on a 1D log grid (nphi = 1, ``self_gravity.mode=axisymmetric``),
an annulus r = 0.85-1.15 with h = 0.005, Sigma ~ r^-2 and c_s ~ r^-1/2 (so Q is uniform), in
its discrete equilibrium with self-gravity. The perturbation: dSigma/Sigma = A cos(k (r - rmin))
with kL = n pi (a standing wave, vr = 0 at both walls), e perturbed adiabatically, and
dvphi = kappa^2/(2 Omega k) A sin(k (r - rmin)), which makes the potential-vorticity
perturbation zero (without it a zero-frequency vortensity mode rides along with half the
amplitude). What makes the WKB relation apply: kr ~ 160 >> 1, a wavelength (~0.04) that is
short against the scale of Sigma, c_s and Omega, walls 30 H away from the measuring window
at r = 1, and a measurement over few periods, because omega varies with r and a standing wave
phase-mixes (dk/dt = -d omega/dr): with h = 0.01 and 3 periods the frequency came out 4 % high
with or without self-gravity, converged in nr and dt; with h = 0.005, 1.5 periods, 0.05 %.

kappa in the theory is the *actual* epicyclic frequency of the equilibrium, kappa^2 =
d(r vphi)^2/dr / r^3 of the balanced vphi (which includes the disc's own gravity and the
pressure): with the Keplerian kappa = Omega_K the growth rate at Q = 0.6 would be 10 % off.

``ring_wave`` builds the perturbed disc, ``measured_omega2`` runs it and returns the measured
omega^2 (negative: minus the growth rate squared) with the local theory at r = 1.
``python -m gridisc.campaign.self_gravity_waves OUTDIR`` draws ``dispersion_measured.png``.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from gridisc.version import png_metadata

H0, RMIN, RMAX, R1 = 0.005, 0.85, 1.15, 1.0
AMP = 1e-5        # linear: the growing case ends below 1e-2


def ring_wave(outdir, q, kh, nr=300, eps_h=0.3, sg=True, cfl=None):
    """Build the perturbed disc; returns (solver, k, sigma0, theory dict at R1)."""
    sigma0 = H0 / (math.pi * q)          # Q = c_s Omega_K / (pi G Sigma) = q at every r
    words = ["problem=disc", "nphi=1", f"nr={nr}", f"rmin={RMIN}", f"rmax={RMAX}", "p=2",
             "s=0.5", f"h0={H0}", f"sigma0={sigma0!r}", f"outdir={Path(outdir) / 'unused'}"]
    if sg:
        words += ["sg=true", "self_gravity.mode=axisymmetric", f"self_gravity.eps_h={eps_h}"]
    if cfl:
        words.append(f"run.cfl={cfl}")
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.scene.loader import get
    from gridisc.engine.zeus import ZeusSolver
    cfg = resolve(parse_argv(words))
    sol = ZeusSolver(cfg, get("disc"))
    g, st, gam = sol.grid, sol.state, cfg.eos.gamma
    n = round(kh / H0 * (RMAX - RMIN) / math.pi)
    k = n * math.pi / (RMAX - RMIN)
    r = g.r_c
    s0, e0, vphi = st["sigma"][:, 0].copy(), st["e"][:, 0].copy(), st["vphi"][:, 0].copy()
    kap2 = np.gradient((r * vphi) ** 2, r) / r ** 3
    pert = AMP * np.cos(k * (r - RMIN))
    st["sigma"][...] = (s0 * (1 + pert))[:, None]
    st["e"][...] = (e0 * (1 + pert) ** gam)[:, None]
    st["vphi"][...] = (vphi + kap2 * r / (2 * vphi * k) * AMP * np.sin(k * (r - RMIN)))[:, None]
    sol.boundaries.apply(st.evolved)
    a = slice(g.i0, g.i1)
    cs2 = gam * (gam - 1) * e0 / s0
    eps = eps_h * H0 * r
    sg_term = 2 * math.pi * s0 * k * np.exp(-k * eps) if sg else 0 * r

    def at_r1(y):
        return float(np.interp(R1, r[a], y[a]))

    theory = {"kappa2": at_r1(kap2), "sg": at_r1(sg_term), "pressure": at_r1(cs2) * k * k,
              "k": k, "sigma": at_r1(s0), "cs2": at_r1(cs2), "eps": eps_h * H0 * R1}
    theory["omega2"] = theory["kappa2"] - theory["sg"] + theory["pressure"]
    theory["omega2_kepler_kappa"] = R1 ** -3 - theory["sg"] + theory["pressure"]
    return sol, k, s0, theory


def window_amplitude(sol, k, s0):
    """A function of the state: the amplitude of cos(k (r - rmin)) in dSigma/Sigma, in a cos^2
    window of half-width one wavelength around R1 (normalised to give A for A cos)."""
    g = sol.grid
    a = slice(g.i0, g.i1)
    r = g.r_c[a]
    hw = 2 * math.pi / k
    w = np.where(np.abs(r - R1) < hw, np.cos(0.5 * math.pi * (r - R1) / hw) ** 2, 0.0)
    c = np.cos(k * (r - RMIN))
    basis = c * w / np.sum(c * c * w)
    return lambda: float(np.sum((sol.state["sigma"][a, 0] / s0[a] - 1) * basis))


def evolve(sol, amplitude, tmax):
    t, step = 0.0, 0
    ts, amps = [0.0], [amplitude()]
    while t < tmax:
        dt, _ = sol.max_dt(t, step)
        sol.advance(dt, step)
        t += dt
        step += 1
        ts.append(t)
        amps.append(amplitude())
    return np.array(ts), np.array(amps)


def oscillation_frequency(ts, amps):
    """omega from the zero crossings of A cos(omega t): they fall at (n + 1/2) pi / omega
    (a least-squares line through the linearly interpolated crossing times)."""
    s = np.sign(amps)
    i = np.nonzero(s[1:] != s[:-1])[0]
    tz = ts[i] - amps[i] * (ts[i + 1] - ts[i]) / (amps[i + 1] - amps[i])
    if len(tz) < 2:
        raise ValueError("no oscillation: fewer than two zero crossings")
    slope = np.polyfit((np.arange(len(tz)) + 0.5) * math.pi, tz, 1)[0]
    return 1.0 / slope


def growth_rate(ts, amps):
    """gamma from A cosh(gamma t), the evolution of a standing unstable wave with vr = 0."""
    from scipy.optimize import curve_fit
    (a0, gam), _ = curve_fit(lambda t, a, g: a * np.cosh(g * t), ts, amps, p0=[amps[0], 0.5])
    return gam


def measured_omega2(outdir, q, kh, periods, **kw):
    """(measured omega^2, theory dict, amplitudes) over ``periods`` 2 pi/|omega| of the theory."""
    sol, k, s0, th = ring_wave(outdir, q, kh, **kw)
    ts, amps = evolve(sol, window_amplitude(sol, k, s0), periods * 2 * math.pi /
                      math.sqrt(abs(th["omega2"])))
    if th["omega2"] > 0:
        return oscillation_frequency(ts, amps) ** 2, th, amps
    return -growth_rate(ts, amps) ** 2, th, amps


def local_omega2(th, k):
    """The relation at R1 with the local quantities of ``th``, for any k."""
    return th["kappa2"] - 2 * math.pi * th["sigma"] * k * np.exp(-k * th["eps"]) + th["cs2"] * k * k


CASES = [(1.5, e, kh) for e in (0.3, 0.6, 1.2) for kh in (0.3, 0.5, 0.8, 1.1, 1.4)] + \
    [(0.6, 0.3, kh) for kh in (0.5, 0.8, 1.1)]


def plot(outdir):
    """dispersion_measured.png: measured omega^2/kappa^2 against the relation; returns the rows
    (q, eps_h, kH, measured, theory) of omega^2/kappa^2."""
    import tempfile
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    rows, curves = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for q, eps_h, kh in CASES:
            w2, th, _ = measured_omega2(tmp, q, kh, 1.5 if q > 1 else 1.0, eps_h=eps_h)
            rows.append((q, eps_h, th["k"] * H0, w2 / th["kappa2"], th["omega2"] / th["kappa2"]))
            curves[(q, eps_h)] = th
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    x = np.linspace(0.05, 1.6, 300)
    colours = {0.3: "C0", 0.6: "C1", 1.2: "C2"}
    for (q, eps_h), th in curves.items():
        c = colours[eps_h] if q > 1 else "C3"
        ax.plot(x, local_omega2(th, x / H0) / th["kappa2"], "-", color=c, lw=1,
                label=f"Q={q}, eps_h={eps_h}")
        pts = [(r[2], r[3]) for r in rows if (r[0], r[1]) == (q, eps_h)]
        ax.plot(*zip(*pts), "o", color=c, ms=4, mfc="none")
    ax.axhline(0, color="grey", lw=0.5)
    ax.set_xlabel("k H  (H = c_s/Omega_K at r = 1, h = 0.005)")
    ax.set_ylabel("omega^2 / kappa^2")
    ax.set_title("Ring waves: lines the softened WKB relation, circles measured\n"
                 "(1D disc, nr = 300 over r = 0.85-1.15; 1.5 periods, Q < 1: 2 pi / growth rate)", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "dispersion_measured.png", dpi=120,
                metadata=png_metadata(Path(out).resolve()))
    return rows


if __name__ == "__main__":
    print("Q eps_h kH measured theory (omega^2/kappa^2)")
    for row in plot(sys.argv[1]):
        print(" ".join(f"{v:.4g}" for v in row), f" rel {row[3] / row[4] - 1:+.2%}")
