"""point_mass: the star's gravity at the radial faces, and its orbital time-step limit, against
the docstring's closed forms (g = -GM r / (r^2 + eps^2)^{3/2} at r_f; Omega_K dt <= omega_dt
with Omega_K at the inner edge)."""
import math

import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.point_mass import Params, PointMass

# the operator and the closed form below evaluate the same expression with a different
# grouping of the power: a few ulps, so 4e-16 relative per value is the scale; 2e-15 covers it
ULPS = 2e-15


def _op(grid, **kw):
    return PointMass(standalone_context(grid, IdealGas(1.4), Params(**kw)))


@pytest.mark.parametrize("gm, eps", [(1.0, 0.0), (2.5, 0.0), (1.0, 0.07)])
@pytest.mark.parametrize("grid", [Grid(24, 0.4, 3.0, nphi=1, spacing="log"),
                                  Grid(16, 0.5, 2.0, nphi=6)],
                         ids=["1d-log", "2d-uniform"])
def test_gravity_at_every_face_is_the_closed_form(grid, gm, eps):
    """static_gravity adds g(r_f) on every face row, ghosts included, the same along phi, to
    whatever the accumulator holds; nothing per step."""
    op = _op(grid, gm=gm, smoothing=eps)
    gr = np.zeros((grid.n, grid.nphi))
    op.static_gravity(gr, None)
    r = grid.r_f[:grid.n]                               # vr[i] sits at r_f[i]
    expect = -gm * r * (r ** 2 + eps ** 2) ** -1.5
    np.testing.assert_allclose(gr, np.repeat(expect[:, None], grid.nphi, axis=1), rtol=ULPS,
                               atol=0)
    # Newton's law: unsoftened, g r^2 = -GM on every face (one more rounding: 2 ULPS)
    if eps == 0.0:
        np.testing.assert_allclose(gr[:, 0] * r ** 2, -gm, rtol=2 * ULPS)
    # it adds to what the accumulator already holds (other gravity), value by value
    before = np.random.default_rng(3).normal(size=(grid.n, grid.nphi))
    acc = before.copy()
    op.static_gravity(acc, None)
    assert np.array_equal(acc, before + gr)
    assert not op.per_step
    state = {"gr": gr.copy()}
    op.apply(state, 0.1)                                # no per-step work
    assert np.array_equal(state["gr"], gr)


@pytest.mark.parametrize("gm, eps, omega_dt", [(1.0, 0.0, 0.5), (4.0, 0.1, 0.25)])
def test_time_step_limit_is_omega_dt_over_the_inner_orbit(gm, eps, omega_dt):
    grid = Grid(32, 0.3, 2.0, nphi=1, spacing="log")
    op = _op(grid, gm=gm, smoothing=eps, omega_dt=omega_dt)
    omega_in = math.sqrt(gm / (0.3 ** 2 + eps ** 2) ** 1.5)
    assert op.scalar_dt_term
    assert op.max_dt({}) == pytest.approx(omega_dt / omega_in, rel=ULPS)
