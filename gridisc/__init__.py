"""gridisc: 2D polar-grid FARGO/ZEUS hydrodynamics for accretion discs, with a 1D shock harness.

The front doors: ``python -m gridisc ...`` (see ``docs/running.md``), :func:`run`, :func:`load`
and :func:`load_history`; :func:`to_xarray` and :func:`to_yt` for analysis (``docs/analysis.md``).
"""
from __future__ import annotations

import functools as _functools
import os as _os

# an idle OpenMP worker must sleep, not spin, or it stalls the other core (PERFORMANCE.md);
# this has to be set before numba starts its threading layer
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"

from gridisc.errors import ConfigError, GridiscError, OutputError, PhysicalStateError  # noqa: E402

_LAZY = {"load": ".io", "load_history": ".history", "to_xarray": ".interop", "to_yt": ".interop"}


def __getattr__(name: str):
    # the front doors on first use: `import gridisc` (and `list`, `describe`) stays free of
    # numpy and h5py
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module 'gridisc' has no attribute {name!r}")


@_functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The package version plus the git commit of the source tree (and '+dirty'), if known."""
    import subprocess
    from pathlib import Path
    here = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        if sha.returncode != 0:
            return __version__
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--",
                                "gridisc", "problems"], capture_output=True, text=True,
                               timeout=5).stdout.strip()
        version = f"{__version__}+g{sha.stdout.strip()}"
        if dirty:
            # which uncommitted change: a hash of the diff and of the untracked files
            import hashlib
            h = hashlib.sha1(subprocess.run(
                ["git", "-C", str(here), "diff", "HEAD", "--", "gridisc", "problems"],
                capture_output=True, timeout=5).stdout)
            untracked = subprocess.run(
                ["git", "-C", str(here), "ls-files", "--others", "--exclude-standard", "--",
                 "gridisc", "problems"], capture_output=True, text=True, timeout=5).stdout
            for name in sorted(untracked.split()):
                h.update(name.encode())
                h.update((here / name).read_bytes())
            version += f".dirty.{h.hexdigest()[:8]}"
        return version
    except (OSError, subprocess.SubprocessError):
        return __version__


def run(args: list[str] | dict | None = None, progress=None):
    """Run a scene from ``key=value`` words (or a dict); returns the summary dict."""
    from gridisc.config import resolve, parse_argv
    from gridisc.simulation import Simulation
    if isinstance(args, dict):
        args = [f"{k}={v}" for k, v in args.items()]
    cfg = resolve(parse_argv(list(args or [])))
    return Simulation(cfg).run(progress=progress)


__all__ = ["ConfigError", "GridiscError", "OutputError", "PhysicalStateError", "load",
           "load_history", "to_xarray", "to_yt", "run", "code_version", "__version__"]
