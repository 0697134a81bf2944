"""Two fixed-kernel convolutions of data zero-padded to twice its rows, blocked for cache
(the self-gravity convolution on the log-polar grid); see :mod:`gridisc.gravity.fft`."""
from __future__ import annotations

import logging
import time

import numpy as np


log = logging.getLogger(__name__)


class PaddedConvolution:
    """Two linear convolutions of one real (rows, ncols) array, zero-padded to 2 rows along
    axis 0 and periodic along axis 1, with two fixed kernels: one forward transform, two
    products, two inverses, blocked so that every transform runs on data in cache.

    ``set_kernels(k0, k1, parity)`` takes the two kernels' spectra, (2 rows, ncols // 2 + 1)
    complex, as a :class:`RealFFT` of the padded (2 rows, ncols) array gives them (with any
    normalisation folded in), of tables even (+1) or odd (-1) in the periodic axis, and keeps
    half of each. ``set_output_map(which, src, wa, wb, col)`` sets what output ``which`` is
    made of the convolution y (the data rows of the padded result): row f of the output is

        out_f = (wa[f] y[src[f]] + wb[f] y[src[f] + 1]) (*) c

    where (*) c is the real circular filter along the periodic axis whose spectrum is ``col``
    (m values; col[k] multiplies wavenumber k). The default is the identity (y itself). A
    weight per row, an interpolation between neighbouring rows and a shift or mean along the
    periodic axis are all such maps; they are applied where the blocks leave the data, so
    they cost no pass of their own. Output ``which`` has ``out_rows[which]`` rows (default
    ``rows``). Then:

    - ``forward(fill)``: for each block of R data rows [r0, r1): ``fill(r0, r1, buf)`` writes
      those rows of the input into ``buf`` (a (r1 - r0, ncols) array of ``dtype``, in cache), and
      an r2c along axis 1 puts their spectra into ``head`` (rows, m); then, for each block of
      B wavenumber columns: gather (transposed, zero padding added), c2c along the padded
      axis, the products with k0 and k1, two inverse c2c, and scatter through the output maps
      into ``head0`` (output 0) and ``head`` (output 1: it reuses the input's columns, already
      consumed, when out_rows[1] <= rows);
    - ``inverse_rows(which, consume)``: for each block of R output rows [f0, f1): a c2r along
      axis 1 into ``buf`` (in cache), then ``consume(f0, f1, buf)``. ``buf`` holds the rows of
      the unnormalised padded inverse DFT of spectrum x kernel, mapped: the circular
      convolution of the padded data with the kernel table, times ``size`` (destroys that
      head);
    - ``inverse(which)``: the whole output as a new array (allocates: diagnostics, tests).

    ``fill`` and ``consume`` run on the worker threads when ``threads`` > 1 with pyfftw and
    there are at least two column blocks (blocks w, w + n, ... on worker w, disjoint rows),
    so they must release the GIL to gain anything (numba ``nogil``) and must only write their
    own rows. The scipy backend runs everything on the calling thread (its transforms with
    ``workers=threads``).

    Against the whole-array two-stage transform, the blocks move far less memory: measured at
    512x1024, 1 thread, inside a disc step, about 3 ms less for the column blocks and about
    1.5 ms less for the row blocks (the input and the outputs never exist as whole real
    arrays). ``block`` = B columns (32: two (32, 2 rows) complex blocks stay in a 2 MB L2 at
    rows = 512); ``row_block`` = R rows (32: a (32, 1024) real and its (32, 513) spectrum,
    0.5 MB each). The scipy backend computes the same numbers with whole-array transforms.

    ``dtype`` float64 (default) or float32: the precision of everything the convolution
    holds and transforms (row buffers, heads, blocks, kernel spectra, output maps; complex64
    with float32). ``fill`` then writes float32 rows and ``consume`` gets them; the kernel
    spectra given to :meth:`set_kernels` are rounded once to it. In float32 FFTW's c2c runs
    about twice as fast as in float64, its r2c and c2r hardly faster (measured here: 16
    against 35 us for 16 c2c of 1024, 29 against 30 us for 32 r2c), and every block moves
    half the bytes.
    """

    def __init__(self, provider, rows: int, ncols: int,
                 effort: str | None = None, block: int = 32, out_rows=None,
                 row_block: int = 32, dtype=np.float64, heads=None):
        from gridisc.kernels.fft_blocks import block_products, gather_block, scatter_map
        self._gather, self._products, self._scatter = gather_block, block_products, \
            scatter_map
        self._set_sizes(rows, ncols, dtype, block, out_rows, row_block)
        self.backend = provider.backend
        self._workers = provider.threads
        self._zeros = provider.zeros_aligned
        self._table_spec = None          # set_kernels_from_table's row spectra (kept)
        # heads: zeroed arrays (shape, dtype) for the three spectra; on MPI ranks of one node
        # the slab transpose puts them in a shared-memory window (gridisc.gravity.slab)
        self._allocate_heads(provider.zeros_aligned if heads is None else heads)
        self._clear_kernels()
        self._set_identity_maps()
        self._row_blocks = {n: self._split_rows(n) for n in {self.rows, *self.out_rows}}
        t0 = time.perf_counter()
        self._pool = None
        if self.backend == "pyfftw":
            self.n_workers = self._plan_pyfftw(provider, effort)
        else:
            self.n_workers = self._plan_scipy()
        self.planning_time = time.perf_counter() - t0

    # -- construction, step by step ----------------------------------------------------------
    def _set_sizes(self, rows, ncols, dtype, block, out_rows, row_block) -> None:
        """The sizes and precisions: data (rows, ncols), m wavenumbers, the padded shape, the
        column blocks of B wavenumbers, the output row counts, R rows per row block."""
        self.rows, self.ncols = int(rows), int(ncols)
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float64, np.float32):
            raise ValueError(f"dtype={dtype!r}: float64 or float32")
        self.cdtype = np.result_type(self.dtype, np.complex64)
        self.m = self.ncols // 2 + 1
        self.block = max(1, min(int(block), self.m))
        self._col_blocks = self._split_columns()
        # the column blocks this process transforms: all of them, but a slice of them on an
        # MPI rank (gridisc.gravity.slab), which then gets those columns of every row
        self._cols_run = self._col_blocks
        self.shape = (2 * self.rows, self.ncols)
        self.size = 2 * self.rows * self.ncols
        self.out_rows = tuple(int(n) for n in
                              ((self.rows, self.rows) if out_rows is None else out_rows))
        if len(self.out_rows) != 2 or min(self.out_rows) < 1:
            raise ValueError(f"out_rows={out_rows!r}: two positive row counts")
        self.row_block = max(1, int(row_block))

    def _split_columns(self) -> list[tuple[int, int]]:
        """(first wavenumber, width) of each column block of B wavenumbers, the last one
        narrower when B does not divide m."""
        return [(c0, min(self.block, self.m - c0)) for c0 in range(0, self.m, self.block)]

    def _split_rows(self, n: int) -> list[tuple[int, int]]:
        """[r0, r1) of each block of R rows of n."""
        return [(r0, min(r0 + self.row_block, n)) for r0 in range(0, n, self.row_block)]

    @staticmethod
    def head_shapes(rows: int, ncols: int, out_rows=None) -> list[tuple[int, int]]:
        """The shapes of the heads :meth:`_allocate_heads` asks for, in its order."""
        m = ncols // 2 + 1
        out = (rows, rows) if out_rows is None else tuple(int(n) for n in out_rows)
        return [(rows, m), (out[0], m)] + ([(out[1], m)] if out[1] > rows else [])

    def _allocate_heads(self, zeros) -> None:
        """The spectra the blocks pass on: ``head`` (the input's row spectra, then output 1
        when it fits), ``head0`` (output 0) and ``head1`` (the shapes of
        :meth:`head_shapes`, asked of ``zeros`` in that order)."""
        cdt = self.cdtype
        self.head = zeros((self.rows, self.m), cdt)
        self.head0 = zeros((self.out_rows[0], self.m), cdt)
        self.head1 = self.head if self.out_rows[1] <= self.rows else \
            zeros((self.out_rows[1], self.m), cdt)
        self._outs = (self.head0, self.head1)

    def _clear_kernels(self) -> None:
        """Zero kernel spectra (the halves that :meth:`set_kernel` fills), both even."""
        self._kt = [np.zeros((self.m, self.rows + 1), self.cdtype) for _ in range(2)]
        # the kernels' parities, as scalars of the dtype (so the block products stay in it)
        self._parity = (self.dtype.type(1.0), self.dtype.type(1.0))
        self._checked = [None, None]      # the parity each kernel's symmetry was checked for

    def _set_identity_maps(self) -> None:
        """Each output is y itself (row f from data row min(f, rows - 1), no filter)."""
        self._maps = [None, None]
        for which in (0, 1):
            n = self.out_rows[which]
            self.set_output_map(which, np.minimum(np.arange(n), self.rows - 1), np.ones(n),
                                np.zeros(n), np.ones(self.m, np.complex128))

    def _plan_scipy(self) -> int:
        """The scipy backend: whole-array transforms on the calling thread, one row buffer."""
        import scipy.fft
        self._sfft = scipy.fft
        self._row_bufs = [np.zeros((self.row_block, self.ncols), self.dtype)]
        return 1

    def _plan_pyfftw(self, provider, effort) -> int:
        """The FFTW plans: one worker per thread (at most one per column block), each with its
        own arrays and single-threaded plans, taking every n-th block (the kernels release
        the GIL, and so does FFTW's execute); the pool of the workers beyond this thread.
        Returns the number of workers."""
        from gridisc.kernels import huge_page_zeros
        fftw = provider.planner
        flags = (effort or provider.effort,)
        nw = max(1, min(provider.threads, len(self._col_blocks)))
        self._workers_blocks = []
        self._row_bufs = []
        for _ in range(nw):
            self._workers_blocks.append(self._plan_column_blocks(fftw, flags))
            self._row_bufs.append(huge_page_zeros((self.row_block, self.ncols), self.dtype))
        self._r2c = self._plan_row_blocks(fftw, flags, nw, self.rows, self.head,
                                          "FFTW_FORWARD")
        self._c2r = [self._plan_row_blocks(fftw, flags, nw, n, h, "FFTW_BACKWARD")
                     for n, h in zip(self.out_rows, self._outs)]
        if nw > 1:
            from concurrent.futures import ThreadPoolExecutor
            self._pool = ThreadPoolExecutor(max_workers=nw - 1, thread_name_prefix="gridisc-fft")
        # planning with MEASURE scribbles on the arrays: hand them back zeroed
        for a in (self.head, self.head0, self.head1, *self._row_bufs):
            a[...] = 0
        return nw

    def _plan_column_blocks(self, fftw, flags) -> dict:
        """One worker's column blocks: width -> (ta, tb, forward c2c of ta, inverse c2c of ta,
        inverse c2c of tb), on views of two (B, 2 rows) complex arrays of its own."""
        from gridisc.kernels import huge_page_zeros
        # both in huge pages: the scatter reads B rows 16 kB apart for every output
        # row, each on a 4 kB page of its own otherwise (gather 0.88 -> 0.75 ms a step)
        ta, tb = (huge_page_zeros((self.block, 2 * self.rows), self.cdtype) for _ in range(2))
        by_width = {}
        for width in {wd for _, wd in self._col_blocks}:
            va, vb = ta[:width], tb[:width]
            by_width[width] = (va, vb, *[
                fftw(a, a, axes=(1,), direction=d, flags=flags, threads=1).execute
                for a, d in ((va, "FFTW_FORWARD"), (va, "FFTW_BACKWARD"),
                             (vb, "FFTW_BACKWARD"))])
        ta[...] = 0
        tb[...] = 0
        return by_width

    def _plan_row_blocks(self, fftw, flags, nw, n, spec, direction) -> list:
        """(r0, r1, buf, execute) for each row block b of spec[:n]: an r2c (forward) from, or
        a c2r (backward, destroying its input) into, worker b % nw's row buffer."""
        out = []
        for b, (r0, r1) in enumerate(self._row_blocks[n]):
            buf = self._row_bufs[b % nw][:r1 - r0]
            if direction == "FFTW_FORWARD":
                f = fftw(buf, spec[r0:r1], axes=(1,), direction=direction,
                         flags=flags, threads=1)
            else:
                f = fftw(spec[r0:r1], buf, axes=(1,), direction=direction,
                         flags=flags + ("FFTW_DESTROY_INPUT",), threads=1)
            out.append((r0, r1, buf, f.execute))
        return out

    # -- kernels and output maps -------------------------------------------------------------
    def set_kernels(self, k0: np.ndarray, k1: np.ndarray, parity=(1, -1)) -> None:
        """The two kernels' padded spectra, (2 rows, ncols // 2 + 1) complex, of kernel tables
        with the given parities in the periodic axis (+1 even, -1 odd: then the spectrum has
        K(2 rows - k, m) = parity conj(K(k, m)), and only k <= rows is stored, halving what
        each step reads). A spectrum without that symmetry (to 1e-10 of its largest value)
        is refused."""
        for which, (k, p) in enumerate(zip((k0, k1), parity)):
            self.set_kernel(which, k, 1.0, p)

    def set_kernel(self, which: int, k: np.ndarray, scale: float = 1.0, parity: int = 1):
        """Kernel ``which`` (0 or 1) from its padded spectrum ``k`` times ``scale`` (see
        :meth:`set_kernels`); ``k`` is only read, so it may be a plan's own array."""
        rows = self.rows
        if k.shape != (2 * rows, self.m):
            raise ValueError(f"kernel spectrum of shape {k.shape}, expected "
                             f"{(2 * rows, self.m)}")
        if self._checked[which] != parity:    # structural: checked once per kernel and parity
            mirror = parity * np.conj(k[rows + 1:][::-1])        # k = 2 rows - 1 ... rows + 1
            if np.abs(k[1:rows] - mirror).max(initial=0.0) > 1e-10 * np.abs(k).max():
                raise ValueError(f"the kernel spectrum lacks the parity {parity:+d} symmetry")
            self._checked[which] = parity
        kt = self._kt[which]
        np.multiply(k[:rows + 1].T, scale, out=kt[:self.m])
        par = list(self._parity)
        par[which] = self.dtype.type(parity)
        self._parity = tuple(par)

    def set_kernels_from_sum(self, z: np.ndarray, scale: float = 1.0) -> None:
        """Both kernels (times ``scale``) from ``z``, the padded spectrum (2 rows, m) of the
        sum of two real tables, table 0 even and table 1 odd in the periodic axis. Along that
        axis the r2c of an even table is real and of an odd one imaginary, and both are real
        along the padded axis, so with Z(-k) = Z(2 rows - k)

            K0(k, c) = (Z(k, c) + conj Z(-k, c)) / 2,   K1(k, c) = (Z(k, c) - conj Z(-k, c)) / 2:

        one transform of the sum instead of one per table (parities (+1, -1), exact by
        construction). ``z`` is only read. Only the wavenumbers of the column blocks this
        process runs are split (all of them; on an MPI rank its own: the others' columns
        of the kernels are never read there)."""
        from gridisc.kernels.fft_blocks import split_sum_spectrum
        if z.shape != (2 * self.rows, self.m):
            raise ValueError(f"kernel spectrum of shape {z.shape}, expected "
                             f"{(2 * self.rows, self.m)}")
        run = self._cols_run
        c0, c1 = (run[0][0], run[-1][0] + run[-1][1]) if run else (0, 0)
        split_sum_spectrum(z, float(scale), self._kt[0], self._kt[1], c0, c1)
        self._parity = (self.dtype.type(1.0), self.dtype.type(-1.0))
        self._checked = [1, -1]

    @property
    def table_transform(self) -> bool:
        """Whether :meth:`set_kernels_from_table` runs here (pyfftw, float64)."""
        return self.backend == "pyfftw" and self.dtype == np.float64

    def set_kernels_from_table(self, table: np.ndarray, scale: float = 1.0) -> None:
        """:meth:`set_kernels_from_sum` of the spectrum of the real table ``table`` (2 rows,
        ncols) of the two kernels' sum (``table`` is only read), transformed in the
        convolution's own blocks instead of by a 2D transform of the whole table: the r2c
        plans of the row blocks on each half of its rows (executed on other arrays of the
        same layout), then for each column block this process runs, the gather of its
        columns of all 2 rows, the forward c2c of the column plans along them, and the split
        of the block into the kernels (``gridisc.kernels.fft_blocks.split_table_block``, the
        operations of ``split_sum_spectrum``). The bits depend on the blocks only, so an MPI
        rank running its own column blocks gets the serial kernels there. At 512 x 1024, 1
        thread: the row blocks 2.0 and the column blocks 2.6 ms, against 3.2 ms for a 2D
        plan of the whole table and 1.6 ms for ``split_sum_spectrum``. Needs
        :attr:`table_transform`."""
        from gridisc.kernels.fft_blocks import gather_table_block, split_table_block
        if not self.table_transform:
            raise ValueError("set_kernels_from_table needs pyfftw and float64")
        rows = self.rows
        if table.shape != (2 * rows, self.ncols):
            raise ValueError(f"kernel table of shape {table.shape}, expected "
                             f"{(2 * rows, self.ncols)}")
        if self._table_spec is None:
            self._table_spec = tuple(self._zeros((rows, self.m), self.cdtype) for _ in range(2))
        z_lo, z_hi = self._table_spec
        nw = self.n_workers

        def row_blocks(w):
            for r0, r1, buf, r2c in self._r2c[w::nw]:
                plan = r2c.__self__
                out = plan.output_array          # the step's output: put back below
                try:
                    for half, z in ((0, z_lo), (rows, z_hi)):
                        buf[...] = table[half + r0:half + r1]
                        plan.update_arrays(buf, z[r0:r1])
                        r2c()
                finally:
                    plan.update_arrays(buf, out)
        self._run(row_blocks, len(self._r2c))
        kt0, kt1 = self._kt
        h = 0.5 * float(scale)

        def column_blocks(w):
            plans = self._workers_blocks[w]
            for c0, width in self._cols_run[w::nw]:
                ta, _, fa, _, _ = plans[width]
                gather_table_block(z_lo, z_hi, c0, ta)
                fa()
                split_table_block(ta, c0, h, kt0, kt1)
        self._run(column_blocks, len(self._cols_run))
        self._parity = (self.dtype.type(1.0), self.dtype.type(-1.0))
        self._checked = [1, -1]

    def set_output_map(self, which: int, src, wa, wb, col) -> None:
        """Output ``which``: row f = (wa[f] y[src[f]] + wb[f] y[src[f] + 1]) filtered along
        the periodic axis by the spectrum ``col`` (see the class). ``src`` has out_rows[which]
        entries in 0 <= src < rows (src + 1 may be ``rows`` where wb is 0); ``col`` must be
        the spectrum of a real filter (col[0], and col[ncols/2] for even ncols, real)."""
        n = self.out_rows[which]
        src = np.ascontiguousarray(src, dtype=np.int64)
        wa, wb = (np.ascontiguousarray(w, dtype=self.dtype) for w in (wa, wb))
        col = np.ascontiguousarray(col, dtype=self.cdtype)
        if src.shape != (n,) or wa.shape != (n,) or wb.shape != (n,):
            raise ValueError(f"output {which} has {n} rows: src, wa, wb need {n} values")
        if col.shape != (self.m,):
            raise ValueError(f"col needs {self.m} values, one per wavenumber")
        if src.min() < 0 or src.max() >= self.rows or np.any((src + 1 >= self.rows) & (wb != 0)):
            raise ValueError(f"src must address the data rows 0 ... {self.rows - 1}")
        nyq = [0] + ([self.ncols // 2] if self.ncols % 2 == 0 else [])
        if np.any(col[nyq].imag != 0):
            raise ValueError("col is not the spectrum of a real filter (col[0] or the "
                             "Nyquist value is complex)")
        self._maps[which] = (src, wa, wb, col)

    # -- forward -----------------------------------------------------------------------------
    def _run(self, fn, nblocks) -> None:
        """fn(w) on every worker w (worker 0 on this thread)."""
        nw = self.n_workers if self.backend == "pyfftw" else 1
        if nw == 1 or nblocks < 2:
            for w in range(nw):
                fn(w)
            return
        jobs = [self._pool.submit(fn, w) for w in range(1, nw)]
        try:
            fn(0)
        finally:                      # never leave a worker writing while an error unwinds
            for j in jobs:
                j.result()

    def forward(self, fill) -> None:
        """The input's rows through ``fill(r0, r1, buf)``, then both convolutions into the
        output heads (see the class)."""
        if self.backend != "pyfftw":
            self._forward_scipy(fill)
            return
        nw = self.n_workers

        def rows(w):
            for r0, r1, buf, r2c in self._r2c[w::nw]:
                fill(r0, r1, buf)
                r2c()
        self._run(rows, len(self._r2c))
        self._run(self._blocks, len(self._cols_run))

    def forward_array(self, x: np.ndarray) -> None:
        """:meth:`forward` of a whole (rows, ncols) array (tests, diagnostics)."""
        x = np.asarray(x, dtype=self.dtype)
        if x.shape != (self.rows, self.ncols):
            raise ValueError(f"input of shape {x.shape}, expected {(self.rows, self.ncols)}")

        def fill(r0, r1, buf):
            buf[...] = x[r0:r1]
        self.forward(fill)

    def _forward_scipy(self, fill) -> None:
        f, w = self._sfft, self._workers
        x = np.empty((self.rows, self.ncols), self.dtype)
        buf = self._row_bufs[0]
        for r0, r1 in self._row_blocks[self.rows]:
            fill(r0, r1, buf[:r1 - r0])
            x[r0:r1] = buf[:r1 - r0]
        spec = np.zeros((2 * self.rows, self.m), self.cdtype)
        spec[:self.rows] = f.rfft(x, axis=1, workers=w)
        spec = f.fft(spec, axis=0, workers=w)
        ys = []
        for kt, p in zip(self._kt, self._parity):
            half = kt[:self.m].T
            full = np.concatenate([half, p * np.conj(half[1:self.rows][::-1])])
            ys.append(f.ifft(spec * full, axis=0, norm="forward", workers=w))
        for which, (h, y) in enumerate(zip(self._outs, ys)):
            src, wa, wb, col = self._maps[which]
            h[:len(src)] = (wa[:, None] * y[src] + wb[:, None] * y[src + 1]) * col

    def _blocks(self, w: int) -> None:
        """Worker w's column blocks: w, w + n, w + 2n, ... (n workers)."""
        plans = self._workers_blocks[w]
        k0, k1 = self._kt
        p0, p1 = self._parity
        (s0, a0, b0, c0_), (s1, a1, b1, c1_) = self._maps
        h0, h1 = self._outs
        gather, products, scatter = self._gather, self._products, self._scatter
        for c0, width in self._cols_run[w::self.n_workers]:
            ta, tb, fa, ia, ib = plans[width]
            gather(self.head, c0, ta)
            fa()
            products(k0, p0, k1, p1, c0, ta, tb)
            ia()
            ib()
            scatter(tb, c0, s0, a0, b0, c0_, h0)
            scatter(ta, c0, s1, a1, b1, c1_, h1)

    # -- inverse -----------------------------------------------------------------------------
    def inverse_rows(self, which: int, consume) -> None:
        """Output ``which`` block by block of rows: ``consume(f0, f1, buf)`` with buf the
        (f1 - f0, ncols) rows [f0, f1) of the output (see the class; destroys that head)."""
        self.inverse_rows_of(((which, consume),))

    def inverse_rows_of(self, outputs) -> None:
        """:meth:`inverse_rows` of several outputs, ``outputs`` = ((which, consume), ...),
        in one pass of the workers (one start and one wait for all of them, and the blocks
        of each output shared out as :meth:`inverse_rows` does)."""
        if self.backend != "pyfftw":
            for which, consume in outputs:
                n = self.out_rows[which]
                out = self._sfft.irfft(self._outs[which][:n], n=self.ncols, axis=1,
                                       norm="forward", workers=self._workers)
                for f0, f1 in self._row_blocks[n]:
                    consume(f0, f1, out[f0:f1])
            return
        nw = self.n_workers

        def rows(w):
            # each block's plan writes into the row buffer of worker b % nw (b its index in
            # its output): worker w takes those blocks of every output
            for which, consume in outputs:
                for f0, f1, buf, c2r in self._c2r[which][w::nw]:
                    c2r()
                    consume(f0, f1, buf)
        self._run(rows, sum(len(self._c2r[which]) for which, _ in outputs))

    def inverse(self, which: int) -> np.ndarray:
        """The whole output ``which``, (out_rows[which], ncols), as a new array (float64)."""
        out = np.empty((self.out_rows[which], self.ncols))

        def consume(f0, f1, buf):
            out[f0:f1] = buf
        self.inverse_rows(which, consume)
        return out
