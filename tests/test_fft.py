"""The FFT provider: both backends give numpy's transforms and the direct-sum field; wisdom;
lazy pyfftw import.

The backend is a test parameter: only its ``pyfftw`` value carries the skip mark, so where
pyfftw is missing the scipy fallback (what such a machine runs) is still tested in full."""
import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import gridisc
from gridisc.analysis.self_gravity_accuracy import direct_sum
from gridisc.errors import ConfigError
from gridisc.gravity.fft import FFTProvider, default_wisdom_path
from gridisc.gravity.field import Params, SelfGravityField
from gridisc.mesh.grid import Grid

ROUNDOFF = 1e-12    # two FFT libraries, different butterflies: ~1e-15 relative per transform

try:
    import pyfftw
except ImportError:      # the scipy fallback is what runs then, and what is tested
    pyfftw = None

needs_pyfftw = pytest.mark.skipif(pyfftw is None, reason="pyfftw does not import")
# every test of a backend takes this parameter: the skip is on the pyfftw value only
BACKENDS = [pytest.param("pyfftw", marks=needs_pyfftw), "scipy"]


@pytest.fixture
def wisdom(tmp_path):
    return tmp_path / "cache" / "w.json"


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(16, 12), (10, 9), (14,)])
def test_backends_agree_with_numpy(backend, shape, wisdom):
    x = np.random.default_rng(5).normal(size=shape)
    plan = FFTProvider(backend=backend, wisdom=wisdom).real_fft(shape)
    assert plan.backend == backend
    plan.real[...] = x
    plan.forward()
    ref = np.fft.rfftn(x)
    assert np.abs(plan.spec - ref).max() < ROUNDOFF * np.abs(ref).max()
    plan.inverse()                       # unnormalised: size * x
    assert np.abs(plan.real / plan.size - x).max() < ROUNDOFF * np.abs(x).max()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(8, 12), (5, 9)])
def test_padded_plan_equals_plan_of_padded_array(backend, shape, wisdom):
    x = np.random.default_rng(6).normal(size=shape)
    padded = np.zeros((2 * shape[0], shape[1]))
    padded[:shape[0]] = x
    ref = np.fft.rfftn(padded)
    plan = FFTProvider(backend=backend, wisdom=wisdom).padded_real_fft(*shape)
    plan.spec[...] = 99.0                  # stale values in the padding rows are cleared
    plan.real[...] = x
    plan.forward()
    assert np.abs(plan.spec - ref).max() < ROUNDOFF * np.abs(ref).max()
    plan.inverse()                         # the first rows of the padded inverse
    assert np.abs(plan.real / plan.size - x).max() < ROUNDOFF * np.abs(x).max()


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape, block, row_block",
                         [((8, 12), 3, 3), ((6, 10), 32, 32), ((5, 9), 2, 2)])
@pytest.mark.parametrize("extra", [1, -2])
@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_padded_convolution_equals_numpy(backend, threads, shape, block, row_block, extra,
                                         dtype, wisdom):
    """Both products of the blocked convolution equal numpy's padded transforms (column and
    row blocks that divide their axis or not, and blocks wider than it; one or two workers),
    each through its own output map: rows + extra rows of a two-tap combination with a shift
    along phi for output 0, and rows - extra rows of a weight, reading up to the last data
    row, for output 1 (with extra = -2 output 1 has more rows than the data, so it needs its
    own head instead of sharing the input's); and a second call with new data gives the new
    answer (no state left in the blocks). In float32 too, to float32 round-off."""
    # float32: 6e-8 a rounding, over a few butterfly levels, the kernels' rounding and the
    # two-tap map: 2e-6 of the largest value (the measured errors are 8e-8 to 5e-7)
    tol = ROUNDOFF if dtype == "float64" else 2e-6
    rows, ncols = shape
    m = ncols // 2 + 1
    rng = np.random.default_rng(8)
    tables = [rng.normal(size=(2 * rows, ncols)) for _ in range(2)]
    mirror = (-np.arange(ncols)) % ncols
    even, odd = 0.5 * (tables[0] + tables[0][:, mirror]), 0.5 * (tables[1] - tables[1][:, mirror])
    kernels = [np.fft.rfftn(even), np.fft.rfftn(odd)]
    out_rows = (rows + extra, rows - extra)
    plan = FFTProvider(backend=backend, threads=threads, wisdom=wisdom).padded_convolution(
        rows, ncols, block=block, out_rows=out_rows, row_block=row_block, dtype=dtype)
    assert plan.head.dtype == np.result_type(dtype, np.complex64)
    with pytest.raises(ValueError, match="parity"):        # half storage needs the symmetry
        plan.set_kernels(np.fft.rfftn(tables[0]), kernels[1], parity=(1, -1))
    plan.set_kernels(*kernels, parity=(1, -1))
    # output 0: a two-tap combination of neighbouring rows (clipped)
    n0, n1 = out_rows
    src = np.minimum(np.arange(n0), rows - 2)
    wa, wb = rng.normal(size=n0), rng.normal(size=n0)
    col = np.exp(-2j * np.pi * np.arange(m) / ncols)           # a shift by one cell along phi
    if ncols % 2 == 0:
        col[-1] = -1.0                                          # real at the Nyquist value
    with pytest.raises(ValueError, match="real filter"):
        plan.set_output_map(0, src, wa, wb, np.full(m, 1j))
    with pytest.raises(ValueError, match="data rows"):
        plan.set_output_map(0, src + 2, wa, wb, col)
    plan.set_output_map(0, src, wa, wb, col)
    # output 1: one tap, a weight per row, rows read in reverse down from the last data row
    src1 = (rows - 1 - np.arange(n1)) % rows
    w1 = rng.normal(size=n1)
    plan.set_output_map(1, src1, w1, np.zeros(n1), np.ones(m))
    for _ in range(2):
        x = rng.normal(size=shape)
        padded = np.zeros((2 * rows, ncols))
        padded[:rows] = x
        spec = np.fft.rfftn(padded)
        plan.forward_array(x)
        ys = [np.fft.irfftn(spec * k, s=padded.shape, axes=(0, 1))[:rows] * plan.size
              for k in kernels]
        # the shift: col = e^{-2 pi i n / ncols} is the spectrum of y[j - 1]
        ref0 = np.roll(wa[:, None] * ys[0][src] + wb[:, None] * ys[0][src + 1], 1, axis=1)
        got0, got1 = plan.inverse(0), plan.inverse(1)
        assert np.abs(got0 - ref0).max() < tol * np.abs(ref0).max()
        ref1 = w1[:, None] * ys[1][src1]
        assert np.abs(got1 - ref1).max() < tol * np.abs(ref1).max()


@pytest.mark.parametrize("shape", [(8, 12), (5, 9), (6, 2)])
def test_kernels_from_the_sum_of_an_even_and_an_odd_table(shape, wisdom):
    """set_kernels_from_sum(spectrum of even + odd) keeps the same half spectra as
    set_kernels(spectrum of even, of odd), to round-off; and its parity checks pass."""
    rows, ncols = shape
    rng = np.random.default_rng(3)
    t = rng.normal(size=(2 * rows, ncols))
    mirror = (-np.arange(ncols)) % ncols
    even = 0.5 * (t + t[:, mirror])
    t = rng.normal(size=(2 * rows, ncols))
    odd = 0.5 * (t - t[:, mirror])
    prov = FFTProvider(backend="scipy", wisdom=wisdom)
    a = prov.padded_convolution(rows, ncols)
    a.set_kernels(np.fft.rfftn(even), np.fft.rfftn(odd), parity=(1, -1))
    b = prov.padded_convolution(rows, ncols)
    b.set_kernels_from_sum(np.fft.rfftn(even + odd), 0.25)
    top = max(np.abs(k).max() for k in a._kt)
    for ka, kb in zip(a._kt, b._kt):
        assert np.abs(0.25 * ka - kb).max() < ROUNDOFF * top
    assert b._parity == (1.0, -1.0)
    with pytest.raises(ValueError, match="expected"):
        b.set_kernels_from_sum(np.zeros((rows, ncols // 2 + 1), complex))


@needs_pyfftw
@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("shape", [(10, 24), (7, 9)])
def test_kernels_from_the_table_in_the_blocks(shape, threads, wisdom):
    """set_kernels_from_table (the table's transform in the convolution's row and column
    blocks) keeps the half spectra set_kernels_from_sum keeps from a 2D transform of the
    same table, to round-off; the step's plans still transform the step's arrays after it
    (a convolution equals that of a plan given the kernels from the sum); and a process
    running only some column blocks (an MPI rank) gets those blocks' kernels bit for bit,
    and nothing in the others. 3-row and 2-column blocks: partial blocks of both kinds."""
    rows, ncols = shape
    rng = np.random.default_rng(5)
    t = rng.normal(size=(2 * rows, ncols))
    mirror = (-np.arange(ncols)) % ncols
    table = 0.5 * (t + t[:, mirror]) + 0.5 * (t - t[:, mirror]) * rng.normal()
    prov = FFTProvider(backend="pyfftw", threads=threads, wisdom=wisdom)
    kw = dict(block=2, row_block=3)
    a = prov.padded_convolution(rows, ncols, **kw)
    a.set_kernels_from_sum(np.fft.rfftn(table), 0.25)
    b = prov.padded_convolution(rows, ncols, **kw)
    b.set_kernels_from_table(table, 0.25)
    top = max(np.abs(k).max() for k in a._kt)
    for ka, kb in zip(a._kt, b._kt):
        assert np.abs(ka - kb).max() < ROUNDOFF * top
    assert b._parity == (1.0, -1.0)
    x = rng.normal(size=(rows, ncols))
    a.forward_array(x)
    b.forward_array(x)
    for which in (0, 1):
        ya, yb = a.inverse(which), b.inverse(which)
        assert np.abs(ya - yb).max() < ROUNDOFF * np.abs(ya).max()
    c = prov.padded_convolution(rows, ncols, **kw)
    c._cols_run = c._col_blocks[1:3]
    c.set_kernels_from_table(table, 0.25)
    lo, hi = c._cols_run[0][0], c._cols_run[-1][0] + c._cols_run[-1][1]
    for kb, kc in zip(b._kt, c._kt):
        assert np.array_equal(kb[lo:hi], kc[lo:hi])
        assert not kc[:lo].any() and not kc[hi:].any()
    with pytest.raises(ValueError, match="expected"):
        b.set_kernels_from_table(np.zeros((rows, ncols)))


@pytest.mark.parametrize("backend", BACKENDS)
def test_plan_starts_zeroed_and_keeps_its_arrays(backend, wisdom):
    """A plan hands back zeroed arrays (FFTW's planning scribbles on them) and transforms in
    place between the same two arrays, which callers keep references to."""
    plan = FFTProvider(backend=backend, wisdom=wisdom).real_fft((8, 6))
    real, spec = plan.real, plan.spec
    assert not real.any() and not spec.any()
    real[...] = 1.0
    plan.forward()
    assert plan.real is real and plan.spec is spec
    assert abs(spec[0, 0] - 48.0) < 1e-12                # the sum of 48 ones, exact
    plan.inverse()
    assert plan.real is real and np.abs(real - 48.0).max() < 1e-12


@needs_pyfftw
def test_wisdom_is_saved_and_loaded(wisdom):
    p = FFTProvider(backend="pyfftw", wisdom=wisdom)
    p.real_fft((24, 20))
    data = json.loads(wisdom.read_text())
    assert data["pyfftw"] == pyfftw.__version__ and len(data["wisdom"]) == 3
    assert not list(wisdom.parent.glob("*.tmp"))        # written atomically, no leftovers
    assert FFTProvider(backend="pyfftw", wisdom=wisdom).wisdom_loaded
    wisdom.write_text("not json")                        # a broken cache only costs time
    assert not FFTProvider(backend="pyfftw", wisdom=wisdom).wisdom_loaded


_PLAN = """
import sys, time, pathlib
from gridisc.gravity.fft import FFTProvider
w, shape, flag = pathlib.Path(sys.argv[1]), tuple(map(int, sys.argv[2].split('x'))), sys.argv[3]
p = FFTProvider(backend="pyfftw", wisdom=w)       # loads the cache as it is now
while flag != "-" and not pathlib.Path(flag).exists():
    time.sleep(0.02)                              # another process plans meanwhile
p.real_fft(shape)
"""

_HAS_PLAN = """
import sys, json, pyfftw
w = json.loads(open(sys.argv[1]).read())["wisdom"]
pyfftw.import_wisdom(tuple(x.encode("latin-1") for x in w))
for s in sys.argv[2:]:
    a = pyfftw.empty_aligned(tuple(map(int, s.split('x'))), dtype="float64")
    b = pyfftw.empty_aligned(a.shape[:-1] + (a.shape[-1] // 2 + 1,), dtype="complex128")
    pyfftw.FFTW(a, b, axes=tuple(range(a.ndim)), flags=("FFTW_MEASURE", "FFTW_WISDOM_ONLY"))
"""


@needs_pyfftw
def test_processes_sharing_the_cache_keep_each_others_plans(wisdom, tmp_path):
    """Two processes on one wisdom file: B loads it, A plans a shape and saves, then B plans
    another. B's save must keep A's plan (before 2026-12-25 it wrote its own wisdom over the
    file and A's was lost: a sweep's next run of A's size measured again, other bits). A
    third process plans both shapes from the file alone (FFTW_WISDOM_ONLY fails without)."""
    import subprocess
    import sys
    flag = tmp_path / "a_done"
    b = subprocess.Popen([sys.executable, "-c", _PLAN, str(wisdom), "38x22", str(flag)])
    subprocess.run([sys.executable, "-c", _PLAN, str(wisdom), "42x26", "-"], check=True,
                   timeout=120)
    flag.write_text("")
    assert b.wait(timeout=120) == 0
    subprocess.run([sys.executable, "-c", _HAS_PLAN, str(wisdom), "42x26", "38x22"],
                   check=True, timeout=120)
    assert (wisdom.parent / (wisdom.name + ".lock")).exists()


@needs_pyfftw
def test_wisdom_saved_says_whether_the_file_was_written(wisdom, tmp_path):
    """wisdom_saved is True once the plans' wisdom is written and False when the write fails
    (a cache path under a regular file: mkdir fails even as root), and the planning log's note
    says so instead of claiming the file."""
    from gridisc.physics.self_gravity import _wisdom_note
    ok = FFTProvider(backend="pyfftw", wisdom=wisdom)
    ok.real_fft((26, 20))
    assert ok.wisdom_saved is True and "saved in" in _wisdom_note(ok)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    bad = FFTProvider(backend="pyfftw", wisdom=blocker / "sub" / "w.json")
    bad.real_fft((28, 20))
    assert bad.wisdom_saved is False
    assert "could not be saved" in _wisdom_note(bad) and "plans at once" not in _wisdom_note(bad)
    assert _wisdom_note(FFTProvider(backend="pyfftw", wisdom=False)) == ""


def test_scipy_backend_writes_no_wisdom(wisdom):
    """The fallback has no planner: it neither reads nor writes the wisdom file."""
    p = FFTProvider(backend="scipy", wisdom=wisdom)
    p.real_fft((24, 20))
    p.padded_convolution(6, 10)
    assert p.backend == "scipy" and not p.wisdom_loaded and not wisdom.exists()


def test_default_wisdom_path(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_wisdom_path() == tmp_path / "gridisc" / "fftw_wisdom.json"


def test_bad_backend():
    with pytest.raises(ConfigError, match="backend"):
        FFTProvider(backend="fftpack")
    with pytest.raises(ConfigError, match="threads"):
        FFTProvider(threads=0)


# the field of a 32 x 64 grid against its O(N^2) direct sum: FFT round-off (~1e-13 measured
# in tests/test_self_gravity.py) with a margin, the bound that file uses
EXACT = 1e-10


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.fixture(scope="module")
def sg_grid():
    return Grid(32, 1.0, 10.0, nphi=64, spacing="log")


@pytest.fixture(scope="module")
def sg_sigma(sg_grid):
    return np.random.default_rng(2).uniform(0.5, 1.5, (sg_grid.n, sg_grid.nphi))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("mode", ["full", "axisymmetric"])
def test_field_equals_the_direct_sum(backend, mode, sg_grid, sg_sigma, wisdom):
    """Each backend's field is the direct sum over the cells (of the ring means, in
    axisymmetric mode), so the fallback is checked against the physics, not only against
    pyfftw."""
    g, sigma = sg_grid, sg_sigma
    f = SelfGravityField(g, Params(mode=mode), FFTProvider(backend=backend, wisdom=wisdom))
    assert f.fft.backend == backend
    gr, gp = f.compute_centres(sigma)
    if mode == "full":
        ref = direct_sum(g, sigma, Params())
        assert _rel(gr, ref[0]) < EXACT and _rel(gp, ref[1]) < EXACT
    else:
        ring = np.repeat(sigma.mean(axis=1, keepdims=True), g.nphi, axis=1)
        ref = direct_sum(g, ring, Params(), cols=[0])
        assert _rel(gr, np.repeat(ref[0], g.nphi, axis=1)) < EXACT and not gp.any()


@needs_pyfftw
@pytest.mark.parametrize("mode", ["full", "axisymmetric"])
def test_backends_give_the_same_field(mode, sg_grid, sg_sigma, wisdom):
    """The two backends' face fields agree to FFT round-off (a comparison of the two, so it
    needs both)."""
    g, sigma = sg_grid, sg_sigma
    out = []
    for backend in ("pyfftw", "scipy"):
        f = SelfGravityField(g, Params(mode=mode), FFTProvider(backend=backend, wisdom=wisdom))
        gr, gp = np.zeros((g.n, g.nphi)), np.zeros((g.n, g.nphi))
        f.compute(sigma, gr, gp)
        out.append((gr, gp))
    for a, b in zip(*out):
        assert np.abs(a - b).max() <= ROUNDOFF * max(np.abs(b).max(), 1.0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_threads_give_the_same_field(backend, sg_grid, wisdom):
    """Two FFT threads (pyfftw: two workers over the column blocks; scipy: workers=2) give
    the one-thread field to round-off."""
    g = sg_grid
    sigma = np.random.default_rng(4).uniform(0.5, 1.5, (g.n, g.nphi))
    res = []
    for threads in (1, 2):
        f = SelfGravityField(g, Params(), FFTProvider(threads=threads, backend=backend,
                                                      wisdom=wisdom))
        gr, gp = np.zeros((g.n, g.nphi)), np.zeros((g.n, g.nphi))
        f.compute(sigma, gr, gp)
        if backend == "pyfftw":
            assert len(f._pr._workers_blocks) == threads     # the blocks ran on two workers
        res.append((gr, gp))
    for a, b in zip(*res):
        assert np.abs(a - b).max() <= ROUNDOFF * np.abs(a).max()


def test_scene_without_self_gravity_never_imports_pyfftw(tmp_path):
    code = textwrap.dedent(f"""
        import sys
        import gridisc
        import gridisc.gravity.fft, gridisc.physics.self_gravity   # importing alone is lazy too
        from gridisc.config import parse_argv, resolve
        from gridisc.engine.simulation import Simulation
        cfg = resolve(parse_argv(["problem=disc", "nr=16", "nphi=32", "tmax=0.1",
                                  "outdir={tmp_path / 'run'}"]))
        Simulation(cfg).run()
        assert "pyfftw" not in sys.modules, "pyfftw was imported"
        assert "scipy.fft" not in sys.modules, "scipy.fft was imported"
        print("ok")
    """)
    root = os.path.dirname(os.path.dirname(gridisc.__file__))     # this checkout, not main
    env = dict(os.environ, PYTHONPATH=root + os.pathsep + os.environ.get("PYTHONPATH", ""))
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip().endswith("ok")


def test_an_estimate_plan_does_not_take_measure_wisdom():
    """planning=estimate is for bits that do not depend on what the wisdom cache holds: an
    ESTIMATE plan of a size that MEASURE has timed gives the same spectrum, bit for bit, as
    one planned before (FFTW answers a plan from wisdom of a more thorough effort, so it took
    MEASURE's plan, whose last bits differ at 128x96, until 2026-12-25); the MEASURE wisdom
    stays for the plans that want it."""
    pyfftw = pytest.importorskip("pyfftw")
    from gridisc.gravity.fft import FFTProvider
    shape = (128, 96)
    x = np.random.default_rng(3).random(shape)
    pyfftw.forget_wisdom()
    prov = FFTProvider(backend="pyfftw", wisdom=False)

    def spectrum(effort):
        p = prov.real_fft(shape, effort)
        p.real[...] = x
        p.forward()
        return p.spec.copy()
    before = spectrum("FFTW_ESTIMATE")
    measured = spectrum("FFTW_MEASURE")
    assert not np.array_equal(measured, before)     # two plans: the case can tell them apart
    assert np.array_equal(spectrum("FFTW_ESTIMATE"), before)
    assert np.array_equal(spectrum("FFTW_MEASURE"), measured)      # its wisdom is back
