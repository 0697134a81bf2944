"""The example of docs/adding_an_operator.md runs as written: the page's operator module is
imported (which registers it; it is removed from the registry after each test), its scene is
saved as problems/coolring.py, and the run cools exactly as the operator's formula says."""
import csv
import importlib.util
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import gridisc
from gridisc.physics import REGISTRY

DOC = Path(__file__).resolve().parent.parent / "docs" / "adding_an_operator.md"
TEXT = DOC.read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", TEXT, flags=re.DOTALL)
OPERATOR, SCENE = (BLOCKS + ["", ""])[:2]


def test_the_page_has_its_example():
    assert len(BLOCKS) == 2
    assert "(Operator):" in OPERATOR and 'name = "newtonian_cooling"' in OPERATOR
    assert "def initial_state" in SCENE and "newtonian_cooling" in SCENE
    assert "`gridisc/physics/newtonian_cooling.py`" in TEXT and "`problems/coolring.py`" in TEXT


@pytest.fixture
def example(tmp_path, monkeypatch):
    """The page's operator, imported from a file as the page gives it (registered for this
    test only), and its scene on the search path."""
    before = dict(REGISTRY)
    path = tmp_path / "newtonian_cooling.py"
    path.write_text(OPERATOR)
    spec = importlib.util.spec_from_file_location("docs_newtonian_cooling", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module          # dataclasses look their module up
    try:
        spec.loader.exec_module(module)
        assert REGISTRY["newtonian_cooling"] is module.NewtonianCooling
        (tmp_path / "problems").mkdir()
        (tmp_path / "problems" / "coolring.py").write_text(SCENE)
        monkeypatch.setenv("GRIDISC_PROBLEMS", str(tmp_path / "problems"))
        yield module
    finally:
        sys.modules.pop(spec.name, None)
        REGISTRY.clear()
        REGISTRY.update(before)


def _history(outdir):
    return list(csv.DictReader(open(Path(outdir) / "history.csv")))


def test_the_example_cools_as_its_formula_says(tmp_path, example):
    s = gridisc.run(["problem=coolring", "history_every=1", f"outdir={tmp_path / 'run'}"])
    assert s["status"] == "ok" and s["steps"] > 5
    snap = gridisc.load(tmp_path / "run")
    assert "newtonian_cooling" in snap.physics
    cfg = snap.config_values()
    gamma, tau, cs = cfg["eos.gamma"], cfg["newtonian_cooling.tau"], cfg["newtonian_cooling.cs"]
    assert tau == 0.5 and snap.time == pytest.approx(2.0)
    # nothing else changes e in a uniform Keplerian ring: the exact relaxation, to round-off
    e0, e_eq = 1e-2 / (gamma - 1.0), cs ** 2 / (gamma * (gamma - 1.0))
    expect = e_eq + (e0 - e_eq) * math.exp(-snap.time / tau)
    np.testing.assert_allclose(snap["e"], expect, rtol=1e-12)
    np.testing.assert_allclose(snap["sigma"], 1.0, rtol=1e-12)
    assert (snap["e"] - e_eq).max() < 0.02 * (e0 - e_eq)     # it did cool: exp(-4) is left
    # the history column decays as exp(-t / tau), row by row
    rows = _history(tmp_path / "run")
    t = np.array([float(r["t"]) for r in rows])
    excess = np.array([float(r["e_excess"]) for r in rows])
    np.testing.assert_allclose(excess / excess[0], np.exp(-t / tau), rtol=1e-10)
    area = math.pi * (1.5 ** 2 - 0.5 ** 2)
    assert excess[0] == pytest.approx((e0 - e_eq) * area, rel=1e-12)
    units = json.loads((tmp_path / "run" / "history.columns.json").read_text())
    assert units["columns"]["e_excess"]["units"] == "M_star r0^2 t0^-2"


def test_the_page_s_command_runs(tmp_path, example, capsys):
    """`python -m gridisc problem=coolring newtonian_cooling.cs=0.03` (shortened) and the
    describe command the page shows."""
    words = re.search(r"`python -m gridisc (problem=coolring [^`]*)` runs it", TEXT).group(1)
    s = gridisc.run(words.split() + ["tmax=0.5", f"outdir={tmp_path / 'run'}"])
    assert s["status"] == "ok"
    snap = gridisc.load(tmp_path / "run")
    assert snap.config_values()["newtonian_cooling.cs"] == 0.03
    from gridisc.cli.main import main
    assert main(["describe", "problem=coolring"]) == 0
    out = capsys.readouterr().out
    assert "newtonian_cooling.tau" in out and "newtonian_cooling.cs" in out


def test_the_example_declares_what_it_touches(tmp_path, example):
    """Through tests/test_declarations.py's guard: it uses exactly sigma and e, writes e."""
    from test_declarations import Seen, guarded_run
    seen = Seen()
    guarded_run(["problem=coolring", "nr=16"], tmp_path / "o", seen)
    assert seen.reads["newtonian_cooling"] == {"sigma", "e"}
    assert seen.writes["newtonian_cooling"] == {"e"}


def test_the_example_is_removed_after_the_test():
    assert "newtonian_cooling" not in REGISTRY
