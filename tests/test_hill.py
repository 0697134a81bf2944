"""physics/_hill_kernels: the Coriolis and tidal kicks of the local sheet. A free epicycle has
frequency kappa = sqrt(2 (2 - q)) Omega (exact map: to round-off over 100 orbits;
Crank-Nicolson: second order in dt) with no amplitude drift; on the staggered grid the
invariant E_h of the module docstring is conserved to round-off for any field; the step is
time-reversible; the kernels match NumPy."""
import math

import numpy as np
import pytest

from gridisc.errors import ConfigError
from gridisc.physics import _hill_kernels as H

NG = 2


def _fill_periodic(a, nx):
    """Doubly periodic ghosts (the shearing ghosts at t = 0)."""
    a[:NG] = a[nx:nx + NG]
    a[nx + NG:] = a[NG:2 * NG]


def _fields(nx, ny, rng=None, vx0=0.0, vy0=0.0):
    vx = np.full((nx + 2 * NG, ny), vx0)
    vy = np.full((nx + 2 * NG, ny), vy0)
    if rng is not None:
        vx[NG:NG + nx] = rng.normal(size=(nx, ny))
        vy[NG:NG + nx] = rng.normal(size=(nx, ny))
        _fill_periodic(vx, nx)
        _fill_periodic(vy, nx)
    return vx, vy


def _run(vx, vy, co, nx, steps, record=None):
    for _ in range(steps):
        H.rotate_hill(co.alpha, co.beta, NG, NG + nx, vx, vy)
        _fill_periodic(vx, nx)
        _fill_periodic(vy, nx)
        if record is not None:
            record.append((vx[NG, 0], vy[NG, 0]))


def _m_vy(vy, nx):
    """vy' averaged to the active x faces (NumPy)."""
    lo, hi = vy[NG - 1:NG + nx - 1], vy[NG:NG + nx]
    return 0.25 * (lo + np.roll(lo, -1, 1) + hi + np.roll(hi, -1, 1))


def _m_vx(vx, nx):
    """vx averaged to the active y faces (NumPy)."""
    lo, hi = vx[NG:NG + nx], vx[NG + 1:NG + nx + 1]
    return 0.25 * (lo + np.roll(lo, 1, 1) + hi + np.roll(hi, 1, 1))


@pytest.mark.parametrize("method", H.METHODS)
@pytest.mark.parametrize("q", [0.0, 1.0, 1.5, 2.0, 2.5])
def test_coefficients_are_a_unimodular_map(method, q):
    co = H.hill_coefficients(1.3, q, 0.2, method)
    assert abs(co.c ** 2 + co.sx * co.sy - 1.0) < 1e-15      # det = 1: I is invariant
    assert abs(co.sx / co.sy - 2.0 / (2.0 - q)) < 1e-14 if q != 2.0 else co.sy == 0.0
    # the three shears K(alpha) L(beta) K(alpha) multiply back to the 2x2 map
    k = np.array([[1.0, co.alpha], [0.0, 1.0]])
    m = k @ np.array([[1.0, 0.0], [-co.beta, 1.0]]) @ k
    assert np.abs(m - [[co.c, co.sx], [-co.sy, co.c]]).max() < 1e-15
    if method == "crank_nicolson":
        assert abs(co.alpha - 1.3 * 0.2) < 1e-16              # alpha = Omega dt
    elif q < 2:
        kap = math.sqrt(2 * (2 - q)) * 1.3
        assert abs(co.alpha - 2 * 1.3 / kap * math.tan(kap * 0.1)) < 1e-15


@pytest.mark.parametrize("q", [1.5, 1.0, 0.0])
def test_uniform_epicycle_is_exact_for_100_orbits(q):
    """A uniform (vx, vy') turns at kappa exactly: the analytic epicycle to round-off after
    100 orbits, with the invariant I = (2 - q) vx^2 + 2 vy'^2 unchanged."""
    om, nx, ny = 1.0, 4, 4
    kap = math.sqrt(2 * (2 - q)) * om
    dt = 2 * math.pi / om / 64
    steps = 64 * 100
    co = H.hill_coefficients(om, q, dt)
    a, b = 0.3, -0.2
    vx, vy = _fields(nx, ny, vx0=a, vy0=b)
    hist = []
    _run(vx, vy, co, nx, steps, hist)
    t = dt * np.arange(1, steps + 1)
    ex = a * np.cos(kap * t) + 2 * om / kap * b * np.sin(kap * t)
    ey = b * np.cos(kap * t) - kap / (2 * om) * a * np.sin(kap * t)
    h = np.array(hist)
    # ~6400 steps, each a few roundings of O(1e-16): the phase error grows to ~1e-13
    assert np.abs(h[:, 0] - ex).max() < 1e-12
    assert np.abs(h[:, 1] - ey).max() < 1e-12
    inv = (2 - q) * h[:, 0] ** 2 + 2 * h[:, 1] ** 2
    assert np.abs(inv / inv[0] - 1.0).max() < 1e-13
    assert np.ptp(vx[NG:NG + nx]) < 1e-14 and np.ptp(vy[NG:NG + nx]) < 1e-14   # still uniform


def test_q2_and_unstable_limits():
    """q = 2 (kappa = 0): vx grows linearly, vx = vx0 + 2 Omega vy' t; q = 3 (kappa^2 < 0):
    the uniform field grows as cosh(|kappa| t)."""
    nx, ny, dt, steps = 4, 4, 0.05, 40
    vx, vy = _fields(nx, ny, vx0=0.1, vy0=0.3)
    _run(vx, vy, H.hill_coefficients(1.0, 2.0, dt), nx, steps)
    assert abs(vx[NG, 0] - (0.1 + 2 * 0.3 * dt * steps)) < 1e-14 and abs(vy[NG, 0] - 0.3) < 1e-15
    vx, vy = _fields(nx, ny, vx0=1.0, vy0=0.0)
    _run(vx, vy, H.hill_coefficients(1.0, 3.0, dt), nx, steps)
    assert abs(vx[NG, 0] / math.cosh(math.sqrt(2) * dt * steps) - 1.0) < 1e-13


def _step_angle(q, dt, method):
    """The measured turning angle per step of a uniform epicycle (scaled variables
    a = sqrt(2 - q) vx, b = sqrt(2) vy' turn clockwise at the epicyclic frequency)."""
    nx = 4
    co = H.hill_coefficients(1.0, q, dt, method)
    vx, vy = _fields(nx, 4, vx0=1.0, vy0=0.0)
    hist = []
    _run(vx, vy, co, nx, 8, hist)
    h = np.array(hist)
    ang = np.unwrap(np.arctan2(-math.sqrt(2) * h[:, 1], math.sqrt(2 - q) * h[:, 0]))
    return np.diff(ang).mean(), h


def test_crank_nicolson_is_second_order_and_keeps_the_amplitude():
    q = 1.5
    kap = math.sqrt(2 * (2 - q))
    errs = []
    for dt in (0.2, 0.1, 0.05):
        w, h = _step_angle(q, dt, "crank_nicolson")
        assert abs(w - 2 * math.atan(kap * dt / 2)) < 1e-14        # the CN phase, exactly
        errs.append(abs(w / dt - kap))
        inv = (2 - q) * h[:, 0] ** 2 + 2 * h[:, 1] ** 2
        assert np.abs(inv / (2 - q) - 1.0).max() < 1e-14           # no amplitude change
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(np.abs(ratios - 4.0) < 0.05), ratios             # (kappa dt)^2 / 12
    w, _ = _step_angle(q, 0.2, "exact")
    assert abs(w - kap * 0.2) < 1e-14


@pytest.mark.parametrize("method", H.METHODS)
def test_staggered_invariant_is_conserved_for_any_field(method):
    """A random field on the periodic staggered grid: E_h (module docstring) is conserved to
    round-off over 2000 steps, and the plain invariant I stays in the band that E_h allows,
    E_h (1 + c) / 2 <= I <= E_h (from 0 <= sum vy'^2 - sum (M vy')^2 <= I / 2): no mode
    grows or decays."""
    q, nx, ny = 1.5, 8, 12
    co = H.hill_coefficients(1.0, q, 0.3, method)
    vx, vy = _fields(nx, ny, np.random.default_rng(4))

    def sums():
        a, b = vx[NG:NG + nx], vy[NG:NG + nx]
        i_plain = (2 - q) * (a ** 2).sum() + 2 * (b ** 2).sum()
        corr = 2 * (1 - co.c) / (1 + co.c) * ((b ** 2).sum() - (_m_vy(vy, nx) ** 2).sum())
        return i_plain + corr, i_plain

    e0, _ = sums()
    band = (1 - co.c) / 2
    lo, hi = np.inf, -np.inf
    for _ in range(20):
        _run(vx, vy, co, nx, 100)
        e, i_plain = sums()
        assert abs(e / e0 - 1.0) < 1e-13          # ~2000 steps of O(1e-16) roundings
        lo, hi = min(lo, i_plain / e), max(hi, i_plain / e)
    assert lo > 1.0 - band - 1e-13 and hi < 1.0 + 1e-13
    assert 1.0 - lo > 0.1 * band           # I does move inside the band: not vacuous


def test_step_is_time_reversible():
    nx, ny = 6, 10
    vx, vy = _fields(nx, ny, np.random.default_rng(5))
    x0, y0 = vx.copy(), vy.copy()
    for dt in (0.25, -0.25):
        _run(vx, vy, H.hill_coefficients(1.0, 1.5, dt), nx, 1)
    assert np.abs(vx - x0).max() < 1e-15 and np.abs(vy - y0).max() < 1e-15


def test_kernels_match_numpy():
    nx, ny = 7, 9
    rng = np.random.default_rng(6)
    vx = rng.normal(size=(nx + 2 * NG, ny))
    vy = rng.normal(size=(nx + 2 * NG, ny))
    a, b = 0.31, 0.17
    # kick_vx / kick_vy on the active rows
    x1, y1 = vx.copy(), vy.copy()
    H.kick_vx(vy, a, NG, NG + nx, x1)
    ref = vx.copy()
    ref[NG:NG + nx] += a * _m_vy(vy, nx)
    assert np.abs(x1 - ref).max() < 1e-15
    H.kick_vy(vx, b, NG, NG + nx, y1)
    ref = vy.copy()
    ref[NG:NG + nx] -= b * _m_vx(vx, nx)
    assert np.abs(y1 - ref).max() < 1e-15
    # rotate_hill: the three shears with the extended rows, every row compared
    x2, y2 = vx.copy(), vy.copy()
    H.rotate_hill(a, b, NG, NG + nx, x2, y2)
    rx, ry = vx.copy(), vy.copy()
    for rows, kick in ((slice(NG - 1, NG + nx + 1), "x"), (slice(NG - 1, NG + nx), "y"),
                       (slice(NG, NG + nx), "x")):
        i = np.arange(rows.start, rows.stop)
        if kick == "x":
            rx[i] += a * 0.25 * (ry[i - 1] + np.roll(ry[i - 1], -1, 1) + ry[i] +
                                 np.roll(ry[i], -1, 1))
        else:
            ry[i] -= b * 0.25 * (rx[i] + np.roll(rx[i], 1, 1) + rx[i + 1] +
                                 np.roll(rx[i + 1], 1, 1))
    assert np.abs(x2 - rx).max() < 1e-15 and np.abs(y2 - ry).max() < 1e-15
    x3, y3 = vx.copy(), vy.copy()
    H.rotate_hill_p(a, b, NG, NG + nx, x3, y3)
    assert np.array_equal(x3, x2) and np.array_equal(y3, y2)      # rows are independent
    # rotate_hill (one pass, the shears pipelined) against the three passes, bit for bit
    x4, y4 = vx.copy(), vy.copy()
    H.rotate_hill_rows(a, b, NG, NG + nx, x4, y4)
    assert np.array_equal(x4, x2) and np.array_equal(y4, y2)


def test_one_line_errors():
    with pytest.raises(ConfigError, match="is not one of"):
        H.hill_coefficients(1.0, 1.5, 0.1, "leapfrog")
    with pytest.raises(ConfigError, match="half an epicycle"):
        H.hill_coefficients(1.0, 1.5, 3.2)
    # it names the keys that set the step (there is no dt key): a box of 1e8 H0 in 32 cells
    with pytest.raises(ConfigError, match=r"raise n or lower L\) or lower run\.cfl"):
        H.hill_coefficients(1.0, 1.5, 3.2)
    with pytest.raises(ConfigError, match=r"is singular at dt = 2.*lower run\.cfl"):
        H.hill_coefficients(1.0, 3.0, 2.0, "crank_nicolson")
