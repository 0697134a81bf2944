"""The ZEUS/FARGO solver on many MPI ranks: each rank steps its block of rings
(:mod:`gridisc.engine.mpi`) with the serial operators and kernels, and everything global is
gathered in ring order, so that the run's bits do not depend on the number of ranks.

What differs from :class:`~gridisc.engine.zeus.ZeusSolver`:

- the grid, state and operators are a rank's (``lgrid``; ``grid`` stays the whole grid, for
  the outputs and the restarts); the initial state is computed on the whole grid (the same
  seeded noise) and cut;
- a boundary pass is :class:`~gridisc.engine.mpi.HaloBoundaries`;
- the time step (:class:`DecomposedTimestep`) gathers every ring's rate and takes the first
  largest, as the serial argmax does; an unphysical cell raises the same error on every
  rank (the message made by the rank that holds the cell);
- snapshots, the scene's analysis and the initial check see the whole state, gathered onto
  the root (rank 0); other ranks get None from :meth:`solution`.

- the self-gravity runs through the slab transpose (:mod:`gridisc.gravity.slab`), its FFT
  plans made on the root first (:class:`~gridisc.gravity.slab.RankFFTProvider`);
- a scene's own history quantities (written for the whole grid) are computed on every rank
  from the fields of the whole state they read, gathered with their ghost rings once per
  history row (:class:`WholeState`).

The shearing sheet runs decomposed in x: its shearing-periodic ghosts pair the first rank
with the last (:class:`~gridisc.engine.mpi.HaloBoundaries`), and so does the flux through
its x faces (``transport_r``, :meth:`~gridisc.engine.mpi.MPIComm.from_first`). Its
self-gravity gathers the box's Sigma onto the root, which solves the whole field and
broadcasts Phi (:mod:`gridisc.physics.sheet_gravity`, "On MPI ranks"): the serial bits, not
divided.

Not decomposed yet (refused on more than one rank with a ConfigError naming the piece): the
reference solvers and ``run.regrid``.
"""
from __future__ import annotations

import math
import types
from collections.abc import Mapping

import numpy as np

from gridisc.engine.comm import world
from gridisc.engine.integrator import LIMITERS, Timestep, _bad_message
from gridisc.engine.mpi import HaloBoundaries, local_grid
from gridisc.engine.zeus import ZeusSolver
from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.mesh.state import State


def check_decomposable(cfg, problem, size: int) -> None:
    """A ConfigError naming what is not decomposed yet, for a run on ``size`` > 1 ranks."""
    where = f"on {size} MPI ranks"
    if cfg.run.solver != "zeus":
        raise ConfigError(f"run.solver={cfg.run.solver} runs on one process only, not {where}: "
                          f"launch it without mpiexec")
    if cfg.run.regrid > 1:
        raise ConfigError(f"run.regrid={cfg.run.regrid} {where}: the prolongation is not "
                          f"decomposed yet: regrid on one process, then continue on many")


class DecomposedTimestep(Timestep):
    """:class:`~gridisc.engine.integrator.Timestep` over ranks: each rank's rings' rates, then
    the gathered rings of the whole grid, reduced as the serial code does."""

    def __init__(self, grid, eos, cfl, operators, comm):
        super().__init__(grid, eos, cfl, operators, comm)
        self.line = False
        self._local = self._gathered = None     # the rows sent and gathered (first step)
        self._scalar_rows = None                # the scalar max_dt rows (first step)
        self._scalar_min: list[float] = []      # their global minima, this step
        n = grid.n
        if not (self.two_d or self.row_ops):        # the squared rates: see rate_rows
            from gridisc.kernels.rate_rows import compute_rate_radial_sq_rows
            self._sq_rows = compute_rate_radial_sq_rows
            self.rate_row = np.zeros(n)
            self.which_row = np.zeros(n, dtype=np.int64)
            self.bad_row = np.full(n, -1, dtype=np.int64)

    def _local_rows(self, state) -> np.ndarray:
        g = self.grid
        if self.two_d or self.row_ops:
            self._fill_rate_rows(state)
        else:
            self._sq_rows(state["sigma"], state["e"], state["vr"], g.dr_c, self.eos.gamma,
                          self.q2, self.use_adv, self.use_av, g.i0, g.i1, self.rate_row,
                          self.which_row, self.bad_row)
        rows = [self.rate_row, self.which_row, self.bad_row]
        for op in self.row_ops:
            row = self.op_rows[op.name]
            row[...] = 0.0
            op.inv_dt2_rows(state, row)
            rows.append(row)
        # each scalar max_dt in a row of its own (this rank's value on its first owned ring,
        # +inf on the others; not on the redundant ring, which the gather leaves out): its
        # minimum over the gathered rings is the global one, without a reduction of its own
        # (a minimum is exact in any order)
        if self._scalar_rows is None:
            self._scalar_rows = [np.full(g.n, math.inf) for _ in self.scalar_ops]
        for row, op in zip(self._scalar_rows, self.scalar_ops):
            row[g.i0 + self.comm.skip] = float(op.max_dt(state))
            rows.append(row)
        a = slice(g.i0, g.i1)
        if self._gathered is None:      # kept for the run: no allocation in the step
            k = len(rows)
            self._local = np.empty((g.i1 - g.i0, k))
            self._gathered = np.empty((self.comm.nr, k))
        for m, r in enumerate(rows):    # ring-major, as gather_rows_into sends rings
            self._local[:, m] = r[a]
        return self._local

    def __call__(self, state, t: float, step: int) -> tuple[float, str]:
        self.comm.gather_rows_into(self._local_rows(state), self._gathered)
        rows = self._gathered.T         # one row per quantity, over the whole grid's rings
        first = 3 + len(self.row_ops)
        self._scalar_min = [float(np.min(rows[first + m])) for m in range(len(self.scalar_ops))]
        rate_g = rows[0]
        which_g = rows[1].astype(np.int64)
        bad_g = rows[2].astype(np.int64)
        bad = np.flatnonzero(bad_g >= 0)
        if bad.size:
            i = int(bad[0])
            raise PhysicalStateError(self._message(state, i, int(bad_g[i]), t, step))
        if self.row_ops:
            tot = np.multiply(rate_g, rate_g)
            for m in range(len(self.row_ops)):
                tot += rows[3 + m]
            k = int(np.argmax(tot))
            rate = math.sqrt(float(tot[k]))
            which, best = LIMITERS[int(which_g[k])], rate_g[k] ** 2
            for m, op in enumerate(self.row_ops):
                if rows[3 + m][k] > best:
                    which, best = op.name, rows[3 + m][k]
        else:
            k = int(np.argmax(rate_g))
            rate = float(rate_g[k]) if self.two_d else math.sqrt(float(rate_g[k]))
            which = LIMITERS[int(which_g[k])]
        return self._finish(rate, which, state, t, step)

    def _scalar_dt(self, m: int, op, state) -> float:
        return self._scalar_min[m]          # gathered with the rates (_local_rows)

    def _message(self, state, i: int, j: int, t: float, step: int) -> str:
        """The serial message for the bad cell (global active ring i), made by its rank."""
        comm, g = self.comm, self.grid
        owner = next(k for k, (s, e) in enumerate(comm.blocks) if s <= i < e)
        msg = None
        if comm.rank == owner:
            s, _ = comm.blocks[owner]
            local = g.i0 + comm.skip + (i - s)
            where = types.SimpleNamespace(i0=local - i, r_c=g.r_c)  # ir = i, r = r_c[local]
            msg = _bad_message(state, where, local, j, t, step)
        return comm.bcast(msg, root=owner)


class WholeState(Mapping):
    """The state of the whole grid as a scene's history function reads it: a field is
    gathered (onto every rank) when it is first read. Every rank runs the same function on
    the same gathered numbers, so every rank reads the same fields in the same order and the
    gathers match."""

    def __init__(self, solver):
        self._solver, self._fields = solver, {}

    def __getitem__(self, k: str) -> np.ndarray:
        if k not in self._fields:
            if k not in self._solver.state:
                raise KeyError(k)
            self._fields[k] = self._solver._whole_field(k)
        return self._fields[k]

    def __contains__(self, k) -> bool:
        return k in self._solver.state

    def __iter__(self):
        return iter(self._solver.state)

    def active(self, name: str) -> np.ndarray:
        return self[name][self._solver.grid.active]

    def __len__(self) -> int:
        return len(self._solver.state)


class DecomposedZeusSolver(ZeusSolver):
    """:class:`ZeusSolver` on a rank's block of rings (the module docstring)."""
    _timestep_class = DecomposedTimestep

    def _communicator(self, cfg):
        return world()

    def _fft_provider(self, cfg):
        from gridisc.gravity.slab import RankLazyFFT
        return RankLazyFFT(cfg.run.threads, self.comm)

    def _local_grid(self, grid):
        comm = self.comm
        s, e = comm.decompose(grid.nr)
        self._block = (s, e)
        return local_grid(grid, grid.i0 + s - comm.skip, grid.i0 + e)

    def _local_fields(self, init: dict) -> dict:
        lg = self.lgrid
        rows = slice(lg.offset, lg.offset + lg.n)
        return {k: np.ascontiguousarray(a[rows]) for k, a in init.items()}

    def _exchange(self, boundaries):
        return HaloBoundaries(boundaries, self.comm, self.lgrid)

    # -- the scene's history quantities, on the whole state --------------------------------
    def _history_quantities(self, problem, params) -> dict:
        out = super()._history_quantities(problem, params)
        for key, fn in problem.history.items():
            out[key] = (lambda fn=fn: self._on_whole_state(fn, params))
        return out

    def diagnostics(self) -> dict[str, float]:
        self._whole = WholeState(self)       # each field gathered at most once per row
        try:
            return super().diagnostics()
        finally:
            self._whole = None

    def _on_whole_state(self, fn, params):
        """``fn(grid, state, eos, params)`` of a scene's history on the whole ghost-inclusive
        state, as the serial run computes it: on every rank, with the fields it reads
        gathered onto every rank, so that every rank gets the same value without a
        broadcast."""
        return fn(self.grid, self._whole, self.eos, params)

    def _whole_field(self, k: str) -> np.ndarray:
        """Field ``k`` on the whole grid, ghost rings included (the first rank's inner ones,
        the last rank's outer ones and the outer face of ``vr``), on every rank."""
        comm, lg, g = self.comm, self.lgrid, self.grid
        a = self.state[k]
        bufs = self.__dict__.setdefault("_whole_bufs", {})     # kept: no page faults a row
        if k not in bufs:
            bufs[k] = np.empty((g.n,) + a.shape[1:], dtype=a.dtype)
        w = bufs[k]
        comm.gather_rows_into(a[lg.active], w[g.i0:g.i1])
        w[:g.i0], w[g.i1:] = comm.edge_values(a[:lg.i0].copy() if comm.first else None,
                                              a[lg.i1:].copy() if comm.last else None)
        return w

    # -- the whole state, on the root ----------------------------------------------------------
    def _gathered(self, names) -> State | None:
        """The fields ``names`` on the whole grid, on the root (None elsewhere): the active
        rings gathered, and the outer boundary face of ``vr`` (the last rank's)."""
        comm, lg, s = self.comm, self.lgrid, self.state
        out = State(self.grid, [], s.specs) if comm.root else None
        for k in names:
            whole = comm.gather_rows_root(s[k][lg.active])
            if out is not None:
                a = np.zeros((self.grid.n, self.grid.nphi))
                a[self.grid.active] = whole
                out[k] = a
        if "vr" in names:
            _, edge = comm.edge_values(None, s["vr"][lg.i1].copy() if comm.last else None)
            if out is not None:
                out["vr"][self.grid.i1] = edge
        return out

    def fields(self):
        """The saved fields of the whole grid on the root; elsewhere zero-stride stand-ins of
        the same shape (their ``nbytes`` is the field's: the output plan checks them)."""
        out = {}
        shape = (self.grid.nr, self.grid.nphi)
        for k, (a, centring, attrs) in super().fields().items():
            whole = self.comm.gather_rows_root(a)
            out[k] = (whole if whole is not None else np.broadcast_to(0.0, shape),
                      centring, attrs)
        return out

    def solution(self, t: float):
        """The whole state's :class:`Solution` on the root, None on the other ranks."""
        s = self._gathered(list(self.state))
        if s is None:
            return None
        return self._solution_of(t, self.grid, s)

    def load_fields(self, fields) -> None:
        s, e = self._block
        lg, ev = self.lgrid, self.state.evolved
        for k, a in fields.items():
            if k in ev:
                self.state[k][lg.active] = np.asarray(a)[s - self.comm.skip:e]
        self.boundaries.apply(ev)

    def check_initial(self) -> None:
        from gridisc.engine.initial import check_fields
        whole = self._gathered(list(self.state.evolved))
        self.comm.agree(lambda: whole is not None and check_fields(whole, self.grid))
        self.check(0.0, 0)
