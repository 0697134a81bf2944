"""Find and load scenes: ``problems/<name>.py`` modules (shipped in the package as
``gridisc.scenes``).

A scene module has a docstring (its first line is the one-line doc shown by ``list``; the
whole docstring is the scene's entry in ``docs/problems.md``), ``PHYSICS`` (the operators
always on), a frozen dataclass ``Params`` (its config section is named after the scene),
``DEFAULTS`` (a dict of ``"section.key"`` values, or a function of ``Params`` returning one)
and ``initial_state(grid, params, eos, ctx)`` (``ctx``: :class:`gridisc.engine.initial.SceneContext`,
with ``gm``, ``rng`` and the config). Optional: ``OPTIONAL`` (operator -> the scene setting
that switches it on, ``"key=value"``, e.g. ``{"wave_damping": "damping=true"}``; the superset
of the physics, the physics of a run and the "set ... to use it" errors all derive from it),
``analyse(solution, params[, memo])``, ``HISTORY`` (name -> f(grid, state, eos, params) ->
float, the scene's history quantities; a tuple of names -> f returning one value per name,
for quantities computed together; ``HISTORY_UNITS``, name -> (units, long name), for the
history's sidecar), ``on_output(solution, params[, memo])`` (run at each
output; returns radial profiles name -> array over the cells, saved in the snapshot),
``time_unit(config) -> (name, length)`` (progress is shown in it), ``on_analysis(solution,
params, memo)`` with ``analysis_interval(config)`` (a memo hook between snapshots), ``SOLVERS``,
``ANALYSIS_ONLY`` and ``validate(config)``. ``memo`` is the scene's own JSON-able dict for the
run: kept across outputs, saved in every snapshot and restored on restart; setting
``memo["stop"]`` to a reason in ``on_output`` ends the run cleanly after that output (status
ok, ``stopped_early`` in the summary). See ``docs/adding_a_scene.md``.

Search path: the directories in ``$GRIDISC_PROBLEMS`` (``:``-separated), then ``./problems``,
then the scenes shipped with gridisc.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import os
import sys
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import Any

from gridisc.errors import ConfigError


def builtin_dir() -> Path:
    """The shipped scenes: the installed ``gridisc.scenes`` package (the top-level
    ``problems/`` folder of the source tree, mapped into the package), or that folder itself
    when gridisc runs from a source tree that is not installed."""
    here = Path(__file__).resolve().parent
    tree = here.parent / "problems"
    if tree.is_dir() and (here.parent / "pyproject.toml").exists():
        return tree
    import importlib.util
    spec = importlib.util.find_spec("gridisc.scenes")
    if spec is not None and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    return tree


def doc_line(path: Path) -> str:
    """A scene's one-line doc, read without importing (running) the module."""
    import ast
    try:
        doc = ast.get_docstring(ast.parse(Path(path).read_text()))
    except (OSError, SyntaxError, ValueError):
        return "(unreadable)"
    return doc.strip().splitlines()[0] if doc else ""


def search_path() -> list[Path]:
    env = [Path(p) for p in os.environ.get("GRIDISC_PROBLEMS", "").split(":") if p]
    here = builtin_dir()
    out = []
    for p in env + [Path.cwd() / "problems", here]:
        if p.is_dir() and p.resolve() not in [q.resolve() for q in out]:
            out.append(p)
    return out


def available() -> dict[str, Path]:
    found: dict[str, Path] = {}
    for d in search_path():
        for f in sorted(d.glob("*.py")):
            if not f.name.startswith("_"):
                found.setdefault(f.stem, f)
    return found


@dataclasses.dataclass(frozen=True)
class Problem:
    name: str
    module: ModuleType

    @property
    def doc(self) -> str:
        return (self.module.__doc__ or "").strip().splitlines()[0] if self.module.__doc__ else ""

    @property
    def Params(self) -> type | None:
        return getattr(self.module, "Params", None)

    @property
    def DEFAULTS(self) -> Any:
        return getattr(self.module, "DEFAULTS", {})

    @property
    def solvers(self) -> tuple[str, ...]:
        return tuple(getattr(self.module, "SOLVERS", ("zeus", "hllc")))

    @property
    def analysis_only(self) -> tuple[str, ...]:
        """Scene parameters used only by ``analyse`` (free to change on a restart)."""
        return tuple(getattr(self.module, "ANALYSIS_ONLY", ()))

    @property
    def optional(self) -> dict[str, str]:
        """Operator -> the scene setting ``key=value`` that switches it on."""
        return dict(getattr(self.module, "OPTIONAL", {}))

    @property
    def switches(self) -> dict[str, str]:
        """Operator -> the full setting that turns it on (named in the errors)."""
        return {op: f"{self.name}.{sw}" for op, sw in self.optional.items()}

    @property
    def declared_physics(self) -> tuple[str, ...]:
        """The superset: always-on PHYSICS plus every OPTIONAL operator."""
        return tuple(dict.fromkeys(tuple(getattr(self.module, "PHYSICS", ())) +
                                   tuple(self.optional)))

    def physics_for(self, params: Any) -> tuple[str, ...]:
        """The physics of a run with these scene parameters."""
        on = [op for op, sw in self.optional.items() if switch_is_on(self, params, sw)]
        return tuple(dict.fromkeys(tuple(getattr(self.module, "PHYSICS", ())) + tuple(on)))

    @property
    def history(self) -> dict:
        return dict(getattr(self.module, "HISTORY", {}))

    @property
    def history_units(self) -> dict:
        return dict(getattr(self.module, "HISTORY_UNITS", {}))

    @property
    def has_output_hook(self) -> bool:
        return callable(getattr(self.module, "on_output", None))

    def analysis_interval(self, cfg) -> float:
        """Code time between the scene's ``on_analysis`` calls (``analysis_interval(cfg)``;
        0: none). They run between snapshots, on the reached state, and write nothing but the
        memo (saved with the next snapshot)."""
        fn = getattr(self.module, "analysis_interval", None)
        if not callable(fn) or not callable(getattr(self.module, "on_analysis", None)):
            return 0.0
        return float(fn(cfg) or 0.0)

    def on_analysis(self, solution, params, memo: dict) -> None:
        self.module.on_analysis(solution, params, memo)

    def on_output(self, solution, params, memo: dict) -> dict:
        fn = getattr(self.module, "on_output", None)
        if not callable(fn):
            return {}
        out = fn(solution, params, memo) if _n_args(fn) >= 3 else fn(solution, params)
        return dict(out or {})

    def time_unit(self, cfg) -> tuple[str, float]:
        """(name, length) of the time unit progress is shown in: the scene's ``time_unit``
        (e.g. outer orbits), else code time."""
        fn = getattr(self.module, "time_unit", None)
        return tuple(fn(cfg)) if callable(fn) else ("", 1.0)

    def validate(self, cfg) -> None:
        fn = getattr(self.module, "validate", None)
        if callable(fn):
            fn(cfg)

    def initial_state(self, grid, params, eos, config) -> dict:
        return self.module.initial_state(grid, params, eos, config)

    def analyse(self, solution, params, memo: dict | None = None) -> dict:
        fn = getattr(self.module, "analyse", None)
        if not callable(fn):
            return {}
        return fn(solution, params, memo or {}) if _n_args(fn) >= 3 else fn(solution, params)


@lru_cache(maxsize=None)
def _load(path: str, name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"gridisc_problem_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def _n_args(fn) -> int:
    import inspect
    try:
        return len(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        return 2


def switch_is_on(problem: "Problem", params: Any, setting: str) -> bool:
    """Whether ``key=value`` holds for the scene parameters (bools compare as true/false)."""
    key, _, want = setting.partition("=")
    if params is None or not hasattr(params, key):
        raise ConfigError(f"problem {problem.name}: OPTIONAL setting {setting!r} names no "
                          f"parameter of its Params")
    have = getattr(params, key)
    if isinstance(have, bool):
        return have == (want.strip().lower() in ("true", "yes", "1", "on"))
    return str(have) == want.strip()


def check_module(name: str, mod: ModuleType) -> None:
    """A scene module declares what the contract needs (one-line errors otherwise)."""
    if not callable(getattr(mod, "initial_state", None)):
        raise ConfigError(f"problem {name} has no initial_state(grid, params, eos, ctx) "
                          f"function")
    if callable(getattr(mod, "physics", None)) or hasattr(mod, "SWITCHES"):
        raise ConfigError(f"problem {name}: physics(params) and SWITCHES are replaced by "
                          f"OPTIONAL = {{operator: 'key=value'}}; see docs/adding_a_scene.md")
    if not hasattr(mod, "PHYSICS"):
        raise ConfigError(f"problem {name} has no PHYSICS tuple")


def get(name: str) -> Problem:
    found = available()
    if name not in found:
        known = ", ".join(sorted(found)) or "(none found)"
        import difflib
        close = difflib.get_close_matches(name, list(found), n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise ConfigError(f"unknown problem {name!r}{hint} known problems: {known}")
    mod = _load(str(found[name]), name)
    check_module(name, mod)
    return Problem(name, mod)
