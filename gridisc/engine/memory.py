"""How much memory a run needs, and whether it is there: a request whose arrays would not fit
is refused before anything is allocated (``gridisc.engine.solvers.make_solver`` calls
:func:`check_memory` first, for every solver)."""
from __future__ import annotations

import os

from gridisc.errors import ConfigError

NG = 2                      # radial ghost cells per side (gridisc.mesh.grid.Grid.ng)

# arrays of (nr + 2 ng) x nphi float64 a run holds at its peak: the fields, every operator's
# scratch, the retry copy and a snapshot's image. Measured with tracemalloc after warm-up
# (2D disc 77, 1D shock 59, 1D hllc 87, 2D blob 34), and rounded up to be a little generous
ARRAYS_PER_CELL = 100
# self-gravity's FFT work arrays (pyfftw, not seen by tracemalloc): the radial axis padded to
# 2 nr, complex, a few of them (densities, kernels, accelerations)
SG_ARRAYS = 8
# per-thread scratch in huge pages (gridisc.kernels.huge_page_zeros: at least 4 MB + 2 MB
# each, whatever the grid): the 2D transports and viscosity, self-gravity's blocks and row
# buffers; a generous count of them
HUGE_PAGE_SCRATCH = 10


def memory_needed(cfg) -> int:
    """A generous estimate of the bytes a run of ``cfg`` allocates (see ARRAYS_PER_CELL)."""
    nr, nphi = int(cfg.grid.nr), int(cfg.grid.nphi)
    cells = (nr + 2 * NG) * nphi
    need = 8 * cells * ARRAYS_PER_CELL
    if "self_gravity" in cfg.physics:
        need += 16 * (2 * nr) * nphi * SG_ARRAYS
    if nphi > 1:
        need += HUGE_PAGE_SCRATCH * (6 << 20)
    return need


def memory_available() -> int | None:
    """Bytes this process may still allocate: /proc/meminfo MemAvailable (else free physical
    pages from os.sysconf), bounded by a cgroup memory limit if there is one; None if unknown."""
    avail = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (AttributeError, ValueError, OSError):
            return None
    try:
        with open("/sys/fs/cgroup/memory.max") as fh:
            limit = fh.read().strip()
        if limit != "max":
            with open("/sys/fs/cgroup/memory.current") as fh:
                used = int(fh.read().strip())
            avail = min(avail, max(int(limit) - used, 0))
    except (OSError, ValueError):
        pass
    return avail


def _bytes(n: float) -> str:
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.3g} {unit}"
        n /= 1000.0
    return f"{n:.3g} EB"


def check_memory(cfg) -> None:
    """Refuse, before anything is allocated, a run whose arrays would not fit in memory."""
    need = memory_needed(cfg)
    avail = memory_available()
    if avail is not None and need > avail:
        raise ConfigError(f"grid.nr={cfg.grid.nr} x grid.nphi={cfg.grid.nphi} needs about "
                          f"{_bytes(need)} of memory, but {_bytes(avail)} is available: "
                          f"lower grid.nr or grid.nphi")
