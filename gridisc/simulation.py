"""Deprecated path, kept for one release: use :mod:`gridisc.engine.simulation` (or
:func:`gridisc.run`)."""
from gridisc.engine.simulation import Simulation

__all__ = ["Simulation"]
