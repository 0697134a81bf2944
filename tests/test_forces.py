"""forces: the ZEUS momentum sources against closed-form results of the docstring's discrete
formulas: Keplerian rotation balances the point mass to round-off (l^2 = GM r is
interpolated exactly), in an inertial and a rotating frame; a linear pressure accelerates
every interior face by exactly -dP/dx / Sigma; a sinusoidal azimuthal pressure gives the
discrete gradient's closed form, cos(phi_f) sin(dphi/2) / (dphi/2)."""
import math

import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.forces import Forces
from gridisc.physics.point_mass import Params as PointMassParams
from gridisc.physics.point_mass import PointMass

GAMMA = 1.4


def _gravity(grid, gm):
    gr = np.zeros((grid.n, grid.nphi))
    ctx = standalone_context(grid, IdealGas(GAMMA), PointMassParams(gm=gm))
    PointMass(ctx).static_gravity(gr, None)
    return gr


@pytest.mark.parametrize("omega_frame", [0.0, 0.7])
@pytest.mark.parametrize("nphi, spacing", [(1, "log"), (8, "uniform")])
def test_keplerian_rotation_balances_the_point_mass(nphi, spacing, omega_frame):
    """Uniform Sigma and e (no pressure gradient), vphi = sqrt(GM/r_c) - Omega_f r_c: the
    curvature term equals GM / r_f^2 at every interior face, so vr stays 0 to round-off."""
    gm, dt = 1.3, 0.05
    g = Grid(40, 0.4, 2.5, nphi=nphi, spacing=spacing, omega_frame=omega_frame)
    shape = (g.n, g.nphi)
    vphi = np.repeat((np.sqrt(gm / g.r_c) - omega_frame * g.r_c)[:, None], nphi, axis=1)
    state = {"sigma": np.full(shape, 0.7), "e": np.full(shape, 0.02), "vr": np.zeros(shape),
             "vphi": vphi.copy(), "gr": _gravity(g, gm)}
    op = Forces(standalone_context(g, IdealGas(GAMMA), physics=("point_mass", "forces")))
    op.apply(state, dt)
    # curvature and gravity are each ~GM/r^2 <= 8 and cancel: a few ulps of that,
    # times dt; 1e-14 of dt GM / r_min^2 is about ten ulps
    bound = 1e-14 * dt * gm / g.r_f[g.i0] ** 2
    assert np.abs(state["vr"]).max() < bound
    # without gravity the same rotation is pure curvature: vr = dt GM / r_f^2 on the
    # interior faces (so the bound above is a real cancellation, not a term left out)
    state["gr"][...] = 0.0
    state["vr"][...] = 0.0
    op.apply(state, dt)
    i = slice(g.i0 + 1, g.i1)
    expect = dt * gm / g.r_f[i] ** 2
    np.testing.assert_allclose(state["vr"][i], np.repeat(expect[:, None], nphi, axis=1),
                               rtol=1e-13)     # the interpolation and the sums: a few ulps
    assert not state["vr"][:g.i0 + 1].any() and not state["vr"][g.i1:].any()   # edge faces
    if nphi > 1:                            # no azimuthal pressure gradient: vphi unchanged
        np.testing.assert_array_equal(state["vphi"], vphi)


def test_linear_pressure_gives_its_exact_gradient():
    """Planar, uniform Sigma, P = P0 + b x at the centres: every interior face gets
    vr += -dt b / Sigma (the difference of a linear function over dr_f is exact; a centred
    gradient of P needs nothing else), the edge faces nothing."""
    g = Grid(32, 0.0, 1.0, geometry="planar")
    sigma0, p0, b, dt = 0.8, 2.0, -1.5, 0.01
    x = g.r_c
    state = {"sigma": np.full((g.n, 1), sigma0),
             "e": ((p0 + b * x) / (GAMMA - 1.0))[:, None], "vr": np.zeros((g.n, 1))}
    Forces(standalone_context(g, IdealGas(GAMMA), physics=("forces",))).apply(state, dt)
    i = slice(g.i0 + 1, g.i1)
    # dP (~0.05) from values ~2 loses ~1e-15 / 0.05 relative: 1e-12 covers it with margin
    np.testing.assert_allclose(state["vr"][i, 0], -dt * b / sigma0, rtol=1e-12)
    assert state["vr"][g.i0, 0] == 0.0 and state["vr"][g.i1, 0] == 0.0


def test_azimuthal_pressure_wave_gives_the_discrete_gradient():
    """2D, uniform Sigma, P = P0 + A sin(phi_c) on every ring (no radial variation):
    (P_j - P_j-1) / (r dphi) = A cos(phi_f,j) sin(dphi/2) / (r dphi/2) exactly, so
    vphi += -dt A cos(phi_f) sinc / (r Sigma); vr gets no pressure force (P does not vary
    with r) and, in a Keplerian disc, no net force either."""
    gm, dt, sigma0, p0, amp = 1.0, 0.02, 1.5, 0.1, 0.03
    g = Grid(12, 0.5, 2.0, nphi=32)
    shape = (g.n, g.nphi)
    e = np.repeat(((p0 + amp * np.sin(g.phi_c)) / (GAMMA - 1.0))[None, :], g.n, axis=0)
    vphi = np.repeat(np.sqrt(gm / g.r_c)[:, None], g.nphi, axis=1)
    state = {"sigma": np.full(shape, sigma0), "e": e, "vr": np.zeros(shape),
             "vphi": vphi.copy(), "gr": _gravity(g, gm), "gphi": np.zeros(shape)}
    Forces(standalone_context(g, IdealGas(GAMMA), physics=("point_mass", "forces"))).apply(
        state, dt)
    half = 0.5 * g.dphi
    grad = amp * np.cos(g.phi_f[:-1])[None, :] * math.sin(half) / half / g.r_c[:, None]
    expect = vphi - dt * grad / sigma0
    a = g.active
    # dP between neighbours (~6e-3) from values ~0.1: ~2e-14 relative rounding of the
    # increment, which is ~1e-2 of vphi: 1e-13 of vphi bounds it
    np.testing.assert_allclose(state["vphi"][a], expect[a], rtol=1e-13)
    np.testing.assert_array_equal(state["vphi"][:g.i0], vphi[:g.i0])     # ghosts untouched
    assert np.abs(state["vr"]).max() < 1e-14 * dt * gm / g.r_f[g.i0] ** 2
    # the pressure force really acted (the check can fail)
    assert np.abs(state["vphi"] - vphi)[a].max() > 0.5 * dt * amp / (g.rmax * sigma0)
