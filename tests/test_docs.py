"""The docs' parameter tables are the schemas' (regenerate with the command in the file)."""
from pathlib import Path

from gridisc.cli.main import _markdown_parameters, _markdown_problems

DOCS = Path(__file__).resolve().parent.parent / "docs"


def test_parameter_tables_up_to_date(monkeypatch):
    monkeypatch.delenv("GRIDISC_PROBLEMS", raising=False)
    monkeypatch.chdir(DOCS.parent)
    expect = _markdown_parameters() + "\n"
    assert (DOCS / "parameters.md").read_text() == expect, \
        "docs/parameters.md is stale: python -m gridisc describe --markdown > docs/parameters.md"


def test_problem_catalogue_up_to_date(monkeypatch):
    monkeypatch.delenv("GRIDISC_PROBLEMS", raising=False)
    monkeypatch.chdir(DOCS.parent)
    expect = _markdown_problems() + "\n"
    assert (DOCS / "problems.md").read_text() == expect, \
        "docs/problems.md is stale: python -m gridisc list --markdown > docs/problems.md"
