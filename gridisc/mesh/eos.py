"""Equation of state."""
from __future__ import annotations

import numpy as np


class IdealGas:
    """P = (gamma - 1) e, with e the internal energy per unit area; c_s^2 = gamma P / Sigma."""

    def __init__(self, gamma: float):
        self.gamma = float(gamma)

    def pressure(self, e: np.ndarray) -> np.ndarray:
        return (self.gamma - 1.0) * e

    def energy(self, p: np.ndarray) -> np.ndarray:
        return p / (self.gamma - 1.0)
