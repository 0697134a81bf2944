"""wave_damping: the exact relaxation x - x0 -> (x - x0) exp(-R t / tau) of all four fields,
each at its own radius, against the docstring's closed form (R the parabolic ramp, tau the
timescale in local Keplerian orbits of the point mass). Because each step is the exact
solution, n steps of dt equal one step of n dt, and the result does not depend on the step.
(tests/test_disc_2d.py checks one step of Sigma and vr inside a built disc run.)"""
import math

import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.wave_damping import Params, WaveDamping

GM, TIMESCALE, INNER, OUTER = 2.0, 0.4, 1.3, 0.8


def _setup(g):
    rng = np.random.default_rng(12)
    shape = (g.n, g.nphi)
    x0 = {"sigma": rng.uniform(0.5, 1.5, shape), "e": rng.uniform(0.5, 1.5, shape),
          "vr": rng.normal(0.0, 0.1, shape), "vphi": rng.uniform(0.5, 1.0, shape)}
    ctx = standalone_context(g, IdealGas(1.4), Params(inner_ratio=INNER, outer_ratio=OUTER,
                                                      timescale=TIMESCALE),
                             physics=("point_mass", "wave_damping"), gm=GM, initial=x0)
    state = {k: v + rng.normal(0.0, 0.2, shape) for k, v in x0.items()}     # perturbed
    return WaveDamping(ctx), x0, state


def _rate(g, r):
    """R(r) / tau(r) from the docstring, per unit time."""
    r_in, r_out = INNER * g.rmin, OUTER * g.rmax
    ramp = np.where(r < r_in, ((r_in - r) / (r_in - g.rmin)) ** 2,
                    np.where(r > r_out, ((r - r_out) / (g.rmax - r_out)) ** 2, 0.0))
    return ramp / (TIMESCALE * 2.0 * math.pi * np.sqrt(r ** 3 / GM))


@pytest.mark.parametrize("nphi, spacing", [(1, "log"), (8, "uniform")])
def test_every_field_relaxes_exactly_at_its_own_radius(nphi, spacing):
    g = Grid(40, 0.5, 3.0, nphi=nphi, spacing=spacing)
    op, x0, state = _setup(g)
    start = {k: v.copy() for k, v in state.items()}
    dt, n = 0.05, 12
    for _ in range(n):
        op.apply(state, dt)
    t = n * dt
    f_c = np.exp(-_rate(g, g.r_c) * t)[:, None]
    f_f = np.exp(-_rate(g, g.r_f[:g.n]) * t)[:, None]
    cells, faces = slice(g.i0, g.i1), slice(g.i0 + 1, g.i1)
    for k in ("sigma", "e", "vphi", "vr"):
        rows, f = (faces, f_f) if k == "vr" else (cells, f_c)
        expect = x0[k] + (start[k] - x0[k]) * f
        # n exact steps compose to the exact factor up to n roundings of exp and of the
        # update, each ~1e-16 of the deviation (~0.2); 1e-14 absolute covers it
        np.testing.assert_allclose(state[k][rows], expect[rows], rtol=0, atol=1e-14,
                                   err_msg=k)
        # outside the zones nothing moves; inside, everything does
        quiet = (f[rows, 0] == 1.0)
        assert np.array_equal(state[k][rows][quiet], start[k][rows][quiet]), k
        assert np.all(state[k][rows][~quiet] != start[k][rows][~quiet]), k
    # the edge faces belong to the boundary conditions; ghost cells to the boundaries too
    assert np.array_equal(state["vr"][g.i0], start["vr"][g.i0])
    assert np.array_equal(state["vr"][g.i1], start["vr"][g.i1])
    assert np.array_equal(state["sigma"][:g.i0], start["sigma"][:g.i0])
    # both zones are on the grid and the damping is strong at the edges (R = 1 there)
    assert f_c[g.i0, 0] < 0.9 and f_c[g.i1 - 1, 0] < 0.99 and (f_c == 1.0).sum() > g.nr // 3


def test_the_result_does_not_depend_on_the_step():
    """One step of 0.6 and 60 steps of 0.01 give the same state: the update is exact for any
    dt (unconditionally stable, with no splitting error of its own)."""
    g = Grid(32, 0.5, 3.0, nphi=4)
    op, _, a = _setup(g)
    b = {k: v.copy() for k, v in a.items()}
    op.apply(a, 0.6)
    for _ in range(60):
        op.apply(b, 0.01)
    for k in a:
        # 60 roundings of a product against one: ~1e-14 of values ~1
        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-13, err_msg=k)
