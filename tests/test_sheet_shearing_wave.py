"""A non-axisymmetric shearing wave on the sheet, through the whole ZEUS step (issue 25).

The scene is ``tests/problems/shwave.py``: an incompressible vortical wave with ky = 2 pi / L
and kx0 = -2 ky (leading), Sigma and e uniform, run until the shear has taken kx through 0 to
+2 ky. Linear theory (docs/sheet.md, "Conventions": vy0 = -S x, S = q Omega): every field of a
shearing wave is a multiple of exp(i (kx(t) x + ky y)) with

    kx(t) = kx0 + S t ky,

at any |k| H, compressible or not, and its linear potential vorticity (Sigma0 = 1)

    pv = w - (2 - q) Omega dSigma,    w = dvy'/dx - dvx/dy,

is constant in amplitude: with D = d/dt - S x d/dy, D w = -(2 - q) Omega div v (the Coriolis
and tidal terms, plus S dvy'/dy from the shear tilting the vy' field; pressure drops out of
a curl) and D dSigma = -div v. (2 - q) Omega is the background's absolute vorticity: 2 Omega of
the frame minus the shear S. Johnson & Gammie (2005, ApJ 626, 978) state the incompressible
limit, |k| H >> 1 (sound crosses a wavelength faster than the shear acts, so dSigma -> 0), in
which w itself is conserved: the velocity amplitude then goes as 1 / |k(t)| (the swing).

The discrete pv (the scene's docstring: w at the cell corners from the staggered velocities,
dSigma the mean of the four cells) is conserved by the scheme up to its truncation:

- the linearised pressure gradient (centred differences) has no discrete curl, exactly;
- Hill's terms with their four-point means M give exactly -A4 ((2 - q) Omega dx vx + 2 Omega
  dy vy') at the corners (A4 the corner mean; the means commute with the differences);
- the orbital advection shifts each row by its own S x dt, so the tilt term comes with the
  shift's exact d/dy where Hill's term has the wide difference A_y dy: D pv = S A_x (d/dy -
  A_y dy) vy', a relative O((ky dy)^2 / 6) rate; with the van Leer fraction of the shift this
  is the spatial part, measured -1.6 % of pv at 32^2 and -0.3 % at 64^2 (cfl 0.025; -1.4 %
  at its least in the tests' runs at cfl 0.1, where the splitting part below offsets it);
- the Coriolis coupling and the continuity equation are in separate substeps (sources, then
  transport): an error of about first order in dt, measured at the end of the run (32^2)
  +1.2 % at cfl 0.1 and +7.6 % at cfl 0.5 over the spatial part (with Hill's rotation
  whole before the kicks, until 2026-12-24: +1.8 % and +11 %; split around them (Strang),
  the axisymmetric modes are neutral, but not this sheared one).

How kx(t) is measured (the scene's ``kx_wave``): the y Fourier mode ky of each row of pv,
c_i; the phase step between neighbouring rows, arg(sum_i c_{i+1} conj(c_i)) / dx. It needs
no time and no assumed shear; pv's amplitude is constant, so its phase is defined at every
t (vx's mode passes near zero once after the swing, where the compressive part oscillates).

What failing looks like (tried): without the orbital advection (``advect=false``, below) kx
stays near kx0 and pv moves by 37 %; with the advection's shear sign flipped in the grid
(vy0 = +S x, by hand in a scratch run) kx follows kx0 - S t ky (it ends at -5.9 ky, not
+2 ky) and pv grows 5.7 times; with only the boundary shift's sign flipped kx ends 0.04 ky off (twice the
tolerance below).
"""
import math
from pathlib import Path

import numpy as np
import pytest

import gridisc
from gridisc.cli.main import main
from gridisc.io.snapshot import snapshots_in

HERE = Path(__file__).resolve().parent
Q_SHEAR = 1.5
KX0 = -2.0                          # in units of ky
T_END = 2 * abs(KX0) / Q_SHEAR      # kx from -2 ky through 0 to +2 ky (Omega = 1)


def _run(tmp, name, *words, snapshots=False):
    out = tmp / name
    orbits = T_END / (2 * math.pi)
    io = [f"io.dt_out={T_END / 8!r}"] if snapshots else []
    assert main(["problem=shwave", f"kx0_ky={KX0}", f"q_shear={Q_SHEAR}", "n=32",
                 f"orbits={orbits!r}", "cfl=0.1", "io.history_every=1", *io, *words,
                 f"outdir={out}"]) == 0
    h = gridisc.load_history(out, pandas=False)
    return out, {k: np.asarray(v) for k, v in h.items() if k != "units"}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The wave at L = 4 H (|k| H from 3.5 down to 1.6 at the swing: compressible), the same
    without orbital advection, and at L = 1 H (|k| H >= 6.3: nearly incompressible)."""
    tmp = tmp_path_factory.mktemp("shwave")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))
        return {"wave": _run(tmp, "wave", "L=4", snapshots=True),
                "still": _run(tmp, "still", "L=4", "advect=false"),
                "short": _run(tmp, "short", "L=1")}


def _kx_error(h):
    return np.abs(h["kx_wave"] - (KX0 + Q_SHEAR * h["t"]))


def _pv_change(h):
    return np.abs(h["pv_amp"] / h["pv_amp"][0] - 1)


def test_the_wave_swings_at_kx0_plus_S_t_ky(runs):
    """kx(t) = kx0 + S t ky, from -2 ky through 0 to +2 ky, and the wave stays one wave.

    0.02 ky: measured 0.007 ky (the van Leer fraction of the orbital advection has
    a phase error that differs from row to row; 0.002 ky at 64^2). A shear rate 0.5 % off
    would leave 0.02 ky at the end, the mirror law kx0 - S t ky up to 8 ky."""
    _, h = runs["wave"]
    assert h["t"][-1] == pytest.approx(T_END)
    assert h["kx_wave"][0] == pytest.approx(KX0, abs=1e-12)
    assert h["kx_wave"][-1] > 1.9                      # it swung through 0 to about -kx0
    assert np.max(_kx_error(h)) < 0.02, np.max(_kx_error(h))
    # one wave: the rows' modes keep a common phase step (0.99988 measured; a mixture of
    # two kx an amplitude ratio r apart lowers it by about r^2)
    assert np.min(h["coherence"]) > 0.999


def test_the_potential_vorticity_amplitude_is_conserved(runs):
    """|pv(t)| / |pv(0)| - 1 within 3 %: measured -1.4 % (spatial, second order) and +0.5 %
    at the end (where the splitting error has overtaken it; -1.7 and +1.2 % before Hill's
    rotation was split around the kicks). The vorticity w
    alone is not conserved here (|k| H ~ 2: compressible): it moves by 26 %, so dropping
    the dSigma term (or getting its factor 2 - q wrong) fails the check."""
    _, h = runs["wave"]
    assert np.max(_pv_change(h)) < 0.03, np.max(_pv_change(h))
    w = h["w_amp"] / h["w_amp"][0]
    assert np.max(np.abs(w - 1)) > 0.2
    # the density the wave makes is what carries the difference: comparable to the velocity
    assert np.max(h["sigma_amp"]) > 1.5 * h["v_amp"][0]


def test_without_orbital_advection_both_checks_fail(runs):
    """The same wave without the advection of the background shear: no swing (kx stays
    within 0.6 ky of kx0, 3.7 ky short of the law at the end) and pv moves by 37 %."""
    _, h = runs["still"]
    assert np.max(_kx_error(h)) > 50 * 0.02
    assert np.max(_pv_change(h)) > 10 * 0.03


def test_in_the_incompressible_limit_the_vorticity_is_conserved(runs):
    """At L = 1 H, |k| H >= 2 pi: the vorticity w itself keeps its amplitude within 5 %
    (JG05's incompressible limit). Measured 3.5 %: the continuum linear theory's w/pv(0)
    stays within 2.1 % of 1 (the (2 - q) Omega dSigma part, O((Omega / c_s |k|)^2)) and pv
    drifts 1.3 % (truncation, as above); at L = 4 H the same check sees 26 %."""
    _, h = runs["short"]
    assert np.max(_pv_change(h)) < 0.03
    w = h["w_amp"] / h["w_amp"][0]
    assert np.max(np.abs(w - 1)) < 0.05, np.max(np.abs(w - 1))
    assert np.max(_kx_error(h)) < 0.02


def _linear_theory(t, L):
    """The continuum linear shearing wave (c_s0 = Sigma0 = Omega = 1, isentropic), from the
    scene's initial state: d vx/dt = 2 vy' - i kx h, d vy'/dt = -(2 - q) vx - i ky h,
    d dSigma/dt = -i (kx vx + ky vy'), h = dSigma, kx = kx0 + q t ky. Returns |v|(t) / |v|(0)."""
    from scipy.integrate import solve_ivp
    ky = 2 * math.pi / L
    kx0 = KX0 * ky
    q = Q_SHEAR

    def rhs(time, u):
        vx, vy, s = u[0] + 1j * u[1], u[2] + 1j * u[3], u[4] + 1j * u[5]
        kx = kx0 + q * ky * time
        d = (2 * vy - 1j * kx * s, -(2 - q) * vx - 1j * ky * s, -1j * (kx * vx + ky * vy))
        return [x for z in d for x in (z.real, z.imag)]

    k0 = math.hypot(kx0, ky)
    sol = solve_ivp(rhs, (0.0, t[-1]), [ky / k0, 0, -kx0 / k0, 0, 0, 0], t_eval=t,
                    rtol=1e-10, atol=1e-13)
    v = np.hypot(np.hypot(sol.y[0], sol.y[1]), np.hypot(sol.y[2], sol.y[3]))
    return v / v[0]


@pytest.mark.parametrize("name,L", [("wave", 4.0), ("short", 1.0)])
def test_the_swing_amplifies_the_velocity_as_linear_theory(runs, name, L):
    """The velocity amplitude against the continuum linear theory, compressible (both
    normalised at t = 0): within 5 %. Measured 3.0 % at L = 4 (the grid's sound waves run
    up to (k dx)^2 / 24 ~ 0.8 % slow at 16 cells per x wavelength, and pv drifts as above)
    and 2.3 % at L = 1. The swing is a factor 2.67 at L = 4 (2.73 in the theory; the
    incompressible 1/|k| law would give 2.24), and without the shear there is no growth."""
    _, h = runs[name]
    v = h["v_amp"] / h["v_amp"][0]
    ref = _linear_theory(h["t"], L)
    assert np.max(np.abs(v / ref - 1)) < 0.05, np.max(np.abs(v / ref - 1))
    assert np.max(v) > 2.0
    still = runs["still"][1]
    assert np.max(still["v_amp"]) < 1.3 * still["v_amp"][0]


def _sheared_frame_errors(out):
    """Per corner row i, at each snapshot: |c_i(t) exp(-i ky S t x_i) / c_i(0) - 1|, c_i the
    ky mode of pv: the remap to the sheared frame (exact for a Fourier mode in y) must give
    back the initial row, in amplitude and in phase."""
    from gridisc.scene.loader import get
    scene = get("shwave").module
    L, rows = 4.0, []
    ky = 2 * math.pi / L
    ref = None
    for path in snapshots_in(out):
        s = gridisc.load(path)
        nx, ny = s["sigma"].shape
        _, pv = scene._pv(s["sigma"], s["vr"], s["vphi"], L / nx, L / ny, Q_SHEAR, 1.0)
        x = s.grid["r_inner_faces"][1:]                 # the corners x_f[1 .. nx - 1]
        c = scene._mode(pv, 1) * np.exp(-1j * ky * Q_SHEAR * s.time * x)
        ref = c if ref is None else ref
        rows.append(np.abs(c / ref - 1))
    return np.array(rows)


@pytest.fixture(scope="module")
def frame(runs):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))
        return _sheared_frame_errors(runs["wave"][0])


def test_in_the_sheared_frame_each_row_keeps_its_wave(frame):
    """Row by row, away from the shearing boundary: within 5 % in amplitude and phase
    (measured 3.0 %: the amplitude drift above, up to 1.4 %, plus the phase of the 0.007 ky drift
    of kx over half a box, 0.022 rad, and the rows' own van Leer fractions, about 0.01 rad)."""
    assert frame.shape[0] == 9
    assert np.max(frame[:, :-1]) < 0.05, np.max(frame[:, :-1])


def test_next_to_the_shearing_boundary_the_wave_is_as_good(frame):
    """The last corner row (x_f[nx - 1], one cell inside +Lx/2) to the same 5 %. It was off
    by 8.6 % at cfl 0.1 (49 % at 0.5) while the shearing boundary's passes after the orbital
    advection used the step's start time, when the sweep had already carried the rows to its
    end (an error S Lx dt in the images' shift every other step, in the rows next to the
    boundary); with the clock's t_shift it is as good as the others."""
    assert np.max(frame[:, -1]) < 0.05, np.max(frame[:, -1])
