"""Every code block of docs/analysis.md runs, on the run the page describes."""
import importlib.util
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parent.parent / "docs" / "analysis.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(), flags=re.S)


def _needs(block):
    return [m for m in ("xarray", "yt", "pandas") if re.search(rf"\bimport {m}\b", block)
            or (m == "yt" and "to_yt" in block) or (m == "xarray" and "to_xarray" in block)]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.simulation import Simulation
    root = tmp_path_factory.mktemp("analysis")
    words = re.search(r"`python -m gridisc (problem=disc[^`]*) outdir=runs/eq`",
                      DOC.read_text()).group(1).split()
    Simulation(resolve(parse_argv([*words, f"outdir={root / 'runs' / 'eq'}"]))).run()
    return root


def test_the_page_has_its_examples():
    assert len(BLOCKS) >= 5


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_doc_block_runs(k, run_dir, monkeypatch):
    for m in _needs(BLOCKS[k]):
        if importlib.util.find_spec(m) is None:
            pytest.skip(f"{m} is not installed")
    if "yt" in _needs(BLOCKS[k]):
        import yt
        yt.set_log_level("error")
    monkeypatch.chdir(run_dir)
    exec(compile(BLOCKS[k], f"{DOC.name} block {k}", "exec"), {})
