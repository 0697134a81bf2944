"""Test scene that wrongly declares both azimuthal transports."""
import numpy as np

PHYSICS = ("forces", "transport_r", "transport_phi", "orbital_advection")
DEFAULTS = {"grid.nphi": 8}


def initial_state(grid, params, eos, ctx):
    return {"sigma": np.ones(grid.n), "p": np.ones(grid.n), "vphi": np.ones(grid.n)}
