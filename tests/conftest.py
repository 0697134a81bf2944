import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import pytest  # noqa: E402

from gridisc.config.convert import parse_argv  # noqa: E402
from gridisc.config.layers import resolve  # noqa: E402
from gridisc.engine.simulation import Simulation  # noqa: E402


def run_scene(tmp_path, *words, name="run"):
    """Run a scene from key=value words into tmp_path/name; returns (summary, simulation)."""
    cfg = resolve(parse_argv([*words, f"outdir={tmp_path / name}"]))
    sim = Simulation(cfg)
    return sim.run(), sim


@pytest.fixture
def run(tmp_path):
    def _run(*words, name="run"):
        return run_scene(tmp_path, *words, name=name)
    return _run
