"""The configuration section of the HLLC reference solver."""
from __future__ import annotations

import dataclasses

from gridisc.config.params import param


@dataclasses.dataclass(frozen=True)
class HllcSection:
    """The Godunov-HLLC reference solver (solver=hllc)."""
    limiter: str = param("mc", "slope limiter of the piecewise-linear reconstruction",
                         choices=("minmod", "vanleer", "mc"))
