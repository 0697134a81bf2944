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


def undeclared_verdicts(root):
    """The (problem, result) pairs of boolean results, in the ``summary.json`` files under
    ``root``, that their shipped scene's ``VERDICTS`` (the predicates a bracket may take)
    does not declare. A sweep refuses an undeclared predicate before any run, so a boolean
    result added to a scene without its declaration could never be bracketed on: the suite
    fails on it (``pytest_sessionfinish`` below). Scenes other than the shipped ones (the
    tests' own) are not checked."""
    import json
    from pathlib import Path
    from gridisc.scene import loader
    shipped = {p.stem: p for p in loader.builtin_dir().glob("*.py")
               if not p.name.startswith("_")}
    found = set()
    for f in Path(root).rglob("summary.json"):
        try:
            s = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        name = s.get("problem") if isinstance(s, dict) else None
        if name not in shipped:
            continue
        scene = loader.Scene(name, loader._load(str(shipped[name]), name))
        # (a function of the run's parameters, as the shock's: its config.toml says them)
        dynamic = callable(getattr(scene.module, "VERDICTS", None))
        names = scene.verdicts_for(_params_of(f.parent, name) if dynamic else None)
        for k, v in (s.get("results") or {}).items():
            if isinstance(v, bool) and names is not None and k not in names:
                found.add((name, k))
    return sorted(found)


def _params_of(run_dir, name):
    """The scene parameters of the run in ``run_dir`` (from its config.toml; the defaults
    when it has none or it no longer resolves), for a VERDICTS that is a function of them."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import GridiscError
    toml = run_dir / "config.toml"
    words = [f"config={toml}"] if toml.exists() else [f"problem={name}"]
    try:
        return resolve(parse_argv(words)).get(name)
    except (GridiscError, OSError, ValueError):
        return resolve(parse_argv([f"problem={name}"])).get(name)


def pytest_sessionfinish(session, exitstatus):
    """Fail the session when a shipped scene's run wrote a boolean result its VERDICTS does
    not declare (:func:`undeclared_verdicts` over the session's temporary directories)."""
    factory = getattr(session.config, "_tmp_path_factory", None)
    if factory is None or getattr(session.config, "workerinput", None) is not None:
        return
    try:
        root = factory.getbasetemp()
    except OSError:
        return
    bad = undeclared_verdicts(root)
    if bad:
        rep = session.config.pluginmanager.get_plugin("terminalreporter")
        say = rep.write_line if rep is not None else print
        say("error: boolean results that their scene's VERDICTS does not declare (a bracket "
            "refuses them as predicate=): " + ", ".join(f"{p}: {k}" for p, k in bad))
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
