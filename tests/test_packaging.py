"""The built wheel carries the scenes inside the gridisc namespace, and runs need no checkout."""
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(ROOT),
                        "-w", str(out)], capture_output=True, text=True, timeout=600)
    if r.returncode != 0:
        pytest.skip(f"cannot build a wheel here: {r.stderr.strip().splitlines()[-1:]}")
    return next(out.glob("gridisc-*.whl"))


def test_wheel_contains_scenes_and_every_package(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    scenes = sorted(p.name for p in (ROOT / "problems").glob("*.py"))
    for s in scenes:
        assert f"gridisc/scenes/{s}" in names, s
    assert not any(n.startswith("problems/") for n in names)     # no top-level package
    # every subpackage of the source tree is listed in pyproject.toml (and so shipped)
    for init in (ROOT / "gridisc").rglob("__init__.py"):
        rel = init.relative_to(ROOT).as_posix()
        assert rel in names, rel


def test_installed_wheel_runs_a_scene_from_anywhere(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, timeout=600)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = dict(os.environ, PYTHONPATH=str(target))
    env.pop("GRIDISC_PROBLEMS", None)
    code = ("import gridisc, gridisc.scene.loader as p; print(gridisc.__file__); "
            "print(p.builtin_dir()); print(sorted(p.available()))")
    out = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, env=env,
                         capture_output=True, text=True, timeout=120, check=True).stdout
    lines = out.splitlines()
    assert lines[0].startswith(str(target))
    assert lines[1] == str(target / "gridisc" / "scenes")
    assert "shock" in lines[2] and "disc" in lines[2]
    # a run with a relative outdir lands where it was asked, recorded as an absolute path
    r = subprocess.run([sys.executable, "-m", "gridisc", "problem=linear", "nr=64",
                        "tmax=0.01", "outdir=out"], cwd=elsewhere, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads((elsewhere / "out" / "summary.json").read_text())
    assert summary["outdir"] == str(elsewhere / "out")
