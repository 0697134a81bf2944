"""tests/INDEX.md, the module -> tests index, is true: every module of gridisc/ and every
shipped scene has a line, every path and test file on a line exists, and every test file is
on some line (the rule is at the top of INDEX.md). Each failure says what to add or fix."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent
INDEX = TESTS / "INDEX.md"
# - `path`: test_a.py, test_b.py
LINE = re.compile(r"^- `(?P<path>[^`]+)`:(?P<tests>.*)$")
TEST_NAME = re.compile(r"^test_\w+\.py$")


def parse(text: str) -> tuple[dict[str, list[str]], list[str]]:
    """(path -> test file names, problems): the index lines, and each line that starts like
    one but does not follow the form (a malformed line, a name that is not a test file, a
    path listed twice)."""
    entries: dict[str, list[str]] = {}
    problems = []
    for k, line in enumerate(text.splitlines(), 1):
        if not line.startswith("- `"):
            continue
        m = LINE.match(line)
        if m is None:
            problems.append(f"INDEX.md line {k} is not of the form "
                            f"- `path/to/module.py`: test_a.py, test_b.py  ({line!r})")
            continue
        path = m["path"]
        names = [t.strip() for t in m["tests"].split(",") if t.strip()]
        bad = [t for t in names if not TEST_NAME.match(t)]
        if not names or bad:
            problems.append(f"INDEX.md line {k} (`{path}`) must name one or more test files "
                            f"of tests/ as test_<name>.py, separated by commas"
                            + (f"; not a test file name: {', '.join(bad)}" if bad else ""))
        if path in entries:
            problems.append(f"INDEX.md lists `{path}` twice (line {k} again): merge the "
                            f"two lines into one")
        entries[path] = names
    return entries, problems


def modules() -> list[str]:
    """Every module of the package and every shipped scene, as repository paths."""
    found = list((ROOT / "gridisc").rglob("*.py")) + list((ROOT / "problems").glob("*.py"))
    return sorted(p.relative_to(ROOT).as_posix() for p in found
                  if "__pycache__" not in p.parts)


def files_in_tests() -> list[str]:
    """The test files of tests/ (what pytest collects)."""
    return sorted(p.name for p in TESTS.glob("test_*.py"))


@pytest.fixture(scope="module")
def index():
    return parse(INDEX.read_text())


def test_index_lines_are_well_formed(index):
    _, problems = index
    assert not problems, "\n".join(problems)


def test_every_module_is_in_the_index(index):
    entries, _ = index
    missing = [m for m in modules() if m not in entries]
    assert not missing, "modules with no line in tests/INDEX.md; add, under the heading of " \
        "its package:\n" + "\n".join(f"- `{m}`: test_<the file that tests it>.py"
                                     for m in missing)


def test_every_listed_path_exists(index):
    entries, _ = index
    gone = [p for p in entries if not (ROOT / p).is_file()]
    assert not gone, "tests/INDEX.md lists files that do not exist; fix the path if the " \
        "file moved, else remove its line:\n" + "\n".join(f"- `{p}`" for p in gone)


def test_every_listed_test_file_exists(index):
    entries, _ = index
    have = set(files_in_tests())
    gone = [(p, t) for p, names in entries.items() for t in names if t not in have]
    assert not gone, "tests/INDEX.md names test files that are not in tests/; fix the " \
        "name or remove it from the line:\n" + "\n".join(f"- `{p}`: {t}" for p, t in gone)


def test_every_test_file_is_in_the_index(index):
    entries, _ = index
    named = {t for names in entries.values() for t in names}
    orphans = [t for t in files_in_tests() if t not in named]
    assert not orphans, "test files that tests/INDEX.md names on no line; add each to the " \
        "end of the line of every module it tests:\n" + "\n".join(
            f"- `gridisc/<package>/<module>.py`: ..., {t}" for t in orphans)


def test_every_operator_has_its_own_test_file(index):
    """One test_<operator>.py per operator module of gridisc/physics/ (every module but the
    package, ``base`` and the private helpers), on that module's line."""
    entries, _ = index
    ops = sorted(p.stem for p in (ROOT / "gridisc" / "physics").glob("*.py")
                 if not p.stem.startswith("_") and p.stem != "base")
    assert "forces" in ops and "transport_r" in ops, ops
    missing = [op for op in ops if not (TESTS / f"test_{op}.py").is_file()]
    assert not missing, "operators with no tests/test_<operator>.py holding its analytic " \
        "check; write " + ", ".join(f"tests/test_{op}.py" for op in missing)
    unlisted = [op for op in ops
                if f"test_{op}.py" not in entries.get(f"gridisc/physics/{op}.py", [])]
    assert not unlisted, "name each operator's own test file on its line of " \
        "tests/INDEX.md:\n" + "\n".join(f"- `gridisc/physics/{op}.py`: test_{op}.py, ..."
                                         for op in unlisted)


@pytest.mark.parametrize("text, complaint", [
    ("- `gridisc/x.py` test_a.py\n", "is not of the form"),
    ("- `gridisc/x.py`:\n", "must name one or more test files"),
    ("- `gridisc/x.py`: test_a.py, conftest.py\n", "not a test file name: conftest.py"),
    ("- `gridisc/x.py`: test_a.py\n- `gridisc/x.py`: test_b.py\n", "twice"),
])
def test_the_parser_reports_malformed_lines(text, complaint):
    """The checks above can fail: the parser flags each kind of bad line, and reads a good
    one with its prose and headings around it."""
    _, problems = parse(text)
    assert len(problems) == 1 and complaint in problems[0], problems
    entries, problems = parse("# Title\n\nprose - `not a line`\n\n- `gridisc/y.py`: "
                              "test_a.py,test_b.py\n")
    assert entries == {"gridisc/y.py": ["test_a.py", "test_b.py"]} and not problems
