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
                          f"out={out}", "movie=true"], capture_output=True, text=True, env=env(), timeout=300)
    assert res.returncode == 0, res.stderr
    # time-coloured curves: the viridis colour bar alone has > 100 colours
    check_png(out / "profiles_1d.png", 100)
    check_png(out / "history.png", 20)
    assert not (out / "sigma_maps.png").exists()          # no polar map for a 1D run
    from PIL import Image
    with Image.open(out / "sigma.gif") as im:              # the Sigma profile, animated
        assert im.n_frames == 5                            # tmax / dt_out + 1 outputs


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


def test_history_panels_by_prefix():
    """The fragmentation diagnostics land in their panels whatever their exact names; an
    empty column is left out and unknown ones go to 'other'."""
    from gridisc.analysis.run_plots import history_panels
    n = np.arange(3.0)
    h = {"t": n, "step": n, "dt": n, "limiter": np.array(["a"] * 3), "units": {},
         "q_min": n, "max_sigma_ratio": n, "alpha_grav": n, "alpha_reyn": n,
         "heat_av": n, "cool_beta": n, "mass": n, "angular_momentum": n, "e_kin": n,
         "q_min_band": np.full(3, np.nan), "weird": n}
    panels = dict(history_panels(h))
    assert panels["Toomre Q_min"] == ["q_min"]
    assert panels["max Σ/⟨Σ⟩_φ"] == ["max_sigma_ratio"]
    assert panels["α"] == ["alpha_grav", "alpha_reyn"]
    assert panels["heating and cooling per interval (mean rate)"] == ["heat_av", "cool_beta"]
    assert panels["other"] == ["weird"]
    assert "q_min_band" not in sum(panels.values(), [])


def test_a_zero_start_is_an_absolute_change_and_the_sheets_contrast_its_own_panel():
    """The sheet's angular momentum starts at exactly 0: its curve is an absolute change,
    and its label says so (it was drawn under the relative axis as if relative); its
    sigma_contrast (over the box mean) is not put under the ring mean's name."""
    from gridisc.analysis.history_plot import conserved_changes
    from gridisc.analysis.run_plots import history_panels
    h = {"mass": np.array([2.0, 2.0, 2.002]), "angular_momentum": np.array([0.0, 1e-3, 3e-3])}
    out = conserved_changes(h, ["mass", "angular_momentum"])
    assert out["mass"][-1] == pytest.approx(1e-3)
    (label,) = [k for k in out if k.startswith("angular_momentum")]
    assert "absolute" in label and out[label][-1] == pytest.approx(3e-3)
    n = np.arange(3.0)
    panels = dict(history_panels({"t": n, "step": n, "dt": n, "units": {},
                                  "limiter": np.array(["a"] * 3), "sigma_contrast": n}))
    assert panels["max Σ / box mean Σ"] == ["sigma_contrast"]


def test_budget_rates_and_accounted_totals():
    """The budget panel shows the mean rate of each cumulative column over intervals that
    tile the run; the conservation panel shows mass + outflow and J + outflow - j_sg, which
    are flat when the budget closes, next to mass and J themselves."""
    from gridisc.analysis.run_plots import budget_rates, conserved_changes, history_panels
    t = np.linspace(0.0, 10.0, 101)
    h = {"t": t, "step": t, "dt": t, "e_av_heat": 3.0 * t, "e_pdv": t ** 2,
         "e_cooled": 2.0 * t, "mass": 1.0 - 0.01 * t, "mass_out_inner": 0.004 * t,
         "mass_out_outer": 0.006 * t, "angular_momentum": 5.0 - 0.02 * t + 0.001 * t,
         "j_out_inner": 0.0 * t, "j_out_outer": 0.02 * t, "j_sg": 0.001 * t}
    panels = dict(history_panels(h))
    budget = panels["heating and cooling per interval (mean rate)"]
    assert budget == ["e_av_heat", "e_pdv", "e_cooled"]
    rates = budget_rates(h, budget, intervals=5)
    edges, r = rates["e_av_heat"]
    assert np.allclose(edges, [0, 2, 4, 6, 8, 10]) and np.allclose(r, 3.0)   # linear: exact
    assert np.allclose(rates["e_pdv"][1], [2, 6, 10, 14, 18])     # d(t^2) / dt at midpoints
    cons = conserved_changes(h, panels["mass, angular momentum (relative change)"])
    assert np.allclose(cons["mass + mass_out_inner + mass_out_outer"], 0.0, atol=1e-15)
    j = cons["angular_momentum + j_out_inner + j_out_outer - j_sg"]
    assert np.allclose(j, 0.0, atol=1e-15)
    assert np.abs(cons["mass"]).max() > 0.09 and np.abs(cons["angular_momentum"]).max() > 0.03


def test_profiles_and_memo_fragments_are_drawn(runs, tmp_path):
    """Saved profiles (signed ones too) each get a panel; a confirmed fragment in the scene
    memo is circled (the map differs from the one without it)."""
    import json
    import shutil

    import h5py
    from gridisc.analysis.run_plots import plot_run
    run = tmp_path / "disc"
    shutil.copytree(runs["disc"], run, ignore=shutil.ignore_patterns("plots"))
    snaps = sorted((run / "snapshots").glob("snap_*.h5"))
    for p in snaps:
        with h5py.File(p, "r+") as f:
            r = f["r"][()]
            for name, v in (("q", 2 + r), ("alpha_grav", 1e-3 * np.sin(3 * r))):
                d = f.create_dataset("profile_" + name, data=v)
                d.attrs["kind"] = "profile"
    plot_run(run, out=tmp_path / "a")
    with h5py.File(snaps[-1], "r+") as f:
        t = float(f.attrs["time"])
        f.attrs["scene_memo"] = json.dumps({"tracker": {"tracks": [
            {"id": 0, "r": 1.5, "phi": 2.0, "hill_radius": 0.1, "size": 0.05,
             "confirmed": True, "alive": True, "t_last": t}]}})
    plot_run(run, out=tmp_path / "b")
    assert gridisc.load(snaps[-1]).profiles.keys() == {"q", "alpha_grav"}
    check_png(tmp_path / "a" / "profiles.png", 50)
    import matplotlib.image as mpimg
    a = mpimg.imread(tmp_path / "a" / "sigma_last.png")
    b = mpimg.imread(tmp_path / "b" / "sigma_last.png")
    assert a.shape == b.shape and np.abs(a - b).max() > 0.1      # the circle is drawn


def test_plot_into_an_unwritable_out_is_one_line(tmp_path, capsys):
    """out= that cannot be created: a one-line error (exit 2), no traceback."""
    import gridisc
    from gridisc.cli.main import main
    gridisc.run(["problem=shock", "nr=50", "tmax=0.05", f"outdir={tmp_path / 'run'}"])
    assert main(["plot", str(tmp_path / "run"), "out=/proc/gridisc-cannot"]) == 2
    err = capsys.readouterr().err.strip()
    assert "cannot be created" in err and len(err.splitlines()) == 1


def test_plots_carry_the_code_and_their_run(tmp_path, capsys, caplog):
    """A figure's PNG names the code and the run it was drawn from (with its config.toml),
    a missing history is said, and a path that does not exist is said so."""
    from PIL import Image
    from gridisc.analysis.run_plots import plot_run
    from gridisc.cli.main import main as cli
    import gridisc
    assert cli(["problem=shock", "nr=64", "tmax=0.05", "dt_out=0.025",
                f"outdir={tmp_path / 'r'}"]) == 0
    (tmp_path / "r" / "history.csv").unlink()
    with caplog.at_level("WARNING"):
        paths = plot_run(tmp_path / "r")
    assert "no history.png" in caplog.text and not any(p.name == "history.png" for p in paths)
    text = Image.open(paths[0]).text
    assert text["Software"] == f"gridisc {gridisc.code_version()}"
    assert text["Source"] == str((tmp_path / "r").resolve())
    assert 'problem = "shock"' in text["Description"]
    assert cli(["plot", str(tmp_path / "nowhere")]) == 2
    assert "does not exist" in capsys.readouterr().err
