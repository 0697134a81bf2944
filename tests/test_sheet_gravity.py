"""gravity/sheet: the shearing-sheet FFT self-gravity. At t = 0 against an independent Ewald
sum over the periodic images of Gaussian masses; at a later t against the analytic field of
shearing waves (at round-off); the softening factors; the kernels and the whole solve against
NumPy on both FFT backends; errors."""
import math

import numpy as np
import pytest
from scipy.special import erfc, i0e, roots_legendre

from gridisc.errors import ConfigError
from gridisc.gravity import sheet as S
from gridisc.gravity.fft import FFTProvider

try:
    import pyfftw
except ImportError:      # the scipy fallback is what runs then, and what is tested
    pyfftw = None

BACKENDS = [pytest.param("pyfftw", marks=pytest.mark.skipif(pyfftw is None,
                                                            reason="pyfftw does not import")),
            "scipy"]
# a few transforms of O(100) terms and phases of up to ~100 rad: measured 1-2e-15 of the
# largest value
ROUNDOFF = 1e-13


def _solver(nx, ny, lx, ly, shear, backend="scipy", **kw):
    fft = FFTProvider(backend=backend, wisdom=False, effort="FFTW_ESTIMATE")
    return S.SheetGravity(nx, ny, lx, ly, shear, fft=fft, **kw)


def _fields(sol, sigma, t):
    gx, gy, pot = (np.empty((sol.nx, sol.ny)) for _ in range(3))
    sol.compute(sigma, t, gx, gy, pot)
    return pot, gx, gy


def numpy_sheet(sigma, lx, ly, shear, t, g=1.0, soft="none", eps=0.0):
    """The discrete formula of the module docstring with numpy.fft: (pot, gx, gy)."""
    nx, ny = sigma.shape
    dx, dy = lx / nx, ly / ny
    e = math.remainder(shear * t, ly / lx)
    x = -lx / 2 + (np.arange(nx) + 0.5) * dx
    ky = 2 * np.pi * np.arange(ny // 2 + 1) / ly
    s = np.fft.fft(np.fft.rfft(sigma, axis=1) * np.exp(-1j * ky * e * x[:, None]), axis=0)
    kx = 2 * np.pi * np.fft.fftfreq(nx, d=dx)[:, None] + e * ky
    kx = np.mod(kx + np.pi / dx, 2 * np.pi / dx) - np.pi / dx
    k = np.hypot(kx, ky)
    f = {"none": 1.0, "rational": 1 / (1 + k * eps), "exponential": np.exp(-k * eps)}[soft]
    green = np.where(k > 0, -2 * np.pi * g * f / np.where(k > 0, k, 1.0), 0.0)
    if ny % 2 == 0:
        green[:, -1] = 0.0
    p0 = np.fft.ifft(s * green, axis=0)
    ghost = np.fft.irfft(p0[-1] * np.exp(1j * ky * e * (x[-1] - lx)), n=ny)
    pot = np.fft.irfft(p0 * np.exp(1j * ky * e * x[:, None]), n=ny, axis=1)
    gx = -(pot - np.vstack([ghost[None], pot[:-1]])) / dx
    gy = -(pot - np.roll(pot, 1, axis=1)) / dy
    return pot, gx, gy


# -- (a) t = 0: the Ewald sum over the periodic images -------------------------------------
SIG = 0.125                     # the masses' Gaussian width: two cells of the 16-cell box
MASSES = [(1.0, 0.13, -0.21), (0.5, -0.31, 0.42), (-0.3, 0.02, 0.61)]    # (M, x, y)


def _gauss_sigma(x, y, lx, ly):
    """Sigma of the Gaussian masses at the points (x, y), periodic (images within one box:
    the next ones are > 8 widths away, e^-32)."""
    out = np.zeros(np.broadcast(x, y).shape)
    for m, xb, yb in MASSES:
        for px in (-1, 0, 1):
            for py in (-1, 0, 1):
                r2 = (x - xb - px * lx) ** 2 + (y - yb - py * ly) ** 2
                out += m / (2 * np.pi * SIG ** 2) * np.exp(-r2 / (2 * SIG ** 2))
    return out


def ewald_potential(x, y, lx, ly, g=1.0, alpha=12.0):
    """Phi of the periodic Gaussian masses at the points (x, y) (1D arrays), up to a constant,
    by the Ewald split of 1/d = erfc(alpha d)/d + erf(alpha d)/d (Parry's 2D-periodic form):

    - real space, over the images n: for each mass, with d = |r - r_b - n|, the integral over
      polar coordinates about the field point,
          (1/SIG^2) int_0^inf erfc(alpha rho) e^{-(d - rho)^2 / 2 SIG^2} i0e(d rho / SIG^2) drho
      (the angular integral of the Gaussian is 2 pi e^{-(d^2+rho^2)/2 SIG^2} I0(d rho/SIG^2)),
      by Gauss-Legendre on [0, 6/alpha] (erfc(6) = 2e-17);
    - reciprocal space: (2 pi / A) sum_{k != 0} erfc(k / 2 alpha) e^{-k^2 SIG^2 / 2} / k
      cos(k . (r - r_b)), the in-plane transform of erf(alpha d)/d being
      2 pi erfc(k / 2 alpha) / k; the k = 0 term (the neutralising background) is a constant.
    """
    area = lx * ly
    rho, w = roots_legendre(200)
    rmax = 6.0 / alpha
    rho, w = 0.5 * rmax * (rho + 1), 0.5 * rmax * w
    real = np.zeros(x.shape)
    for m, xb, yb in MASSES:
        for px in range(-2, 3):
            for py in range(-2, 3):
                d = np.hypot(x - xb - px * lx, y - yb - py * ly)[:, None]
                f = erfc(alpha * rho) * np.exp(-(d - rho) ** 2 / (2 * SIG ** 2)) * \
                    i0e(d * rho / SIG ** 2)
                real += m * (f @ w) / SIG ** 2
    recip = np.zeros(x.shape)
    mm, nn = np.meshgrid(np.arange(-14, 15), np.arange(-20, 21), indexing="ij")
    kx, ky = 2 * np.pi * mm.ravel() / lx, 2 * np.pi * nn.ravel() / ly
    k = np.hypot(kx, ky)
    keep = k > 0
    kx, ky, k = kx[keep], ky[keep], k[keep]
    amp = 2 * np.pi / area * erfc(k / (2 * alpha)) * np.exp(-0.5 * (k * SIG) ** 2) / k
    for m, xb, yb in MASSES:
        recip += m * (np.cos(np.outer(x - xb, kx) + np.outer(y - yb, ky)) @ amp)
    return -g * (real + recip)


def _band_limit_bound(nx, ny, lx, ly, g=1.0):
    """An upper bound on what the grid cannot hold: the field of the Gaussians' modes outside
    the FFT's band (and on the zeroed y-Nyquist column), counted twice (missing from the
    solution, and aliased into the sampled Sigma), sum 2 (2 pi G / A) sum|M| e^{-k^2 SIG^2/2}/k."""
    mm, nn = np.meshgrid(np.arange(-6 * nx, 6 * nx), np.arange(-6 * ny, 6 * ny), indexing="ij")
    out = (mm < -nx // 2) | (mm >= nx // 2) | (np.abs(nn) >= ny // 2)
    k = np.hypot(2 * np.pi * mm[out] / lx, 2 * np.pi * nn[out] / ly)
    mtot = sum(abs(m) for m, _, _ in MASSES)
    return 2 * 2 * np.pi * g / (lx * ly) * mtot * np.sum(np.exp(-0.5 * (k * SIG) ** 2) / k)


def test_ewald_check_is_converged():
    """The Ewald sum does not depend on its split parameter (so it is converged)."""
    x, y = np.array([0.0, 0.3, -0.45]), np.array([0.1, -0.6, 0.7])
    a, b = ewald_potential(x, y, 1.0, 1.5, alpha=12.0), ewald_potential(x, y, 1.0, 1.5,
                                                                        alpha=8.0)
    assert np.abs((a - a.mean()) - (b - b.mean())).max() < 1e-12 * np.abs(a).max()


@pytest.mark.parametrize("backend", BACKENDS)
def test_t0_field_against_the_ewald_sum(backend):
    lx, ly, nx, ny = 1.0, 1.5, 16, 24
    sol = _solver(nx, ny, lx, ly, 1.5, backend)
    xc = -lx / 2 + (np.arange(nx) + 0.5) * lx / nx
    yc = (np.arange(ny) + 0.5) * ly / ny
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    pot, gx, gy = _fields(sol, _gauss_sigma(X, Y, lx, ly), 0.0)
    ref = ewald_potential(X.ravel(), Y.ravel(), lx, ly).reshape(nx, ny)
    ref -= ref.mean()                 # the FFT field has no K = 0 mode: zero grid mean
    tol = _band_limit_bound(nx, ny, lx, ly) + ROUNDOFF * np.abs(ref).max()
    assert tol < 1e-6 * np.abs(ref).max()         # the check is sharp: ~1e-8 of the field
    err = np.abs(pot - ref).max()
    assert err < tol, (err, tol)
    # the faces are the centred differences of that potential (periodic at t = 0); the sign
    # and placement of the face values follow from the Ewald field's
    rgx = -(ref - np.roll(ref, 1, axis=0)) * nx / lx
    rgy = -(ref - np.roll(ref, 1, axis=1)) * ny / ly
    assert np.abs(gx - rgx).max() < 2 * tol * nx / lx
    assert np.abs(gy - rgy).max() < 2 * tol * ny / ly
    # the total force on the box vanishes (even Green's function, Sigma_f the face mean)
    sig = _gauss_sigma(X, Y, lx, ly)
    fx = np.sum(0.5 * (sig + np.roll(sig, 1, axis=0)) * gx)
    fy = np.sum(0.5 * (sig + np.roll(sig, 1, axis=1)) * gy)
    scale = np.sum(np.abs(sig) * np.abs(gx))
    assert abs(fx) < 1e-13 * scale and abs(fy) < 1e-13 * scale


# -- (b) later t: shearing waves -------------------------------------------------------------
WAVES = [(0.3, -4, 1, 0.4), (0.1, 3, 2, -1.1), (0.05, 0, 3, 2.0)]   # (A, m0, n, phase)


def _wave_fields(lx, ly, shear, t, x, y, soft="none", eps=0.0):
    """Sigma and the analytic Phi of the waves A cos(K_x(t) x + k_y y + ph), K_x(t) =
    2 pi m0 / Lx + S t k_y: Phi = -2 pi A F(|K| eps) / |K| cos(...)."""
    sig = np.full(np.broadcast(x, y).shape, 1.0)
    pot = np.zeros_like(sig)
    for a, m0, n, ph in WAVES:
        ky = 2 * np.pi * n / ly
        kx = 2 * np.pi * m0 / lx + shear * t * ky
        k = math.hypot(kx, ky)
        f = {"none": 1.0, "rational": 1 / (1 + k * eps), "exponential": math.exp(-k * eps)}[soft]
        c = np.cos(kx * x + ky * y + ph)
        sig += a * c
        pot += -2 * np.pi * a * f / k * c
    return sig, pot


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("t", [0.0, 4.3, -2.9, 61.7])
def test_shearing_waves_at_round_off(backend, t):
    """Three shearing waves (one leading at t = 0, unwinding through K_x = 0 near t = 4) on a
    non-square box: Phi, g_x, g_y equal the analytic field and its centred differences (with
    the exact image row below row 0) at round-off, for strains beyond one shear period."""
    lx, ly, nx, ny, shear = 1.0, 2.0, 32, 24, 1.5
    sol = _solver(nx, ny, lx, ly, shear, backend)
    xc = -lx / 2 + (np.arange(nx) + 0.5) * lx / nx
    yc = (np.arange(ny) + 0.5) * ly / ny
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    # beyond t = 10 the physical waves are wound past the grid's Nyquist wavenumber; the
    # waves of the reduced strain, K_x = 2 pi m0 / Lx + e k_y, are shearing-periodic at t too
    t_eff = t if abs(t) < 10 else math.remainder(shear * t, ly / lx) / shear
    for a, m0, n, ph in WAVES:       # every wave is resolved (inside the Nyquist band)
        assert abs(2 * np.pi * m0 / lx + shear * t_eff * 2 * np.pi * n / ly) < np.pi * nx / lx
    sig, ref = _wave_fields(lx, ly, shear, t_eff, X, Y)
    pot, gx, gy = _fields(sol, sig, t)
    scale = np.abs(ref).max()
    assert np.abs(pot - ref).max() < ROUNDOFF * scale
    _, ghost = _wave_fields(lx, ly, shear, t_eff, xc[0] - lx / nx, yc)
    rgx = -(ref - np.vstack([ghost[None], ref[:-1]])) * nx / lx
    rgy = -(ref - np.roll(ref, 1, axis=1)) * ny / ly
    assert np.abs(gx - rgx).max() < ROUNDOFF * scale * nx / lx
    assert np.abs(gy - rgy).max() < ROUNDOFF * scale * ny / ly


def test_result_is_periodic_in_the_shear_period():
    """t and t + Ly / (S Lx) give the same field (the strain is reduced modulo Ly/Lx)."""
    lx, ly, shear = 1.0, 2.0, 1.5
    sol = _solver(16, 12, lx, ly, shear)
    sig = np.random.default_rng(7).normal(size=(16, 12))
    a = sol.potential(sig, 0.37)
    b = sol.potential(sig, 0.37 + 5 * ly / (shear * lx))
    assert np.abs(a - b).max() < ROUNDOFF * np.abs(a).max()


@pytest.mark.parametrize("t", [0.2, 0.37])
def test_total_force_vanishes_in_the_sheared_box(t):
    """At t > 0 the box still feels no net self-force: sum Sigma_f g over the faces is 0 to
    round-off when the face density below row 0 uses the exact image row of Sigma (the
    spectral shift of its last row by D = S Lx t; a remapped ghost row misses it by the
    remap's error, ~1e-4 of the force scale here)."""
    nx, ny, lx, ly, shear = 16, 24, 1.0, 1.5, 1.5
    sol = _solver(nx, ny, lx, ly, shear)
    sig = 1 + 0.3 * np.random.default_rng(10).random((nx, ny))
    _, gx, gy = _fields(sol, sig, t)
    ky = 2 * np.pi * np.arange(ny // 2 + 1) / ly
    image = np.fft.irfft(np.fft.rfft(sig[-1]) * np.exp(-1j * ky * shear * lx * t), n=ny)
    fx = 0.5 * (sig + np.vstack([image[None], sig[:-1]])) * gx
    fy = 0.5 * (sig + np.roll(sig, 1, axis=1)) * gy
    assert abs(fx.sum()) < 1e-14 * np.abs(fx).sum()
    assert abs(fy.sum()) < 1e-14 * np.abs(fy).sum()


# -- (c) softening -----------------------------------------------------------------------
@pytest.mark.parametrize("soft", ["rational", "exponential"])
def test_softening_factors(soft):
    lx, ly, nx, ny, shear, eps, t = 1.0, 2.0, 32, 24, 1.5, 0.07, 4.3
    sol = _solver(nx, ny, lx, ly, shear, softening=soft, eps=eps)
    xc = -lx / 2 + (np.arange(nx) + 0.5) * lx / nx
    yc = (np.arange(ny) + 0.5) * ly / ny
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    sig, ref = _wave_fields(lx, ly, shear, t, X, Y, soft, eps)
    _, hard = _wave_fields(lx, ly, shear, t, X, Y)
    assert np.abs(ref - hard).max() > 1e-2 * np.abs(hard).max()   # the softening matters here
    pot = sol.potential(sig, t)
    assert np.abs(pot - ref).max() < ROUNDOFF * np.abs(ref).max()
    # a single wave: Phi_soft / Phi = F(|K| eps) exactly
    a, m0, n, ph = WAVES[0]
    ky = 2 * np.pi * n / ly
    kx = 2 * np.pi * m0 / lx + shear * t * ky
    k = math.hypot(kx, ky)
    one = 1.0 + a * np.cos(kx * X + ky * Y + ph)
    plain = _solver(nx, ny, lx, ly, shear).potential(one, t)
    f = 1 / (1 + k * eps) if soft == "rational" else math.exp(-k * eps)
    assert np.abs(sol.potential(one, t) - f * plain).max() < ROUNDOFF * np.abs(plain).max()


def test_bad_settings_are_one_line_errors():
    with pytest.raises(ConfigError, match="not one of"):
        _solver(8, 8, 1.0, 1.0, 1.5, softening="plummer", eps=0.1)
    with pytest.raises(ConfigError, match="needs eps > 0"):
        _solver(8, 8, 1.0, 1.0, 1.5, softening="rational")
    with pytest.raises(ConfigError, match="needs a softening"):
        _solver(8, 8, 1.0, 1.0, 1.5, eps=0.1)
    with pytest.raises(ConfigError, match="Lx, Ly > 0"):
        _solver(8, 8, 0.0, 1.0, 1.5)


# -- (d) numba against NumPy -------------------------------------------------------------
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape,soft", [((16, 12), "none"), ((10, 9), "rational"),
                                        ((12, 16), "exponential"),
                                        # larger boxes, nx != ny, odd and even mode counts
                                        ((40, 96), "rational"), ((70, 66), "none")])
def test_solve_matches_numpy(backend, shape, soft):
    nx, ny = shape
    lx, ly, shear, t = 1.3, 2.1, 1.5, 3.7
    eps = 0.0 if soft == "none" else 0.05
    sig = np.random.default_rng(8).normal(size=shape)
    sol = _solver(nx, ny, lx, ly, shear, backend, softening=soft, eps=eps, g=0.7)
    got = _fields(sol, sig, t)
    ref = numpy_sheet(sig, lx, ly, shear, t, 0.7, soft, eps)
    for a, b in zip(got, ref):
        assert np.abs(a - b).max() < ROUNDOFF * np.abs(b).max()
    e = sol.energy(sig, t)
    assert abs(e - 0.5 * np.sum(sig * ref[0]) * lx * ly / (nx * ny)) < 1e-12 * abs(e)


def test_the_shear_phase_at_a_production_size():
    """512^2 (several PHASE_BLOCKs of modes, products carried across them) at a strain near
    its largest, Ly / (2 Lx): against the phases in extended precision, within 3e-14 of the
    spectrum's largest value. The bound: the rounding of the phase itself, up to ~1e-16 of
    |n dky strain x| ~ 200 rad here (numpy's exp of the double phase is 5e-14 off; the
    kernel measured 2e-14)."""
    n, lx = 512, 16.0
    dx = lx / n
    x = -0.5 * lx + (np.arange(n) + 0.5) * dx
    dky, e = 2 * np.pi / lx, 0.49
    rng = np.random.default_rng(1)
    spec = rng.normal(size=(n, n // 2 + 1)) + 1j * rng.normal(size=(n, n // 2 + 1))
    ld = np.longdouble
    if np.finfo(ld).eps >= np.finfo(float).eps:
        pytest.skip("no extended precision on this platform")
    phase = -(ld(dky) * ld(e)) * np.outer(x.astype(ld), np.arange(n // 2 + 1).astype(ld))
    ref = spec * (np.cos(phase).astype(float) + 1j * np.sin(phase).astype(float))
    a = spec.copy()
    S.apply_shear_phase(x, dky, e, -1.0, a)
    assert np.abs(a - ref).max() < 3e-14 * np.abs(spec).max()
    S.apply_shear_phase(x, dky, e, 1.0, a)          # and back
    assert np.abs(a - spec).max() < 3e-14 * np.abs(spec).max()


@pytest.mark.parametrize("nx", [7, 48, 512])
def test_shear_phase_mirror_rows_are_their_own_phases(nx):
    """apply_shear_phase gives a row whose centre mirrors another's (x[nx-1-i] == -x[i],
    as the solver's centres are built) the conjugates of that row's phases: the same bits as
    the row's own phases, each row done alone (a one-row call has no mirror), for both signs,
    an odd nx (its middle row at x = 0), a strain of either sign and a zero strain, with
    exactly zero entries of both signs in the spectrum (whose signs a phase of imaginary
    part -0 instead of +0 would change: mode 0's phase is 1 at any strain, every phase at a
    zero strain), and centres of which one pair is not a mirror (that row builds its own);
    and the solver's centres are symmetric bit for bit at a dx that is not a power of two."""
    lx = 3.3
    f = S.SheetGravity(nx, 8, lx, 2.0, 1.5)
    x = f.x_c
    assert np.array_equal(x[::-1], -x)
    assert np.allclose(x, -0.5 * lx + (np.arange(nx) + 0.5) * (lx / nx), rtol=0, atol=1e-15)
    rng = np.random.default_rng(nx)
    spec = rng.normal(size=(nx, 37)) + 1j * rng.normal(size=(nx, 37))
    zeros = np.array([complex(-0.0, -1.0), complex(-0.0, 1.0), complex(1.0, -0.0),
                      complex(-1.0, -0.0), complex(-0.0, -0.0), complex(0.0, 0.0)])
    spec[:, :6] = zeros                      # every row, mode 0 among them
    off = x.copy()
    off[0] = np.nextafter(off[0], 0.0)       # rows 0 and nx-1 no longer mirror each other
    for xs in (x, off):
        for e in (0.49, -0.3, 0.0):
            for sign in (-1.0, 1.0):
                a = spec.copy()
                S.apply_shear_phase(xs, 1.7, e, sign, a)
                b = spec.copy()
                for i in range(nx):
                    S.apply_shear_phase(xs[i:i + 1], 1.7, e, sign, b[i:i + 1])
                assert np.array_equal(a.view(np.int64), b.view(np.int64)), (e, sign)


def test_kernels_match_numpy():
    rng = np.random.default_rng(9)
    nx, nyh, dx, dky, e = 10, 7, 0.1, 2.0, 0.83
    spec = rng.normal(size=(nx, nyh)) + 1j * rng.normal(size=(nx, nyh))
    x = rng.normal(size=nx)
    a = spec.copy()
    S.apply_shear_phase(x, dky, e, -1.0, a)
    ref = spec * np.exp(-1j * dky * np.arange(nyh) * e * x[:, None])
    assert np.abs(a - ref).max() < 1e-14 * np.abs(spec).max()
    dkx = 2 * np.pi / (nx * dx)
    for soft, eps in ((0, 0.0), (1, 0.2), (2, 0.2)):
        b = spec.copy()
        S.apply_sheet_green(dkx, dky, dx, e, -3.0, soft, eps, True, b)
        kx = dkx * np.fft.fftfreq(nx, d=1.0 / nx)[:, None] + e * dky * np.arange(nyh)
        kx = np.mod(kx + np.pi / dx, 2 * np.pi / dx) - np.pi / dx
        k = np.hypot(kx, dky * np.arange(nyh))
        f = [np.ones_like(k), 1 / (1 + k * eps), np.exp(-k * eps)][soft]
        g = np.where(k > 0, -3.0 * f / np.where(k > 0, k, 1.0), 0.0)
        g[:, -1] = 0.0
        assert np.abs(b - spec * g).max() < 1e-14 * np.abs(spec * g).max()
    pot = rng.normal(size=(nx, 9))
    ghost = rng.normal(size=9)
    gx, gy = np.empty_like(pot), np.empty_like(pot)
    S.sheet_face_accelerations(pot, ghost, 3.0, 5.0, gx, gy)
    assert np.array_equal(gx, -(pot - np.vstack([ghost[None], pot[:-1]])) * 3.0)
    assert np.array_equal(gy, -(pot - np.roll(pot, 1, axis=1)) * 5.0)
    # rows padded (the solver's buffer): the padding is not read
    padded = np.full((nx, 11), np.nan)
    padded[:, :9] = pot
    gx2, gy2 = np.empty_like(pot), np.empty_like(pot)
    S.sheet_face_accelerations(padded, ghost, 3.0, 5.0, gx2, gy2)
    assert np.array_equal(gx2, gx) and np.array_equal(gy2, gy)


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_solve_reads_sigma_in_place_with_the_same_bits(backend):
    """The r2c reads an aligned C-contiguous Sigma where it lies (no copy into the plan's
    input), any other array through that input, and the result is the same bit for bit (one
    plan, FFTW's new-array execute); Phi is written in place into the spectrum's buffer."""
    nx, ny = 16, 12
    sol = _solver(nx, ny, 8.0, 6.0, 1.5, backend)
    p = sol.plan
    rng = np.random.default_rng(3)
    aligned = FFTProvider(backend=backend, wisdom=False).zeros_aligned((nx, ny))
    aligned[...] = 1.0 + 0.1 * rng.standard_normal((nx, ny))
    ref = sol.potential(aligned, 0.3)
    if backend == "pyfftw":
        assert p._bound is aligned                  # read in place, not copied
        assert not np.array_equal(p.inp, aligned)
    wide = np.zeros((nx, ny + 1))
    wide[:, :ny] = aligned                          # not contiguous: read through inp
    other = sol.potential(wide[:, :ny], 0.3)
    if backend == "pyfftw":
        assert p._bound is p.inp and np.array_equal(p.inp, aligned)
    np.testing.assert_array_equal(other, ref)
    np.testing.assert_array_equal(sol.potential(aligned, 0.3), ref)     # bound again
    aligned *= 2.0            # exact, and so is the field's answer: read from aligned itself
    np.testing.assert_array_equal(sol.potential(aligned, 0.3), 2.0 * ref)
    assert np.shares_memory(p.real, p.spec) and p.real.shape == (nx, ny)
    np.testing.assert_allclose(ref, numpy_sheet(aligned / 2.0, 8.0, 6.0, 1.5, 0.3)[0],
                               rtol=0, atol=ROUNDOFF * np.abs(ref).max())
