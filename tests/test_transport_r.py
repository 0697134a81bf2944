"""transport_r: the consistent van Leer radial transport against exact results. A constant
state (planar, uniform velocity) stays constant; the steady source-free flow of cylindrical
geometry (Sigma, e/Sigma and r vphi constant, r vr constant: the same mass flux through every
face) keeps Sigma, e and vphi; and on any state mass and angular momentum change only by what
the edge fluxes it reports carry out (mass + mass_out_inner + mass_out_outer and
J + j_out_inner + j_out_outer are constant to round-off)."""
import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.transport_r import TransportR


def _op(grid, state):
    return TransportR(standalone_context(grid, IdealGas(1.4), initial=state))


def test_constant_state_stays_constant_planar():
    g = Grid(32, 0.0, 1.0, geometry="planar")
    shape = (g.n, 1)
    state = {"sigma": np.full(shape, 1.7), "e": np.full(shape, 0.6), "vr": np.full(shape, 0.4)}
    op = _op(g, state)
    for _ in range(5):
        op.apply(state, 0.02)
    # zero slopes and equal fluxes through every face: the updates subtract equal numbers
    # (exact) or divide by the face volumes, which differ by ulps on a uniform grid:
    # a few ulps, so 1e-14 relative
    np.testing.assert_allclose(state["sigma"], 1.7, rtol=1e-14)
    np.testing.assert_allclose(state["e"], 0.6, rtol=1e-14)
    np.testing.assert_allclose(state["vr"], 0.4, rtol=1e-14)
    # what it reports through the edges is the flux Sigma v dt per step, in and out
    assert op.out["mass_out_inner"] == pytest.approx(-5 * 1.7 * 0.4 * 0.02, rel=1e-14)
    assert op.out["mass_out_outer"] == pytest.approx(5 * 1.7 * 0.4 * 0.02, rel=1e-14)


@pytest.mark.parametrize("nphi, spacing", [(1, "log"), (8, "uniform")])
@pytest.mark.parametrize("c", [0.05, -0.05], ids=["outflow", "inflow"])
def test_steady_cylindrical_flow_keeps_sigma_e_and_vphi(nphi, spacing, c):
    """r vr = c on every face and Sigma, e, l = r vphi uniform: F_m = Sigma c dt per unit
    azimuth through every face, so a step leaves Sigma, e and l as they were. (One step: vr
    itself changes, as the momentum of this flow is not steady without a pressure gradient,
    so the next step's fluxes differ.)"""
    g = Grid(40, 0.5, 2.5, nphi=nphi, spacing=spacing)
    shape = (g.n, nphi)
    ell = 1.1
    state = {"sigma": np.full(shape, 0.8), "e": np.full(shape, 0.3),
             "vr": np.repeat((c / g.r_f[:g.n])[:, None], nphi, axis=1),
             "vphi": np.repeat((ell / g.r_c)[:, None], nphi, axis=1)}
    vphi0 = state["vphi"].copy()
    op = _op(g, state)
    op.apply(state, 0.01)
    a = g.active
    # (c / r_f) r_f is c to an ulp, so the fluxes differ by ulps: 1e-14 relative
    np.testing.assert_allclose(state["sigma"][a], 0.8, rtol=1e-14)
    np.testing.assert_allclose(state["e"][a], 0.3, rtol=1e-14)
    np.testing.assert_allclose(state["vphi"][a], vphi0[a], rtol=1e-14)
    # the mass that crossed each edge is 2 pi Sigma c dt, and l times it the angular momentum
    flux = 2 * np.pi * 0.8 * c * 0.01
    assert op.out["mass_out_inner"] == pytest.approx(-flux, rel=1e-13)
    assert op.out["mass_out_outer"] == pytest.approx(flux, rel=1e-13)
    assert op.out["j_out_outer"] == pytest.approx(flux * ell, rel=1e-13)


def _totals(g, s):
    vol = (g.vol_c * g.dphi)[g.active, None]
    a = g.active
    mass = float(np.sum(s["sigma"][a] * vol))
    sig_f = 0.5 * (s["sigma"] + np.roll(s["sigma"], 1, axis=1))     # at the vphi faces
    j = float(np.sum((sig_f * g.r_c[:, None] * s["vphi"])[a] * vol))
    return mass, j


@pytest.mark.parametrize("nphi", [1, 16])
def test_mass_and_angular_momentum_close_with_the_edge_fluxes(nphi):
    """A random state (velocities of both signs at the edges): over 20 steps the totals change
    by exactly the accumulated edge fluxes, to round-off."""
    g = Grid(24, 0.5, 2.0, nphi=nphi, spacing="log")
    rng = np.random.default_rng(9)
    shape = (g.n, nphi)
    state = {"sigma": rng.uniform(0.5, 1.5, shape), "e": rng.uniform(0.5, 1.5, shape),
             "vr": rng.normal(0.0, 0.1, shape), "vphi": rng.uniform(0.5, 1.0, shape)}
    op = _op(g, state)
    m0, j0 = _totals(g, state)
    for _ in range(20):
        op.apply(state, 0.01)
    m1, j1 = _totals(g, state)
    out = op.out
    moved = out["mass_out_inner"] + out["mass_out_outer"]
    assert abs(moved) > 1e-4 * m0                 # gas really crossed the edges
    assert abs(m1 - m0) > 1e-4 * m0               # and the total really changed
    # sums of ~400 cells over 20 steps, each cell's update telescoping: ~1e-15 relative
    # per step; 1e-13 of the total bounds it
    assert abs(m1 + moved - m0) < 1e-13 * m0
    assert abs(j1 + out["j_out_inner"] + out["j_out_outer"] - j0) < 1e-13 * abs(j0)
