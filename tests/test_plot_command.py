"""python -m gridisc plot on tiny real runs: a 1D shock and a 2D disc with noise."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gridisc

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("plot_runs")
    shock = base / "shock"
    gridisc.run({"problem": "shock", "nr": 100, "tmax": 0.04, "dt_out": 0.01,
                 "outdir": str(shock)})
    disc = base / "disc"
    gridisc.run({"problem": "disc", "noise": 0.05, "nr": 16, "nphi": 32, "spacing": "log",
                 "tmax": 0.6, "dt_out": 0.15, "outdir": str(disc)})
    return {"shock": shock, "disc": disc}


def colours(path: Path) -> tuple[int, float]:
    """(number of distinct RGB colours, standard deviation of the grey levels) of a PNG."""
    import matplotlib.image as mpimg
    img = mpimg.imread(path)[..., :3]
    q = (img * 255).astype(np.uint8).reshape(-1, 3)
    return len(np.unique(q, axis=0)), float(img.mean(axis=2).std())


def check_png(path: Path, min_colours: int):
    assert path.exists(), path
    # 20 kB: an empty axes frame at these sizes is ~10 kB; real curves or maps are well above
    assert path.stat().st_size > 20_000, (path, path.stat().st_size)
    n, sd = colours(path)
    # a blank or single-colour image has sd ~ 0 and a handful of colours (text antialiasing)
    assert sd > 0.05 and n >= min_colours, (path, n, sd)


def env():
    return {**os.environ, "PYTHONPATH": str(ROOT), "OMP_WAIT_POLICY": "PASSIVE"}


def test_plot_command_1d(runs):
    out = runs["shock"] / "pics"
    res = subprocess.run([sys.executable, "-m", "gridisc", "plot", str(runs["shock"]),
                          f"out={out}"], capture_output=True, text=True, env=env(), timeout=300)
    assert res.returncode == 0, res.stderr
    # time-coloured curves: the viridis colour bar alone has > 100 colours
    check_png(out / "profiles_1d.png", 100)
    check_png(out / "history.png", 20)
    assert not (out / "sigma_maps.png").exists()          # no polar map for a 1D run


def test_plot_2d_maps_and_movie(runs):
    from gridisc.analysis.run_plots import plot_run
    paths = plot_run(runs["disc"], movie=True)
    out = runs["disc"] / "plots"
    # a log-scaled map: hundreds of colours
    check_png(out / "sigma_maps.png", 300)
    check_png(out / "sigma_last.png", 300)
    check_png(out / "profiles.png", 50)
    check_png(out / "history.png", 20)
    gif = out / "sigma.gif"
    assert gif in paths
    from PIL import Image
    with Image.open(gif) as im:
        assert im.n_frames == len(list((runs["disc"] / "snapshots").glob("snap_*.h5")))
        assert im.n_frames >= 4          # tmax / dt_out + 1 = 5 outputs


def test_plot_bad_input_is_one_line(tmp_path):
    res = subprocess.run([sys.executable, "-m", "gridisc", "plot", str(tmp_path)],
                         capture_output=True, text=True, env=env(), timeout=120)
    assert res.returncode != 0
    assert "no snapshots" in res.stderr and "Traceback" not in res.stderr
    res = subprocess.run([sys.executable, "-m", "gridisc", "plot", str(tmp_path), "movie=yes"],
                         capture_output=True, text=True, env=env(), timeout=120)
    assert res.returncode != 0 and "movie" in res.stderr and "Traceback" not in res.stderr
