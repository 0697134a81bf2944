"""artificial_viscosity: the von Neumann-Richtmyer pressure against closed-form results of
the docstring's discrete formulas. A uniform compression dv = -a dx in a run of cells has the
same Q = q^2 Sigma a^2 dx^2 in each: it heats each by dt Q a and, with dQ = 0, accelerates no
face inside the run, only the face where the run ends; an expansion does nothing at all. Along phi the same, with the one
expanding cell at the seam giving the closed-form kick to its two faces."""
import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.artificial_viscosity import ArtificialViscosity, Params
from gridisc.physics.base import standalone_context

Q_COEF = 1.41


def increment_tol(x0):
    """The increment x_new - x0 of a value x0 carries the rounding of x_new itself: one ulp of
    x0 (twice, for margin), whatever the increment's own accuracy."""
    return 2.0 * float(np.spacing(np.max(np.abs(x0))))


def _op(grid, **kw):
    return ArtificialViscosity(standalone_context(grid, IdealGas(1.4), Params(**kw)))


@pytest.mark.parametrize("grid", [Grid(32, 0.0, 1.0, geometry="planar"),
                                  Grid(32, 1.0, 2.0, nphi=4)], ids=["planar", "2d-uniform"])
def test_uniform_radial_compression_heats_by_the_closed_form(grid):
    """vr = -a (r_f - r_min) up to the face k = i0 + 20, constant beyond: the 20 cells inside
    are compressed by dv = -a dx (Q = q^2 Sigma (a dx)^2, heated by dt Q a), the others not.
    Inside the compressed run dQ = 0, so no face moves; face k, between the last compressed
    cell and the first quiet one, gets vr += dt Q / (Sigma dx)."""
    g, a, sigma0, e0, dt = grid, 0.8, 1.3, 0.5, 0.01
    shape = (g.n, g.nphi)
    k = g.i0 + 20
    x = np.minimum(g.r_f[:g.n], g.r_f[k]) - g.r_f[g.i0]
    vr = np.repeat((-a * x)[:, None], g.nphi, axis=1)
    state = {"sigma": np.full(shape, sigma0), "e": np.full(shape, e0), "vr": vr.copy()}
    if g.nphi > 1:
        state["vphi"] = np.full(shape, 0.3)          # uniform: no azimuthal compression
    _op(g, q=Q_COEF).apply(state, dt)
    dx = (g.rmax - g.rmin) / g.nr
    q = Q_COEF ** 2 * sigma0 * (a * dx) ** 2
    de = state["e"] - e0
    # dv = a dx from the difference of two face velocities ~1: relative rounding ~1e-14 of
    # dv, three times in Q dv; 1e-12 relative to the heating covers it (plus e's own ulp)
    np.testing.assert_allclose(de[g.i0:k], dt * q * a, rtol=1e-12, atol=increment_tol(e0))
    assert np.all(de[k:] == 0.0) and np.all(de[:g.i0] == 0.0)     # quiet cells, ghosts
    dv = state["vr"] - vr
    kick = dt * q / (sigma0 * dx)
    tol = increment_tol(vr)                                        # vr's own ulp
    np.testing.assert_allclose(dv[k], kick, rtol=1e-12, atol=tol)
    # dQ between compressed neighbours is rounding only (~1e-14 Q): 1e-11 of the kick bounds it
    assert np.abs(dv[g.i0 + 1:k]).max() < 1e-11 * kick + tol
    assert np.all(dv[k + 1:] == 0.0) and np.all(dv[:g.i0 + 1] == 0.0)   # the edge face i0 too
    if g.nphi > 1:
        assert np.array_equal(state["vphi"], np.full(shape, 0.3))


def test_expansion_does_nothing():
    g = Grid(32, 0.0, 1.0, geometry="planar")
    rng = np.random.default_rng(2)
    vr = np.cumsum(rng.uniform(0.01, 0.1, g.n))[:, None]        # increasing: dv > 0
    state = {"sigma": rng.uniform(0.5, 2.0, (g.n, 1)), "e": rng.uniform(0.5, 2.0, (g.n, 1)),
             "vr": vr.copy()}
    e0 = state["e"].copy()
    _op(g).apply(state, 0.05)
    assert np.array_equal(state["e"], e0) and np.array_equal(state["vr"], vr)


def test_uniform_azimuthal_compression_and_the_seam():
    """vphi_j = -b j dphi on every ring: dv = -b dphi in cells 0 .. nphi-2 (compressed, same
    Q = q^2 Sigma (b dphi)^2), the last cell expands (+b (nphi-1) dphi, Q = 0). Heating
    dt Q b / r in the compressed cells; the faces inside the compressed run feel no force; the
    seam's two faces get -+ dt Q / (Sigma r dphi)."""
    g = Grid(8, 1.0, 3.0, nphi=16)
    b, sigma0, e0, dt = 0.2, 0.9, 0.4, 0.01
    shape = (g.n, g.nphi)
    vphi = np.repeat((-b * np.arange(g.nphi) * g.dphi)[None, :], g.n, axis=0)
    state = {"sigma": np.full(shape, sigma0), "e": np.full(shape, e0), "vr": np.zeros(shape),
             "vphi": vphi.copy()}
    _op(g, q=Q_COEF).apply(state, dt)
    r = g.r_c[g.active][:, None]
    q = Q_COEF ** 2 * sigma0 * (b * g.dphi) ** 2
    a = g.active
    de = state["e"][a] - e0
    # differences of velocities ~1 give dv to ~1e-15 / (b dphi) relative: 1e-12 covers it
    # (plus e's own ulp)
    np.testing.assert_allclose(de[:, :-1], np.broadcast_to(dt * q * b / r, de[:, :-1].shape),
                               rtol=1e-12, atol=increment_tol(e0))
    assert np.all(de[:, -1] == 0.0)                       # the expanding cell is not heated
    dv = state["vphi"][a] - vphi[a]
    kick = dt * q / (sigma0 * r * g.dphi)
    tol = increment_tol(vphi)                                    # vphi's own ulp
    np.testing.assert_allclose(dv[:, -1:], kick, rtol=1e-12, atol=tol)   # Q_last - Q_prev = -Q
    np.testing.assert_allclose(dv[:, :1], -kick, rtol=1e-12, atol=tol)   # Q_0 - Q_last = +Q
    assert np.abs(dv[:, 1:-1]).max() < 1e-11 * kick.max() + tol  # dQ = rounding inside
    assert np.array_equal(state["vr"], np.zeros(shape))           # no radial compression
