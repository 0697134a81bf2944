"""``describe`` shows what each parameter allows; a wrong choice is one line with the nearest
valid value; output into a closed pipe ends quietly."""
import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gridisc.cli.main import main
from gridisc.config.describe import describe
from gridisc.config.convert import nearest, parse_argv
from gridisc.config.layers import resolve

ROOT = Path(__file__).resolve().parent.parent
SCENES = ["shock", "linear", "riemann", "disc", "blob"]


def choice_fields(cfg):
    """(section.key, choices) of every choice parameter of the resolved scene."""
    return [(f"{sec}.{f.name}", f.metadata["choices"]) for sec, obj in cfg.sections.items()
            for f in dataclasses.fields(obj) if f.metadata.get("choices")]


def err(capsys, argv):
    assert main(argv) == 2
    e = capsys.readouterr().err.strip()
    assert "Traceback" not in e
    assert len(e.splitlines()) == 1 and e.startswith("error: "), e
    return e


@pytest.mark.parametrize("scene", SCENES)
def test_describe_lists_every_choice(scene):
    cfg = resolve(parse_argv([f"problem={scene}"]))
    lines = describe(cfg).splitlines()
    found = choice_fields(cfg)
    assert any(k == "run.solver" for k, _ in found)     # the test sees at least one choice
    for key, choices in found:
        (i,) = [n for n, line in enumerate(lines) if line.split() and line.split()[0] == key]
        # the doc line under the key names every allowed value, in the schema's order
        assert f"one of: {', '.join(map(str, choices))}" in lines[i + 1], (key, lines[i + 1])


def test_describe_shows_ranges():
    text = describe(resolve(parse_argv(["problem=shock"])))
    lines = text.splitlines()
    (i,) = [n for n, line in enumerate(lines) if line.split()[:1] == ["run.cfl"]]
    assert "range: > 0 and <= 1" in lines[i + 1]


@pytest.mark.parametrize("scene", SCENES)
def test_wrong_choice_suggests_the_nearest(capsys, tmp_path, scene):
    cfg = resolve(parse_argv([f"problem={scene}"]))
    for key, choices in choice_fields(cfg):
        good = str(choices[-1])
        if key in ("run.problem",):
            continue
        for bad in (good.upper() if good.upper() != good else good + "X", good[:-1] + "#"):
            words = [f"problem={scene}", f"{key}={bad}", f"outdir={tmp_path / 'never'}"]
            if key == "run.solver":
                words[1] = f"solver={bad}"
            e = err(capsys, words)
            assert "is not one of" in e and "did you mean" in e, e
            # the suggestion is a valid choice, and the obvious one for a one-letter typo
            assert e.rstrip("?").endswith(f"={good}"), e
        assert not (tmp_path / "never").exists()


def test_riemann_unknown_case_is_one_line(capsys, tmp_path):
    e = err(capsys, ["problem=riemann", "case=Toro1", f"outdir={tmp_path / 'x'}"])
    assert "riemann.case='Toro1'" in e and "did you mean riemann.case=toro1?" in e
    e = err(capsys, ["problem=riemann", "case=nonsense_tube", f"outdir={tmp_path / 'x'}"])
    assert "is not one of sod, toro1" in e


def test_nearest():
    assert nearest("LOG", ("uniform", "log")) == "log"
    assert nearest("unifrom", ("uniform", "log")) == "uniform"
    assert nearest("zzzz", ("uniform", "log")) is None


@pytest.mark.parametrize("argv", [["describe", "problem=shock"], ["list"],
                                  ["describe", "--markdown"]])
def test_closed_pipe_is_quiet(argv):
    """The reader goes away before gridisc writes (as ``| head -1`` does): no traceback, no
    'Exception ignored' message, and the exit status of a process killed by SIGPIPE."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_WAIT_POLICY": "PASSIVE"}
    p = subprocess.Popen([sys.executable, "-m", "gridisc", *argv], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=env, cwd=ROOT)
    p.stdout.close()                   # closed before the child has imported anything
    err_text = p.stderr.read().decode()
    rc = p.wait(timeout=60)
    assert err_text == "", err_text
    assert rc == 141


def test_describe_into_head():
    """The shell pipeline of the issue, end to end."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_WAIT_POLICY": "PASSIVE"}
    r = subprocess.run(f"{sys.executable} -m gridisc describe problem=shock | head -1",
                       shell=True, capture_output=True, text=True, env=env, cwd=ROOT,
                       timeout=60)
    assert r.stdout.startswith("problem shock:")
    assert r.stderr == "", r.stderr
