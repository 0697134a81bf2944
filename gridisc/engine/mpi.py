"""A radial domain decomposition over MPI ranks (mpi4py): the communicator, the split of the
rings, a rank's local grid and its ghost-ring exchange.

Imported only when an MPI launcher started more than one process
(:func:`gridisc.engine.comm.world`); the serial path never imports mpi4py.

The split (global active rings ``0 .. nr - 1``): rank k owns the contiguous block
``[s_k, e_k)``, the blocks as even as they go (the first ``nr mod N`` ranks one ring more).
Every rank but the first also evolves one ring below its block, ``s_k - 1`` (a *redundant*
ring, also its lower neighbour's): with it the rank's local grid has, at its lower edge, the
layout of the serial grid at the inner boundary (``ng`` ghost rings, then an active ring whose
inner face the kernels do not evolve), so the inner face of the rank's first owned ring,
``s_k``, is the local face ``i0 + 1``, evolved by the unchanged kernels from the same values
as in the serial run. At the upper edge the layout is the serial one at the outer boundary.
No kernel changes, and every owned cell and face is computed by the same arithmetic as in the
serial run, so the bits are the same on any number of ranks.

The ghost exchange (in each boundary pass, and after each source operator but the last, as
the serial run's neighbouring rings are fresh there): rank k sends its last ``ng + 1`` owned rings up
(they fill rank k+1's ghost rings and its redundant ring, faces and cells alike: ``vr[i]``
sits at the inner face of ring i, so face and cell arrays have the same rows) and its first
``ng`` owned rings down (rank k-1's upper ghosts), with non-blocking Isend/Irecv, one message
per neighbour holding every field. The physical boundary conditions apply on the first rank
(inner) and the last (outer) only. On the shearing sheet (both sides ``shearing``) the first
and the last rank also exchange their ng edge rows in every pass and remap them into their
ghosts (:meth:`HaloBoundaries.exchange`).
"""
from __future__ import annotations

import copy
import time

import numpy as np

from gridisc.errors import ConfigError, GridiscError

#: the fewest rings a rank may own: its last ng + 1 = 3 fill its upper neighbour's lower
#: ghosts and redundant ring, and none of them may be a ring the inner boundary writes
MIN_ROWS = 4


def split_rows(nr: int, size: int) -> list[tuple[int, int]]:
    """The owned blocks [s, e) of the global active rings, rank by rank."""
    base, extra = divmod(nr, size)
    out, s = [], 0
    for k in range(size):
        e = s + base + (1 if k < extra else 0)
        out.append((s, e))
        s = e
    return out


class MPIComm:
    """The :class:`~gridisc.engine.comm.SerialComm` interface over ``MPI.COMM_WORLD``, plus
    the decomposition (:meth:`decompose`). Times its communication (``seconds``, by kind:
    ``halo``, ``reduce``) for ``bench``."""

    def __init__(self, comm=None):
        from mpi4py import MPI
        self.MPI = MPI
        self.comm = MPI.COMM_WORLD if comm is None else comm
        self.rank, self.size = self.comm.Get_rank(), self.comm.Get_size()
        self.root = self.rank == 0
        self.first = self.rank == 0
        self.last = self.rank == self.size - 1
        self.skip = 0 if self.first else 1      # the redundant ring below the owned block
        self.blocks: list[tuple[int, int]] | None = None
        self._layouts: dict = {}      # _rows_layout's, by row shape and dtype
        self._edge_bufs: dict = {}    # from_first's, by shape and dtype
        self.seconds = {"halo": 0.0, "reduce": 0.0}
        self.calls: list | None = None   # (kind, seconds) of every timed call, when recording

    def spent(self, kind: str, t0: float) -> None:
        """Count the time since ``t0`` (``time.perf_counter``) in a call of ``kind`` (halo,
        reduce, transpose): into ``seconds``, and, while :attr:`calls` is a list (``bench``
        records), as one call. Every rank makes the same timed calls in the same order, so
        the call lists of the ranks line up: for each call, the least time any rank spent in it
        is that of the rank that came last, which did not wait, and the rest of the others'
        time is waiting for it (``bench``'s "messages" and "waits")."""
        dt = time.perf_counter() - t0
        self.seconds[kind] = self.seconds.get(kind, 0.0) + dt
        if self.calls is not None:
            self.calls.append((kind, dt))

    # -- the decomposition -------------------------------------------------------------------
    def decompose(self, nr: int) -> tuple[int, int]:
        """Split ``nr`` rings over the ranks; returns this rank's owned block [s, e)."""
        if nr < MIN_ROWS * self.size:
            raise ConfigError(f"grid.nr={nr} on {self.size} MPI ranks leaves fewer than "
                              f"{MIN_ROWS} rings per rank: use at most {nr // MIN_ROWS} ranks "
                              f"or raise grid.nr")
        self.nr = nr
        self.blocks = split_rows(nr, self.size)
        self._layouts.clear()
        return self.blocks[self.rank]

    # -- reductions --------------------------------------------------------------------------
    def _allreduce(self, x, op):
        t = time.perf_counter()
        out = self.comm.allreduce(x, op=op)
        self.spent("reduce", t)
        return out

    def sum(self, x: float) -> float:
        """An MPI sum: its rounding depends on the rank count (see the module docstring of
        :mod:`gridisc.engine.comm`)."""
        return self._allreduce(x, self.MPI.SUM)

    def max(self, x: float) -> float:
        return self._allreduce(x, self.MPI.MAX)

    def min(self, x: float) -> float:
        return self._allreduce(x, self.MPI.MIN)

    def any(self, flag: bool) -> bool:
        return bool(self._allreduce(bool(flag), self.MPI.LOR))

    def _rows_layout(self, y):
        """(counts, displs, MPI datatype) of an Allgatherv of rows shaped like ``y``'s, made
        once per row shape and dtype: a step's gathers then run no NumPy set-up code (with
        the caches cold after a stretch of work, that code cost more than the message: about
        70 against 20 us a call, measured on 2 ranks here)."""
        key = (y.shape[1:], y.dtype.str)
        lay = self._layouts.get(key)
        if lay is None:
            from mpi4py.util.dtlib import from_numpy_dtype
            per = int(np.prod(y.shape[1:], dtype=np.int64))
            counts = np.array([(e - s) * per for s, e in self.blocks], dtype=np.int64)
            displs = np.array([s * per for s, _ in self.blocks], dtype=np.int64)
            lay = self._layouts[key] = (counts, displs, from_numpy_dtype(y.dtype))
        return lay

    def _own(self, x, axis):
        if axis == 0 and isinstance(x, np.ndarray) and x.flags.c_contiguous:
            return x[self.skip:]           # rows of a C-contiguous array: contiguous
        y = np.moveaxis(np.asarray(x), axis, 0)[self.skip:]
        return np.ascontiguousarray(y)

    def gather_rows(self, x, axis: int = 0):
        """``x`` with this rank's local active rings along ``axis`` (its redundant ring
        first, on all ranks but the first) -> the owned rings of every rank, in global ring
        order, C-contiguous with the axes of ``x``, on every rank."""
        t = time.perf_counter()
        y = self._own(x, axis)
        out = np.empty((self.nr,) + y.shape[1:], dtype=y.dtype)
        counts, displs, mtype = self._rows_layout(y)
        self.comm.Allgatherv(y, (out, (counts, displs), mtype))
        self.spent("reduce", t)
        return out if axis == 0 else np.ascontiguousarray(np.moveaxis(out, 0, axis))

    def gather_rows_into(self, x, out) -> None:
        """:meth:`gather_rows` along axis 0 straight into ``out`` (C-contiguous, the whole
        grid's rings), on every rank: no allocation, no copy after the message."""
        t = time.perf_counter()
        y = self._own(x, 0)
        counts, displs, mtype = self._rows_layout(y)
        self.comm.Allgatherv(y, (out, (counts, displs), mtype))
        self.spent("reduce", t)

    def gather_rows_root(self, x):
        """Like :meth:`gather_rows` along axis 0, but only onto the root (None elsewhere):
        the fields of a snapshot."""
        a = np.asarray(x)           # only its row shape and dtype: no copy of its rows here
        out = np.empty((self.nr,) + a.shape[1:], dtype=a.dtype) if self.root else None
        self.gather_rows_root_into(x, out)
        return out

    def gather_rows_root_into(self, x, out) -> None:
        """:meth:`gather_rows_root` into ``out`` (C-contiguous, the whole grid's rings) on the
        root; ``out`` is not used elsewhere (None is fine). No allocation."""
        t = time.perf_counter()
        y = self._own(x, 0)
        counts, displs, mtype = self._rows_layout(y)
        self.comm.Gatherv(y, (out, (counts, displs), mtype) if self.root else None, root=0)
        self.spent("reduce", t)

    def bcast_array(self, a, root: int = 0) -> None:
        """The root's ``a`` (a C-contiguous array of one shape and dtype on every rank) into
        ``a`` on every rank."""
        t = time.perf_counter()
        self.comm.Bcast(a, root=root)
        self.spent("reduce", t)

    def edge_values(self, inner, outer):
        """``inner`` as the first rank holds it and ``outer`` as the last one does, on every
        rank."""
        return self.comm.bcast(inner, root=0), self.comm.bcast(outer, root=self.size - 1)

    def bcast(self, obj, root: int = 0):
        return self.comm.bcast(obj, root=root)

    def barrier(self) -> None:
        self.comm.Barrier()

    def from_first(self, x):
        """``x`` (a C-contiguous array, of the same shape and dtype on the first and the last
        rank: the last's is the template of what it receives) from the first rank, on the
        last rank (into a buffer kept per shape); None on the others (counted as halo)."""
        t = time.perf_counter()
        out = None
        if self.first:
            self.comm.Send(x, dest=self.size - 1, tag=5)
        elif self.last:
            key = (x.shape, x.dtype.str)
            out = self._edge_bufs.get(key)
            if out is None:
                out = self._edge_bufs[key] = np.empty_like(x)
            self.comm.Recv(out, source=0, tag=5)
        self.spent("halo", t)
        return out

    def agree(self, fn, *args, **kw):
        """``fn(*args, **kw)`` on every rank; if it raised on any, every rank raises the
        error of the lowest such rank (its class and message), so that all stop alike."""
        try:
            result, mine = fn(*args, **kw), None
        except Exception as exc:        # noqa: BLE001 -- re-raised on every rank below
            result, mine = None, exc
        errors = self.comm.allgather(None if mine is None else (type(mine), str(mine)))
        first = next((e for e in errors if e is not None), None)
        if first is None:
            return result
        if mine is not None and (type(mine), str(mine)) == first:
            mine.all_ranks = True          # every rank raises it (gridisc.cli.main)
            raise mine
        cls, msg = first
        try:
            err = cls(msg)
        except Exception:               # noqa: BLE001 -- a class not built from a message
            err = GridiscError(msg)
        err.all_ranks = True
        raise err

    def abort(self, code: int = 1) -> None:
        self.comm.Abort(code)


def local_grid(grid, a0: int, a1: int):
    """The grid of the active rings [a0, a1) (global array indices) with ``ng`` ghost rings on
    each side: the global grid's arrays sliced, so every length, area and volume is the
    serial one bit for bit. ``rmin``, ``rmax`` stay the global edges (the damping zones are
    placed from them); ``nr``, ``n``, ``i0``, ``i1`` are local."""
    ng = grid.ng
    lo, hi = a0 - ng, a1 + ng
    if lo < 0 or hi > grid.n:
        raise ValueError(f"local grid [{a0}, {a1}) needs ghost rings outside the grid")
    lg = copy.copy(grid)
    cells, faces = slice(lo, hi), slice(lo, hi + 1)
    for name in ("r_c", "dr_c", "dr_f", "vol_c", "vol_f"):
        setattr(lg, name, getattr(grid, name)[cells].copy())
    for name in ("r_f", "area_f"):
        setattr(lg, name, getattr(grid, name)[faces].copy())
    lg.h_c = lg.r_c if grid.h_c is grid.r_c else grid.h_c[cells].copy()
    lg.h_f = lg.r_f if grid.h_f is grid.r_f else grid.h_f[faces].copy()
    if hasattr(grid, "vy0_c"):      # the sheet's background shear flow, at centres and faces
        lg.vy0_c, lg.vy0_f = grid.vy0_c[cells].copy(), grid.vy0_f[faces].copy()
    lg.nr = a1 - a0
    lg.n = hi - lo
    lg.i0, lg.i1 = ng, ng + lg.nr
    lg.active = slice(lg.i0, lg.i1)
    lg.face0 = grid.face0 - grid.i0 + lg.i0
    lg.offset = lo            # global array index of local row 0
    lg.global_grid = grid
    return lg


class HaloBoundaries:
    """One boundary pass on a rank: the physical conditions of :class:`RadialBoundaries` on
    the sides the rank holds (inner on the first, outer on the last), then the ghost rings
    exchanged with the neighbours (module docstring)."""

    def __init__(self, bc, comm: MPIComm, lgrid):
        self.bc, self.comm, self.grid = bc, comm, lgrid
        ng, i0, i1, n = lgrid.ng, lgrid.i0, lgrid.i1, lgrid.n
        self.below = None if comm.first else comm.rank - 1
        self.above = None if comm.last else comm.rank + 1
        # the shearing sheet: the first rank's lower ghosts are the last rank's last ng active
        # rows remapped, and the last's upper ghosts the first's first ng (module docstring)
        self.time_dependent = bc.time_dependent
        self.shearing = bc.inner == bc.outer == "shearing"
        if self.shearing:
            if i1 - i0 < ng:
                raise ConfigError(f"the shearing sheet on {comm.size} MPI ranks: each edge "
                                  f"rank needs at least {ng} active rows")
            self.pair = comm.size - 1 if comm.first else (0 if comm.last else None)
            self.send_pair = slice(i0, i0 + ng) if comm.first else slice(i1 - ng, i1)
            self._pair_bufs: dict[int, np.ndarray] = {}    # received rows, by field count
            self._flux = np.empty(lgrid.nphi + 1)          # the remap's scratch row
        self.recv_lo = slice(0, i0 + 1)              # ghosts and the redundant ring
        self.recv_hi = slice(i1, n)
        self.send_up = slice(i1 - ng - 1, i1)         # the last ng + 1 owned rings
        self.send_down = slice(i0 + 1, i0 + 1 + ng)   # the first ng owned rings
        self._types_cache: dict = {}

    @property
    def inner(self):
        return self.bc.inner

    @property
    def outer(self):
        return self.bc.outer

    def hold(self, fields) -> None:
        self.bc.hold(fields)

    def _types(self, arrays):
        """The four messages of an exchange of ``arrays`` as MPI datatypes over their own
        memory (absolute addresses: one block of rows per array, sent from and received into
        the fields themselves, with ``MPI.BOTTOM``): send up, send down, receive below,
        receive above, and on the shearing sheet's edge ranks the rows sent to the other
        edge rank. Made once per set of arrays (the run's fields are the same arrays for
        the whole run) and kept with references to them, so an address cannot be reused."""
        key = tuple(id(a) for a in arrays)
        got = self._types_cache.get(key)
        if got is not None and all(x is y for x, y in zip(got[0], arrays)):
            return got[1]
        MPI = self.comm.MPI
        for a in arrays:
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise GridiscError("the ghost exchange needs C-contiguous float64 fields")
        types = []
        layouts = [self.send_up, self.send_down, self.recv_lo, self.recv_hi]
        if self.shearing and self.pair is not None:
            layouts.append(self.send_pair)
        for rows in layouts:
            lengths = [(rows.stop - rows.start) * a.shape[1] for a in arrays]
            where = [MPI.Get_address(a[rows.start:]) for a in arrays]
            t = MPI.DOUBLE.Create_hindexed(lengths, where)
            t.Commit()
            types.append(t)
        if got is not None:
            for t in got[1]:
                t.Free()
        self._types_cache[key] = (list(arrays), types)
        return types

    def apply(self, fields: dict[str, np.ndarray]) -> None:
        bc, comm = self.bc, self.comm
        if self.shearing:
            self.exchange(fields, pair=True)
            return
        if comm.first:
            for name, a in fields.items():
                bc._side(name, a, "inner", bc.inner)
        if comm.last:
            for name, a in fields.items():
                bc._side(name, a, "outer", bc.outer)
        self.exchange(fields)

    def exchange(self, fields: dict[str, np.ndarray], pair: bool = False) -> None:
        """The ghost rings (and the redundant ring) from the neighbours, no physical side:
        also between two source operators (:class:`gridisc.engine.integrator.Integrator`),
        where the serial run's rings there are fresh but a rank's ghosts would not be.
        Non-blocking, one message each way per neighbour holding every field's rings, sent
        from and received into the fields themselves (:meth:`_types`: no packing in Python;
        with the caches cold after a stretch of work, the 32 row copies of an 8-field
        exchange cost more than its messages). With ``pair`` (the shearing sheet's pass),
        also the shearing-periodic x ghosts of the first and the last rank: each sends the
        other its ng edge rows, received into a buffer and remapped into the ghosts as the
        serial pass does (:func:`gridisc.mesh.shearing.shift_row`)."""
        comm = self.comm
        t = time.perf_counter()
        arrays = list(fields.values())
        up, down, lo, hi, *edge = self._types(arrays)
        c, bottom, reqs = comm.comm, comm.MPI.BOTTOM, []
        if self.below is not None:
            reqs.append(c.Irecv((bottom, 1, lo), source=self.below, tag=1))
        if self.above is not None:
            reqs.append(c.Irecv((bottom, 1, hi), source=self.above, tag=2))
            reqs.append(c.Isend((bottom, 1, up), dest=self.above, tag=1))
        if self.below is not None:
            reqs.append(c.Isend((bottom, 1, down), dest=self.below, tag=2))
        got = None
        if pair and self.pair is not None:
            k = len(arrays)
            got = self._pair_bufs.get(k)
            if got is None:
                got = self._pair_bufs[k] = np.empty((k, self.grid.ng, self.grid.nphi))
            tag = 3 if comm.first else 4           # first -> last: 4; last -> first: 3
            reqs.append(c.Irecv(got, source=self.pair, tag=tag))
            reqs.append(c.Isend((bottom, 1, edge[0]), dest=self.pair, tag=7 - tag))
        comm.MPI.Request.Waitall(reqs)
        if got is not None:
            self._remap(arrays, got)
        comm.spent("halo", t)

    def _remap(self, arrays, got) -> None:
        """The shearing-periodic ghosts from the other edge rank's rows ``got`` (k, ng, nphi),
        at the clock's time: on the first rank a[i0 - ng + m] = shift(got[m], +s), on the
        last a[i1 + m] = shift(got[m], -s) (the serial fill_shearing_ghosts' rows)."""
        from gridisc.mesh.shearing import boundary_shift, shift_row_into
        g, comm = self.grid, self.comm
        s = boundary_shift(g.shear, g.lx, g.ly, self.bc.clock.t_shift) / g.dphi
        ng = g.ng
        for a, rows in zip(arrays, got):
            for m in range(ng):
                if comm.first:
                    shift_row_into(rows[m], s, 0.0, a[g.i0 - ng + m], self._flux)
                if comm.last:
                    shift_row_into(rows[m], -s, 0.0, a[g.i1 + m], self._flux)
