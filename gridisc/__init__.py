"""gridisc: 2D polar-grid FARGO/ZEUS hydrodynamics for accretion discs, with a 1D shock harness.

The front doors: ``python -m gridisc ...`` (see ``docs/running.md``), :func:`run`, :func:`load`
and :func:`load_history`; :func:`to_xarray` and :func:`to_yt` for analysis (``docs/analysis.md``).
"""
from __future__ import annotations

import os as _os

# an idle OpenMP worker must sleep, not spin, or it stalls the other core (PERFORMANCE.md);
# this has to be set before numba starts its threading layer
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from gridisc.errors import ConfigError, GridiscError, OutputError, PhysicalStateError  # noqa: E402
from gridisc.version import __version__, code_version  # noqa: E402

_LAZY = {"load": "gridisc.io.snapshot", "load_history": "gridisc.io.history",
         "to_xarray": "gridisc.io.interop", "to_yt": "gridisc.io.interop"}


def __getattr__(name: str):
    # the front doors on first use: `import gridisc` (and `list`, `describe`) stays free of
    # numpy and h5py
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'gridisc' has no attribute {name!r}")


def run(args: list[str] | dict | None = None, progress=None):
    """Run a scene from ``key=value`` words (or a dict); returns the summary dict."""
    from gridisc.config.layers import resolve
    from gridisc.config.convert import parse_argv
    from gridisc.engine.simulation import Simulation
    if isinstance(args, dict):
        args = [f"{k}={v}" for k, v in args.items()]
    cfg = resolve(parse_argv(list(args or [])))
    return Simulation(cfg).run(progress=progress)


__all__ = ["ConfigError", "GridiscError", "OutputError", "PhysicalStateError", "load",
           "load_history", "to_xarray", "to_yt", "run", "code_version", "__version__"]
