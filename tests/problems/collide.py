"""Test scene whose parameter name collides with grid.nr, to exercise ambiguous bare keys."""
import dataclasses

import numpy as np

from gridisc.scene import param

PHYSICS = ("forces", "transport_r")


@dataclasses.dataclass(frozen=True)
class Params:
    """A scene with a colliding key."""
    nr: int = param(3, "a parameter named like grid.nr")


DEFAULTS = {"grid.geometry": "planar", "grid.rmin": 0.0, "grid.rmax": 1.0, "run.tmax": 0.01}


def initial_state(grid, params, eos, ctx):
    return {"sigma": np.ones(grid.n), "p": np.ones(grid.n)}
