"""mesh/shearing: the conservative azimuthal remap of the shearing-periodic ghost rows against
NumPy, its conservation, exactness for whole cells, second order, monotonicity, and the ghost
rows of a shearing-periodic field (shift and vy offset signs)."""
import math

import numpy as np
import pytest

from gridisc.errors import ConfigError
from gridisc.mesh import shearing as S

ROUNDOFF = 1e-13      # a handful of float64 operations per value, relative to max |row|


def _vanleer(dl, dr):
    p = dl * dr
    return np.where(p > 0.0, 2.0 * p / np.where(p > 0.0, dl + dr, 1.0), 0.0)


def numpy_shift(src, s, add=0.0):
    """The remap of shearing.shift_row written with whole-row NumPy operations."""
    n = math.floor(s)
    f = s - n
    if f >= 1.0:
        n, f = n + 1, 0.0
    sl = _vanleer(src - np.roll(src, 1), np.roll(src, -1) - src)
    flux = f * (np.roll(src, 1) + np.roll(sl, 1) * 0.5 * (1.0 - f))      # at face j
    b = src - (np.roll(flux, -1) - flux)
    return np.roll(b, n) + add


def shifted(src, s):
    out = np.empty_like(src)
    S.shift_row(src, s, 0.0, out)
    return out


@pytest.mark.parametrize("s", [0.37, -2.81, 13.5, 40.02, -0.999999])
def test_shift_row_matches_numpy(s):
    src = np.random.default_rng(1).normal(size=24) + 3.0
    out = np.empty(24)
    S.shift_row(src, s, 0.25, out)
    assert np.abs(out - numpy_shift(src, s, 0.25)).max() < ROUNDOFF * np.abs(src).max()


@pytest.mark.parametrize("s", [0.5, -3.3, 7.77, 100.123])
def test_row_sum_is_conserved(s):
    src = np.random.default_rng(2).uniform(0.1, 5.0, 64)
    out = shifted(src, s)
    # the fluxes telescope: the sums differ by the rounding of ~3 operations per cell
    assert abs(out.sum() - src.sum()) < 64 * 4e-16 * np.abs(src).sum()


@pytest.mark.parametrize("k", [0, 1, 5, -3, 37])
def test_whole_cell_shift_is_exact(k):
    src = np.random.default_rng(3).normal(size=32)
    assert np.array_equal(shifted(src, float(k)), np.roll(src, k))   # bit for bit


def test_shift_moves_towards_plus_y():
    src = np.zeros(16)
    src[4] = 1.0
    out = shifted(src, 2.25)       # a quarter of the cell crosses into the next one
    assert np.argmax(out) == 6 and out[7] > 0.0 and out[5] == 0.0
    assert abs(out[6] - 0.75) < 1e-15 and abs(out[7] - 0.25) < 1e-15   # flat: slopes 0


def test_remap_is_monotone():
    src = np.where(np.arange(40) < 20, 1.0, 0.0) + np.where(np.arange(40) == 30, 2.0, 0.0)
    for s in (0.3, 0.5, 0.9, -0.4, 5.61):
        out = shifted(src, s)
        assert out.min() >= src.min() - 1e-15 and out.max() <= src.max() + 1e-15


def test_round_trip_is_second_order():
    """A shift by +s then -s returns a smooth periodic row with a second-order error. The
    fraction of a cell is the same at every resolution (the error of one remap scales as
    f (1 - f) dy^2); the largest error sits at the extrema, where the van Leer slope is
    limited (the L1 error falls faster, about as dy^3)."""
    errs = []
    for ny in (32, 64, 128, 256):
        y = (np.arange(ny) + 0.5) / ny
        # cell averages of 1 + 0.5 sin(2 pi y) + 0.3 cos(4 pi y) over [y - h, y + h]
        h = 0.5 / ny
        w1, w2 = 2 * np.pi, 4 * np.pi
        src = (1.0 + 0.5 * (np.cos(w1 * (y - h)) - np.cos(w1 * (y + h))) / (w1 * 2 * h)
               + 0.3 * (np.sin(w2 * (y + h)) - np.sin(w2 * (y - h))) / (w2 * 2 * h))
        back = shifted(shifted(src, 3.4), -3.4)
        errs.append(np.abs(back - src).max())
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[0] < 2e-2
    assert rates.min() > 1.9, rates        # measured 1.98-2.00


def test_ghosts_of_a_shearing_periodic_field():
    """Fill the ghosts of f(x, y) = g(y + S t x) (shearing-periodic: f(x+Lx, y) = f(x, y + D))
    and compare with f sampled in the ghost rows; with D a whole number of cells the ghosts
    are exact, and the total vy = vy' - S x gets its offset with the documented sign."""
    nx, ny, ng, lx, ly = 8, 32, 2, 2.0, 4.0
    dy = ly / ny
    shear = 1.5
    dx = lx / nx
    x = -lx / 2 + (np.arange(-ng, nx + ng) + 0.5) * dx
    yc = (np.arange(ny) + 0.5) * dy
    kwave = 2 * np.pi / ly

    def cell_avg(xv, t):          # cell averages in y of sin(k (y + S t x)) for every row
        a = kwave * (yc[None, :] + shear * t * xv[:, None])
        return (np.cos(a - kwave * dy / 2) - np.cos(a + kwave * dy / 2)) / (kwave * dy)

    for t, exact in ((dy * 5 / (shear * lx), True), (0.731, False)):
        d = S.boundary_shift(shear, lx, ly, t)
        assert 0.0 <= d < ly
        field = 2.0 + cell_avg(x, t)
        vy = -shear * x[:, None] + 0.1 * cell_avg(x, t)          # total vy
        a, v = field.copy(), vy.copy()
        a[:ng] = a[-ng:] = v[:ng] = v[-ng:] = -99.0
        i0, i1 = ng, ng + nx
        S.check_ghost_layout(a.shape[0], i0, i1, ng)
        S.fill_shearing_ghosts(d / dy, 0.0, i0, i1, ng, a, np.empty(a.shape[1] + 1))
        S.fill_shearing_ghosts(d / dy, shear * lx, i0, i1, ng, v, np.empty(v.shape[1] + 1))
        # exact for whole cells; else the remap's second-order error at 32 cells per
        # wavelength, (pi/32)^2 ~ 1e-2 of the amplitude at most
        tol = 1e-13 if exact else 1e-2
        ghosts = np.r_[0:ng, i1:i1 + ng]
        assert np.abs(a[ghosts] - field[ghosts]).max() < tol
        assert np.abs(v[ghosts] - vy[ghosts]).max() < 0.1 * tol + 1e-13
        assert np.array_equal(a[i0:i1], field[i0:i1])          # active rows untouched


def test_boundary_shift_reduces_and_errors():
    assert S.boundary_shift(1.5, 2.0, 4.0, 10.0) == pytest.approx(30.0 % 4.0, abs=1e-12)
    assert S.boundary_shift(-1.5, 2.0, 4.0, 1.0) == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(ConfigError, match="Lx > 0"):
        S.boundary_shift(1.5, 0.0, 1.0, 1.0)
    with pytest.raises(ConfigError, match="ghost rows"):
        S.check_ghost_layout(10, 2, 9, 2)
