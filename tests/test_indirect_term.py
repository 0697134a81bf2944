"""indirect_term: the star's acceleration by the disc, and the opposite acceleration on every
cell, against the closed form for an m = 1 disc. With Sigma_ij = S_i + A_i cos(phi_j) +
B_i sin(phi_j), the discrete orthogonality of cos and sin on the nphi cell centres
(sum cos = sum sin = sum sin cos = 0, sum cos^2 = sum sin^2 = nphi/2) gives exactly

    a_star = G sum m cos / r^2 = pi sum_i (A_i, B_i) V_i / r_i^2

(dphi nphi = 2 pi): the axisymmetric part S_i pulls nothing. Every face then gets -a_star in
its own direction: g_r = -(a_x cos phi_c + a_y sin phi_c), g_phi = -(-a_x sin phi_f +
a_y cos phi_f)."""
import math

import numpy as np
import pytest

from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.indirect_term import IndirectTerm


@pytest.mark.parametrize("nphi", [8, 64])
def test_m1_disc_pulls_the_star_by_the_closed_form(nphi):
    g = Grid(20, 0.5, 3.0, nphi=nphi, spacing="log")
    rng = np.random.default_rng(6)
    s_i, a_i, b_i = (rng.uniform(0.5, 2.0, g.n), rng.uniform(-0.2, 0.2, g.n),
                     rng.uniform(-0.2, 0.2, g.n))
    sigma = (s_i[:, None] + a_i[:, None] * np.cos(g.phi_c)[None, :] +
             b_i[:, None] * np.sin(g.phi_c)[None, :])
    static = rng.normal(size=(g.n, nphi))               # the point mass's part, say
    state = {"sigma": sigma, "gr": static.copy(), "gphi": np.zeros((g.n, nphi))}
    op = IndirectTerm(standalone_context(g, IdealGas(1.4), physics=("point_mass",)))
    op.apply(state, 0.01)
    act = g.active
    w = g.vol_c[act] / g.r_c[act] ** 2
    ax, ay = math.pi * np.sum(a_i[act] * w), math.pi * np.sum(b_i[act] * w)
    # the axisymmetric part (~1, against A, B ~ 0.1) cancels to round-off of the sums: up to
    # nr nphi = 1280 roundings of random sign, ~sqrt(1280) ulps = 4e-15 of sum S V / r^2;
    # 1e-13 of that leaves a margin of 25
    scale = math.pi * np.sum(s_i[act] * w)
    assert op.last[0] == pytest.approx(ax, abs=1e-13 * scale)
    assert op.last[1] == pytest.approx(ay, abs=1e-13 * scale)
    assert math.hypot(ax, ay) > 1e-3 * scale            # the m = 1 part is really there
    ax, ay = op.last
    expect_r = -(ax * np.cos(g.phi_c) + ay * np.sin(g.phi_c))
    expect_phi = -(-ax * np.sin(g.phi_f[:-1]) + ay * np.cos(g.phi_f[:-1]))
    # the same products, with the rounding of the add onto g_r (~1 ulp of the static part)
    np.testing.assert_allclose(state["gr"] - static, np.broadcast_to(expect_r, static.shape),
                               rtol=1e-14, atol=4 * float(np.spacing(np.abs(static).max())))
    np.testing.assert_allclose(state["gphi"], np.broadcast_to(expect_phi, static.shape),
                               rtol=1e-14, atol=1e-16 * scale)


def test_a_rotated_disc_rotates_the_pull():
    """Sigma rotated by k cells: the star's acceleration turns by k dphi (to round-off; the
    sums run in another order)."""
    g = Grid(16, 0.5, 2.0, nphi=32)
    rng = np.random.default_rng(8)
    sigma = rng.uniform(0.5, 1.5, (g.n, g.nphi))
    op = IndirectTerm(standalone_context(g, IdealGas(1.4), physics=("point_mass",)))
    zeros = np.zeros((g.n, g.nphi))
    op.apply({"sigma": sigma, "gr": zeros.copy(), "gphi": zeros.copy()}, 0.0)
    a0 = np.array(op.last)
    k = 5
    op.apply({"sigma": np.roll(sigma, k, axis=1), "gr": zeros.copy(), "gphi": zeros.copy()},
             0.0)
    c, s = math.cos(k * g.dphi), math.sin(k * g.dphi)
    # each component is a sum of 512 terms m cos / r^2 whose magnitudes add up to `scale`:
    # 512 roundings of random sign, ~sqrt(512) ulps = 2.5e-15 of scale; 1e-13 leaves a margin
    # of 40, and a pull turned the wrong way or not at all is off by ~|a| ~ 1e-2 scale
    scale = float(np.sum(sigma[g.active] * (g.vol_c[g.active] * g.dphi /
                                            g.r_c[g.active] ** 2)[:, None]))
    np.testing.assert_allclose(op.last, [c * a0[0] - s * a0[1], s * a0[0] + c * a0[1]],
                               rtol=0, atol=1e-13 * scale)
    assert np.hypot(*a0) > 1e-3 * scale
