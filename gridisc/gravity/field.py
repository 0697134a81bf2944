"""self_gravity: the disc's own softened gravity by FFT on a log grid (Baruteau & Masset 2008).

Continuous: for a field point (r, phi) and sources of mass m' at (r', phi'),

    Pot(r, phi) = -G sum' m' / sqrt(r^2 + r'^2 - 2 r r' cos(phi - phi') + eps^2),

with Plummer softening eps = eps_hat r at the *field* point (eps_hat = eps_h h, one h for the
whole disc), or the symmetric softening eps^2 = lam^2 (r - r')^2 + chi^2 r r' (Moldenhauer).
Only then does eps^2 / (r r') depend on u - u' = ln(r/r') alone, which makes the sum a
convolution in (u, phi); a softening eps = lambda H(r) of a flared disc would not be.

Discrete (u = ln(r/r0), r0 = r_c[i0]; cell mass by the same quadrature as the FFT,
m = Sigma r_c^2 du dphi at the centre; the true area (grid.vol_c dphi) is smaller by the
factor 2 tanh(du/2)/du = 1 - du^2/12 + ...):

    g_r(k, j)   = -G du dphi (r_k/r0)^{-1/2} sum_{(k',j') != (k,j)} S_r(k', j')   K_r(k-k', j-j')
    g_phi(k, j) = -G du dphi (r_k/r0)^{-3/2} sum_{(k',j') != (k,j)} S_phi(k', j') K_phi(k-k', j-j')
    Pot(k, j)   = -G du dphi r0 (r_k/r0)^{-1/2} sum_{(k',j') != (k,j)} S_phi(k', j') K_pot(...)

with S_r = Sigma (r/r0)^{1/2}, S_phi = Sigma (r/r0)^{3/2} and the kernels of
:func:`gridisc.kernels.self_gravity.fill_kernel_tables`. For Plummer, g_r is exactly
-dPot_i/dr_i of the discrete sum (the eps^2 term in K_r is d(eps^2)/dr). The sums are linear
convolutions: the radial axis is zero-padded to 2 nr, the azimuth is periodic and unpadded.

One forward transform per step: since r_k'/r0 = (r_k/r0) e^{-(u_k - u_k')},
S_phi(k') = (r_k/r0) e^{-(u_k - u_k')} S_r(k'), so g_phi is the same sum written as a
convolution of S_r,

    g_phi(k, j) = -G du dphi (r_k/r0)^{-1/2} sum' S_r(k', j') K'_phi(k-k', j-j'),
    K'_phi(d, j) = e^{-d du} K_phi(d, j),

and both components take the one transform of S_r (then two products and two inverses:
three transforms a step, not four). The factor e^{-d du} is at most e^{ln(rmax/rmin)} where
K_phi falls as e^{-3|u|/2}, so K'_phi still decays and the FFT's round-off stays that of g_r.

Self-force compensation: the self cell (k', j') = (k, j) is excluded by setting the kernel
tables to 0 at offset (0, 0) before they are transformed. For Plummer K_r(0, 0) = 1/eps_hat,
so this equals FARGO-ADSG's g_r += G Sigma du dphi / eps_hat after the convolution (tested),
without the cancellation; without it every cell feels a spurious inward pull. The symmetric
kernel has K_r(0, 0) = 0 already and is pairwise antisymmetric: it conserves momentum.

Mode ``axisymmetric``: the m = 0 part only, with 1D transforms of length 2 nr of the ring
mean <S_r>_phi against the ring kernel K_0(k) = sum_j K_r(k, j) over n_k azimuthal points
(self cell excluded), n_k = grid.nphi, or the integer nearest 2 pi / du (square cells) on a
1D grid. For nphi > 1 it equals the azimuthal mean of the ``full`` field of the ring-averaged
Sigma, to round-off. g_phi = 0.

Precision ``single`` (full mode): the convolution (S_r rows, their spectra, the column blocks,
the kernel spectra, the output maps) is float32/complex64; the kernel tables are computed and
transformed in float64 and rounded once, and the face values are stored into the float64
accelerations. The error against the direct sum is then float32 round-off, ~3e-7 of the
largest field at 48x96 (``double``: ~1e-14), far below the discretisation error of the field
(1e-4 to 1e-3 against the Kuzmin disc); FFTW's float32 c2c runs twice as fast and every block
moves half the bytes. The round-off is relative to the *largest* field: the field of a
perturbation of relative amplitude A is accurate to about 5e-8/A of itself (so single is for
seeds of 1e-4 and more; the disc scenes warn below, :func:`check_seed`). A steady disc stays
steady (the equilibrium test holds at the same ~1e-13: the balance is built with the float32
field, and a Sigma that moves by ~1e-13 nearly always rounds to the same float32 rows).

Faces: see :func:`face_maps` (g_r linear in r between the two neighbouring centres,
extrapolated at the boundary faces i0, i1; g_phi the mean of the two neighbouring cells; ghost
faces 0). Both are linear along the rows and the azimuthal filter is diagonal in the azimuthal
spectrum, so the convolution applies them, with the output weights, where its column blocks
leave the data, and its row blocks hand over face values ready to store
(:class:`~gridisc.gravity.convolution.PaddedConvolution`): no pass over the grid of its own.
The axisymmetric mode interpolates the same way in real space
(:func:`gridisc.kernels.self_gravity.radial_faces_from_centres_1d`).
"""
from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.gravity.fft import PLANNING, FFTProvider
from gridisc.kernels import self_gravity as K
from gridisc.config.params import param

log = logging.getLogger(__name__)

KERNELS = ("plummer", "symmetric")
MODES = ("full", "axisymmetric")
PRECISIONS = ("double", "single")
CHI_H_MAX = 0.6472 / 0.7543     # chi = 0.6472 h - 0.7543 h^2 > 0 needs h below this


@dataclasses.dataclass(frozen=True)
class Params:
    """FFT self-gravity of the disc on a log grid (Baruteau & Masset 2008)."""
    eps_h: float = param(0.3, "Plummer softening over the aspect ratio: eps = eps_h h r at the "
                         "field point (0.3 as FARGO-ADSG; 0.6, and 1.2 of Mueller, Kley & Meru "
                         "2012, are also used)", lo=0.0, lo_open=True)
    kernel: str = param("plummer", "softening: plummer (eps = eps_h h r) or symmetric "
                        "(Moldenhauer: eps^2 = lam^2 (r-r')^2 + chi^2 r r', from h; "
                        "conserves momentum)", choices=KERNELS)
    mode: str = param("full", "full 2D field, or axisymmetric (m = 0 only, 1D transforms; "
                      "runs on nphi = 1)", choices=MODES)
    planning: str = param("measure", "FFTW planner effort for the full-mode transforms: "
                          "measure (about 1 s cold at 512x1024) or patient (about 40 s cold, "
                          "then free from the saved wisdom; compute was 13-17 % faster before "
                          "the convolution was blocked, no gain in the bench since; that "
                          "wisdom then serves measure runs of the size too), or estimate "
                          "(no timing: the same plans, so the same bits, on any cache; "
                          "transforms 9 % slower at 512^2, 50 % at 1024^2)",
                          choices=PLANNING)
    precision: str = param("double", "floating point of the full-mode convolution: double "
                           "(the direct sum to ~1e-14) or single (float32 transforms and "
                           "kernel spectra: the direct sum to ~3e-7 of the largest field, "
                           "so for perturbations of 1e-4 and more; self-gravity about 28 % "
                           "cheaper at 512x1024)",
                           choices=PRECISIONS)
    h: float = param(0.05, "the one disc aspect ratio in eps_hat = eps_h h and in the "
                     "symmetric kernel's lam, chi; a scene sets it from its reference aspect "
                     "ratio", lo=0.0, lo_open=True)
    adapt_every: int = param(0, "every this many steps, re-measure h as the disc's mass-weighted "
                             "aspect ratio (adiabatic c_s / v_K) and re-transform the kernels "
                             "if it changed by more than adapt_tol, so the softening follows a "
                             "cooling disc (as FargoCPT does); 0: h stays fixed (FARGO-ADSG)",
                             lo=0)
    adapt_tol: float = param(1e-3, "relative change of the measured h that rebuilds the kernels",
                             lo=0.0)
    centred_field: bool = param(False, "also keep the field at the cell centres of each history "
                                "row's state (g_sg_r_c, g_sg_phi_c; one more convolution a "
                                "row), for a history's gravitational stress")


_DTYPES = {"double": np.float64, "single": np.float32}
_WARNED_RATIOS: set = set()      # rmax/rmin ratios the symmetric kernel has warned about


def symmetric_coefficients(h: float) -> tuple[float, float]:
    """(lam, chi) of the symmetric kernel: lam = 0.4571 h + 0.6737 sqrt(h),
    chi = 0.6472 h - 0.7543 h^2 (fitted for r_out/r_in = 12.5)."""
    return 0.4571 * h + 0.6737 * math.sqrt(h), 0.6472 * h - 0.7543 * h * h


def validate(grid, p: Params) -> None:
    """One-line ConfigErrors for what the FFT method cannot do."""
    if grid.geometry != "cylindrical":
        raise ConfigError("self_gravity needs grid.geometry=cylindrical (a planar grid has "
                          "no azimuth)")
    if grid.spacing != "log":
        raise ConfigError("self_gravity needs grid.spacing=log (the FFT convolution is in ln r)")
    if p.kernel not in KERNELS:
        raise ConfigError(f"self_gravity.kernel={p.kernel!r} is not one of {', '.join(KERNELS)}")
    if p.planning not in PLANNING:
        raise ConfigError(f"self_gravity.planning={p.planning!r} is not one of "
                          f"{', '.join(PLANNING)}")
    if p.mode not in MODES:
        raise ConfigError(f"self_gravity.mode={p.mode!r} is not one of {', '.join(MODES)}")
    if not p.eps_h > 0:
        raise ConfigError(f"self_gravity.eps_h={p.eps_h} must be > 0 (0.3, 0.6 or 1.2 are "
                          f"usual)")
    if not p.h > 0:
        raise ConfigError(f"self_gravity.h={p.h} must be > 0 (the disc's aspect ratio)")
    if p.kernel == "symmetric" and not p.h < CHI_H_MAX:
        raise ConfigError(f"self_gravity.h={p.h} gives chi <= 0 for kernel=symmetric: set "
                          f"self_gravity.h to the disc aspect ratio (0 < h < {CHI_H_MAX:.3f})")
    if p.precision not in PRECISIONS:
        raise ConfigError(f"self_gravity.precision={p.precision!r} is not one of "
                          f"{', '.join(PRECISIONS)}")
    if p.precision == "single" and p.mode != "full":
        raise ConfigError("self_gravity.precision=single needs self_gravity.mode=full (the "
                          "axisymmetric mode's 1D transforms are always double)")
    if p.mode == "full" and grid.nphi == 1:
        raise ConfigError("self_gravity.mode=full needs grid.nphi > 1: set "
                          "self_gravity.mode=axisymmetric on a 1D grid")


# below this seed amplitude the float32 field of the perturbation is off by more than ~1e-3
# of itself (its round-off is ~3e-7 of the largest field; measured for an m = 2 perturbation
# of amplitude A: 4e-6 at A = 1e-2, 5e-4 at 1e-4, 4e-2 at 1e-6)
SINGLE_MIN_SEED = 1e-4


def check_seed(params: Params, noise: float) -> None:
    """Warn (one line) when a scene seeds perturbations too small for precision=single."""
    if params.precision == "single" and 0.0 < noise < SINGLE_MIN_SEED:
        log.warning("self_gravity.precision=single: its round-off (~3e-7 of the largest field) "
                    "is ~%.0e of the field of a noise=%g perturbation: use "
                    "self_gravity.precision=double for small-amplitude studies",
                    5e-8 / noise, noise)


_NO_RING = np.zeros(0)


def _acc_args(out, acc, base):
    """(mode, base, base_ring, out, acc) for the row kernels: STORE, ADD, or acc = base + g
    with ``base`` a 2D array (ASSIGN) or a 1D one constant along rings (ASSIGN_RING)."""
    if acc is None:
        return K.STORE, out, _NO_RING, out, out
    if base is None:
        return K.ADD, acc, _NO_RING, out, acc
    if base.ndim == 1:
        return K.ASSIGN_RING, out, base, out, acc
    return K.ASSIGN, base, _NO_RING, out, acc


def face_maps(w, r_c, r_f, i0, i1, nphi):
    """The output maps (:meth:`PaddedConvolution.set_output_map`) that turn the two
    convolutions at the centres into face values, with the output weights, in the spectrum.

    ``w`` (nr): the output weight (-G du dphi (r/r0)^{-1/2}, the inverse FFT's 1/N is in the
    kernel transform), so the centre values are g_c[k, j] = w[k] y[k, j] for k = i - i0.

    - g_r at the radial (vr) faces i0 <= i <= i1 (output row f = i - i0, nr + 1 rows), linear
      in r through cells a, a+1 with a = min(max(i-1, i0), i1-2) (interpolation inside,
      linear extrapolation at i0 and i1):

          g_r[i, j] = (1 - t) g_c[a, j] + t g_c[a+1, j],   t = (r_f[i] - r_c[a]) / (r_c[a+1] - r_c[a]),

      src = a - i0, wa = (1 - t) w[a - i0], wb = t w[a + 1 - i0], col = 1;
    - g_phi at the azimuthal (vphi) faces (r_c[i], phi_f[j]), the mean of the two cells,
      g_phi[i, j] = (g_c[k, j-1] + g_c[k, j]) / 2, periodic in j: src = k, wa = w[k], wb = 0,
      and the filter col[n] = (1 + e^{-2 pi i n / nphi}) / 2 on wavenumber n (0 at the Nyquist
      wavenumber of an even nphi, where the mean of two cells is 0).

    Returns ((src, wa, wb, col) for g_r, the same for g_phi). The interpolation is exact
    algebra on the same numbers, so the faces equal the centre formula to round-off.
    """
    nr = w.shape[0]
    i = np.arange(i0, i1 + 1)
    a = np.minimum(np.maximum(i - 1, i0), i1 - 2)
    t = (r_f[i] - r_c[a]) / (r_c[a + 1] - r_c[a])
    ka = a - i0
    m = nphi // 2 + 1
    one = np.ones(m, np.complex128)
    mean = 0.5 * (1.0 + np.exp(-2j * np.pi * np.arange(m) / nphi))
    if nphi % 2 == 0:
        mean[nphi // 2] = 0.0
    mean[0] = 1.0
    return ((ka, (1.0 - t) * w[ka], t * w[ka + 1], one),
            (np.arange(nr), w.copy(), np.zeros(nr), mean))


def centre_maps(w, nphi):
    """Output maps of the centre values g_c = w y for both outputs (nr + 1 rows for the
    first, its last row a copy of row nr - 1; nr for the second), unfiltered."""
    nr = w.shape[0]
    m = nphi // 2 + 1
    k = np.minimum(np.arange(nr + 1), nr - 1)
    one = np.ones(m, np.complex128)
    return ((k, w[k], np.zeros(nr + 1), one), (np.arange(nr), w.copy(), np.zeros(nr), one))


class SelfGravityField:
    """The self-gravity accelerations of a Sigma field: plans, buffers and kernel transforms.

    Built once from (grid, params, fft provider); ``compute`` allocates nothing. ``eps_hat``
    is the dimensionless softening used: eps_h h (plummer) or chi (symmetric: eps / r at
    r = r'). With ``fft.threads`` > 1 the row and column blocks of the convolution run on
    that many workers.
    """

    def __init__(self, grid, params: Params, fft: FFTProvider | None = None):
        validate(grid, params)
        self.grid, self.params = grid, params
        self.fft = fft if fft is not None else FFTProvider()
        nr, nphi = grid.nr, grid.nphi
        i0, i1 = grid.i0, grid.i1
        self.i0, self.i1, self.nr = i0, i1, nr
        self.du = math.log(grid.rmax / grid.rmin) / nr
        self.r0 = float(grid.r_c[i0])
        x = grid.r_c[i0:i1] / self.r0
        self.w_r_in = np.sqrt(x)
        self.w_phi_in = x ** 1.5
        if params.kernel != "plummer":
            ratio = grid.rmax / grid.rmin
            if abs(ratio - 12.5) > 2.0 and ratio not in _WARNED_RATIOS:
                _WARNED_RATIOS.add(ratio)     # once: the equilibrium builds a field of its own
                log.warning("self_gravity kernel=symmetric: its lam, chi were fitted for "
                            "rmax/rmin = 12.5, this grid has %.3g", ratio)
        self.full = params.mode == "full"
        self.nphi_kernel = nphi if nphi > 1 else max(4, round(2 * math.pi / self.du))
        self.dphi_kernel = 2 * math.pi / self.nphi_kernel
        c = -self.du * self.dphi_kernel                          # -G du dphi, G = 1
        self.w_r_out = c / np.sqrt(x)
        t0 = self.fft.planning_time
        if self.full:       # one forward transform for both components (see the docstring)
            self._pr = self.fft.padded_convolution(nr, nphi, "FFTW_" + params.planning.upper(),
                                                   out_rows=(nr + 1, nr),
                                                   dtype=_DTYPES[params.precision],
                                                   **self._convolution_options())
            self._face_maps = face_maps(self.w_r_out, grid.r_c, grid.r_f, i0, i1, nphi)
            self._centre_maps = centre_maps(self.w_r_out, nphi)
            for which, mp in enumerate(self._face_maps):
                self._pr.set_output_map(which, *mp)
        else:
            # one FFTW thread at any run.threads: a threaded plan may take other algorithms,
            # and so other bits (as the sheet's did)
            self._pr = self.fft.real_fft((2 * nr,), threads=1)
        self._khat_r = None
        self._kplan = None          # the kernel tables' transform (full mode)
        self._tables = None         # K_phi and K_pot tables (reused by set_h)
        self.set_h(params.h)        # plans the kernel tables' transform too
        self.planning_time = self.fft.planning_time - t0
        self._zero_row = np.zeros((1, nphi))      # the field in the ghost rows
        self._torque_w = grid.r_c * grid.vol_c * grid.dphi    # ring_torques' weights

    def _convolution_options(self) -> dict:
        """Extra arguments of the provider's ``padded_convolution`` (on MPI ranks: the
        communicator, :class:`gridisc.gravity.slab.SlabField`)."""
        return {}

    def set_h(self, h: float) -> None:
        """(Re)build the kernel tables and their transforms for the aspect ratio h (at
        construction, and when ``adapt_every`` finds that the disc's h has changed)."""
        p = self.params
        self.h = float(h)
        if p.kernel == "plummer":
            self.eps_hat = p.eps_h * self.h
            eps2, lam2, chi2 = self.eps_hat ** 2, 0.0, 0.0
        else:
            lam, chi = symmetric_coefficients(self.h)
            if not chi > 0:
                raise PhysicalStateError(f"self_gravity: the disc's aspect ratio h = {h:.4g} "
                                         f"gives chi <= 0 for kernel=symmetric")
            self.eps_hat = chi
            eps2, lam2, chi2 = 0.0, lam * lam, chi * chi
        nr = self.nr
        k = np.arange(2 * nr)
        u = np.where(k <= nr, k, k - 2 * nr) * self.du
        phi = np.arange(self.nphi_kernel) * self.dphi_kernel
        shape = (2 * nr, self.nphi_kernel)
        if self.full and self._kplan is None:
            # the kernel tables' transform: one plan of the (2 nr, nphi) table, made at the
            # first build (planned like the step's, so free from the wisdom after the first
            # run); the kernel sum is filled straight into its input array. One FFTW thread
            # at any run.threads (a threaded 2D r2c gave other bits: 1.6e-13 at 256 x 128)
            self._kplan = self.fft.real_fft(shape, "FFTW_" + p.planning.upper(), threads=1)
        cell = [np.empty((1, 1)) for _ in range(3)]          # the kernels at (0, 0)
        K.fill_kernel_tables(u[:1], phi[:1], eps2, lam2, chi2, *cell)
        self.self_cell = (float(cell[0][0, 0]), float(cell[2][0, 0]))  # what is compensated
        self._kpot_hat = None
        self._kpot_w = None          # energy(): Re K_pot's spectrum, weighted
        if self.full:
            # one table, K_r + K'_phi (K'_phi = K_phi e^{-u}: g_phi from the transform of S_r),
            # filled straight into the plan's input, and one transform: K_r is even in phi and
            # K'_phi odd, so the convolution splits their spectra (set_kernels_from_sum) and
            # keeps half of each, with the inverse FFT's 1/N folded in. The self cell is left
            # out of every table (the self-force compensation)
            if self._tables is None:    # kept for rebuilds: a fresh 8 MB array faults in pages
                self._tables = (np.empty(shape),)
            kp, kpot = self._kplan, self._tables[0]
            K.fill_kernel_sum(u, phi, eps2, lam2, chi2, np.exp(-u), kp.real, kpot)
            kp.real[0, 0] = kpot[0, 0] = 0.0
            self._kpot = kpot
            if self._pr.table_transform:     # in the convolution's blocks (its columns only)
                self._pr.set_kernels_from_table(kp.real, 1.0 / kp.real.size)
            else:                            # float32 steps: the kernels from a float64 2D FFT
                kp.forward()
                self._pr.set_kernels_from_sum(kp.spec, 1.0 / kp.real.size)
        else:
            if self._tables is None:
                self._tables = (np.empty(shape), np.empty(shape))
            kr = np.empty(shape)
            kphi, kpot = self._tables
            K.fill_kernel_tables(u, phi, eps2, lam2, chi2, kr, kphi, kpot)
            kr[0, 0] = kpot[0, 0] = 0.0                  # the self-force compensation
            self._kpot = kpot.sum(axis=1)
            self._khat_r = self._transform(kr.sum(axis=1), self._khat_r)

    def _transform(self, table, out=None):
        """The (1D) kernel's transform (numpy) with the inverse FFT's 1/N folded in, into
        ``out`` (reused on a rebuild) or a new aligned array."""
        spec = np.fft.rfftn(table, axes=tuple(range(table.ndim)))
        hat = out if out is not None else self.fft.empty_aligned(spec.shape, np.complex128)
        np.multiply(spec, 1.0 / table.size, out=hat)
        return hat

    # -- the per-step path -------------------------------------------------------------------
    def _transform_density(self, sigma) -> None:
        """S_r = sigma (r/r0)^{1/2}, its forward transform and (full mode) both products, into
        the output maps (:class:`gridisc.gravity.convolution.PaddedConvolution`)."""
        p = self._pr
        if self.full:
            fill, w, i0 = K.fill_rows, self.w_r_in, self.i0
            p.forward(lambda r0, r1, buf: fill(sigma, w, i0, r0, buf))
        else:
            K.fill_reduced_density_mean(sigma, self.w_r_in, self.i0, p.real)
            p.forward()
            np.multiply(p.spec, self._khat_r, out=p.spec)
            p.inverse()

    def compute(self, sigma, gr_out, gphi_out=None, acc_r=None, acc_phi=None,
                base_r=None, base_phi=None, keep=True, torques=None) -> None:
        """Write the accelerations at the staggered faces into gr_out (and gphi_out).

        ``sigma``, ``gr_out``, ``gphi_out``: ghost-inclusive (grid.n, grid.nphi) arrays;
        gphi_out may be None, and g_phi is then not computed (axisymmetric mode writes 0 to
        it). ``acc_r``, ``acc_phi`` (optional, same shape): the summed-gravity accumulators,
        updated in the same pass that writes the faces: acc += g, or, with ``base_r`` /
        ``base_phi`` given, acc = base + g on every face (see
        :func:`gridisc.kernels.self_gravity.store_rows`; a 1D base is one value per ring).
        ``keep=False`` (full mode, with accumulators) leaves gr_out and gphi_out untouched:
        the accumulators alone are written. ``torques`` (optional, (grid.n,), full mode with
        gphi_out): the torque of this field on each active ring's mass,
        :func:`gridisc.kernels.self_gravity.ring_torques`, from the g_phi rows in the same
        pass (the axisymmetric mode has none: g_phi = 0).
        One forward transform of S_r, then g_r and g_phi in turn, row block by row block.
        """
        g = self.grid
        self._transform_density(sigma)
        if not self.full:
            K.radial_faces_from_centres_1d(self._pr.real, self.w_r_out, g.r_c, g.r_f,
                                           self.i0, self.i1, gr_out)
            if acc_r is not None:
                b = acc_r if base_r is None else base_r
                np.add(b if b.ndim == 2 else b[:, None], gr_out, out=acc_r)
            if gphi_out is not None:
                gphi_out[...] = 0.0
            return
        store, p = K.store_rows, self._pr
        i0, i1, n = self.i0, self.i1, g.n
        outputs, ghosts = [], []
        for which, out, acc, base, last in ((0, gr_out, acc_r, base_r, i1 + 1),
                                            (1, gphi_out, acc_phi, base_phi, i1)):
            if out is None:
                continue
            args = (keep or acc is None,) + _acc_args(out, acc, base)
            tq = torques is not None and which == 1     # g_phi's rows: the ring torques too

            def consume(f0, f1, buf, args=args, tq=tq):
                store(buf, i0 + f0, *args)
                if tq:
                    K.ring_torques(buf, i0 + f0, sigma, self._torque_w, torques)
            outputs.append((which, consume))
            ghosts.append((last, args))
        p.inverse_rows_of(outputs)          # both outputs in one pass of the workers
        for last, args in ghosts:
            K.ghost_rows(0, i0, self._zero_row, *args)
            K.ghost_rows(last, n, self._zero_row, *args)

    def compute_centres(self, sigma) -> tuple[np.ndarray, np.ndarray]:
        """(g_r, g_phi) at the active cell centres, shape (nr, nphi) (allocates; diagnostics)."""
        nr, nphi = self.nr, self.grid.nphi
        if not self.full:
            self._transform_density(sigma)
            gr = np.repeat((self._pr.real[:nr] * self.w_r_out)[:, None], nphi, axis=1)
            return gr, np.zeros((nr, nphi))
        p = self._pr
        try:
            for which, mp in enumerate(self._centre_maps):
                p.set_output_map(which, *mp)
            self._transform_density(sigma)
            return p.inverse(0)[:nr], p.inverse(1)
        finally:
            for which, mp in enumerate(self._face_maps):
                p.set_output_map(which, *mp)

    # -- diagnostics (may allocate) ----------------------------------------------------------
    def cell_mass(self, sigma) -> np.ndarray:
        """m = Sigma r_c^2 du dphi at the active centres: the quadrature of the convolution."""
        rc = self.grid.r_c[self.i0:self.i1]
        return sigma[self.i0:self.i1] * (rc ** 2 * self.du * self.grid.dphi)[:, None]

    def potential(self, sigma) -> np.ndarray:
        """Pot at the active centres, shape (nr, nphi), self cell excluded (see the module
        docstring; for the symmetric kernel, the pair potential whose softening it uses)."""
        return self._potential(sigma)

    def _potential(self, sigma) -> np.ndarray:
        """:meth:`potential` of the Sigma given, whole: what :meth:`energy` sums (a subclass
        that overrides ``potential`` to gather first, SlabField, hands energy the gathered
        Sigma already; before 2026-12-25 it gathered again, and e_grav on 2 ranks was 1.87
        times the serial one)."""
        nr = self.nr
        act = sigma[self.i0:self.i1]
        if self.full:
            s = np.zeros((2 * nr, self.grid.nphi))
            s[:nr] = act * self.w_phi_in[:, None]
        else:
            s = np.zeros(2 * nr)
            s[:nr] = act.mean(axis=1) * self.w_phi_in
        if self._kpot_hat is None:
            self._kpot_hat = np.fft.rfftn(self._kpot)
        axes = tuple(range(s.ndim))
        conv = np.fft.irfftn(np.fft.rfftn(s) * self._kpot_hat, s=s.shape, axes=axes)[:nr]
        w = self.r0 * self.w_r_out                      # -G du dphi r0 (r/r0)^{-1/2}
        if self.full:
            return conv * w[:, None]
        return np.repeat((conv * w)[:, None], self.grid.nphi, axis=1)

    def energy(self, sigma) -> float:
        """E = 1/2 sum_i m_i Pot_i over the active cells (the pair energy, self excluded).

        Full mode, by Parseval's theorem on the padded grid: with s = Sigma (r/r0)^{3/2} (zero
        in the padding rows), m_i = Sigma r^2 du dphi and Pot = r0 w_out (K_pot * s), w_out =
        -G du dphi (r/r0)^{-1/2}, each m_i Pot_i = C s_i (K_pot * s)_i with
        C = -G r0^3 du^2 dphi^2, so

            E = C / (2 N) sum_k |S_k|^2 Re K_pot,k

        over the spectrum of the N = 2 nr nphi padded cells (K_pot is real, so the imaginary
        parts cancel in pairs); on the r2c half each wavenumber 0 < m < nphi/2 stands for two.
        One forward transform with the kernel tables' plan, against a numpy convolution
        (three transforms): 25 -> 7-10 ms at 512 x 1024. Axisymmetric mode sums m Pot."""
        if not self.full:
            pot = self._potential(sigma)
            return 0.5 * float(np.sum(self.cell_mass(sigma) * pot))
        kp, nr = self._kplan, self.nr
        if self._kpot_w is None:
            kp.real[...] = self._kpot
            kp.forward()
            ncols = kp.real.shape[1]
            pairs = np.full(kp.spec.shape[1], 2.0)
            pairs[0] = 1.0
            if ncols % 2 == 0:
                pairs[-1] = 1.0
            self._kpot_w = kp.spec.real * (pairs / kp.real.size)
        np.multiply(sigma[self.i0:self.i1], self.w_phi_in[:, None], out=kp.real[:nr])
        kp.real[nr:] = 0.0
        kp.forward()
        c = self.r0 ** 3 * self.du * self.grid.dphi * (-self.du * self.dphi_kernel)
        return 0.5 * c * K.weighted_power(kp.spec, self._kpot_w)
