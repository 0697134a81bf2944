"""Config layering and every bad-input error: one line, no traceback, non-zero exit, and no
existing output touched."""
import json
import math
import os
import re
from pathlib import Path

import pytest

from gridisc.errors import ConfigError

from gridisc.cli.main import main
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.cli.error_cases import SIMPLE

HERE = Path(__file__).resolve().parent


@pytest.fixture
def existing_run(tmp_path):
    """A finished run directory whose files must survive every bad command."""
    out = tmp_path / "old"
    assert main(["problem=linear", "nr=50", "tmax=0.05", f"outdir={out}"]) == 0
    return out, {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}


def untouched(existing):
    out, files = existing
    now = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    return now == files


# a run's progress line on a stderr that is not a terminal (gridisc.cli.main.Progress): the
# first comes as soon as the time loop has run 0.25 s, however short the run was meant to be,
# so a loaded machine (one CPU, a long test session's garbage collections) can add one before
# the error line; it is the run's output, not part of its error
PROGRESS = re.compile(r"^(t=\S+|\S+/\S+ \S+)  step \d+  dt=\S+ \(\S*\)")
# with a cold numba cache (a fresh clone) the first run of a scene also says it compiles
PROGRESS = re.compile(PROGRESS.pattern + r"|^compiling kernels \(first run only")


def err(capsys, argv, code=2):
    """The one error line of a command that must fail with ``code``: no traceback, and
    nothing else on stderr but the run's progress lines before it."""
    assert main(argv) == code
    e = capsys.readouterr().err.strip()
    assert "Traceback" not in e
    lines = e.splitlines()
    assert lines and all(PROGRESS.match(x) for x in lines[:-1]), e
    assert lines[-1].startswith("error: "), e
    return lines[-1]


# the bad-input classes are listed once, in gridisc/cli/error_cases.py (the source of docs/errors.md)
BAD = [(list(c.words), c.message) for c in SIMPLE]


@pytest.mark.parametrize("argv,msg", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input(capsys, existing_run, argv, msg):
    out, _ = existing_run
    e = err(capsys, argv + [f"outdir={out}"])
    assert msg in e, e
    assert untouched(existing_run)


def test_ambiguous_bare_key(capsys, monkeypatch):
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(HERE / "problems"))
    e = err(capsys, ["problem=collide", "nr=10"])
    assert "ambiguous key 'nr'" in e and "grid.nr" in e and "collide.nr" in e
    cfg = resolve(parse_argv(["problem=collide", "grid.nr=10", "collide.nr=7"]))
    assert cfg.grid.nr == 10 and cfg.collide.nr == 7


def test_unreadable_config_file(capsys, tmp_path, existing_run):
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid\nnr = 3")
    e = err(capsys, ["problem=shock", f"config={bad}", f"outdir={existing_run[0]}"])
    assert "cannot be read" in e
    assert untouched(existing_run)


def test_existing_outdir_refused(capsys, existing_run):
    out, _ = existing_run
    e = err(capsys, ["problem=linear", "nr=50", "tmax=0.05", f"outdir={out}"])
    assert "already holds a run" in e and "overwrite=true" in e
    assert untouched(existing_run)
    assert main(["problem=linear", "nr=50", "tmax=0.05", f"outdir={out}",
                 "overwrite=true"]) == 0


def test_a_refused_command_leaves_the_run_lock_file_alone(capsys, existing_run):
    """The lock of an existing run's directory is taken to look at it, but its holder line is
    only written by a run that goes on: a refused command leaves the file's bytes (those of a
    run that ended earlier, in another second, would differ in its time)."""
    out, _ = existing_run
    lock = out / ".gridisc.lock"
    assert lock.read_text().startswith("process ")       # the run announced itself
    lock.write_text("process 1 on elsewhere since 2000-01-01 00:00:00\n")
    e = err(capsys, ["problem=linear", "nr=50", "tmax=0.05", f"outdir={out}"])
    assert "already holds a run" in e
    assert lock.read_text() == "process 1 on elsewhere since 2000-01-01 00:00:00\n"


def test_unwritable_outdir(capsys, tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    e = err(capsys, ["problem=linear", "nr=50", "tmax=0.05", f"outdir={f}/sub"])
    assert "cannot be written" in e
    assert f.read_text() == "x"


def test_layers(tmp_path):
    toml = tmp_path / "c.toml"
    toml.write_text("[grid]\nnr = 123\n[artificial_viscosity]\nq = 0.7\n[run]\ncfl = 0.3\n")
    cfg = resolve(parse_argv(["problem=shock", f"config={toml}", "q=2.0"]))
    assert cfg.run.tmax == 2.2 and cfg.sources["run.tmax"] == "problem shock"
    assert cfg.grid.nr == 123 and cfg.sources["grid.nr"].startswith("file")
    assert cfg.artificial_viscosity.q == 2.0 and cfg.sources["artificial_viscosity.q"] == \
        "command line"
    assert cfg.run.cfl == 0.3
    assert cfg.io.dt_out == 0.0 and cfg.sources["io.dt_out"] == "default"
    # section.key and a bare key are one key: given both ways, it is given twice (an error,
    # not "the last word wins", which hid which value a run used)
    with pytest.raises(ConfigError, match="artificial_viscosity.q is given twice"):
        resolve(parse_argv(["problem=shock", "artificial_viscosity.q=0.5", "q=0.25"]))
    # a case-dependent problem default
    assert resolve(parse_argv(["problem=riemann", "case=toro3"])).run.tmax == 0.012
    # a file's key that the command line switches off, or misspells, is named with its file:
    # the command never gave it (a cooled run's own config.toml with cooling=false)
    cooled = tmp_path / "cooled.toml"
    cooled.write_text("[run]\nproblem = 'sheet'\n[sheet]\ncooling = true\n"
                      "[beta_cooling]\nbeta = 5.0\n")
    with pytest.raises(ConfigError, match=r"beta_cooling\.beta: beta_cooling is not active .*"
                                          r"\(the key is in file .*cooled\.toml\)"):
        resolve(parse_argv([f"config={cooled}", "cooling=false"]))
    toml.write_text("[grid]\nnrr = 123\n")
    with pytest.raises(ConfigError, match=r"unknown key.*\(the key is in file .*c\.toml\)"):
        resolve(parse_argv(["problem=shock", f"config={toml}"]))


def test_resolved_config_reproduces_run(tmp_path):
    out = tmp_path / "r"
    assert main(["problem=shock", "nr=60", "q=0.8", "tmax=0.1", f"outdir={out}"]) == 0
    cfg = resolve(parse_argv([f"config={out / 'config.toml'}"]))
    assert cfg.artificial_viscosity.q == 0.8 and cfg.grid.nr == 60 and cfg.problem == "shock"


def test_describe_and_list(capsys):
    assert main(["describe", "problem=shock"]) == 0
    text = capsys.readouterr().out
    for key in ("run.tmax", "grid.nr", "artificial_viscosity.q", "run.cfl", "run.outdir",
                "run.problem", "shock.cs0"):
        assert key in text
    assert "G M_star" in text          # units are shown
    # the boolean results a bracket can take (the scene's VERDICTS)
    assert ("predicate=): probes_resolved, probe_resolved_at_r1.115, "
            "probe_resolved_at_r1.125, probe_resolved_at_r1.135") in text
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    for name in ("shock", "linear", "riemann"):
        assert name in text


def test_unphysical_run_stops_and_keeps_snapshots(capsys, tmp_path):
    """Without viscosity at CFL 1 the strong Toro 5 collision goes negative: the run must stop
    with the step, time and cell, and leave only good snapshots (retries=0: with the default
    retries the halved steps carry it through, see tests/test_hard_cases.py)."""
    import numpy as np
    import json
    import gridisc
    out = tmp_path / "bad"
    e = err(capsys, ["problem=riemann", "case=toro5", "q=0", "cfl=1", "dt_out=0.002",
                     "retries=0", f"outdir={out}"], code=3)
    assert "step" in e and "t=" in e and "cell" in e and "last good snapshot" in e
    assert "lower run.cfl" in e
    snaps = sorted((out / "snapshots").glob("snap_*.h5"))
    assert len(snaps) >= 2
    for s in snaps:
        snap = gridisc.load(s)
        assert np.all(snap["sigma"] > 0) and np.all(snap["e"] >= 0)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["last_good_snapshot"] == str(snaps[-1])
    assert not list(out.rglob("*.tmp"))


def test_a_slow_unphysical_run_prints_progress_then_one_error_line(capsys, tmp_path,
                                                                    monkeypatch):
    """The stray line of issue 23: a run whose time loop takes longer than 0.25 s (here one
    step made slow, as a loaded one-CPU machine makes it) prints a progress line on a
    stderr that is not a terminal, before its error. The error is still one line, the last;
    the progress line is the run's. (The test above must not depend on the machine's speed.)"""
    import time
    from gridisc.engine.simulation import Simulation
    step = Simulation._step_with_retries
    slowed = []

    def slow_step(self, *a, **k):
        if not slowed:
            slowed.append(time.sleep(0.3))
        return step(self, *a, **k)
    monkeypatch.setattr(Simulation, "_step_with_retries", slow_step)
    argv = ["problem=riemann", "case=toro5", "q=0", "cfl=1", "dt_out=0.002", "retries=0",
            f"outdir={tmp_path / 'slow'}"]
    assert main(argv) == 3
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) >= 2 and PROGRESS.match(lines[0]), lines     # the progress line
    assert [x for x in lines if not PROGRESS.match(x)] == lines[-1:], lines
    assert lines[-1].startswith("error: ") and "lower run.cfl" in lines[-1]


def test_messages_show_numbers_plainly():
    """numpy 2 reprs (np.float64(nan)) never reach a message: a value is shown as Python
    shows its number, a string quoted (issue 23)."""
    import numpy as np
    from gridisc.config.convert import convert, shown
    assert [shown(v) for v in (np.float64("nan"), np.float64(0.5), np.int64(3), 0.5,
                               np.bool_(True), "abc", np.str_("x"), (np.float64(1), 2.0))] \
        == ["nan", "0.5", "3", "0.5", "True", "'abc'", "'x'", "(1.0, 2.0)"]
    with pytest.raises(ConfigError) as e:
        convert(np.float64("nan"), float, "run.cfl")
    assert str(e.value) == "run.cfl=nan is not a valid float"
    with pytest.raises(ConfigError) as e:
        convert(np.float64(2.5), int, "grid.nr")
    assert str(e.value) == "grid.nr=2.5 is not a valid int"


def test_import_sets_passive_omp_wait(tmp_path):
    """An idle OpenMP worker must sleep, not spin: gridisc sets this before numba starts."""
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    out = subprocess.run([sys.executable, "-c", "import os, gridisc; "
                          "print(os.environ.get('OMP_WAIT_POLICY'))"], env=env,
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == "PASSIVE"


def test_no_words_prints_the_usage_and_runs_nothing(tmp_path, monkeypatch, capsys):
    """`python -m gridisc` alone prints the usage (exit 2), and writes no run."""
    from gridisc.cli.main import main
    monkeypatch.chdir(tmp_path)
    assert main([]) == 2
    err = capsys.readouterr().err
    assert "python -m gridisc" in err and "describe" in err
    assert not (tmp_path / "runs").exists()


def test_a_run_that_cannot_reach_tmax_in_max_steps_says_so_at_its_start(tmp_path, caplog):
    """At its first time step the run works out the steps to tmax: beyond run.max_steps it
    warns at once, naming both (a sheet of L=1e-30 H0 stepped for 40 minutes before
    2026-12-25 with only its ETA as a sign), and the warning is in the summary; a run that
    fits says nothing."""
    out = tmp_path / "cut"
    assert main(["problem=shock", "max_steps=3", f"outdir={out}"]) == 3
    warned = json.loads((out / "summary.json").read_text())["warnings"]
    assert any(re.search(r"needs about \d+ steps to tmax=2.2, beyond the 3 that "
                         r"run.max_steps=3 leaves", w) for w in warned), warned
    caplog.clear()
    assert main(["problem=shock", "nr=100", "tmax=0.1", f"outdir={tmp_path / 'ok'}"]) == 0
    assert not [r for r in caplog.records if "run.max_steps" in r.getMessage()]


def test_durations_for_progress_lines():
    """One format for the run's and the campaigns' progress (seconds, minutes, hours, and
    days beyond 100 hours, so an absurd ETA stays one short word)."""
    from gridisc.campaign.runner import fmt_time
    assert [fmt_time(x) for x in (5, 65, 3700, 99 * 3600, 101 * 3600, 1e30, math.nan)] == \
        ["5s", "1m05s", "1h01m", "99h00m", "4.21d", "1.16e+25d", "?"]


def test_a_bare_key_the_scene_also_derives_is_the_scenes_own():
    """The sheet's softening= names sheet.softening and sheet_gravity.softening, which the
    scene derives from it (and which takes no other value): the bare key is the scene's
    (before 2026-12-25 it read "ambiguous", and the hint's sheet_gravity.softening= was then
    refused as derived)."""
    cfg = resolve(parse_argv(["problem=sheet", "sg=true", "softening=rational", "eps=0.5",
                              "follow_h=true"]))
    assert cfg.sheet.softening == "rational" and cfg.sheet.eps == 0.5 and cfg.sheet.follow_h
    assert cfg.sheet_gravity.softening == "rational" and cfg.sheet_gravity.eps == 0.5
    with pytest.raises(ConfigError, match="need sg=true"):
        resolve(parse_argv(["problem=sheet", "softening=rational", "eps=0.5"]))
