"""Radial boundary conditions: the open boundary lets gas out and nothing in."""
import numpy as np
import pytest

from gridisc.mesh.boundaries import RadialBoundaries
from gridisc.mesh.grid import Grid


def test_open_boundary_clips_inflow_and_copies_cells():
    g = Grid(8, 0.0, 1.0, geometry="planar")
    rng = np.random.default_rng(1)
    f = {"sigma": rng.uniform(1, 2, (g.n, 1)), "vr": rng.uniform(-1, 1, (g.n, 1))}
    bc = RadialBoundaries(g, "open", "open", {"sigma": "cell", "vr": "face"},
                          {"sigma": 1, "vr": -1})
    for inner, outer in ((-0.7, 0.6), (0.7, -0.6)):
        f["vr"][g.i0 + 1], f["vr"][g.i1 - 1] = inner, outer
        bc.apply(f)
        # the boundary faces take the neighbouring face's velocity if it points outwards, else 0
        assert f["vr"][g.i0, 0] == min(inner, 0.0)
        assert f["vr"][g.i1, 0] == max(outer, 0.0)
        assert np.all(f["vr"][:g.i0] == f["vr"][g.i0]) and \
            np.all(f["vr"][g.i1 + 1:] == f["vr"][g.i1])
        assert np.all(f["sigma"][:g.i0] == f["sigma"][g.i0]) and \
            np.all(f["sigma"][g.i1:] == f["sigma"][g.i1 - 1])


@pytest.mark.parametrize("bc", ["open", "outflow"])
def test_open_boundary_in_a_run(run, bc):
    """A uniform flow to the left: it leaves through the inner edge either way; at the outer
    edge `outflow` lets new gas in (the flow stays uniform) and `open` does not (the gas
    near the edge rarefies and the mass falls by at least the outflow)."""
    s, sim = run("problem=riemann", "case=custom", "rho_l=1", "u_l=-1", "p_l=1", "rho_r=1",
                 "u_r=-1", "p_r=1", "nr=100", "tmax=0.1", f"inner={bc}", f"outer={bc}",
                 "history_every=1", name=bc)
    sol = sim.solver.solution(s["t"])
    rho = sol.sigma[:, 0]
    if bc == "outflow":
        np.testing.assert_allclose(rho, 1.0, rtol=1e-12)       # round-off only
    else:
        assert rho[-1] < 0.95 and rho[0] == pytest.approx(1.0, rel=1e-12)
        assert sim.solver.state["vr"][sim.solver.grid.i1, 0] >= 0.0    # never inflow
