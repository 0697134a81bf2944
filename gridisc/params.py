"""Deprecated path, kept for one release: scenes import ``param`` from :mod:`gridisc.scene`
(it lives in :mod:`gridisc.config.params`)."""
from gridisc.config.params import param

__all__ = ["param"]
