"""Self-gravity of the razor-thin shearing sheet by FFT, in shearing coordinates.

Conventions (docs/sheet.md): x radial, y azimuthal; arrays ``[i_x, j_y]``, y contiguous, the
active block only (nx, ny); cell centres x_c[i] = -Lx/2 + (i + 1/2) dx (formed as
(i + 1/2 - nx/2) dx, symmetric about 0 bit for bit), y_c[j] = (j + 1/2) dy;
the background flow is vy0 = -S x, S = q_shear Omega, so a field advected by it is
shearing-periodic, f(x + Lx, y, t) = f(x, y + S Lx t, t).

Continuous: Phi_K = -2 pi G Sigma_K F(|K| eps) / |K| in the plane of the sheet, K = (K_x, k_y),
with the K = 0 mode removed and the softening factor F = 1 (none), 1 / (1 + |K| eps) or
exp(-|K| eps) (eps a length).

Discrete (Sigma at the cell centres, sampled point values; e = the strain S t reduced modulo
Ly/Lx, which leaves the result unchanged):

1. the y transform of each row, Sigma_i(k_y) = sum_j Sigma_ij e^{-i k_y y_j}, k_y = 2 pi n / Ly,
   0 <= n <= ny/2 (real-to-complex);
2. the shear phase: S0_i(k_y) = Sigma_i(k_y) e^{-i k_y e x_c[i]}, periodic in x (the field in
   the frame that moves with the shear, where it is periodic);
3. the x transform, S0(m, k_y) = sum_i S0_i(k_y) e^{-2 pi i m i / nx};
4. Phi0(m, n) = -(2 pi G / (nx ny)) S0(m, n) F(|K| eps) / |K|, with the time-dependent
   K_x = 2 pi m / Lx + e k_y (the physical radial wavenumber of the mode: one with
   K_x k_y < 0 leads, unwinds through K_x = 0 and then trails), taken in the Nyquist band
   [-pi/dx, pi/dx) (the aliases K_x + 2 pi p / dx are the same numbers on the grid),
   |K| = sqrt(K_x^2 + k_y^2); Phi0 = 0 at K = 0 and on the y-Nyquist column n = ny/2 of an
   even ny (a mode at k_y = pi/dy has no fractional shift on the grid);
5. the inverse x transform, the inverse phase e^{+i k_y e x_c[i]}, and the inverse y
   transform: Phi at the cell centres.

A single shearing wave Sigma1 cos(K_x(t) x + k_y y) (K_x(t) = K_x0 + S t k_y, within the
Nyquist band) gets Phi = -2 pi G Sigma1 F / |K(t)| cos(...) at round-off, at any t.

Face accelerations (chosen: centred differences of Phi, the ZEUS gradient, the same operator
as the pressure gradient, so that pressure and self-gravity get the same discrete factor):

    g_x[i, j] = -(Phi[i, j] - Phi[i-1, j]) / dx     at the x face x_f[i] = -Lx/2 + i dx,
    g_y[i, j] = -(Phi[i, j] - Phi[i, j-1]) / dy     at the y face y_f[j] = j dy (j periodic),

where Phi[-1, :] is the shearing image of the last row, Phi(x_c[nx-1] - Lx, y) =
Phi(x_c[nx-1], y - S Lx t), made exactly from the spectrum (the last row's y spectrum times
e^{i k_y e (x_c[nx-1] - Lx)}, one 1D inverse transform): not a remap. The face nx (x = +Lx/2)
is the image of face 0, a ghost for the caller's shearing boundaries. In the linearised scheme
(the divergence (vx_i+1 - vx_i)/dx) an axisymmetric wave then has

    omega^2 = kappa^2 + K_d^2 (c_s^2 - 2 pi G Sigma0 F(|k| eps) / |k|),   K_d = (2/dx) sin(k dx/2).

Momentum: the solve is a symmetric operator (unitary phases, a real Green's function) that
commutes with both differences, so with Sigma_f = (Sigma_i-1 + Sigma_i) / 2 the total force
sum_f Sigma_f g (x and y) vanishes to round-off at any t, provided the density below row 0 is
the exact image of the last row (the spectral shift by D = S Lx t); with a remapped ghost row it
is off by the remap's error.

Transforms: :class:`SheetFFT`, staged plans from the FFT provider's backend (pyfftw or scipy),
r2c along y row by row (reading Sigma where it lies) and an in-place c2c along x, with the
phase kernel between the stages, and the c2r writing Phi into the spectrum's own buffer.
"""
from __future__ import annotations

import math
import time

import numpy as np

from gridisc.errors import ConfigError
from gridisc.kernels._compile import jit

SOFTENINGS = ("none", "rational", "exponential")    # F = 1, 1/(1 + |K| eps), exp(-|K| eps)


class SheetFFT:
    """Staged real transforms of (nx, ny) data through an :class:`~gridisc.gravity.fft.
    FFTProvider`'s backend: ``forward_y_from(a)`` (spec <- r2c of ``a`` along y, row by row),
    ``forward_x`` (in-place c2c along x), ``inverse_x`` and ``inverse_y`` (c2r into ``real``,
    destroying ``spec``), all unnormalised like the provider's plans; ``row`` is a 1D plan of
    length ny (one row's r2c/c2r).

    Memory: one aligned buffer ``buf`` of (nx, 2 (ny/2 + 1)) doubles holds the spectrum
    (``spec``, its complex view) and, after ``inverse_y``, the real result (``real``, the
    view ``buf[:, :ny]``: an in-place c2r, each row padded by 2 doubles). The r2c reads its
    input where it lies: an (nx, ny) C-contiguous float64 array aligned as the plan's own
    input (``inp``) is transformed in place, FFTW's new-array execute of the same plan
    (pyfftw ``update_arrays``, done only when the array changes), so the solver's Sigma is
    never copied; any other array is copied into ``inp`` first. The same plan either way,
    so the same bits. Before 2026-12-24 the solve copied Sigma into a real array of its own
    and the c2r wrote a second 2 MB array at 512^2: 4 MB of the step's cache for the field
    instead of 2, and a copy; the other kernels of the sheet's step paid for the traffic
    (docs/sheet.md, "Speed").

    With pyfftw a call allocates nothing; scipy allocates one temporary per call. The plans
    are serial (one FFTW thread, one scipy worker) at any ``run.threads``, so that the field
    has the same bits on any number of threads. Built here from the provider's pyfftw module
    and planning bookkeeping (``_pyfftw``, ``_planned``), as its own PaddedRealFFT is; the
    pyfftw stages are :func:`gridisc.gravity.fft.staged_plans`, the padded transform's own."""

    def __init__(self, provider, nx: int, ny: int, effort: str | None = None):
        self.shape = (int(nx), int(ny))
        nyh = int(ny) // 2 + 1
        self.spec_shape = (int(nx), nyh)
        self.size = int(nx) * int(ny)
        self.backend = provider.backend
        self.buf = provider.zeros_aligned((int(nx), 2 * nyh), np.float64)
        self.spec = self.buf.view(np.complex128)
        self.real = self.buf[:, :int(ny)]
        self.inp = provider.zeros_aligned(self.shape, np.float64)
        # one thread whatever the run's: FFTW's threaded plans (and so a run with
        # run.threads=2) gave other bits than its serial ones, 1e-17 of the kicks
        self._workers = 1
        t0 = time.perf_counter()
        if self.backend == "pyfftw":
            from gridisc.gravity.fft import staged_plans
            (self._r2c, fx, ix, iy) = staged_plans(provider, self.inp, self.spec, self.spec,
                                                   effort, threads=1, real_out=self.real,
                                                   objects=True)
            self.forward_x, self.inverse_x, self.inverse_y = fx.execute, ix.execute, iy.execute
            self._bound = self.inp          # the r2c's input now
            self._align = self._r2c.input_alignment
        else:
            import scipy.fft
            self._sfft = scipy.fft
        self.planning_time = time.perf_counter() - t0
        provider._planned(self)          # the provider's planning total and FFTW wisdom
        # the base class's method: on MPI ranks the whole SheetFFT is planned on the root
        # first (FFTProvider.plan_alike), its row plan with it
        from gridisc.gravity.fft import FFTProvider
        self.row = FFTProvider.real_fft(provider, (int(ny),), effort, threads=1)

    def _readable(self, a) -> bool:
        """Whether the r2c can read ``a`` where it lies (the plan's shape, C order, float64,
        its input's alignment)."""
        return (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.shape == self.shape
                and a.strides == self.inp.strides and a.ctypes.data % self._align == 0)

    def forward_y_from(self, a) -> None:
        """spec <- the r2c of ``a`` (nx, ny) along y: read in place when it can be (the class
        docstring), else through ``inp``."""
        if self.backend != "pyfftw":
            self.spec[...] = self._sfft.rfft(a, axis=1, workers=self._workers)
            return
        if not self._readable(a):
            self.inp[...] = a
            a = self.inp
        if a.ctypes.data != self._bound.ctypes.data:
            self._r2c.update_arrays(a, self.spec)
        self._bound = a                 # (a reference: its memory stays while it is bound)
        self._r2c.execute()

    # scipy path (the pyfftw path binds the three stages to FFTW.execute in __init__)
    def forward_x(self) -> None:
        self.spec[...] = self._sfft.fft(self.spec, axis=0, workers=self._workers)

    def inverse_x(self) -> None:
        self.spec[...] = self._sfft.ifft(self.spec, axis=0, norm="forward",
                                         workers=self._workers)

    def inverse_y(self) -> None:
        self.real[...] = self._sfft.irfft(self.spec, n=self.shape[1], axis=1, norm="forward",
                                          workers=self._workers)


# -- kernels ---------------------------------------------------------------------------------
PHASE_BLOCK = 64      # modes per block of apply_shear_phase


@jit
def _row_phases(w, er, t):
    """t[n] = exp(i w n), n < len(t), by the blocks of :func:`apply_shear_phase` (``er``: a
    scratch row of PHASE_BLOCK)."""
    step = complex(math.cos(w), math.sin(w))
    z = 1.0 + 0.0j
    for r in range(PHASE_BLOCK):
        er[r] = z
        z *= step
    jump = complex(math.cos(w * PHASE_BLOCK), math.sin(w * PHASE_BLOCK))
    anchor = 1.0 + 0.0j
    for n0 in range(0, t.shape[0], PHASE_BLOCK):
        seg = t[n0:n0 + PHASE_BLOCK]
        for r in range(seg.shape[0]):
            seg[r] = anchor * er[r]
        anchor *= jump


@jit
def apply_shear_phase(x, dky, strain, sign, spec):
    """spec[i, n] *= exp(sign i n dky strain x[i]) for every row i and y mode n (k_y = n dky):
    sign = -1 takes the y spectra of a shearing-periodic field to the frame where it is
    periodic in x (step 2 of the module docstring), sign = +1 back.

    Per row, with w = sign dky strain x[i] and B = PHASE_BLOCK: the block's phases
    e_r = exp(i w r), r < B, by repeated products of exp(i w), and the block anchors
    E_b = exp(i w B b) by repeated products of exp(i w B) (two cos/sin pairs per row); then
    the row's phases E_b e_r (independent products that vectorise) multiply it. At most
    B - 1 + ny/(2B) products per phase (5e-15 at 512^2) against the rounding of the phase
    itself, ~1e-16 of up to ~ny rad: at 512^2 with a strain of 0.49 the result is within
    2.0e-14 of the extended-precision product (numpy's own exp(i n w) is 5.0e-14 off).

    Rows in mirror pairs: where x[nx-1-i] == -x[i] exactly (the solver's centres are
    symmetric by construction), row nx-1-i gets the complex conjugates of row i's phases,
    which are its own phases bit for bit (its w is -w exactly; libm's cosine is even and its
    sine odd; each product of conjugates is the conjugate of the product), so half the rows
    build no phases: a pass took 94 -> 70 us at 512^2 (97 us, and 0.38 ms with an exact anchor
    every 16 modes before 2026-12-24). The conjugate's imaginary part is formed as 0 - im, so
    that an exactly zero one stays +0, as the row's own products make it (the phase 1 of mode
    0, and every phase at a zero strain), and the sign of an exactly zero spectrum entry is
    the one-row result's too. Any other row builds its own."""
    nx, nyh = spec.shape
    er = np.empty(PHASE_BLOCK, np.complex128)
    t = np.empty(nyh, np.complex128)
    c = sign * dky * strain
    for i in range((nx + 1) // 2):
        j = nx - 1 - i
        _row_phases(c * x[i], er, t)
        row = spec[i]
        for n in range(nyh):
            row[n] *= t[n]
        if j == i:
            continue
        row = spec[j]
        if x[j] == -x[i]:
            for n in range(nyh):
                row[n] *= complex(t[n].real, 0.0 - t[n].imag)
        else:
            _row_phases(c * x[j], er, t)
            for n in range(nyh):
                row[n] *= t[n]


@jit
def apply_sheet_green(dkx, dky, dx, strain, coef, soft, eps, zero_nyquist, spec):
    """spec[m, n] *= coef F(|K| eps) / |K| (step 4 of the module docstring; coef =
    -2 pi G / (nx ny)), K_x = 2 pi m_s / Lx + strain k_y wrapped into [-pi/dx, pi/dx) (m_s the
    signed index of row m), k_y = n dky; 0 at K = 0, and on the column n = ny/2 when
    ``zero_nyquist``. ``soft``: 0 none, 1 rational 1/(1 + |K| eps), 2 exp(-|K| eps).

    Per row: |K| into a real scratch row, then the factor, then the product, each a loop
    without a branch that vectorises (one loop with the K = 0 test and the softening's
    branch inside took 0.56 ms at 512^2, these 0.08 ms; the same operations, bit for bit)."""
    nx, nyh = spec.shape
    span = 2.0 * math.pi / dx
    half = 0.5 * span
    ky = np.empty(nyh)
    sky = np.empty(nyh)
    g = np.empty(nyh)
    for n in range(nyh):
        ky[n] = dky * n
        sky[n] = strain * ky[n]
    for m in range(nx):
        ms = m if 2 * m < nx else m - nx
        kx0 = dkx * ms
        for n in range(nyh):
            kx = kx0 + sky[n]
            kx -= span * math.floor((kx + half) / span)
            g[n] = math.sqrt(kx * kx + ky[n] * ky[n])
        if m == 0:
            g[0] = 1.0                  # K = 0 (the mean): set to 0 below
        if soft == 0:
            for n in range(nyh):
                g[n] = coef / g[n]
        elif soft == 1:
            for n in range(nyh):
                g[n] = coef / g[n] / (1.0 + g[n] * eps)
        else:
            for n in range(nyh):
                g[n] = coef / g[n] * math.exp(-g[n] * eps)
        row = spec[m]
        for n in range(nyh):
            row[n] = row[n] * g[n]
        if m == 0:
            row[0] = 0.0
        if zero_nyquist:
            row[nyh - 1] = 0.0


@jit
def sheet_face_accelerations(pot, ghost, inv_dx, inv_dy, gx, gy):
    """gx[i, j] = -(pot[i, j] - pot[i-1, j]) inv_dx (x faces; pot[-1] = ``ghost``, the
    shearing image row) and gy[i, j] = -(pot[i, j] - pot[i, j-1]) inv_dy (y faces, j
    periodic), for the (nx, ny) active block, (nx, ny) the shape of ``gy``: ``pot``'s rows
    may be longer (the solver's padded buffer), their first ny values are read."""
    nx, ny = gy.shape
    for i in range(nx):
        for j in range(ny):
            below = pot[i - 1, j] if i > 0 else ghost[j]
            gx[i, j] = -(pot[i, j] - below) * inv_dx
        gy[i, 0] = -(pot[i, 0] - pot[i, ny - 1]) * inv_dy
        for j in range(1, ny):
            gy[i, j] = -(pot[i, j] - pot[i, j - 1]) * inv_dy


# -- the solver ------------------------------------------------------------------------------
def check_args(nx: int, ny: int, softening: str, eps: float, prefix: str = "sheet gravity ",
               keys: tuple[str, str] = ("softening", "eps")) -> None:
    """The field's arguments, one-line ConfigErrors: two cells at least each way, and a
    softening with a length > 0 or none with none. ``prefix`` and ``keys`` (the softening's
    and the length's names) word them for the caller: the sheet scene checks its own keys
    with it before anything is built."""
    ks, ke = keys
    if softening == "none" and eps != 0.0:
        raise ConfigError(f"{prefix}{ke}={eps:g} needs a softening ({ks}=rational or "
                          f"exponential); set {ke}=0 for none")
    if softening != "none" and not eps > 0.0:
        raise ConfigError(f"{prefix}{ks}={softening} needs {ke} > 0 (got {eps:g})")
    if nx < 2 or ny < 2:
        raise ConfigError(f"{prefix}needs at least 2 cells in x and in y (nx={nx}, ny={ny}); "
                          f"an axisymmetric sheet (ny=1) runs without its self-gravity")


class SheetGravity:
    """The potential and face accelerations of a shearing-periodic razor-thin sheet.

    ``nx, ny``: active cells; ``lx, ly``: box lengths; ``shear``: S = q_shear Omega (the
    background flow is vy0 = -S x); ``g``: the gravitational constant; ``softening``: one of
    :data:`SOFTENINGS`, ``eps`` its length (> 0 unless ``none``); ``fft``: an
    :class:`~gridisc.gravity.fft.FFTProvider` (a default one if None). Built once;
    :meth:`compute` allocates nothing with pyfftw. ``root_only`` (MPI ranks): the plans and
    their arrays on rank 0 only (``plan`` is None elsewhere, where nothing may be solved).
    """

    def __init__(self, nx: int, ny: int, lx: float, ly: float, shear: float, *,
                 g: float = 1.0, softening: str = "none", eps: float = 0.0, fft=None,
                 effort: str | None = None, root_only: bool = False):
        if softening not in SOFTENINGS:
            raise ConfigError(f"sheet gravity softening={softening!r} is not one of "
                              f"{', '.join(SOFTENINGS)}")
        check_args(nx, ny, softening, eps)
        if not (lx > 0 and ly > 0):
            raise ConfigError(f"sheet gravity needs Lx, Ly > 0 (got {lx}, {ly})")
        if fft is None:
            from gridisc.gravity.fft import FFTProvider
            fft = FFTProvider()
        self.nx, self.ny, self.lx, self.ly = int(nx), int(ny), float(lx), float(ly)
        self.shear, self.g, self.softening, self.eps = float(shear), float(g), softening, eps
        self.dx, self.dy = self.lx / nx, self.ly / ny
        # the centres symmetric about x = 0 bit for bit, (i + 1/2 - nx/2) dx (exact half
        # integers times dx), so that apply_shear_phase pairs every row with its mirror
        self.x_c = (np.arange(nx) + 0.5 - 0.5 * nx) * self.dx
        self._x_ghost = np.array([self.x_c[-1] - self.lx])
        self.dkx, self.dky = 2 * math.pi / self.lx, 2 * math.pi / self.ly
        self._soft = SOFTENINGS.index(softening)
        self._coef = -2.0 * math.pi * self.g / (nx * ny)
        # (root_only on MPI ranks: the plans and their arrays on rank 0 only, the others
        # just taking part in the planning's collective; they must not solve)
        self.plan = fft.plan_alike(SheetFFT, fft, nx, ny, effort, root_only=root_only)
        self.ghost = np.zeros(ny)          # Phi's image row at x_c[0] - dx
        self._ghost_spec = None if self.plan is None else self.plan.row.spec.reshape(1, -1)

    def set_eps(self, eps: float) -> None:
        """A new softening length (the Green's function is applied afresh every solve, so
        the next solve uses it)."""
        if self.softening == "none":
            raise ConfigError("sheet gravity: a softening length needs a softening "
                              "(rational or exponential)")
        if not (eps > 0.0 and math.isfinite(eps)):
            raise ConfigError(f"sheet gravity: softening length {eps} must be finite and > 0")
        self.eps = float(eps)

    def strain(self, t: float) -> float:
        """S t reduced modulo Ly/Lx into [-Ly/(2 Lx), Ly/(2 Lx)] (a whole shear period of the
        box leaves the field and every result unchanged; the reduction keeps the phases
        small)."""
        return math.remainder(self.shear * t, self.ly / self.lx)

    def solve(self, sigma, t: float) -> np.ndarray:
        """Phi at the cell centres into ``self.plan.real`` (returned: a view into the
        solver's buffer, rows padded, overwritten by the next call), and its image row below
        row 0 into ``self.ghost``. ``sigma``: (nx, ny), read in place when it can be
        (:class:`SheetFFT`)."""
        p, e = self.plan, self.strain(t)
        p.forward_y_from(sigma)
        apply_shear_phase(self.x_c, self.dky, e, -1.0, p.spec)
        p.forward_x()
        apply_sheet_green(self.dkx, self.dky, self.dx, e, self._coef, self._soft, self.eps,
                          self.ny % 2 == 0, p.spec)
        p.inverse_x()
        gs = self._ghost_spec
        gs[0] = p.spec[self.nx - 1]
        apply_shear_phase(self._x_ghost, self.dky, e, 1.0, gs)
        p.row.inverse()
        self.ghost[...] = p.row.real
        apply_shear_phase(self.x_c, self.dky, e, 1.0, p.spec)
        p.inverse_y()
        return p.real

    def compute(self, sigma, t: float, gx_out, gy_out, pot_out=None) -> None:
        """g_x on the x faces and g_y on the y faces (module docstring) of the (nx, ny) block
        into ``gx_out``, ``gy_out`` (views into ghost-inclusive arrays are fine), and Phi at
        the centres into ``pot_out`` when given."""
        pot = self.solve(sigma, t)
        # the buffer itself (C-contiguous, rows padded) rather than the view pot of it
        sheet_face_accelerations(self.plan.buf, self.ghost, 1.0 / self.dx, 1.0 / self.dy,
                                 gx_out, gy_out)
        if pot_out is not None:
            pot_out[...] = pot

    def potential(self, sigma, t: float) -> np.ndarray:
        """Phi at the centres, a new (nx, ny) array (diagnostics)."""
        return self.solve(sigma, t).copy()

    def energy(self, sigma, t: float) -> float:
        """E = 1/2 sum Sigma Phi dx dy over the box (the mean of Sigma does not contribute:
        Phi has no K = 0 mode)."""
        pot = self.solve(sigma, t)
        return 0.5 * float(np.sum(np.asarray(sigma) * pot)) * self.dx * self.dy


@jit
def razor_thin_sum(spec, dkx, dky, dx, strain, ny, soft=0, eps=0.0):
    """sum over the modes of K_x k_y |spec|^2 w(|K| eps) / |K| (both signs of K: twice the
    half spectrum's 0 < n < ny/2), spec[m, n] the x and y transform of Phi in the sheared
    frame, K_x = 2 pi m_s / Lx + strain k_y wrapped into [-pi/dx, pi/dx) as in
    :func:`gridisc.gravity.sheet.apply_sheet_green`, k_y = n dky. The n = 0 column has k_y = 0
    and the y-Nyquist column of an even ny is zero in Phi: both are skipped.

    w is 1 without a softening (``soft`` 0) and otherwise the factor that makes the sum the
    stress of the softened kernel's own force (see ``gridisc.physics.sheet_gravity``):
    w(u) = (F(u) - u F'(u)) / F(u)^2, so 1 + 2u for the rational F = 1/(1 + u) (``soft`` 1)
    and (1 + u) e^u for the exponential F = e^-u (``soft`` 2)."""
    nx, nyh = spec.shape
    span = 2.0 * math.pi / dx
    half = 0.5 * span
    total = 0.0
    for m in range(nx):
        ms = m if 2 * m < nx else m - nx
        kx0 = dkx * ms
        for n in range(1, nyh):
            if 2 * n == ny:
                continue
            ky = dky * n
            kx = kx0 + strain * ky
            kx -= span * math.floor((kx + half) / span)
            c = spec[m, n]
            k = math.sqrt(kx * kx + ky * ky)
            w = 1.0
            if soft == 1:
                w = 1.0 + 2.0 * k * eps
            elif soft == 2:
                w = (1.0 + k * eps) * math.exp(k * eps)
            total += kx * ky * (c.real * c.real + c.imag * c.imag) * w / k
    return 2.0 * total
