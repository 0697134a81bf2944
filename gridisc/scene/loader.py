"""Find and load scenes: ``problems/<name>.py`` modules (shipped in the package as
``gridisc.scenes``), each checked against the scene contract.

A scene module has a docstring (its first line is the one-line doc shown by ``list``; the
whole docstring is the scene's entry in ``docs/problems.md``) and the names of
:data:`CONTRACT`: ``PHYSICS`` and ``initial_state(grid, params, eos, ctx)`` (``ctx``:
:class:`gridisc.engine.initial.SceneContext`, with ``gm``, ``rng`` and the config) always,
the others optional with no-op defaults (:class:`Scene`). Any other public name the module
itself defines is refused at load with a did-you-mean, and every hook must take the
arguments of :data:`HOOK_ARGS` (:func:`check_module`). ``memo`` is the scene's own JSON-able
dict for the run: kept across outputs, saved in every snapshot and restored on restart;
setting ``memo["stop"]`` to a reason in ``on_output`` ends the run cleanly after that output
(status ok, ``stopped_early`` in the summary). See ``docs/adding_a_scene.md``.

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
    here = Path(__file__).resolve().parent.parent          # gridisc/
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


#: The scene contract: every public name a scene module may define, and what it is. A scene
#: defines ``initial_state`` and ``PHYSICS``; everything else is optional. Any other public
#: name the module itself defines is refused at load with a did-you-mean (a misspelled hook,
#: ``analyze``, would otherwise never run): helpers are private (``_name``).
CONTRACT: dict[str, str] = {
    "PHYSICS": "the operators always on (a tuple of names)",
    "OPTIONAL": "operator -> the scene setting 'key=value' that switches it on",
    "Params": "a frozen dataclass: the scene's config section, named after it",
    "DEFAULTS": "'section.key' -> value, or a function of Params returning that dict",
    "DERIVED": "'section.key' -> the scene keys DEFAULTS derives it from (a given value that "
               "differs is refused), or None (derived, but a given value wins)",
    "SOLVERS": "the solvers that can run it (default: zeus, hllc)",
    "ANALYSIS_ONLY": "scene parameters used only by the analysis (free to change on restart)",
    "TABLE_COLUMNS": "the results a sweep's table.csv shows (default: every scalar result)",
    "VERDICTS": "the boolean results a sweep's bracket can take as predicate=: a tuple of "
                "names, or a function of Params returning one; any other predicate is "
                "refused before a run starts (without VERDICTS, on the first round's results)",
    "DEPARTURES": "'section.key' -> why: the defaults that depart from the published setup "
                  "the scene reproduces (describe lists them)",
    "HISTORY": "name (or tuple of names) -> f(grid, state, eos, params): history quantities",
    "HISTORY_UNITS": "name -> (units, long name), for the history's sidecar",
    "initial_state": "initial_state(grid, params, eos, ctx) -> fields",
    "validate": "validate(config): the scene's own checks of a resolved configuration",
    "time_unit": "time_unit(config) -> (name, length): the unit progress is shown in",
    "on_output": "on_output(solution, params, memo) -> radial profiles: at every snapshot",
    "analysis_interval": "analysis_interval(config) -> code time between on_analysis calls",
    "on_analysis": "on_analysis(solution, params, memo): between snapshots (memo only)",
    "analyse": "analyse(solution, params, memo) -> results: at the end of an ok run",
    "states": "states(params) -> (left, right, x0): a Riemann problem (solver=exact)",
}
#: each hook's arguments: a hook takes exactly these, so none is told apart by its arity
HOOK_ARGS: dict[str, tuple[str, ...]] = {
    "initial_state": ("grid", "params", "eos", "ctx"), "validate": ("config",),
    "time_unit": ("config",), "on_output": ("solution", "params", "memo"),
    "analysis_interval": ("config",), "on_analysis": ("solution", "params", "memo"),
    "analyse": ("solution", "params", "memo"), "states": ("params",), "DEFAULTS": ("params",),
    "VERDICTS": ("params",),
}


@dataclasses.dataclass(frozen=True)
class Scene:
    """A loaded scene module with the contract's defaults filled in (no-op hooks)."""
    name: str
    module: ModuleType

    def _get(self, key: str, default: Any = None) -> Any:
        return getattr(self.module, key, default)

    @property
    def doc(self) -> str:
        return (self.module.__doc__ or "").strip().splitlines()[0] if self.module.__doc__ else ""

    @property
    def Params(self) -> type | None:
        return self._get("Params")

    @property
    def DEFAULTS(self) -> Any:
        return self._get("DEFAULTS", {})

    @property
    def derived(self) -> dict[str, tuple[str, ...] | None]:
        """The keys ``DEFAULTS`` derives from the scene's keys (gridisc.config.derived):
        key -> the scene keys that set it, as a tuple (``DERIVED`` may give one as a
        string), or None (derived, but a given value wins)."""
        return {key: (keys,) if isinstance(keys, str) else (None if keys is None else
                                                              tuple(keys))
                for key, keys in self._get("DERIVED", {}).items()}

    @property
    def solvers(self) -> tuple[str, ...]:
        return tuple(self._get("SOLVERS", ("zeus", "hllc")))

    @property
    def analysis_only(self) -> tuple[str, ...]:
        """Scene parameters used only by ``analyse`` (free to change on a restart)."""
        return tuple(self._get("ANALYSIS_ONLY", ()))

    @property
    def optional(self) -> dict[str, str]:
        """Operator -> the scene setting ``key=value`` that switches it on."""
        return dict(self._get("OPTIONAL", {}))

    @property
    def switches(self) -> dict[str, str]:
        """Operator -> the full setting that turns it on (named in the errors)."""
        return {op: f"{self.name}.{sw}" for op, sw in self.optional.items()}

    @property
    def declared_physics(self) -> tuple[str, ...]:
        """The superset: always-on PHYSICS plus every OPTIONAL operator."""
        return tuple(dict.fromkeys(tuple(self._get("PHYSICS", ())) + tuple(self.optional)))

    def physics_for(self, params: Any) -> tuple[str, ...]:
        """The physics of a run with these scene parameters."""
        on = [op for op, sw in self.optional.items() if switch_is_on(self, params, sw)]
        return tuple(dict.fromkeys(tuple(self._get("PHYSICS", ())) + tuple(on)))

    def verdicts_for(self, params: Any) -> tuple[str, ...] | None:
        """The boolean results a bracket can take as its predicate, for a run with these
        scene parameters (``VERDICTS``: a tuple, or a function of Params, as the shock's,
        whose names follow its probe_radii); None when the scene does not say (its runs'
        results then tell)."""
        v = self._get("VERDICTS")
        if v is None:
            return None
        return tuple(v(params) if callable(v) else v)

    @property
    def departures(self) -> dict[str, str]:
        """'section.key' -> why, for the defaults that depart from the published setup."""
        return dict(self._get("DEPARTURES", {}))

    @property
    def history(self) -> dict:
        return dict(self._get("HISTORY", {}))

    @property
    def history_units(self) -> dict:
        return dict(self._get("HISTORY_UNITS", {}))

    @property
    def has_output_hook(self) -> bool:
        return hasattr(self.module, "on_output")

    def analysis_interval(self, cfg) -> float:
        """Code time between the scene's ``on_analysis`` calls (``analysis_interval(cfg)``;
        0: none). They run between snapshots, on the reached state, and write nothing but the
        memo (saved with the next snapshot)."""
        fn = self._get("analysis_interval")
        if fn is None or self._get("on_analysis") is None:
            return 0.0
        return float(fn(cfg) or 0.0)

    def on_analysis(self, solution, params, memo: dict) -> None:
        self.module.on_analysis(solution, params, memo)

    def on_output(self, solution, params, memo: dict) -> dict:
        fn = self._get("on_output")
        return {} if fn is None else dict(fn(solution, params, memo) or {})

    def time_unit(self, cfg) -> tuple[str, float]:
        """(name, length) of the time unit progress is shown in: the scene's ``time_unit``
        (e.g. outer orbits), else code time."""
        fn = self._get("time_unit")
        return tuple(fn(cfg)) if fn is not None else ("", 1.0)

    def validate(self, cfg) -> None:
        fn = self._get("validate")
        if fn is not None:
            fn(cfg)

    def initial_state(self, grid, params, eos, config) -> dict:
        return self.module.initial_state(grid, params, eos, config)

    def analyse(self, solution, params, memo: dict | None = None) -> dict:
        fn = self._get("analyse")
        return {} if fn is None else fn(solution, params, memo or {})


@lru_cache(maxsize=None)
def _load(path: str, name: str, stamp: tuple[int, int] = (0, 0)) -> ModuleType:
    """The scene module at ``path``, loaded once per ``stamp`` (its mtime and size): a file
    edited while the process lives (a notebook, a sweep's own worker) is loaded anew, so the
    code that runs is the file a campaign's inputs digest hashed (before 2026-12-25 the
    first load was kept for the process's life)."""
    spec = importlib.util.spec_from_file_location(f"gridisc_problem_{name}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def switch_is_on(problem: "Scene", params: Any, setting: str) -> bool:
    """Whether ``key=value`` holds for the scene parameters (bools compare as true/false)."""
    key, _, want = setting.partition("=")
    if params is None or not hasattr(params, key):
        raise ConfigError(f"problem {problem.name}: OPTIONAL setting {setting!r} names no "
                          f"parameter of its Params")
    have = getattr(params, key)
    if isinstance(have, bool):
        return have == (want.strip().lower() in ("true", "yes", "1", "on"))
    return str(have) == want.strip()


def _defined_here(mod: ModuleType, value: Any) -> bool:
    """Whether a public name of the module is the scene's own (not an imported module,
    function, class or ``__future__`` feature)."""
    import __future__
    import types
    if isinstance(value, (types.ModuleType, __future__._Feature)):
        return False
    if isinstance(value, (types.FunctionType, type)):
        return getattr(value, "__module__", None) == mod.__name__
    return not callable(value)


def _positional(fn) -> int | None:
    """How many positional arguments ``fn`` takes (None: any number, or unknown)."""
    import inspect
    try:
        ps = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_POSITIONAL for p in ps):
        return None
    return sum(p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in ps)


def check_module(name: str, mod: ModuleType) -> None:
    """A scene module keeps the contract (:data:`CONTRACT`): one-line ConfigErrors for a
    missing ``initial_state`` or ``PHYSICS``, an unknown public name (with a did-you-mean),
    or a hook with the wrong arguments."""
    import difflib
    if callable(getattr(mod, "physics", None)) or hasattr(mod, "SWITCHES"):
        raise ConfigError(f"problem {name}: physics(params) and SWITCHES are replaced by "
                          f"OPTIONAL = {{operator: 'key=value'}}; see docs/adding_a_scene.md")
    for key, value in vars(mod).items():
        if key.startswith("_") or key in CONTRACT or not _defined_here(mod, value):
            continue
        close = difflib.get_close_matches(key, list(CONTRACT), n=1, cutoff=0.6) or \
            difflib.get_close_matches(key.lower(), [c.lower() for c in CONTRACT], n=1,
                                      cutoff=0.6)
        hint = ""
        if close:
            match = next(c for c in CONTRACT if c.lower() == close[0].lower())
            hint = f" (did you mean {match}?)"
        raise ConfigError(f"problem {name}: unknown name {key!r}{hint}; a scene defines only "
                          f"the names of the contract ({', '.join(CONTRACT)}): make a helper "
                          f"private (_{key}); see docs/adding_a_scene.md")
    if not callable(getattr(mod, "initial_state", None)):
        raise ConfigError(f"problem {name} has no initial_state(grid, params, eos, ctx) "
                          f"function")
    if not isinstance(getattr(mod, "PHYSICS", None), (tuple, list)):
        raise ConfigError(f"problem {name} has no PHYSICS tuple")
    for hook, args in HOOK_ARGS.items():
        fn = getattr(mod, hook, None)
        if fn is None or (hook == "DEFAULTS" and isinstance(fn, dict)) or \
                (hook == "VERDICTS" and not callable(fn)):      # (checked below)
            continue
        if not callable(fn):
            raise ConfigError(f"problem {name}: {hook} must be a function {hook}"
                              f"({', '.join(args)})")
        n = _positional(fn)
        if n is not None and n != len(args):
            raise ConfigError(f"problem {name}: {hook} takes {n} argument(s); the contract's "
                              f"{hook} takes {len(args)}: {hook}({', '.join(args)})")
    for key, kind in (("OPTIONAL", dict), ("HISTORY", dict), ("HISTORY_UNITS", dict),
                      ("DEPARTURES", dict), ("DERIVED", dict)):
        if hasattr(mod, key) and not isinstance(getattr(mod, key), kind):
            raise ConfigError(f"problem {name}: {key} must be a dict")
    v = getattr(mod, "VERDICTS", None)
    if v is not None and not callable(v) and (not isinstance(v, (tuple, list)) or
                                              not all(isinstance(x, str) and x for x in v)):
        raise ConfigError(f"problem {name}: VERDICTS must be a tuple of result names, or a "
                          f"function VERDICTS(params) returning one")


def get(name: str) -> Scene:
    found = available()
    if name not in found:
        known = ", ".join(sorted(found)) or "(none found)"
        import difflib
        close = difflib.get_close_matches(name, list(found), n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise ConfigError(f"unknown problem {name!r}{hint} known problems: {known}")
    try:
        st = os.stat(found[name])
        stamp = (st.st_mtime_ns, st.st_size)
    except OSError:
        stamp = (0, 0)
    mod = _load(str(found[name]), name, stamp)
    check_module(name, mod)
    return Scene(name, mod)
