"""self_gravity on MPI ranks: the padded convolution of :mod:`gridisc.gravity.field` through a
slab transpose (issue 26, item 3). Imported only on more than one rank.

The serial convolution (:class:`~gridisc.gravity.convolution.PaddedConvolution`) runs in
three stages: an r2c along phi of each row block of S_r, the column blocks (for B azimuthal
wavenumbers at a time, all radii: the c2c along the padded radial axis, the two kernel
products, two inverse c2c, the output maps), and a c2r along phi of each row block of the two
outputs. Only the middle stage needs all radii. On N ranks, rank k owns the rings [s_k, e_k)
(:func:`gridisc.engine.mpi.split_rows`) and a contiguous run of the serial column blocks, the
wavenumbers [c_k, c_{k+1}) (as even in width as the blocks allow), and one step is

1. the r2c of the serial row blocks that hold owned rings (the owned rows filled, the others
   zero), so each owned row's spectrum is the serial row's;
2. one ``Alltoallv``: rank k sends the spectra of its rings at the wavenumbers of rank q to q,
   and receives all radii of its own wavenumbers;
3. its column blocks, the serial ones with the serial plans;
4. one ``Alltoallv`` back: the output rows each rank's local grid holds (its rings, the
   redundant ring, the ghost rings that are active rings of the whole grid, and for g_r the
   faces), at every wavenumber;
5. the c2r of the serial row blocks that hold those output rows, stored as the serial
   :meth:`~gridisc.gravity.field.SelfGravityField.compute` stores them (and the ring
   torques); the rows that are ghost rows of the whole grid get what the serial ones get.

Every number passes through the same transforms (the same FFTW plan shapes: row blocks of the
serial grid of blocks, the serial column blocks) and the same kernels as in the serial run,
so the field on N ranks is the serial field bit for bit, as long as the ranks' FFTW plans are
the serial process's: on ranks every plan is made on the root first and its wisdom handed
to the others (:class:`RankFFTProvider`). The transposes move complex numbers only: per
step, each rank sends about ``16 nr m (N - 1) / N^2`` bytes in the forward all-to-all (one
spectrum) and twice that, plus a few extra output rows, back (two outputs), m = nphi/2 + 1
(complex64 in ``precision=single``: half); :meth:`SlabField.bytes_per_step`.

**On one node** (every rank in one shared-memory domain, ``MPI_COMM_TYPE_SHARED``; the
default ``GRIDISC_TRANSPOSE=auto``) the three spectra the stages pass on (the convolution's
heads) live in one MPI-3 shared-memory window instead (:class:`NodeHeads`): each rank's r2c
writes its rows of every wavenumber into the window, its column blocks read all rows of its
wavenumbers from it and write the outputs there, and its c2r reads its rows back, so each
transpose is a barrier, not a message. The FFTW plans are the serial ones, executed in place
on the window; a row block that holds rows of two ranks runs on a private copy at the same
offset (``update_arrays``: the same plan, so the same bits), an r2c block copying its own rows
into the window afterwards, a c2r block (it destroys its input) copying the rows the rank
needs out of the window first; the rank that owns a c2r block's first row runs it in place.
Four barriers order a field: before the r2c (the previous field's c2r are done on every rank),
after it, after the column blocks, and after the c2r copies (before any in-place c2r destroys
rows another rank copies). ``GRIDISC_TRANSPOSE=messages`` forces the all-to-alls (the path of
ranks on several nodes); ``shared`` refuses to run without the window.

The axisymmetric mode (1D transforms of the ring means) gathers Sigma on every rank and runs
the serial code. The diagnostics (:meth:`energy`, the axisymmetric field) gather Sigma too.
"""
from __future__ import annotations

import os
import time

import numpy as np

from gridisc.errors import ConfigError, GridiscError
from gridisc.gravity.convolution import PaddedConvolution
from gridisc.gravity.fft import FFTProvider
from gridisc.gravity.field import SelfGravityField, _acc_args
from gridisc.gravity.lazy import LazyFFT
from gridisc.kernels import self_gravity as K


#: how the slab transpose moves the spectra: auto (a shared-memory window when every rank is
#: on one node, else all-to-all messages), shared (the window, or refuse) or messages
TRANSPOSE_ENV = "GRIDISC_TRANSPOSE"
TRANSPOSES = ("auto", "shared", "messages")


def transpose_mode() -> str:
    """The transpose asked for in the environment (``GRIDISC_TRANSPOSE``, default auto)."""
    mode = os.environ.get(TRANSPOSE_ENV, "").strip().lower() or "auto"
    if mode not in TRANSPOSES:
        raise ConfigError(f"{TRANSPOSE_ENV}={mode!r} is not one of {', '.join(TRANSPOSES)}")
    return mode


class NodeHeads:
    """Zeroed arrays carved, in the order asked, out of one MPI-3 shared-memory window of all
    the ranks (one node): the convolution's heads (module docstring). Each piece starts on a
    64-byte boundary of the window, whose base is 64-byte aligned in every process (checked
    by :func:`node_heads`), so every row block sits at the alignment it has in a serial
    run's heads and the serial FFTW plans run on it."""
    ALIGN = 64

    def __init__(self, comm, node, shapes, dtype):
        self.node = node
        self.dtype = np.dtype(dtype)
        a = self.ALIGN
        sizes = [-(-int(np.prod(sh)) * self.dtype.itemsize // a) * a for sh in shapes]
        self.nbytes = sum(sizes)
        self.win = comm.MPI.Win.Allocate_shared(self.nbytes + a if node.Get_rank() == 0 else 0,
                                                1, comm=node)
        buf, _ = self.win.Shared_query(0)
        self.raw = np.frombuffer(buf, np.uint8)
        # a passive epoch for the run, so that Win_sync orders each rank's loads and stores
        # against the barriers (MPI's unified memory model); on x86 it costs nothing
        self.win.Lock_all(comm.MPI.MODE_NOCHECK)
        self.offset = (-self.raw.ctypes.data) % a      # rank 0's: every rank must agree
        self._pos = 0

    def aligned_with(self, offset: int) -> bool:
        return (self.raw.ctypes.data + offset) % self.ALIGN == 0

    def __call__(self, shape, dtype) -> np.ndarray:
        dt = np.dtype(dtype)
        if dt != self.dtype:
            raise ValueError(f"NodeHeads holds {self.dtype}, asked for {dt}")
        n = int(np.prod(shape)) * dt.itemsize
        lo = self.offset + self._pos
        if self._pos + n > self.nbytes:
            raise ValueError("NodeHeads: more asked than the window holds")
        out = self.raw[lo:lo + n].view(dt).reshape(shape)
        out[...] = 0
        self._pos += -(-n // self.ALIGN) * self.ALIGN
        return out

    def barrier(self) -> None:
        """Every rank's writes to the window before it visible to every rank after it."""
        self.win.Sync()
        self.node.Barrier()
        self.win.Sync()

    def free(self) -> None:
        """End the epoch and free the window and its communicator (collective)."""
        self.win.Unlock_all()
        self.win.Free()
        self.node.Free()


def node_heads(comm, shapes, dtype) -> NodeHeads | None:
    """A :class:`NodeHeads` window for the heads ``shapes`` (collective), or None where the
    ranks span several nodes or ``GRIDISC_TRANSPOSE=messages`` (``shared`` refuses then)."""
    def read():                 # rank 0's word: the environment may differ between nodes
        mode, err = None, None
        if comm.root:
            try:
                mode = transpose_mode()
            except ConfigError as exc:
                err = str(exc)
        mode, err = comm.comm.bcast((mode, err), root=0)
        if err:
            raise ConfigError(err)
        return mode
    mode = comm.agree(read)
    if mode == "messages":
        return None
    MPI = comm.MPI
    node = comm.comm.Split_type(MPI.COMM_TYPE_SHARED)
    if node.Get_size() != comm.size:          # the same answer on every rank: no node holds all
        node.Free()
        if mode == "shared":
            raise ConfigError(f"{TRANSPOSE_ENV}=shared: the {comm.size} MPI ranks are not all on "
                              "one node (use auto or messages)")
        return None
    heads = NodeHeads(comm, node, shapes, dtype)
    off = comm.comm.bcast(heads.offset, root=0)
    if not comm.comm.allreduce(heads.aligned_with(off), op=MPI.LAND):
        heads.free()
        if mode == "shared":
            raise ConfigError(f"{TRANSPOSE_ENV}=shared: the shared window is not aligned "
                              "alike in every rank")
        return None
    heads.offset = off
    return heads


def column_split(blocks, size: int) -> list[tuple[int, int]]:
    """The serial column blocks [(c0, width)] shared out to ``size`` ranks in contiguous runs,
    balanced by width: rank k takes the blocks whose middle wavenumber c0 + width / 2 lies in
    [k m / size, (k + 1) m / size). Returns the block index range [b0, b1) of each rank."""
    m = sum(w for _, w in blocks)
    out, b = [], 0
    for k in range(size):
        hi = (k + 1) * m / size
        b0 = b
        while b < len(blocks) and (k == size - 1 or blocks[b][0] + blocks[b][1] / 2 < hi):
            b += 1
        out.append((b0, b))
    return out


def local_layout(blocks, ng: int, i0: int):
    """(offset, n) of each rank's local grid (global array index of its row 0, its rows), as
    :func:`gridisc.engine.mpi.local_grid` makes them from the owned blocks."""
    out = []
    for k, (s, e) in enumerate(blocks):
        skip = 0 if k == 0 else 1
        lo, hi = i0 + s - skip - ng, i0 + e + ng
        out.append((lo, hi - lo))
    return out


class SlabField(SelfGravityField):
    """:class:`SelfGravityField` of a rank's rings (module docstring): built on the whole
    grid (plans, kernel spectra, output maps are the serial ones); :meth:`compute` and
    :meth:`compute_centres` take and fill the arrays of the rank's local grid ``lgrid``."""

    def __init__(self, grid, params, fft, comm, lgrid):
        self.comm, self.lgrid = comm, lgrid     # before the convolution is made (its heads)
        super().__init__(grid, params, fft)
        self.off, self.n_loc = lgrid.offset, lgrid.n
        self.own = comm.blocks[comm.rank]
        self._sig_g = np.zeros((grid.n, grid.nphi))       # gathered Sigma (diagnostics)
        self._torque_w = lgrid.r_c * lgrid.vol_c * lgrid.dphi
        self._zero_row = np.zeros((1, lgrid.nphi))
        if self.full:
            if self._pr.backend != "pyfftw":
                raise ConfigError("self-gravity on MPI ranks needs pyfftw (the slab transpose "
                                  "runs the serial FFTW plans): pip install pyfftw")
            self._setup()

    def _convolution_options(self) -> dict:
        return {"shared": self.comm}

    # -- the layout of the two transposes ------------------------------------------------------
    def _setup(self) -> None:
        comm, conv, g = self.comm, self._pr, self.grid
        size, me = comm.size, comm.rank
        self.MPI = comm.MPI
        from mpi4py.util.dtlib import from_numpy_dtype
        self._mpi_type = from_numpy_dtype(np.dtype(conv.cdtype))
        blocks = conv._col_blocks
        split = column_split(blocks, size)
        self.cols = []                                    # [c0, c1) of each rank
        for b0, b1 in split:
            c0 = blocks[b0][0] if b1 > b0 else 0
            self.cols.append((c0, c0 + sum(w for _, w in blocks[b0:b1])))
        conv._cols_run = blocks[split[me][0]:split[me][1]]
        self.rows = comm.blocks                           # owned rings of each rank
        layout = local_layout(self.rows, g.ng, g.i0)
        nr = g.nr
        # output rows each rank stores: faces (g_r, nr + 1 rows) and cells (g_phi, nr rows)
        # whose global array index i0 + f lies in its local grid; centres: its active rings
        self.faces, self.centres = [], []
        for k, (lo, n) in enumerate(layout):
            a = max(0, lo - g.i0)
            self.faces.append(((a, min(nr, lo + n - 1 - g.i0) + 1),
                               (a, min(nr - 1, lo + n - 1 - g.i0) + 1)))
            s, e = self.rows[k]
            act = (s - (0 if k == 0 else 1), e)
            self.centres.append((act, act))
        s, e = self.own
        self._r2c_mine = [b for b, (r0, r1, _, _) in enumerate(conv._r2c) if r0 < e and r1 > s]
        self._fwd = self._forward_counts()
        self._inv = {"faces": self._inverse_counts(self.faces),
                     "centres": self._inverse_counts(self.centres)}
        self.heads = getattr(conv, "node_heads", None)
        if self.heads is not None:
            self._setup_shared()

    def _setup_shared(self) -> None:
        """The heads are in the node's window (module docstring): the row blocks this rank
        runs on private arrays (each its own, 64-byte aligned: the serial plan pointed at
        it), and the rows it copies between them and the window."""
        import pyfftw
        conv, me = self._pr, self.comm.rank
        s, e = self.own

        def private(rows):
            out = pyfftw.empty_aligned((rows, conv.m), conv.cdtype, n=NodeHeads.ALIGN)
            out[...] = 0
            return out
        # r2c blocks that hold another rank's rings: into a private array, own rows copied
        self._r2c_copy = []                 # (block's private array, r0, a, z)
        for b in self._r2c_mine:
            r0, r1, buf, r2c = conv._r2c[b]
            if r0 < s or r1 > e:
                pb = private(r1 - r0)
                r2c.__self__.update_arrays(buf, pb)
                self._r2c_copy.append((pb, r0, max(r0, s), min(r1, e)))
        # c2r blocks: in place on the window by the rank that owns their first row, from a
        # private copy of the rows it needs by every other rank that needs some
        owner = np.zeros(self.nr + 1, np.int64)
        for k, (ks, ke) in enumerate(self.rows):
            owner[ks:ke] = k
        owner[self.nr] = self.comm.size - 1
        needs = (("faces", self.faces[me]), ("centres", self.centres[me]))
        self._c2r_copy = {key: [] for key, _ in needs}   # (which, private, f0, a, z)
        for which, blocks in enumerate(conv._c2r):
            for f0, f1, buf, c2r in blocks:
                if owner[f0] == me:
                    continue
                rows = [(key, max(f0, nd[which][0]), min(f1, nd[which][1])) for key, nd in needs]
                rows = [(key, lo, hi) for key, lo, hi in rows if lo < hi]
                if not rows:
                    continue
                pb = private(f1 - f0)
                c2r.__self__.update_arrays(pb, buf)
                for key, lo, hi in rows:
                    self._c2r_copy[key].append((which, pb, f0, lo, hi))

    def _barrier(self) -> None:
        t0 = time.perf_counter()
        self.heads.barrier()
        self.comm.spent("transpose", t0)

    def _buffers(self, send, recv):
        cdt = self._pr.cdtype
        sc, rc = np.array(send, np.int64), np.array(recv, np.int64)
        sd = np.concatenate([[0], np.cumsum(sc)[:-1]]).astype(np.int64)
        rd = np.concatenate([[0], np.cumsum(rc)[:-1]]).astype(np.int64)
        return (np.empty(int(sc.sum()), cdt), sc, sd), (np.empty(int(rc.sum()), cdt), rc, rd)

    def _forward_counts(self):
        me = self.comm.rank
        s, e = self.own
        c0, c1 = self.cols[me]
        send = [0 if q == me else (e - s) * (b - a) for q, (a, b) in enumerate(self.cols)]
        recv = [0 if p == me else (b - a) * (c1 - c0) for p, (a, b) in enumerate(self.rows)]
        return self._buffers(send, recv)

    def _inverse_counts(self, need):
        me = self.comm.rank
        c0, c1 = self.cols[me]
        mine = sum(b - a for a, b in need[me])
        send = [0 if p == me else sum(b - a for a, b in need[p]) * (c1 - c0)
                for p in range(self.comm.size)]
        recv = [0 if q == me else mine * (b - a) for q, (a, b) in enumerate(self.cols)]
        return self._buffers(send, recv)

    def bytes_per_step(self) -> tuple[int, int]:
        """(forward, inverse) bytes this rank sends in the two all-to-alls of one step
        (full mode; it receives as many, summed over the ranks)."""
        item = np.dtype(self._pr.cdtype).itemsize
        return item * self._fwd[0][0].size, item * self._inv["faces"][0][0].size

    def _alltoall(self, bufs) -> None:
        (sbuf, sc, sd), (rbuf, rc, rd) = bufs
        self.comm.comm.Alltoallv([sbuf, sc, sd, self._mpi_type], [rbuf, rc, rd, self._mpi_type])

    def _transpose_forward(self) -> None:
        """Owned rows at the others' wavenumbers out; all rows of this rank's in."""
        t0 = time.perf_counter()
        head, me = self._pr.head, self.comm.rank
        s, e = self.own
        (sbuf, sc, sd), (rbuf, rc, rd) = self._fwd
        for q, (a, b) in enumerate(self.cols):
            if sc[q]:
                sbuf[sd[q]:sd[q] + sc[q]].reshape(e - s, b - a)[...] = head[s:e, a:b]
        self._alltoall(self._fwd)
        c0, c1 = self.cols[me]
        for p, (a, b) in enumerate(self.rows):
            if rc[p]:
                head[a:b, c0:c1] = rbuf[rd[p]:rd[p] + rc[p]].reshape(b - a, c1 - c0)
        self.comm.spent("transpose", t0)

    def _transpose_inverse(self, need) -> None:
        """The output rows each rank stores, at this rank's wavenumbers, out; this rank's
        rows at every wavenumber in."""
        t0 = time.perf_counter()
        conv, me = self._pr, self.comm.rank
        heads = (conv.head0, conv.head1)
        bufs = self._inv["faces" if need is self.faces else "centres"]
        (sbuf, sc, sd), (rbuf, rc, rd) = bufs
        c0, c1 = self.cols[me]
        w = c1 - c0
        for p in range(self.comm.size):
            if sc[p]:
                d = sd[p]
                for h, (a, b) in zip(heads, need[p]):
                    sbuf[d:d + (b - a) * w].reshape(b - a, w)[...] = h[a:b, c0:c1]
                    d += (b - a) * w
        self._alltoall(bufs)
        for q, (qa, qb) in enumerate(self.cols):
            if rc[q]:
                d, wq = rd[q], qb - qa
                for h, (a, b) in zip(heads, need[me]):
                    h[a:b, qa:qb] = rbuf[d:d + (b - a) * wq].reshape(b - a, wq)
                    d += (b - a) * wq
        self.comm.spent("transpose", t0)

    # -- the three stages ----------------------------------------------------------------------
    def _forward(self, sigma) -> None:
        """Stages 1-3: the owned rows' r2c, the forward transpose, this rank's columns."""
        conv = self._pr
        nw = conv.n_workers
        s, e = self.own
        fill, w, i0 = K.fill_rows, self.w_r_in, self.i0 - self.off   # local row of ring 0

        def rows(worker):
            for b in self._r2c_mine:
                if b % nw != worker:       # each plan writes into its worker's row buffer
                    continue
                r0, r1, buf, r2c = conv._r2c[b]
                a, z = max(r0, s), min(r1, e)
                buf[:a - r0] = 0.0
                buf[z - r0:] = 0.0
                fill(sigma, w, i0, a, buf[a - r0:z - r0])
                r2c()
        if self.heads is None:
            conv._run(rows, len(self._r2c_mine))
            self._transpose_forward()
        else:
            self._barrier()              # every rank's c2r of the previous field done
            conv._run(rows, len(self._r2c_mine))
            t0 = time.perf_counter()
            for pb, r0, a, z in self._r2c_copy:
                conv.head[a:z] = pb[a - r0:z - r0]
            self.comm.spent("transpose", t0)
            self._barrier()              # every rank's rows in the window
        conv._run(conv._blocks, len(conv._cols_run))

    def _inverse(self, need, outputs) -> None:
        """Stages 4-5: the inverse transpose, then ``consume(f0, f1, rows)`` of the output
        rows [f0, f1) this rank stores, for ``outputs`` = ((which, consume), ...)."""
        conv = self._pr
        if self.heads is None:
            self._transpose_inverse(need)
        else:
            self._barrier()              # every rank's wavenumbers in the window
            t0 = time.perf_counter()
            outs = conv._outs
            for which, pb, f0, a, z in self._c2r_copy["faces" if need is self.faces
                                                       else "centres"]:
                pb[a - f0:z - f0] = outs[which][a:z]
            self.comm.spent("transpose", t0)
            self._barrier()              # copied before any in-place c2r destroys those rows
        nw = conv.n_workers
        me = need[self.comm.rank]
        mine = {which: [b for b, (f0, f1, _, _) in enumerate(conv._c2r[which])
                        if f0 < me[which][1] and f1 > me[which][0]] for which, _ in outputs}

        def rows(worker):
            for which, consume in outputs:
                fa, fb = me[which]
                for b in mine[which]:
                    if b % nw != worker:
                        continue
                    f0, f1, buf, c2r = conv._c2r[which][b]
                    c2r()
                    a, z = max(f0, fa), min(f1, fb)
                    consume(a, z, buf[a - f0:z - f0])
        conv._run(rows, sum(len(v) for v in mine.values()))

    # -- the per-step path ---------------------------------------------------------------------
    def _gather_sigma(self, sigma) -> np.ndarray:
        lg, g = self.lgrid, self.grid
        self.comm.gather_rows_into(sigma[lg.active], self._sig_g[g.i0:g.i1])
        return self._sig_g

    def compute(self, sigma, gr_out, gphi_out=None, acc_r=None, acc_phi=None,
                base_r=None, base_phi=None, keep=True, torques=None) -> None:
        """:meth:`SelfGravityField.compute` on the rank's local arrays (same arguments)."""
        if not self.full:
            self._compute_gathered(sigma, gr_out, gphi_out, acc_r, base_r)
            return
        self._forward(sigma)
        store, i0g, off, n = K.store_rows, self.i0, self.off, self.n_loc
        outputs, ghosts = [], []
        for which, out, acc, base, last in ((0, gr_out, acc_r, base_r, self.i1 + 1),
                                            (1, gphi_out, acc_phi, base_phi, self.i1)):
            if out is None:
                continue
            args = (keep or acc is None,) + _acc_args(out, acc, base)
            tq = torques is not None and which == 1

            def consume(f0, f1, buf, args=args, tq=tq):
                store(buf, i0g + f0 - off, *args)
                if tq:
                    K.ring_torques(buf, i0g + f0 - off, sigma, self._torque_w, torques)
            outputs.append((which, consume))
            ghosts.append((last, args))
        self._inverse(self.faces, outputs)
        for last, args in ghosts:        # the rows that are ghost rows of the whole grid
            lo, hi = i0g - off, last - off
            if lo > 0:
                K.ghost_rows(0, lo, self._zero_row, *args)
            if hi < n:
                K.ghost_rows(max(hi, 0), n, self._zero_row, *args)

    def _compute_gathered(self, sigma, gr_out, gphi_out, acc_r, base_r) -> None:
        """Axisymmetric mode: the serial field of the gathered Sigma, cut to the local rows."""
        g, rows = self.grid, slice(self.off, self.off + self.n_loc)
        gr = np.zeros((g.n, g.nphi))
        super().compute(self._gather_sigma(sigma), gr)
        gr_out[...] = gr[rows]
        if acc_r is not None:
            b = acc_r if base_r is None else base_r
            np.add(b if b.ndim == 2 else b[:, None], gr_out, out=acc_r)
        if gphi_out is not None:
            gphi_out[...] = 0.0

    def compute_centres(self, sigma) -> tuple[np.ndarray, np.ndarray]:
        """(g_r, g_phi) at the local active cell centres, (lgrid.nr, nphi)."""
        lg = self.lgrid
        if not self.full:
            gr, gphi = super().compute_centres(self._gather_sigma(sigma))
            rows = slice(self.off + lg.i0 - self.i0, self.off + lg.i1 - self.i0)
            return gr[rows], gphi[rows]
        p = self._pr
        out = (np.empty((lg.nr, lg.nphi)), np.empty((lg.nr, lg.nphi)))
        first = self.centres[self.comm.rank][0][0]

        def keep(which):
            def consume(f0, f1, buf):
                out[which][f0 - first:f1 - first] = buf
            return which, consume
        try:
            for which, mp in enumerate(self._centre_maps):
                p.set_output_map(which, *mp)
            self._forward(sigma)
            self._inverse(self.centres, (keep(0), keep(1)))
        finally:
            for which, mp in enumerate(self._face_maps):
                p.set_output_map(which, *mp)
        return out

    def energy(self, sigma) -> float:
        """The whole disc's pair energy (the serial sum, on every rank), from the gathered
        Sigma."""
        return super().energy(self._gather_sigma(sigma))

    def potential(self, sigma) -> np.ndarray:
        """Pot at every active centre of the whole grid (gathered Sigma), on every rank."""
        return super().potential(self._gather_sigma(sigma))


class RankFFTProvider(FFTProvider):
    """The FFT provider of a rank: every plan is made on the root first and its FFTW wisdom
    handed to the other ranks before they plan, so that every rank runs the root's
    algorithms (FFTW_MEASURE times candidates, and two processes timing alike is luck: on a
    fresh machine without saved wisdom the ranks' fields would differ at the round-off).
    Every rank must make the same plans in the same order (the run's do)."""

    def __init__(self, comm, threads: int = 1):
        super().__init__(threads=threads)
        self.comm = comm

    def _same(self, make, *args, **kw):
        if self.backend != "pyfftw":
            return make(*args, **kw)
        comm, fftw = self.comm, self._pyfftw
        if comm.root:
            try:
                plan = make(*args, **kw)
            except Exception:
                comm.bcast(None)
                raise
            comm.bcast(fftw.export_wisdom())
            return plan
        wisdom = comm.bcast(None)
        if wisdom is None:
            raise GridiscError("FFT planning failed on MPI rank 0")
        fftw.import_wisdom(wisdom)
        return make(*args, **kw)

    def real_fft(self, *args, **kw):
        return self._same(super().real_fft, *args, **kw)

    def padded_real_fft(self, *args, **kw):
        return self._same(super().padded_real_fft, *args, **kw)

    def plan_alike(self, make, *args, root_only: bool = False, **kw):
        if root_only and not self.comm.root:
            if self.backend == "pyfftw" and self.comm.bcast(None) is None:
                raise GridiscError("FFT planning failed on MPI rank 0")
            return None
        return self._same(make, *args, **kw)

    def padded_convolution(self, rows, ncols, effort=None, block=32, out_rows=None,
                           row_block=32, dtype=np.float64, shared=None):
        """The serial convolution (plans made on the root first); with ``shared`` (the
        communicator of a :class:`SlabField`) its heads in the node's shared window where
        every rank is on one node (:func:`node_heads`; collective)."""
        heads = None
        if shared is not None and self.backend == "pyfftw":
            cdt = np.result_type(np.dtype(dtype), np.complex64)
            heads = node_heads(self.comm, PaddedConvolution.head_shapes(rows, ncols, out_rows),
                               cdt)
        # agreed: a rank whose planning failed stops every rank with its error (not a rank
        # waiting at the barrier below for one that left)
        plan = self.comm.agree(self._same, super().padded_convolution, rows, ncols, effort,
                               block, out_rows, row_block, dtype, heads)
        plan.node_heads = heads
        if heads is not None:
            heads.barrier()      # every rank planned (and zeroed the heads) before any runs
        return plan


class RankLazyFFT(LazyFFT):
    """:class:`~gridisc.gravity.lazy.LazyFFT` of a rank: a :class:`RankFFTProvider`."""

    def __init__(self, threads: int, comm):
        super().__init__(threads)
        self.comm = comm

    def get(self):
        if self._provider is None:
            self._provider = RankFFTProvider(self.comm, self.threads)
        return self._provider
