"""A fast start: the compile notice appears only when numba really compiles, and the light
commands import no heavy package (start-up *times* are reported by ``bench startup``, not
asserted here)."""
import os
import subprocess
import sys
from pathlib import Path

from numba import njit

from gridisc.cli.main import compile_notice, main
from gridisc.cli.startup_bench import _parse

ROOT = Path(__file__).resolve().parent.parent


class Sink:
    def __init__(self):
        self.text = ""

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_notice_only_on_a_real_compilation():
    @njit(cache=False)
    def fresh(x):          # a new function: numba must compile it
        return x + 1

    out = Sink()
    with compile_notice(out):
        assert fresh(1) == 2
        assert fresh(2) == 3          # the second call compiles nothing: still one line
    assert out.text.count("compiling kernels (first run only") == 1
    quiet = Sink()
    with compile_notice(quiet):
        assert fresh(3) == 4          # already compiled: nothing to say
    assert quiet.text == ""


def test_warm_run_prints_no_notice(capsys, tmp_path):
    words = ["problem=linear", "nr=40", "tmax=0.05", "overwrite=true"]
    assert main(words + [f"outdir={tmp_path / 'a'}"]) == 0      # may compile (cold cache)
    capsys.readouterr()
    assert main(words + [f"outdir={tmp_path / 'b'}"]) == 0
    assert "compiling kernels" not in capsys.readouterr().err


def imported(code):
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_WAIT_POLICY": "PASSIVE"}
    r = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sys.modules))"],
                       capture_output=True, text=True, env=env, cwd=ROOT, timeout=60)
    assert r.returncode == 0, r.stderr
    return set(r.stdout.split())


def test_light_commands_stay_light():
    mods = imported("import gridisc")
    assert not {"numpy", "h5py", "numba", "matplotlib"} & mods
    mods = imported("from gridisc.cli import main\nimport contextlib, io\n"
                    "with contextlib.redirect_stdout(io.StringIO()): main(['list'])")
    assert not {"numpy", "h5py", "numba", "matplotlib"} & mods
    mods = imported("from gridisc.cli import main\nimport contextlib, io\n"
                    "with contextlib.redirect_stdout(io.StringIO()): "
                    "main(['problem=linear', 'nr=40', 'tmax=0.05', 'outdir=/tmp/gridisc-light',"
                    " 'overwrite=true'])")
    assert "matplotlib" not in mods and "scipy.fft" not in mods and "pyfftw" not in mods


def test_bench_startup_options():
    import pytest
    from gridisc.errors import ConfigError
    assert _parse([])["repeat"] == 5
    for bad in (["repeat=0"], ["repeat=x"], ["base=/nonexistent"], ["steps=3"]):
        with pytest.raises(ConfigError):
            _parse(bad)
