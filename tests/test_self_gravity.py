"""FFT self-gravity: kernels against NumPy, exactness against direct sums, momentum, errors.

The Kuzmin-disc accuracy and FargoCPT-style checks are in test_self_gravity_accuracy.py; the
FFT provider's own tests in test_fft.py.
"""
import math

import numpy as np
import pytest

from gridisc.analysis.self_gravity_accuracy import direct_sum
from gridisc.errors import ConfigError
from gridisc.gravity.fft import FFTProvider
from gridisc.mesh.grid import Grid
from gridisc.kernels import self_gravity as K
from gridisc.gravity.field import Params, SelfGravityField, symmetric_coefficients

RTOL_KERNEL = 1e-13     # same arithmetic, another order or a stabler form: a few ulps
EXACT = 1e-10           # the bound: FFT round-off (~1e-13 measured) with margin


@pytest.fixture(scope="module")
def fft(tmp_path_factory):
    wisdom = tmp_path_factory.mktemp("wisdom") / "w.json"
    return FFTProvider(backend="auto", wisdom=wisdom)


@pytest.fixture(scope="module")
def grid():
    return Grid(48, 1.0, 10.0, nphi=96, spacing="log")


@pytest.fixture(scope="module")
def sigma(grid):
    return np.random.default_rng(11).uniform(0.2, 2.0, (grid.n, grid.nphi))


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


# -- kernels against NumPy ------------------------------------------------------------------

def test_fill_rows(grid, sigma):
    nr, i0 = grid.nr, grid.i0
    x = grid.r_c[i0:grid.i1] / grid.r_c[i0]
    for w in (x ** 0.5, x ** 1.5):
        for r0, r1 in ((0, nr), (3, 8), (nr - 1, nr)):    # a row block anywhere
            buf = np.full((r1 - r0, grid.nphi), 7.0)
            K.fill_rows(sigma, w, i0, r0, buf)
            np.testing.assert_allclose(buf, sigma[i0 + r0:i0 + r1] * w[r0:r1, None],
                                       rtol=RTOL_KERNEL, atol=0)


def test_fill_reduced_density_mean(grid, sigma):
    nr, i0 = grid.nr, grid.i0
    w = np.sqrt(grid.r_c[i0:grid.i1] / grid.r_c[i0])
    b = np.full(2 * nr, 7.0)
    K.fill_reduced_density_mean(sigma, w, i0, b)
    ref = np.zeros(2 * nr)
    ref[:nr] = sigma[grid.active].mean(axis=1) * w
    np.testing.assert_allclose(b, ref, rtol=RTOL_KERNEL, atol=0)


@pytest.mark.parametrize("eps2, lam2, chi2", [(0.015 ** 2, 0.0, 0.0), (0.0, 0.03, 0.001)])
def test_fill_kernel_tables(eps2, lam2, chi2):
    u = np.linspace(-2.0, 2.0, 41)
    phi = np.arange(32) * 2 * np.pi / 32
    shape = (u.size, phi.size)
    kr, kp, kpot = np.empty(shape), np.empty(shape), np.empty(shape)
    K.fill_kernel_tables(u, phi, eps2, lam2, chi2, kr, kp, kpot)
    U, P = np.meshgrid(u, phi, indexing="ij")
    d = eps2 * np.exp(U) + 2 * (np.cosh(U) - np.cos(P)) + lam2 * (np.exp(U) + np.exp(-U) - 2) \
        + chi2
    # the naive form cancels near (0, 0): relative round-off ~ 1e-16 / d, d >= 2e-4 here
    tol = 1e-11
    np.testing.assert_allclose(kpot, d ** -0.5, rtol=tol)
    np.testing.assert_allclose(kp, np.sin(P) * d ** -1.5, rtol=tol, atol=tol * np.abs(kp).max())
    np.testing.assert_allclose(kr, (1 + eps2 - np.cos(P) * np.exp(-U)) * d ** -1.5, rtol=tol,
                               atol=tol * np.abs(kr).max())


@pytest.mark.parametrize("eps2, lam2, chi2", [(0.015 ** 2, 0.0, 0.0), (0.0, 0.03, 0.001)])
def test_fill_kernel_sum_is_the_tables_combined(eps2, lam2, chi2):
    """The one-pass fill of full 2D mode: kr + kphi e^{-u} and kpot, bit for bit the tables
    of fill_kernel_tables combined the way the step uses them."""
    u = np.linspace(-2.0, 2.0, 41)
    phi = np.arange(32) * 2 * np.pi / 32
    shape = (u.size, phi.size)
    kr, kp, kpot = np.empty(shape), np.empty(shape), np.empty(shape)
    K.fill_kernel_tables(u, phi, eps2, lam2, chi2, kr, kp, kpot)
    emu = np.exp(-u)
    z, zpot = np.empty(shape), np.empty(shape)
    K.fill_kernel_sum(u, phi, eps2, lam2, chi2, emu, z, zpot)
    assert np.array_equal(z, kr + kp * emu[:, None]) and np.array_equal(zpot, kpot)


def test_store_and_ghost_rows(grid):
    """store_rows copies a block of face rows and does the accumulator; ghost_rows zeroes."""
    rng = np.random.default_rng(3)
    n, m, i0, i1 = grid.n, grid.nphi, grid.i0, grid.i1
    buf = rng.normal(size=(i1 + 1 - i0, m))
    acc0 = rng.normal(size=(n, m))
    base, ring = rng.normal(size=(n, m)), rng.normal(size=n)
    none = np.zeros(0)
    g_ref = np.zeros((n, m))
    g_ref[i0:i1 + 1] = buf

    def run(mode, b, bring, keep=True):
        g, acc = np.full((n, m), 9.0), acc0.copy()
        args = (keep, mode, b, bring, g, acc)
        K.store_rows(buf[:4], i0, *args)                # two blocks ...
        K.store_rows(buf[4:], i0 + 4, *args)
        zero = np.zeros((1, m))
        K.ghost_rows(0, i0, zero, *args)                # ... and the ghosts
        K.ghost_rows(i1 + 1, n, zero, *args)
        assert np.array_equal(g, g_ref if keep else np.full((n, m), 9.0))
        return acc
    assert np.array_equal(run(K.STORE, base, none), acc0)        # not asked to add
    assert np.array_equal(run(K.ADD, base, none), acc0 + g_ref)
    # ASSIGN: acc = base + g everywhere, bit for bit what a reset to base and ADD give
    assert np.array_equal(run(K.ASSIGN, base, none), base + g_ref)
    assert np.array_equal(run(K.ASSIGN_RING, base, ring), ring[:, None] + g_ref)
    # keep=False: the accumulator alone, the same bits, and the field array untouched
    assert np.array_equal(run(K.ASSIGN_RING, base, ring, keep=False), ring[:, None] + g_ref)
    assert np.array_equal(run(K.ADD, base, none, keep=False), acc0 + g_ref)


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("backend", ["pyfftw", "scipy"])
def test_faces_from_centres(grid, sigma, backend, threads, tmp_path):
    """compute() (face maps applied inside the convolution) equals the docstring's face
    formulas applied to compute_centres(): g_r linear in r (extrapolated at i0, i1), g_phi
    the mean of the two cells; ghost faces 0."""
    f = SelfGravityField(grid, Params(), FFTProvider(threads=threads, backend=backend,
                                                     wisdom=tmp_path / "w.json"))
    n, m, i0, i1 = grid.n, grid.nphi, grid.i0, grid.i1
    gr, gp = np.full((n, m), 9.0), np.full((n, m), 9.0)
    f.compute(sigma, gr, gp)
    cr, cp = f.compute_centres(sigma)
    gc = np.zeros((n, m))
    gc[i0:i1] = cr
    ref = np.zeros((n, m))
    for i in range(i0, i1 + 1):       # the docstring's formula, face by face
        a = min(max(i - 1, i0), i1 - 2)
        t = (grid.r_f[i] - grid.r_c[a]) / (grid.r_c[a + 1] - grid.r_c[a])
        ref[i] = gc[a] + t * (gc[a + 1] - gc[a])
    # the same sums in another order (spectral, not real-space, interpolation): round-off
    scale = np.abs(cr).max()
    assert np.abs(gr - ref).max() < 1e-12 * scale
    pc = np.zeros((n, m))
    pc[i0:i1] = cp
    assert np.abs(gp - 0.5 * (pc + np.roll(pc, 1, axis=1))).max() < 1e-12 * scale
    assert not gr[:i0].any() and not gr[i1 + 1:].any()
    assert not gp[:i0].any() and not gp[i1:].any()


def test_radial_faces_1d(grid):
    rng = np.random.default_rng(3)
    nr, n, m, i0, i1 = grid.nr, grid.n, grid.nphi, grid.i0, grid.i1
    br, wr = rng.normal(size=(nr, m)), rng.uniform(1, 2, nr)
    g1 = np.full((n, m), 9.0)
    K.radial_faces_from_centres_1d(br[:, 0].copy(), wr, grid.r_c, grid.r_f, i0, i1, g1)
    np.testing.assert_allclose(g1, np.repeat(ref_1d(grid, br, wr), m, axis=1),
                               rtol=RTOL_KERNEL, atol=1e-15)


def ref_1d(grid, br, wr):
    gc = np.zeros(grid.n)
    gc[grid.i0:grid.i1] = br[:grid.nr, 0] * wr
    out = np.zeros(grid.n)
    for i in range(grid.i0, grid.i1 + 1):
        a = min(max(i - 1, grid.i0), grid.i1 - 2)
        t = (grid.r_f[i] - grid.r_c[a]) / (grid.r_c[a + 1] - grid.r_c[a])
        out[i] = gc[a] + t * (gc[a + 1] - gc[a])
    return out[:, None]


# -- exactness against the direct sum -------------------------------------------------------

@pytest.mark.parametrize("kernel", ["plummer", "symmetric"])
def test_fft_equals_direct_sum(grid, sigma, fft, kernel):
    p = Params(kernel=kernel)
    f = SelfGravityField(grid, p, fft)
    gr, gp = f.compute_centres(sigma)
    ref = direct_sum(grid, sigma, p)
    assert rel(gr, ref[0]) < EXACT
    assert rel(gp, ref[1]) < EXACT
    assert rel(f.potential(sigma), ref[2]) < EXACT
    e_ref = 0.5 * np.sum(f.cell_mass(sigma) * ref[2])
    assert abs(f.energy(sigma) / e_ref - 1) < EXACT


# float32 round-off of the transforms and of the kernel spectra, over the ~log2(N) butterfly
# levels: measured 2-3e-7 of the largest value at 48x96; 2e-6 leaves a margin of 7
SINGLE = 2e-6


@pytest.mark.parametrize("backend", ["pyfftw", "scipy"])
@pytest.mark.parametrize("kernel", ["plummer", "symmetric"])
def test_single_precision_equals_direct_sum(grid, sigma, fft, backend, kernel, tmp_path):
    """precision=single: the direct sum to float32 round-off, and no better (the convolution
    really runs in float32), with both backends; the field lands in float64 arrays."""
    if backend == "pyfftw":
        pytest.importorskip("pyfftw")
    p = Params(kernel=kernel, precision="single")
    f = SelfGravityField(grid, p, FFTProvider(backend=backend, wisdom=tmp_path / "w.json"))
    gr, gp = f.compute_centres(sigma)
    ref = direct_sum(grid, sigma, Params(kernel=kernel))
    for got, want in ((gr, ref[0]), (gp, ref[1])):
        assert got.dtype == np.float64
        assert 1e-9 < rel(got, want) < SINGLE
    out_r, out_p = np.zeros((grid.n, grid.nphi)), np.zeros((grid.n, grid.nphi))
    f.compute(sigma, out_r, out_p)
    d = SelfGravityField(grid, Params(kernel=kernel), fft)
    dr, dp = np.zeros_like(out_r), np.zeros_like(out_p)
    d.compute(sigma, dr, dp)
    assert 1e-9 < rel(out_r, dr) < SINGLE and 1e-9 < rel(out_p, dp) < SINGLE


def test_compensation_is_fargo_term(grid, sigma, fft):
    """Excluding the self cell = the sum over all cells + G Sigma du dphi / eps_hat."""
    p = Params()
    f = SelfGravityField(grid, p, fft)
    gr, _ = f.compute_centres(sigma)
    every = direct_sum(grid, sigma, p, self_cell=True)[0]
    comp = sigma[grid.active] * f.du * grid.dphi / f.eps_hat
    assert abs(f.self_cell[0] - 1 / f.eps_hat) < 1e-12 / f.eps_hat   # K_r(0, 0) = 1/eps_hat
    assert rel(gr, every + comp) < EXACT
    assert np.abs(comp).max() > 0.01 * np.abs(gr).max()    # the term is not negligible here


@pytest.mark.parametrize("kernel", ["plummer", "symmetric"])
def test_axisymmetric_is_ring_mean_of_full(grid, sigma, fft, kernel):
    p = Params(kernel=kernel, mode="axisymmetric")
    f = SelfGravityField(grid, p, fft)
    gr, gp = f.compute_centres(sigma)
    ring = np.repeat(sigma.mean(axis=1, keepdims=True), grid.nphi, axis=1)
    ref = direct_sum(grid, ring, p, cols=[0])
    assert rel(gr, np.repeat(ref[0], grid.nphi, axis=1)) < EXACT
    assert not gp.any()
    # for an axisymmetric Sigma the full field is axisymmetric and equal to it
    full_r, _ = SelfGravityField(grid, Params(kernel=kernel), fft).compute_centres(ring)
    assert rel(gr, full_r) < EXACT
    assert rel(f.potential(sigma), np.repeat(ref[2], grid.nphi, axis=1)) < EXACT


def test_axisymmetric_on_1d_grid(fft):
    g1 = Grid(48, 1.0, 10.0, nphi=1, spacing="log")
    f = SelfGravityField(g1, Params(mode="axisymmetric"), fft)
    nk = f.nphi_kernel
    assert nk == round(2 * math.pi / f.du)        # square cells
    prof = 1.0 / g1.r_c
    gr, _ = f.compute_centres(prof[:, None])
    g2 = Grid(48, 1.0, 10.0, nphi=nk, spacing="log")
    ref = direct_sum(g2, np.repeat(prof[:, None], nk, axis=1), Params(), cols=[0])[0]
    assert rel(gr, ref) < EXACT
    out = np.full((g1.n, 1), 5.0)
    f.compute(prof[:, None], out, None)
    i = g1.i0 + 10            # an interior face: linear in r between its two centres
    t = (g1.r_f[i] - g1.r_c[i - 1]) / (g1.r_c[i] - g1.r_c[i - 1])
    ref_f = gr[10 - 1, 0] + t * (gr[10, 0] - gr[10 - 1, 0])
    assert abs(out[i, 0] - ref_f) < 1e-13 * np.abs(gr).max()
    assert not out[:g1.i0].any() and not out[g1.i1 + 1:].any()


def test_faces_match_centres_formula(grid, sigma, fft):
    f = SelfGravityField(grid, Params(), fft)
    gr_c, gp_c = f.compute_centres(sigma)
    gr, gp = np.full((grid.n, grid.nphi), 3.0), np.full((grid.n, grid.nphi), 3.0)
    f.compute(sigma, gr, gp)
    i0, i1, rc, rf = grid.i0, grid.i1, grid.r_c, grid.r_f
    for i in (i0, i0 + 1, i0 + 20, i1 - 1, i1):
        a = min(max(i - 1, i0), i1 - 2)
        t = (rf[i] - rc[a]) / (rc[a + 1] - rc[a])
        ref = gr_c[a - i0] + t * (gr_c[a + 1 - i0] - gr_c[a - i0])
        np.testing.assert_allclose(gr[i], ref, rtol=1e-12, atol=1e-14 * np.abs(gr_c).max())
    np.testing.assert_allclose(gp[i0:i1], 0.5 * (gp_c + np.roll(gp_c, 1, axis=1)), rtol=1e-12,
                               atol=1e-14 * np.abs(gp_c).max())
    assert not gr[:i0].any() and not gr[i1 + 1:].any()
    assert not gp[:i0].any() and not gp[i1:].any()
    again = np.empty_like(gr)
    f.compute(sigma, again, np.empty_like(gp))       # padding re-zeroed: same answer twice
    assert np.array_equal(again, gr)


# -- momentum -------------------------------------------------------------------------------

def net_force(grid, f, sigma):
    gr, gp = f.compute_centres(sigma)
    m = f.cell_mass(sigma)
    c, s = np.cos(grid.phi_c), np.sin(grid.phi_c)
    fx = np.sum(m * (gr * c - gp * s))
    fy = np.sum(m * (gr * s + gp * c))
    scale = np.sum(m * np.hypot(gr, gp))
    return math.hypot(fx, fy) / scale


def test_momentum(grid, sigma, fft):
    sym = net_force(grid, SelfGravityField(grid, Params(kernel="symmetric"), fft), sigma)
    plum = net_force(grid, SelfGravityField(grid, Params(), fft), sigma)
    print(f"net self-gravity force / sum m|g|: symmetric {sym:.2e}, plummer {plum:.2e}")
    assert sym < 1e-12      # pairwise antisymmetric: only round-off of ~N terms remains
    assert plum > 1e3 * sym  # Plummer with eps(field point) is not antisymmetric


# -- bad input ------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, params, match", [
    (dict(spacing="uniform"), Params(), "grid.spacing=log"),
    (dict(nphi=1, geometry="planar", spacing="log"), Params(mode="axisymmetric"),
     "grid.geometry=cylindrical"),
    (dict(spacing="log"), Params(eps_h=0.0), "eps_h"),
    (dict(spacing="log"), Params(kernel="symmetric", h=0.9), "self_gravity.h"),
    (dict(spacing="log"), Params(h=-0.1), "self_gravity.h"),
    (dict(nphi=1, spacing="log"), Params(), "mode=axisymmetric"),
    (dict(spacing="log"), Params(mode="axisymmetric", precision="single"), "mode=full"),
    (dict(spacing="log"), Params(precision="half"), "precision"),
])
def test_bad_input(kw, params, match, fft):
    kw = dict(dict(nphi=8), **kw)
    g = Grid(8, 1.0, 4.0, **kw)
    with pytest.raises(ConfigError, match=match) as exc:
        SelfGravityField(g, params, fft)
    assert "\n" not in str(exc.value)


# -- the operator, against a stand-in build context -----------------------------------------

def test_operator_adds_to_the_accumulators(grid, sigma, fft):
    from types import SimpleNamespace

    from gridisc.physics.self_gravity import SelfGravity
    from gridisc.engine.comm import SerialComm
    ctx = SimpleNamespace(grid=grid, eos=None, params=Params(), fft=fft, azimuthal=True,
                          threads=1, gm=1.0, comm=SerialComm())
    op = SelfGravity(ctx)
    shape = (grid.n, grid.nphi)
    base_r, base_phi = np.full(shape, -1.0), np.full(shape, 0.5)
    state = {"sigma": sigma, "gr": base_r.copy(), "gphi": base_phi.copy(),
             "g_sg_r": np.zeros(shape), "g_sg_phi": np.zeros(shape)}
    op.apply(state, 0.1)
    ref_r, ref_phi = np.zeros(shape), np.zeros(shape)
    op.field.compute(sigma, ref_r, ref_phi)
    assert np.array_equal(state["g_sg_r"], ref_r) and np.array_equal(state["g_sg_phi"], ref_phi)
    assert np.array_equal(state["gr"], base_r + ref_r)
    assert np.array_equal(state["gphi"], base_phi + ref_phi)
    e = op.history()["e_grav"](grid, state, None, op.params)
    assert e < 0 and e == op.field.energy(sigma)
    attrs = op.snapshot_attrs()
    assert attrs == {"self_gravity_kernel": "plummer", "self_gravity_mode": "full",
                     "self_gravity_precision": "double",
                     "self_gravity_eps": pytest.approx(0.015), "self_gravity_h": 0.05}
    with pytest.raises(ConfigError, match="mode=axisymmetric"):
        SelfGravity(SimpleNamespace(grid=grid, eos=None, params=Params(), fft=fft,
                                    azimuthal=False, threads=1, gm=1.0))


def test_compute_allocates_nothing(grid, sigma, fft):
    import tracemalloc
    f = SelfGravityField(grid, Params(), fft)
    if f.fft.backend != "pyfftw":
        pytest.skip("the scipy fallback allocates its results by design")
    gr, gp = np.zeros((grid.n, grid.nphi)), np.zeros((grid.n, grid.nphi))
    f.compute(sigma, gr, gp)                       # warm-up: numba dispatch, caches
    tracemalloc.start()
    before = tracemalloc.get_traced_memory()[1]
    for _ in range(3):
        f.compute(sigma, gr, gp)
    peak = tracemalloc.get_traced_memory()[1] - before
    tracemalloc.stop()
    # one (48, 96) float64 array is 37 kB: a few hundred bytes are interpreter bookkeeping
    assert peak < 2000, peak


def test_symmetric_coefficients():
    lam, chi = symmetric_coefficients(0.05)    # FargoCPT's values for h = 0.05 (research notes)
    assert abs(lam - 0.1735) < 1e-4 and abs(chi - 0.0305) < 1e-4


def test_patient_planning_gives_the_same_field(grid, sigma, tmp_path):
    """self_gravity.planning=patient changes only how FFTW plans: the same field to round-off
    (a different plan sums in a different order: 1e-13 is ~500 ulps of the largest value)."""
    pytest.importorskip("pyfftw")
    from gridisc.gravity.fft import FFTProvider
    a = SelfGravityField(grid, Params(), FFTProvider(wisdom=False))
    b = SelfGravityField(grid, Params(planning="patient"), FFTProvider(wisdom=False))
    ga, pa = a.compute_centres(sigma)
    gb, pb = b.compute_centres(sigma)
    assert rel(gb, ga) < 1e-13 and rel(pb, pa) < 1e-13
    with pytest.raises(ConfigError, match="fft effort"):
        FFTProvider(wisdom=False).real_fft((8,), effort="FFTW_SLOW")


def test_set_h_rebuilds_the_same_kernels(grid, sigma, fft):
    """A field rebuilt for another h equals one built for that h from the start, bit for bit."""
    a = SelfGravityField(grid, Params(h=0.05), fft)
    a.set_h(0.03)
    b = SelfGravityField(grid, Params(h=0.03), fft)
    ga, gb = (np.zeros((grid.n, grid.nphi)) for _ in range(2))
    pa, pb = (np.zeros((grid.n, grid.nphi)) for _ in range(2))
    a.compute(sigma, ga, pa)
    b.compute(sigma, gb, pb)
    assert a.eps_hat == b.eps_hat == pytest.approx(0.3 * 0.03)
    assert np.array_equal(ga, gb) and np.array_equal(pa, pb)
    c = SelfGravityField(grid, Params(h=0.05), fft)
    gc = np.zeros_like(ga)
    c.compute(sigma, gc, None)
    assert not np.allclose(gc, ga)            # the softening really changed the field
