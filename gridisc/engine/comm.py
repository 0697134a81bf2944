"""The communicator: every global reduction of a step goes through it.

A run on one process has :class:`SerialComm`, whose operations are the identity. A run launched
by an MPI launcher on more than one process (``mpiexec -n N python -m gridisc ...``, ``srun``)
has :class:`gridisc.engine.mpi.MPIComm` with the same interface (:func:`world` decides, from the
launcher's environment, without importing mpi4py on the serial path).

The operations that decide a run's bits are order-fixed: :meth:`gather_rows` gathers per-ring
partials in global ring order, so that a sum over them is the serial sum on any number of
ranks. ``sum`` is an MPI reduction whose rounding depends on the rank count: nothing whose
value reaches a snapshot or the history may use it on more than one rank.
"""
from __future__ import annotations

import os

#: environment variables an MPI launcher sets to the number of processes it started
#: (MPICH's hydra and Slurm's PMI/PMI-2: PMI_SIZE; Open MPI: OMPI_COMM_WORLD_SIZE; PMIx)
_SIZE_VARS = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE")


class SerialComm:
    """The communicator of a run on one process. Every global reduction of a step goes
    through it (the time step, the indirect term's sums, the history totals), so a radial
    domain decomposition can replace it without touching the operators."""
    size = 1
    rank = 0
    root = True                 # the rank that writes the outputs
    first = last = True         # owns the inner / the outer radial boundary

    def sum(self, x: float) -> float:
        return x

    def max(self, x: float) -> float:
        return x

    def min(self, x: float) -> float:
        return x

    def gather_rows(self, x, axis: int = 0):
        """``x`` with the local active rings along ``axis`` -> the same for all rings, in
        global order, C-contiguous (one process: ``x`` itself)."""
        return x

    def edge_values(self, inner, outer):
        """Values held by the rank of the inner boundary and by that of the outer one ->
        both, on every rank (one process: as they are)."""
        return inner, outer

    def bcast(self, obj, root: int = 0):
        return obj

    def any(self, flag: bool) -> bool:
        return bool(flag)

    def agree(self, fn, *args, **kw):
        """``fn(*args, **kw)``; on many ranks an error on any rank is raised on all."""
        return fn(*args, **kw)

    def barrier(self) -> None:
        pass

    def from_first(self, x):
        """``x`` as the first rank holds it, on the last rank (None on the others): the
        shearing sheet's x = -Lx/2 and +Lx/2 faces are the first's and the last's. One
        process: ``x`` itself."""
        return x


_WORLD = None


def launched_size(environ=None) -> int:
    """The number of processes the MPI launcher started, from its environment (1 if none)."""
    env = os.environ if environ is None else environ
    for name in _SIZE_VARS:
        try:
            n = int(env.get(name, "1"))
        except ValueError:
            continue
        if n > 1:
            return n
    return 1


_RANK_VARS = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "PMIX_RANK")


def launched_rank(environ=None) -> int:
    """This process's rank as the MPI launcher numbered it, from its environment (0 if
    none), without starting MPI: for a command that must refuse to run on many processes
    before any MPI call (one that starts MPI on some ranks only waits for ever)."""
    env = os.environ if environ is None else environ
    for name in _RANK_VARS:
        try:
            return int(env[name])
        except (KeyError, ValueError):
            continue
    return 0


def world():
    """The communicator of this process: MPI when an MPI launcher started more than one
    process (mpi4py imported only then), else :class:`SerialComm`."""
    global _WORLD
    if _WORLD is None:
        if launched_size() > 1:
            from gridisc.engine.mpi import MPIComm
            _WORLD = MPIComm()
        else:
            _WORLD = SerialComm()
    return _WORLD
