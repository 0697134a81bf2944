"""Every class of bad input and what it gets: one list, the source of ``docs/errors.md``
(``python -m gridisc describe --errors``) and of the test cases (tests/test_errors.py, and the
simple ones in tests/test_cli.py).

A case is a command line (``words``, or ``setup(tmp_path) -> words`` when it needs files made
first), the exit status, a fragment of the one-line message, and the row of the docs table.
Exit statuses: 2 bad input (nothing written, no output touched), 3 a run that stopped on an
unphysical state or at ``run.max_steps`` (its outputs so far kept), 4 an output that could not
be written (everything written before it kept), 141 output into a closed pipe.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Callable


@dataclasses.dataclass(frozen=True)
class Case:
    what: str                               # the docs row: the bad input
    code: int                               # exit status
    message: str                            # a fragment of the one-line message
    words: tuple[str, ...] = ()
    setup: Callable[[Path], list[str]] | None = None    # makes files, returns the words
    pipe: bool = False                      # stdout is a pipe closed by its reader
    example: str = ""                       # the docs' example when words need a setup

    def argv(self, tmp_path: Path) -> list[str]:
        return list(self.setup(tmp_path)) if self.setup else list(self.words)

    @property
    def shown(self) -> str:
        return self.example or " ".join(self.words)


# -- setups: files a case needs -------------------------------------------------------------
def _finished_run(tmp_path: Path, name: str = "src", *words: str) -> Path:
    import gridisc                  # the front door, not the CLI: the table drives the CLI
    out = tmp_path / name
    if not out.exists():
        summary = gridisc.run(["problem=shock", "nr=50", "tmax=0.05", "dt_out=0.025", *words,
                               f"outdir={out}"])
        assert summary["status"] == "ok", f"the setup run failed ({summary['status']})"
    return out


def corrupt(path: Path, where: str = "middle") -> Path:
    """A copy of snapshot ``path`` with 64 bytes inverted (a bit-flipped file), beside it."""
    data = bytearray(Path(path).read_bytes())
    k = {"middle": int(0.92 * len(data)),                  # the root's metadata blocks
         "config": data.find(b'"config"'),                 # the resolved config's JSON
         "format": data.find(b"format_version")}[where]
    for j in range(k, min(k + 64, len(data))):
        data[j] ^= 0xFF
    bad = Path(path).with_name(f"flipped_{where}.h5")
    bad.write_bytes(bytes(data))
    return bad


def _restart_corrupted(tmp_path):
    snap = _finished_run(tmp_path) / "snapshots" / "snap_00001.h5"
    return [f"restart={corrupt(snap)}", f"outdir={tmp_path / 'cont'}"]


def _binary_config(tmp_path):
    f = tmp_path / "binary.toml"
    f.write_bytes(bytes(range(256)) * 4)
    return ["problem=shock", f"config={f}"]


def _bad_toml(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[grid\nnr = 3")
    return ["problem=shock", f"config={f}"]


def _later_snapshots(tmp_path):
    snap = _finished_run(tmp_path) / "snapshots" / "snap_00001.h5"
    return [f"restart={snap}"]


def _other_run(tmp_path):
    a = _finished_run(tmp_path)
    b = _finished_run(tmp_path, "other", "q=2")
    import shutil
    foreign = a / "snapshots" / "snap_00009.h5"
    shutil.copy(b / "snapshots" / "snap_00001.h5", foreign)
    return [f"restart={foreign}", "overwrite=true"]


def _restart_changed(tmp_path):
    snap = _finished_run(tmp_path) / "snapshots" / "snap_00001.h5"
    return [f"restart={snap}", "q=2", f"outdir={tmp_path / 'cont'}"]


def _regrid_hllc(tmp_path):
    out = tmp_path / "hllc"
    if not out.exists():
        import gridisc
        summary = gridisc.run(["problem=shock", "solver=hllc", "nr=100", "tmax=0.1",
                               f"outdir={out}"])
        assert summary["status"] == "ok", f"the setup run failed ({summary['status']})"
    return [f"restart={out / 'snapshots' / 'snap_00000.h5'}", "regrid=2",
            f"outdir={tmp_path / 'hllc_fine'}"]


def _restart_sg_off(tmp_path):
    out = tmp_path / "sg"
    if not out.exists():
        import gridisc
        summary = gridisc.run(["problem=disc", "nr=32", "nphi=64", "sg=true", "sigma0=4e-3",
                               "tmax=0.5", f"outdir={out}"])
        assert summary["status"] == "ok", f"the setup run failed ({summary['status']})"
    return [f"restart={out / 'snapshots' / 'snap_00000.h5'}", "sg=false",
            f"outdir={tmp_path / 'cont'}"]


def _restart_other_problem(tmp_path):
    snap = _finished_run(tmp_path) / "snapshots" / "snap_00001.h5"
    return [f"restart={snap}", "problem=riemann", f"outdir={tmp_path / 'cont'}"]


def _sweep_table_unwritable(tmp_path):
    d = tmp_path / "sw"
    (d / "table.csv").mkdir(parents=True)      # as a full disk does: the write fails
    return ["sweep", "problem=shock", "q=0,1", "nr=50", "tmax=0.05", "workers=1",
            f"outdir={d}"]


def _existing_outdir(tmp_path):
    out = _finished_run(tmp_path)
    return ["problem=shock", "nr=50", "tmax=0.05", f"outdir={out}"]


def _unwritable(tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    return ["problem=shock", "nr=50", "tmax=0.05", f"outdir={f}/sub"]


def _max_steps(tmp_path):
    return ["problem=shock", "nr=50", "max_steps=3", f"outdir={tmp_path / 'ms'}"]


def _unphysical(tmp_path):
    return ["problem=shock", "nr=200", "q=10", "cfl=1", "retries=0",
            f"outdir={tmp_path / 'bad'}"]


# -- the list -------------------------------------------------------------------------------
# the simple command-line classes first (tests/test_cli.py runs these against an existing run
# that must stay untouched)
SIMPLE = [
    Case("unknown problem", 2, "unknown problem 'nosuch'", ("problem=nosuch",)),
    Case("misspelt problem", 2, "did you mean shock", ("problem=shok",)),
    Case("unknown bare key", 2, "did you mean", ("problem=shock", "nrr=100")),
    Case("unknown section key", 2, "grid.nr", ("problem=shock", "grid.nrr=100")),
    Case("key of an inactive operator (bare)", 2, "point_mass is not active",
         ("problem=riemann", "gm=2")),
    Case("key of an inactive operator (section.key)", 2, "point_mass is not active",
         ("problem=riemann", "point_mass.gm=2")),
    Case("ZEUS key under another solver", 2, "solver=hllc does not use it",
         ("problem=riemann", "solver=hllc", "q=1")),
    Case("hllc key under ZEUS", 2, "only with solver=hllc", ("problem=shock", "limiter=mc")),
    Case("ZEUS's orbital step limit under HLLC", 2, "would do nothing here",
         ("problem=shock", "solver=hllc", "point_mass.omega_dt=0.01")),
    Case("a Courant number for the exact solution", 2, "takes no time steps",
         ("problem=riemann", "solver=exact", "cfl=0.3")),
    Case("not an int", 2, "is not a valid int", ("problem=shock", "nr=abc")),
    Case("not a float", 2, "is not a valid float", ("problem=shock", "q=fast")),
    Case("not a bool", 2, "is not a valid bool", ("problem=shock", "overwrite=maybe")),
    Case("too few cells", 2, "must be >= 4", ("problem=shock", "nr=3")),
    Case("negative q", 2, "must be >= 0", ("problem=shock", "q=-1")),
    Case("cfl = 0", 2, "must be > 0", ("problem=shock", "cfl=0")),
    Case("cfl > 1", 2, "must be <= 1", ("problem=shock", "cfl=1.5")),
    Case("tmax = 0", 2, "must be > 0", ("problem=shock", "tmax=0")),
    Case("tmax < 0", 2, "must be > 0", ("problem=shock", "tmax=-1")),
    Case("value outside the choices", 2, "is not one of uniform, log",
         ("problem=shock", "spacing=cubic")),
    Case("unknown Riemann case", 2, "did you mean riemann.case=toro5",
         ("problem=riemann", "case=toro9")),
    Case("missing config file", 2, "does not exist",
         ("problem=shock", "config=/nonexistent/x.toml")),
    Case("a word without =", 2, "expected key=value", ("problem=shock", "nr")),
    Case("a key given twice", 2, "is given twice", ("problem=shock", "nr=10", "nr=20")),
    Case("a key given bare and dotted", 2, "grid.nr is given twice",
         ("problem=shock", "nr=100", "grid.nr=200")),
    Case("a Riemann discontinuity outside the grid", 2, "x0=2 is outside the grid",
         ("problem=riemann", "x0=2")),
    Case("a shock's density step outside the grid", 2, "r_jump=5 is outside the grid",
         ("problem=shock", "r_jump=5")),
    Case("a disc with r_in above r_out", 2, "must be below r_out",
         ("problem=fragmentation", "res=32", "r_in=30")),
    Case("snapshots that would flood the disk", 2, "beyond io.max_output_gb=5",
         ("problem=shock", "dt_out=1e-9")),
    Case("outputs far finer than the time step", 2, "times below the first time step",
         ("problem=fragmentation", "res=32", "outputs=1e6", "orbits=0.01")),
    Case("custom-case key without case=custom", 2, "set case=custom",
         ("problem=riemann", "rho_l=2")),
    Case("incomplete custom case", 2, "needs u_l", ("problem=riemann", "case=custom", "rho_l=1")),
    Case("non-positive custom state", 2, "must be > 0",
         ("problem=riemann", "case=custom", "rho_l=-1", "u_l=0", "p_l=1", "rho_r=1", "u_r=0",
          "p_r=1")),
    Case("geometry a scene cannot use", 2, "riemann needs grid.geometry=planar",
         ("problem=riemann", "solver=zeus", "grid.geometry=cylindrical", "rmin=0.5")),
    Case("solver a scene cannot use", 2, "cannot run problem shock",
         ("problem=shock", "solver=exact")),
    Case("2D grid for a 1D reference solver", 2, "runs 1D scenes only",
         ("problem=shock", "solver=hllc", "nphi=4")),
    Case("rotating frame on a planar scene", 2, "set grid.omega_frame=0",
         ("problem=riemann", "omega_frame=1")),
    Case("arrays that cannot fit in memory (1D)", 2, "of memory, but",
         ("problem=shock", "nr=1000000000000")),
    Case("arrays that cannot fit in memory (2D)", 2, "lower grid.nr or grid.nphi",
         ("problem=disc", "nr=100000", "nphi=100000")),
    Case("nonexistent restart snapshot", 2, "no such snapshot",
         ("restart=/nonexistent/snap_00001.h5",)),
    Case("a fixed softening that the adaptive one would replace", 2,
         "add self_gravity.adapt_every=0", ("problem=fragmentation", "self_gravity.h=0.05")),
    Case("the alpha band outside the fragmentation disc", 2, "must lie in (0, r_out)",
         ("problem=fragmentation", "band_lo=0")),
    Case("the alpha band's outer edge beyond the fragmentation disc", 2, "give band_hi <= r_out",
         ("problem=fragmentation", "band_hi=1000")),
    Case("an axisymmetric blob", 2, "problem blob needs grid.nphi >= 2",
         ("problem=blob", "nphi=1")),
    Case("the HLLC reference on the disc", 2, "cannot run problem disc",
         ("problem=disc", "nphi=1", "solver=hllc")),
    Case("a self-gravitating sheet one cell wide", 2, "needs at least 2 cells in x and in y",
         ("problem=sheet", "n=32", "ny=1", "sg=true")),
    Case("the sheet's softening length without a softening", 2, "needs a softening",
         ("problem=sheet", "sg=true", "sheet.eps=1")),
    Case("a relaxed start's beta without a relaxed start", 2, "this run has none",
         ("problem=sheet", "cooling=true", "beta_cooling.relax_beta=5")),
    Case("two shock probes that name one result", 2, "name the same result twice",
         ("problem=shock", "probe_radii=1.12500001,1.1250004")),
    Case("a shock grid whose rmax is below its rmin", 2, "must exceed grid.rmin",
         ("problem=shock", "rmin=1.5", "rmax=0.5")),
    Case("a shock step that would run inwards (sigma_out >= 1)", 2, "must be < 1",
         ("problem=shock", "sigma_out=2")),
    Case("an alpha band with no ring of the grid in it", 2, "holds no ring centre",
         ("problem=fragmentation", "res=32", "band_lo=10", "band_hi=10.5")),
    Case("a relaxed start that lasts the whole run", 2, "would never act",
         ("problem=fragmentation", "res=32", "orbits=0.5", "beta_cooling.relax=100")),
    Case("a key the scene derives, given at another value", 2,
         "is derived by problem sheet from its own keys",
         ("problem=sheet", "tmax=3")),
    Case("the sheet's Omega changed (its units are Omega = 1)", 2,
         "the scene's units are Omega = 1", ("problem=sheet", "grid.omega_sheet=2")),
    Case("a radial cooling floor on the sheet (its x is no radius)", 2, "x is no radius",
         ("problem=sheet", "cooling=true", "beta_cooling.cs_irr=0.5")),
    Case("the sheet's softening without its self-gravity", 2, "they need sg=true",
         ("problem=sheet", "sheet.softening=rational", "sheet.eps=1")),
    Case("noise on a sheet wave set-up", 2, "leave noise out",
         ("problem=sheet", "wave=density", "noise=0.01")),
    Case("a sweep bracketing an int key", 2, "bracketing is for float keys, and grid.nr is "
         "an int", ("sweep", "problem=shock", "nr=bracket(100,200)"),
         example="sweep problem=shock nr=bracket(100,200) outdir=sw"),
    Case("a sweep whose runs ask for more threads than numba can use here", 2,
         "run.threads=4096 exceeds the", ("sweep", "problem=shock", "q=0,1", "threads=4096"),
         example="sweep problem=shock q=0,1 threads=4096 outdir=sw"),
    Case("a sweep value spelt twice (the same run)", 2, "are one run",
         ("sweep", "problem=shock", "q=0,0.0"), example="sweep problem=shock q=0,0.0 outdir=sw"),
    Case("a value twice in an entropy study's list", 2, "lists a value twice",
         ("study", "entropy", "q=0.5,0.5")),
    Case("words after list", 2, "list takes no words", ("list", "extra")),
]

OTHER = [
    Case("unknown command", 2, "unknown command 'frobnicate'", ("frobnicate",)),
    Case("config file that is not TOML", 2, "cannot be read", setup=_bad_toml,
         example="problem=shock config=bad.toml"),
    Case("binary config file", 2, "is not a text (TOML) file", setup=_binary_config,
         example="problem=shock config=/bin/ls"),
    Case("bit-flipped (corrupted) snapshot to restart from", 2, "is damaged",
         setup=_restart_corrupted, example="restart=flipped.h5"),
    Case("restart that would replace later snapshots", 2, "set overwrite=true",
         setup=_later_snapshots, example="restart=run/snapshots/snap_00001.h5"),
    Case("snapshot of another run put into a run directory", 2, "does not belong to the run",
         setup=_other_run, example="restart=run/snapshots/snap_00009.h5 overwrite=true"),
    Case("restart that changes the physics", 2, "start a new run", setup=_restart_changed,
         example="restart=run/snapshots/snap_00001.h5 q=2"),
    Case("regrid of an HLLC run", 2, "refines a ZEUS run's state", setup=_regrid_hllc,
         example="restart=hllc/snapshots/snap_00000.h5 regrid=2 outdir=fine"),
    Case("restart that switches an operator off", 2,
         "disc.sg cannot change when continuing a run", setup=_restart_sg_off,
         example="restart=sg_disc/snapshots/snap_00000.h5 sg=false"),
    Case("restart under another problem", 2, "run.problem cannot change when continuing a run",
         setup=_restart_other_problem,
         example="restart=run/snapshots/snap_00001.h5 problem=riemann"),
    Case("outdir that already holds a run", 2, "already holds a run", setup=_existing_outdir,
         example="problem=shock outdir=run"),
    Case("outdir that cannot be written", 2, "cannot be written", setup=_unwritable,
         example="problem=shock outdir=a_file/sub"),
    Case("outdir on a disk with no room (or /proc)", 2, "less than one snapshot",
         ("problem=shock", "outdir=/proc/gridisc-run")),
    Case("a run that becomes unphysical", 3, "lower run.cfl", setup=_unphysical,
         example="problem=shock q=10 cfl=1 retries=0"),
    Case("run.max_steps reached before tmax", 3, "run.max_steps=3 reached", setup=_max_steps,
         example="problem=shock max_steps=3"),
    Case("a sweep's table.csv that cannot be written (disk full)", 4,
         "rerun the same command to write table.csv", setup=_sweep_table_unwritable,
         example="sweep problem=shock q=0,1 outdir=sw"),
    Case("output into a pipe its reader closed early (gridisc's own status)", 141, "",
         ("describe", "problem=shock"), pipe=True,
         example="describe problem=shock | head -1; echo ${PIPESTATUS[0]}"),
]

CASES = SIMPLE + OTHER


def markdown() -> str:
    """docs/errors.md: the table of every bad-input class."""
    out = ["# Errors", "",
           "Generated from `gridisc/cli/error_cases.py` by `python -m gridisc describe --errors "
           "> docs/errors.md`; tests/test_errors.py and tests/test_cli.py run every row.", "",
           "Each error is one line on stderr starting `error:`, without a traceback. Exit "
           "status 2: bad input, caught before anything is written (existing outputs are "
           "untouched). Exit status 3: a run that stopped on an unphysical state or at "
           "`run.max_steps`; its snapshots so far, its history and a `summary.json` (status "
           "`failed`, `last_good_snapshot`) are kept. Exit status 4: an output could not be "
           "written (disk full): that file is left out, with no partial or temporary file, "
           "and everything written before it is kept. Exit 141 (128 + SIGPIPE, as a C "
           "tool's): the reader of the output went away before gridisc had written all of "
           "it, and gridisc stops quietly. The shell's `$?` "
           "of a pipeline is its last command's, so `describe problem=shock | head -1` gives "
           "0 there (head's); gridisc's own status is `${PIPESTATUS[0]}` in bash, or the "
           "pipeline's under `set -o pipefail`, and it is 0 when the whole output was in the "
           "pipe before the reader left. An interrupted run (SIGINT, SIGTERM, SIGHUP) exits "
           "130 after a checkpoint: see [running.md](running.md#restarts).", "",
           "| bad input | example | exit | the message contains |",
           "| --- | --- | --- | --- |"]
    for c in CASES:
        msg = f"`{c.message}`" if c.message else "(nothing)"
        shown = c.shown.replace("|", "\\|")     # a table cell's pipe, even in code
        out.append(f"| {c.what} | `{shown}` | {c.code} | {msg} |")
    out += ["", "From Python, `gridisc.load` of a missing, non-HDF5, damaged or bit-flipped "
            "file raises one `gridisc.GridiscError` naming the file. A `MemoryError` that the "
            "up-front memory estimate did not foresee is also one line (exit 2).", ""]
    return "\n".join(out)
