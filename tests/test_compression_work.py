"""compression_work: the time-centred P dV update against closed-form results. A homologous
flow vr = a r has the discrete divergence 2a (cylindrical: (A v)_i+1 - (A v)_i over V_i is
exact for it) or a (planar) in every cell, so one step multiplies e by (1 - f)/(1 + f),
f = dt (gamma - 1) div / 2; repeated, the update is the Crank-Nicolson solution of
de/dt = -lambda e, whose error after time t is -lambda t (lambda dt)^2 / 12 to leading order."""
import itertools
import math

import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.compression_work import CompressionWork, Params

GAMMA = 5.0 / 3.0


def _setup(grid, a, vphi=0.0):
    shape = (grid.n, grid.nphi)
    rng = np.random.default_rng(4)
    state = {"e": rng.uniform(0.5, 2.0, shape),
             "vr": np.repeat((a * grid.r_f[:grid.n])[:, None], grid.nphi, axis=1)}
    if grid.nphi > 1:
        state["vphi"] = np.full(shape, vphi)     # uniform along the ring: no phi divergence
    op = CompressionWork(standalone_context(grid, IdealGas(GAMMA), Params()))
    return op, state


@pytest.mark.parametrize("grid, div_per_a", [
    (Grid(24, 0.5, 3.0, nphi=1, spacing="log"), 2.0),
    (Grid(16, 0.5, 2.0, nphi=8), 2.0),                 # the 2D kernel (phi term included)
    (Grid(24, 0.0, 1.0, geometry="planar"), 1.0)], ids=["1d-log", "2d", "planar"])
@pytest.mark.parametrize("a", [0.3, -0.3], ids=["expansion", "compression"])
def test_homologous_flow_one_step(grid, div_per_a, a):
    dt = 0.02
    op, state = _setup(grid, a, vphi=0.4)
    e0 = state["e"].copy()
    op.apply(state, dt)
    f = 0.5 * dt * (GAMMA - 1.0) * div_per_a * a
    ratio = (1.0 - f) / (1.0 + f)
    act = grid.active
    # the discrete divergence of a r is 2a up to the rounding of (r^2)_i+1 - (r^2)_i over V_i
    # (~1e-15 relative on these grids); f ~ 4e-3 turns that into ~1e-17 of the ratio, so
    # the few roundings of the update itself dominate: 1e-14
    np.testing.assert_allclose(state["e"][act], e0[act] * ratio, rtol=1e-14)
    assert np.array_equal(state["e"][:grid.i0], e0[:grid.i0])      # ghosts untouched
    assert np.array_equal(state["e"][grid.i1:], e0[grid.i1:])
    # expansion cools, compression heats
    assert np.all((state["e"][act] < e0[act]) == (a > 0))


def test_repeated_steps_are_crank_nicolson():
    """n steps of dt on a steady homologous expansion: e_n / e_0 = ((1 - z/2)/(1 + z/2))^n,
    z = lambda dt, lambda = 2 a (gamma - 1); against exp(-lambda t) its relative error is
    exp(-lambda t z^2 / 12 - ...) - 1 = -lambda t z^2 / 12 (1 + O(z^2)): second order in dt,
    with the leading coefficient known."""
    grid = Grid(16, 0.5, 2.0, nphi=1)
    a, t = 0.25, 3.0
    lam = 2.0 * a * (GAMMA - 1.0)
    errors = []
    for n in (30, 60, 120):
        op, state = _setup(grid, a)
        e0 = state["e"].copy()
        dt = t / n
        for _ in range(n):
            op.apply(state, dt)
        act = grid.active
        rel = state["e"][act] / (e0[act] * math.exp(-lam * t)) - 1.0
        z = lam * dt
        predicted = -lam * t * z ** 2 / 12.0
        # the next terms are O(z^2) of it: 0.15 z^2 from z^5/80 and lambda t z^2/24 from the
        # exponential, 2e-4 at most (z <= 0.033); the round-off of n updates (~n 1e-16) is
        # 1e-14 against |predicted| >= 6e-6: 1e-3 of it leaves a margin of five
        np.testing.assert_allclose(rel, predicted, rtol=1e-3)
        errors.append(abs(rel).max())
    # halving dt quarters the error: second order (to the same O(z^2), 2e-4, of the ratio)
    for coarse, fine in itertools.pairwise(errors):
        assert coarse / fine == pytest.approx(4.0, rel=1e-3)
