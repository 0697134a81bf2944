"""What a solver hands a scene's analysis: the cell-centred primitives."""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


@dataclasses.dataclass
class Solution:
    """Cell-centred primitives of the active cells, for a scene's analysis: arrays (nr, nphi)."""
    t: float
    r: np.ndarray          # cell centres (nr,)
    r_f: np.ndarray        # cell faces (nr + 1,)
    sigma: np.ndarray
    p: np.ndarray
    vr: np.ndarray
    vphi: np.ndarray | None
    gamma: float
    geometry: str
    vr_faces: np.ndarray | None = None      # vr where the solver keeps it (ZEUS: inner faces)
    gm: float | None = None                 # G M of the point mass, if the scene has one
    initial: "Solution | None" = None       # the same at t = 0
    config: Any = None                      # the run's resolved configuration
    attrs: dict = dataclasses.field(default_factory=dict)   # the operators' snapshot_attrs
    # the operators' saved cell-centred fields (e.g. beta_cooling's e_cooled), active cells,
    # as read-only views of the state (valid while the hook runs)
    cell_fields: dict = dataclasses.field(default_factory=dict)

    @property
    def dr(self) -> np.ndarray:
        return np.diff(self.r_f)

    @property
    def vol(self) -> np.ndarray:
        """Cell volumes per unit azimuth (nr,), as the grid's ``vol_c``:
        (r_f,i+1^2 - r_f,i^2) / 2 on a cylindrical grid, dr otherwise."""
        if self.geometry == "cylindrical":
            return 0.5 * (self.r_f[1:] ** 2 - self.r_f[:-1] ** 2)
        return self.dr
