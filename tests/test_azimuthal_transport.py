"""transport_phi and orbital_advection (gridisc/physics/azimuthal_transport.py) against exact
results. At Courant number 1 the van Leer upwind scheme is exact: a ring moving one cell per
step is shifted by one cell (Sigma, e and vr rows; a uniform vphi stays). Orbital advection
of rings that move a whole number N of cells per step is the exact shift by N, whatever N.
Both conserve each ring's mass, energy and angular momentum to round-off (the fluxes
telescope around the periodic ring)."""
import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.azimuthal_transport import OrbitalAdvection, TransportPhi
from gridisc.physics.base import standalone_context

OPERATORS = {"transport_phi": TransportPhi, "orbital_advection": OrbitalAdvection}


def _op(name, grid):
    return OPERATORS[name](standalone_context(grid, IdealGas(1.4), cfl=0.5))


def _random(grid, seed, vphi):
    rng = np.random.default_rng(seed)
    shape = (grid.n, grid.nphi)
    return {"sigma": rng.uniform(0.5, 1.5, shape), "e": rng.uniform(0.5, 1.5, shape),
            "vr": rng.normal(0.0, 0.1, shape), "vphi": vphi}


def test_transport_phi_at_courant_number_one_is_a_shift_by_one_cell():
    """vphi = r_c dphi / dt on each ring: nu = 1 on every cell face and, on a uniform grid
    (r_f,i the mean of r_c,i-1 and r_c,i), on every vr face: every row moves one cell."""
    g = Grid(10, 1.0, 2.0, nphi=24)
    dt = 0.1
    vphi = np.repeat((g.r_c * g.dphi / dt)[:, None], g.nphi, axis=1)
    state = _random(g, 1, vphi.copy())
    before = {k: v.copy() for k, v in state.items()}
    _op("transport_phi", g).apply(state, dt)
    cells, faces = slice(g.i0, g.i1), slice(g.i0 + 1, g.i1)
    # nu = 1 to a few ulps: the upwind offset (1 - nu)/2 times the slope and the flux
    # differences leave ~1e-15 of the values; 1e-13 relative bounds it
    for k, rows in (("sigma", cells), ("e", cells), ("vr", faces)):
        np.testing.assert_allclose(state[k][rows], np.roll(before[k][rows], 1, axis=1),
                                   rtol=1e-13, atol=1e-15, err_msg=k)
    np.testing.assert_allclose(state["vphi"], vphi, rtol=1e-13)
    for k in state:                                   # ghost rows and edge faces untouched
        assert np.array_equal(state[k][:g.i0], before[k][:g.i0]), k
    assert np.array_equal(state["vr"][g.i0], before["vr"][g.i0])


@pytest.mark.parametrize("log", [False, True])
def test_orbital_advection_of_whole_cells_is_the_exact_shift(log):
    """Ring i moves N_i cells per step (N_i from -7 to 40, in both directions): the
    residual is zero, only the exact shift remains. vr = 0 (its rows' shifts come from the
    mean of two rings and leave a residual): it stays 0."""
    g = Grid(16, 0.5, 2.0, nphi=64, spacing="log" if log else "uniform")
    dt = 0.05
    n_cells = np.random.default_rng(5).integers(-7, 41, g.n)
    vphi = np.repeat((n_cells * g.r_c * g.dphi / dt)[:, None], g.nphi, axis=1)
    state = _random(g, 2, vphi.copy())
    state["vr"][...] = 0.0
    before = {k: v.copy() for k, v in state.items()}
    _op("orbital_advection", g).apply(state, dt)
    for i in range(g.i0, g.i1):
        for k in ("sigma", "e"):
            # the residual nu = s_c vphi - N is N ulps or so (N <= 40: ~1e-14), times the
            # slopes and fluxes (~1): 1e-13 relative leaves a margin of a few
            np.testing.assert_allclose(state[k][i], np.roll(before[k][i], n_cells[i]),
                                       rtol=1e-13, err_msg=(k, i))
    np.testing.assert_allclose(state["vphi"], vphi, rtol=1e-13)
    assert np.array_equal(state["vr"], before["vr"])
    assert len(set(n_cells[g.active] % g.nphi)) > 5       # really different shifts


def _ring_totals(g, s):
    a = g.active
    sig_f = 0.5 * (s["sigma"] + np.roll(s["sigma"], 1, axis=1))      # at the vphi faces
    return {"mass": s["sigma"][a].sum(axis=1), "energy": s["e"][a].sum(axis=1),
            "angular momentum": (sig_f * s["vphi"])[a].sum(axis=1)}


@pytest.mark.parametrize("name", list(OPERATORS))
def test_every_ring_conserves_what_it_carries(name):
    """A random state with a Keplerian-like rotation plus noise: after ten steps each ring's
    mass, energy and angular momentum (Sigma_f vphi on the face control volumes, per unit r)
    are what they were. Through the operators, so orbital advection's own choice of the
    shifts (ring means, integer parts) is in it; tests/test_properties.py checks the kernel
    with given shifts on random states. (A vr row's momentum is carried with the row's own
    density, rho_v - dF_v, which the state does not keep, so it has no total here.)"""
    g = Grid(12, 0.5, 2.0, nphi=32, spacing="log")
    rng = np.random.default_rng(7)
    vphi = (g.r_c ** -0.5)[:, None] + rng.normal(0.0, 0.05, (g.n, g.nphi))
    state = _random(g, 3, vphi)
    sigma0 = state["sigma"].copy()
    op = _op(name, g)
    dt = 0.4 * g.dphi * g.rmin / np.abs(vphi).max()          # Courant number <= 0.4
    t0 = _ring_totals(g, state)
    for _ in range(10):
        op.apply(state, dt)
    t10 = _ring_totals(g, state)
    # sums of 32 values ~1 whose fluxes telescope: a few ulps of the total per step;
    # 1e-13 relative after ten steps
    for k in ("mass", "energy", "angular momentum"):
        np.testing.assert_allclose(t10[k], t0[k], rtol=1e-13, err_msg=k)
    assert np.abs(state["sigma"] - sigma0).max() > 1e-3        # it really moved
