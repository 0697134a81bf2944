"""Self-gravity on many MPI ranks (docs/parallel.md, issue 26 item 3): the slab transpose
gives the serial field bit for bit on 2, 3 and 4 ranks, and the self-gravitating scenes
(``disc`` with ``sg=true``, ``fragmentation``) give the serial run's bits on 2 and 3.

Skipped with the reason where mpi4py or an mpiexec is missing (``pip install -e ".[mpi]"``).
"""
from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from test_mpi import (
    TIMEOUT,
    _continues_as_serial,
    _env,
    _mpiexec,
    _ranks_give_the_serial_bits,
    _run,
    _serial_outputs,
    needs_mpi,
)

# The field on the ranks against the serial field of the same Sigma, computed in each rank's
# own process with the same provider (so with the same FFTW plans): exact equality, as the
# slab runs every number through the same transforms and kernels. Two calls in a row, so a
# transpose that left stale spectra behind would show. Rank 0 prints one line per rank.
FIELD_CHECK = textwrap.dedent("""
    import sys
    import numpy as np
    from gridisc.engine.mpi import MPIComm, local_grid
    from gridisc.mesh.grid import Grid
    from gridisc.gravity.field import Params, SelfGravityField
    from gridisc.gravity.slab import RankFFTProvider, SlabField
    nr, nphi, precision, threads = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
    comm = MPIComm()
    g = Grid(nr, 0.4, 5.0, nphi=nphi, spacing="log")
    s, e = comm.decompose(nr)
    lg = local_grid(g, g.i0 + s - comm.skip, g.i0 + e)
    sigma = 1.0 + 0.3 * np.random.default_rng(3).random((g.n, nphi))
    p = Params(precision=precision)
    fft = RankFFTProvider(comm, threads)
    serial = SelfGravityField(g, p, fft)
    gr, gphi, tq = np.zeros((g.n, nphi)), np.zeros((g.n, nphi)), np.zeros(g.n)
    serial.compute(sigma, gr, gphi, torques=tq)
    slab = SlabField(g, p, fft, comm, lg)
    rows = slice(lg.offset, lg.offset + lg.n)
    lsig = sigma[rows].copy()
    lgr, lgphi, ltq = np.full((lg.n, nphi), 7.0), np.full((lg.n, nphi), 7.0), np.zeros(lg.n)
    base = np.full((lg.n, nphi), 0.25)
    acc = np.zeros((lg.n, nphi))
    for _ in range(2):
        slab.compute(lsig, lgr, lgphi, acc_r=acc, base_r=base, torques=ltq)
    a = slice(lg.i0, lg.i1)
    cr, cphi = serial.compute_centres(sigma)
    lcr, lcphi = slab.compute_centres(lsig)
    own = slice(s - comm.skip, e)
    checks = dict(
        g_r=np.array_equal(lgr, gr[rows]), g_phi=np.array_equal(lgphi, gphi[rows]),
        acc=np.array_equal(acc, 0.25 + gr[rows]),
        torques=np.array_equal(ltq[a], tq[rows][a]),
        centres=np.array_equal(lcr, cr[own]) and np.array_equal(lcphi, cphi[own]),
        energy=slab.energy(lsig) == serial.energy(sigma))
    # a kernel rebuild between fields (adapt_every), then g_r alone, on another Sigma
    sigma2 = sigma[:, ::-1].copy()
    for f in (serial, slab):
        f.set_h(0.07)
    gr2 = np.zeros((g.n, nphi))
    serial.compute(sigma2, gr2)
    lgr2 = np.full((lg.n, nphi), 7.0)
    slab.compute(sigma2[rows].copy(), lgr2)
    checks["rebuilt"] = np.array_equal(lgr2, gr2[rows])
    rel = float(np.abs(lgr - gr[rows]).max() / np.abs(gr).max())
    bad = " ".join(k for k, v in checks.items() if not v) or "ok"
    how = "shared" if slab.heads is not None else "messages"
    line = f"RANK {comm.rank} {bad} {rel} {how}"
    lines = comm.comm.gather(line, root=0)       # one writer: the ranks' lines never mix
    for ln in lines if comm.root else ():
        print(ln, flush=True)
""")


def _field_check(tmp_path, ranks, nr, nphi, precision="double", threads=1,
                 transpose="auto"):
    """{rank: (failed checks or "ok", max relative difference of g_r)}; asserts that the
    transpose ran as asked (auto: the shared window, as every rank here is on one node)."""
    script = tmp_path / "field_check.py"
    script.write_text(FIELD_CHECK)
    env = {**_env(), "GRIDISC_TRANSPOSE": transpose}
    p = subprocess.run([_mpiexec(), "-n", str(ranks), sys.executable, str(script), str(nr),
                        str(nphi), precision, str(threads)], cwd=tmp_path, env=env,
                       capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert p.returncode == 0, p.stderr[-2000:]
    lines = [ln.split() for ln in p.stdout.splitlines() if ln.startswith("RANK")]
    assert len(lines) == ranks, p.stdout
    want = "messages" if transpose == "messages" else "shared"
    assert {ln[4] for ln in lines} == {want}, p.stdout
    return {int(ln[1]): (ln[2], float(ln[3])) for ln in lines}


@needs_mpi
@pytest.mark.parametrize("ranks,transpose", [(2, "auto"), (3, "auto"), (4, "auto"),
                                             (3, "messages")])     # (2 messages: below)
def test_slab_field_is_the_serial_field(ranks, transpose, tmp_path):
    """nr = 50: uneven ring blocks that cut the 32-row FFT blocks (r2c blocks of two ranks'
    rings, c2r blocks that two ranks need rows of); nphi = 96: 49 wavenumbers in two column
    blocks (32 and 17), so with 3 and 4 ranks some ranks hold no wavenumber. Both transposes:
    the node's shared window (auto, on this one machine) and the all-to-all messages."""
    out = _field_check(tmp_path, ranks, 50, 96, transpose=transpose)
    assert all(v == ("ok", 0.0) for v in out.values()), out


@needs_mpi
def test_slab_field_through_the_window_when_asked(tmp_path):
    """GRIDISC_TRANSPOSE=shared on one node: the window, the serial bits (nr = 64: ring
    blocks that fall on the 32-row FFT blocks)."""
    out = _field_check(tmp_path, 2, 64, 64, transpose="shared")
    assert all(v == ("ok", 0.0) for v in out.values()), out


def test_transpose_mode_from_the_environment(monkeypatch):
    """GRIDISC_TRANSPOSE: auto by default, the three words in any case, anything else
    refused in one line naming them."""
    from gridisc.errors import ConfigError
    from gridisc.gravity.slab import TRANSPOSE_ENV, transpose_mode
    monkeypatch.delenv(TRANSPOSE_ENV, raising=False)
    assert transpose_mode() == "auto"
    for word in ("shared", "Messages", " auto "):
        monkeypatch.setenv(TRANSPOSE_ENV, word)
        assert transpose_mode() == word.strip().lower()
    monkeypatch.setenv(TRANSPOSE_ENV, "window")
    with pytest.raises(ConfigError, match="auto, shared, messages"):
        transpose_mode()


@needs_mpi
def test_slab_field_single_precision_and_threads(tmp_path):
    """float32 transposes (complex64 messages) and two FFT workers per rank: still the serial
    bits (nphi = 160: 81 wavenumbers, three column blocks over two ranks)."""
    for transpose in ("auto", "messages"):
        out = _field_check(tmp_path, 2, 40, 160, "single", 2, transpose)
        assert all(v == ("ok", 0.0) for v in out.values()), (transpose, out)


SCENES = {
    # the disc with its own gravity, noise (a full 2D field) and a snapshot every 0.3
    "disc_sg": ["problem=disc", "sg=true", "grid.nr=32", "grid.nphi=64", "run.tmax=0.6",
                "io.dt_out=0.3", "noise=0.01"],
    # the axisymmetric field: its history's e_grav gathered once (on 2 ranks it was 1.87 times
    # the serial one before 2026-12-25, the fields the serial bits)
    "disc_sg_axisymmetric": ["problem=disc", "sg=true", "self_gravity.mode=axisymmetric",
                             "grid.nr=32", "grid.nphi=64", "run.tmax=0.6", "io.dt_out=0.3",
                             "noise=0.01"],
    # the fragmentation scene: adapt_every (a gathered h), the centred field and the scene's
    # own history quantities (on the gathered state), beta cooling; about 250 steps, a
    # snapshot every 0.01 outer orbit (four)
    "fragmentation": ["problem=fragmentation", "res=32", "orbits=0.03", "outputs=100",
                      "beta=3"],
}


@pytest.fixture(scope="module")
def serial_runs(tmp_path_factory):
    return _serial_outputs(SCENES, tmp_path_factory.mktemp("serial_sg"))


@needs_mpi
@pytest.mark.parametrize("ranks", [2, 3])
@pytest.mark.parametrize("scene", list(SCENES))
def test_self_gravity_ranks_give_the_serial_bits(scene, ranks, serial_runs, tmp_path):
    _ranks_give_the_serial_bits(SCENES[scene], ranks, serial_runs[scene], tmp_path)


@needs_mpi
def test_self_gravity_restart_crosses_rank_counts(serial_runs, tmp_path):
    """A serial fragmentation snapshot taken mid-run (the softening h re-measured by then, the
    torque integral j_sg under way) continued on 3 ranks gives the serial run's later
    snapshots and history: the operator's run state crosses rank counts."""
    serial = serial_runs["fragmentation"]
    out = tmp_path / "on3"
    _run([*SCENES["fragmentation"], f"restart={serial / 'snapshots' / 'snap_00001.h5'}",
          f"outdir={out}"], 3, tmp_path)
    assert len(_continues_as_serial(out, serial, 2)) >= 2


@needs_mpi
def test_a_bad_transpose_word_is_refused_in_one_line(tmp_path, monkeypatch):
    """GRIDISC_TRANSPOSE=bogus on 2 ranks: one error line and the configuration status, no
    hang (rank 0 reads the word and every rank raises it)."""
    monkeypatch.setenv("GRIDISC_TRANSPOSE", "bogus")
    p = _run(["problem=disc", "sg=true", "grid.nr=32", "grid.nphi=64", "run.tmax=0.1",
              f"outdir={tmp_path / 'd'}"], 2, tmp_path, check=False)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "GRIDISC_TRANSPOSE='bogus'" in lines[0], p.stderr


# -- serial: the layouts ---------------------------------------------------------------------

def test_column_split_is_contiguous_and_balanced():
    """Every serial column block goes to one rank, in order, and each boundary between ranks
    lies within half a block (16 wavenumbers) of its even place k m / N: the column stage is
    shared out as evenly as whole blocks allow (by the first wavenumber instead of the
    middle, 2 ranks at nphi = 1024 got 288 and 225)."""
    from gridisc.gravity.slab import column_split
    for m, block in ((513, 32), (49, 32), (33, 32), (1025, 32), (17, 4)):
        blocks = [(c0, min(block, m - c0)) for c0 in range(0, m, block)]
        for size in (1, 2, 3, 4, 7):
            split = column_split(blocks, size)
            assert split[0][0] == 0 and split[-1][1] == len(blocks)
            assert all(split[k][1] == split[k + 1][0] for k in range(size - 1))
            widths = [sum(w for _, w in blocks[b0:b1]) for b0, b1 in split]
            assert sum(widths) == m
            edges = np.cumsum(widths)[:-1]
            assert all(abs(c - (k + 1) * m / size) <= block / 2 for k, c in enumerate(edges)), \
                (m, size, widths)


def test_local_layout_is_the_local_grids():
    """The slab's idea of every rank's rows is what local_grid gives that rank."""
    from gridisc.engine.mpi import local_grid, split_rows
    from gridisc.gravity.slab import local_layout
    from gridisc.mesh.grid import Grid
    g = Grid(50, 0.4, 5.0, nphi=8, spacing="log")
    for size in (1, 2, 3, 4):
        blocks = split_rows(50, size)
        for k, ((s, e), (off, n)) in enumerate(zip(blocks, local_layout(blocks, g.ng, g.i0))):
            lg = local_grid(g, g.i0 + s - (0 if k == 0 else 1), g.i0 + e)
            assert (lg.offset, lg.n) == (off, n)
