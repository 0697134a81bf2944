"""The example scene of docs/adding_a_scene.md is a scene that runs, as written: the page's
code block is saved as problems/<name>.py and run on a tiny grid."""
import re
from pathlib import Path

import numpy as np

import gridisc

DOC = Path(__file__).resolve().parent.parent / "docs" / "adding_a_scene.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def test_the_page_has_its_example():
    assert len(BLOCKS) == 1 and "def initial_state" in BLOCKS[0]


def test_the_example_scene_runs(tmp_path, monkeypatch):
    (tmp_path / "problems").mkdir()
    (tmp_path / "problems" / "docscene.py").write_text(BLOCKS[0])
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(tmp_path / "problems"))
    monkeypatch.chdir(tmp_path)
    s = gridisc.run(["problem=docscene", "nr=16", "nphi=32", "tmax=0.05",
                     f"outdir={tmp_path / 'run'}"])
    assert s["status"] == "ok"
    snap = gridisc.load(tmp_path / "run")
    # what its analyse reports is the final state's
    assert s["results"]["max_sigma"] == float(np.max(snap["sigma"]))
    # the switch of OPTIONAL turns the damping on
    s2 = gridisc.run(["problem=docscene", "nr=16", "nphi=32", "tmax=0.05", "damping=true",
                      f"outdir={tmp_path / 'run2'}"])
    assert "wave_damping" in gridisc.load(tmp_path / "run2").attrs["physics"]
    assert s2["status"] == "ok"
