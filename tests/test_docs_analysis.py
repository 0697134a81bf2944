"""Every code block of docs/analysis.md runs, on the run the page describes, and the values
its comments state are the values it gets."""
import ast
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
    # (runs/disc-eq: the README's runs/eq is the linear scene's, which a reader may have made)
    words = re.search(r"`python -m gridisc (problem=disc[^`]*) outdir=runs/disc-eq`",
                      DOC.read_text()).group(1).split()
    Simulation(resolve(parse_argv([*words, f"outdir={root / 'runs' / 'disc-eq'}"]))).run()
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
    ns = {}
    exec(compile(BLOCKS[k], f"{DOC.name} block {k}", "exec"), ns)
    # every name the block assigns at its top level is bound (it ran to its end)
    assigned = {t.id for node in ast.parse(BLOCKS[k]).body if isinstance(node, ast.Assign)
                for t in node.targets if isinstance(t, ast.Name)}
    assert assigned <= ns.keys(), assigned - ns.keys()
    # a one-line expression whose comment is a Python literal (`ds.sigma.dims  # ('r', 'phi')`)
    # states its value: the page's claim, checked exactly (names and units, no numbers)
    for code, value in _stated_values(BLOCKS[k]):
        assert eval(code, ns) == value, code


def _stated_values(block):
    """(expression, the literal its comment states) for each one-line expression statement of
    ``block`` with a comment that parses as a Python literal."""
    lines = block.splitlines()
    out = []
    for node in ast.parse(block).body:
        if isinstance(node, ast.Expr) and node.lineno == node.end_lineno:
            code, _, comment = lines[node.lineno - 1].partition("#")
            try:
                out.append((code.strip(), ast.literal_eval(comment.strip())))
            except (ValueError, SyntaxError):
                pass                    # a comment in words, not a stated value
    return out


def test_the_page_states_values_the_blocks_check():
    assert sum(len(_stated_values(b)) for b in BLOCKS) >= 5
