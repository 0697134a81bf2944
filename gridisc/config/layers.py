"""Typed, layered configuration.

Layers, lowest first: code defaults (the dataclass schemas) < the problem's ``DEFAULTS`` <
``config=file.toml`` < the command line (or, on restart, the snapshot's configuration < the
command line). A key is ``section.key=value``; a bare ``key=value`` is accepted when exactly one
active section has that key. Only the sections of the active scene (its problem section, the
operators its physics declares, the chosen solver) are accepted: a parameter of an inactive
operator is an error that names the switch.

The result is a :class:`Config`: one frozen dataclass per active section, plus the source of
every value.
"""
from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from gridisc.errors import ConfigError
from gridisc.config.params import default_of, fields_of
from gridisc.config.schema import RESTART_MAY_CHANGE, SOLVERS, Config, Run
from gridisc.config.convert import _type_of, check_range, choice_error, convert, load_toml


class _Keys:
    """The keys of the active sections, with bare-key lookup and suggestions."""

    def __init__(self, active: dict[str, type], inactive: dict[str, str]):
        self.active = active
        self.inactive = inactive          # section -> why it is inactive
        self.full = {f"{s}.{f.name}": (s, f) for s, sch in active.items()
                     for f in fields_of(sch)}
        self.bare: dict[str, list[str]] = {}
        for full in self.full:
            self.bare.setdefault(full.split(".", 1)[1], []).append(full)

    def resolve(self, key: str, inactive_schemas: dict[str, type]) -> str:
        if key in self.full:
            return key
        if "." in key:
            sec, name = key.split(".", 1)
            if sec in self.inactive:
                raise ConfigError(f"{key}: {self.inactive[sec]}")
            if sec in self.active:
                names = [f.name for f in fields_of(self.active[sec])]
                raise ConfigError(f"unknown key {key!r}" + _suggest(name, names, f"{sec}."))
            raise ConfigError(f"unknown section in {key!r}" +
                              _suggest(key, list(self.full), ""))
        cands = self.bare.get(key, [])
        if len(cands) == 1:
            return cands[0]
        if len(cands) > 1:
            raise ConfigError(f"ambiguous key {key!r}: say which, one of {', '.join(cands)}")
        for sec, sch in inactive_schemas.items():
            if key in [f.name for f in fields_of(sch)]:
                raise ConfigError(f"{key} (= {sec}.{key}): {self.inactive[sec]}")
        raise ConfigError(f"unknown key {key!r}" +
                          _suggest(key, list(self.bare) + list(self.full), ""))


def _suggest(word: str, options: list[str], prefix: str) -> str:
    close = difflib.get_close_matches(word, options, n=3, cutoff=0.6)
    if close:
        return "; did you mean " + " or ".join(prefix + c for c in close) + "?"
    return ""


def resolve(argv_pairs: list[tuple[str, str]], *, base_layer: dict[str, Any] | None = None,
            base_source: str = "") -> Config:
    """Resolve the layers into a :class:`Config`.

    ``argv_pairs`` are the command-line ``(key, value)`` words. ``base_layer`` (used on restart)
    is a flat {"section.key": value} dict that replaces defaults, problem defaults and file.
    """
    from gridisc.scene import loader as problem_registry
    from gridisc.engine.contract import (active_sections, check_requirements, check_slots, sort_by_slot)

    cli = [(k, v) for k, v in argv_pairs if k != "config"]
    files = [v for k, v in argv_pairs if k == "config"]
    restart = [v for k, v in cli if k in ("restart", "run.restart")]
    if restart and restart[-1] and files:
        raise ConfigError("config= cannot be combined with restart=: a restart continues the "
                          "snapshot's own configuration (change tmax, io.* or threads on the "
                          "command line)")
    if restart and restart[-1] and base_layer is None:
        base_layer, base_source = restart_layer(restart[-1])
    file_layer: dict[str, Any] = {}
    for path in files:
        file_layer.update(load_toml(path))
    if any(k in ("restart", "run.restart") and v for k, v in file_layer.items()):
        raise ConfigError("restart= goes on the command line, not in a config file")
    file_source = "file " + ", ".join(files) if files else ""

    def early(names: tuple[str, ...], default: str) -> str:
        for k, v in reversed(cli):
            if k in names:
                return v
        for layer in (file_layer, base_layer or {}):
            for n in names:
                if n in layer:
                    return str(layer[n])
        return default

    problem_name = early(("problem", "run.problem"), Run.problem)
    problem = problem_registry.get(problem_name)
    solver = early(("solver", "run.solver"), default=str(_problem_default(problem, "run.solver",
                                                                          Run.solver)))
    if solver not in SOLVERS:
        raise choice_error("solver", solver, SOLVERS)
    # the problem's own section first: its parameters may select the physics and defaults
    declared = problem.declared_physics
    check_slots(problem, tuple(dict.fromkeys(declared)), slots=False)
    active0, inactive0, schemas0 = active_sections(problem, solver, declared)
    keys0 = _Keys(active0, inactive0)
    pvals: dict[str, Any] = {}
    if problem.Params is not None:
        pvals = {f"{problem.name}.{f.name}": default_of(f) for f in fields_of(problem.Params)}
        layers = [base_layer or {}] if base_layer is not None else [file_layer]
        for k, v in [kv for layer in layers for kv in layer.items()] + cli:
            key = keys0.resolve(k, schemas0)
            if key.startswith(problem.name + "."):
                sec, f = keys0.full[key]
                pvals[key] = convert(v, _type_of(problem.Params, f.name), key)
                check_range(f, pvals[key], key)      # before its values select physics
    pparams = _build(problem.name, problem.Params, pvals) if problem.Params else None
    physics = problem.physics_for(pparams)
    check_slots(problem, physics)
    physics = sort_by_slot(physics)
    active, inactive, inactive_schemas = active_sections(problem, solver, physics)
    keys = _Keys(active, inactive)

    # layer 0: code defaults
    values: dict[str, Any] = {k: default_of(f) for k, (s, f) in keys.full.items()}
    sources: dict[str, str] = {k: "default" for k in keys.full}

    def apply(layer: dict[str, Any], source: str) -> None:
        for raw_key, raw in layer.items():
            key = keys.resolve(raw_key, inactive_schemas)
            sec, f = keys.full[key]
            typ = _type_of(active[sec], f.name)
            val = convert(raw, typ, key)
            check_range(f, val, key)
            values[key] = val
            sources[key] = source

    if base_layer is not None:
        apply(base_layer, base_source)
        before = dict(values)
        apply(dict(cli), "command line")
        if restart and restart[-1]:
            check_restart_changes(problem, before, values)
    else:
        # layer 1: the problem's DEFAULTS, which may depend on the problem's own parameters
        defaults = problem.DEFAULTS
        if callable(defaults):
            defaults = defaults(pparams)
        apply(dict(defaults), f"problem {problem.name}")
        apply(file_layer, file_source)
        apply(dict(cli), "command line")

    absolute_paths(values)
    sections = {s: _build(s, sch, values) for s, sch in active.items()}
    cfg = Config(sections=sections, sources=sources, physics=tuple(physics))
    problem.validate(cfg)        # the scene's own checks first: they name the scene's fix
    check_requirements(problem, physics, sections)
    return cfg


# the policies resolve applies, each a function of its own ---------------------------------

def restart_layer(path: str) -> tuple[dict[str, Any], str]:
    """Restart policy, first half: the snapshot's configuration replaces the defaults, the
    scene's DEFAULTS and any file (reads the snapshot: the one file access of resolve)."""
    from gridisc.io.snapshot import load
    snap = load(path)
    layer = {k: v for k, v in snap.config_values().items()
             if k not in ("run.restart", "run.outdir", "run.overwrite")}
    return layer, f"restart {path}"


def check_restart_changes(problem, before: dict[str, Any], values: dict[str, Any]) -> None:
    """Restart policy, second half: only tmax, max_steps, threads, outdir, overwrite, io.* and
    the scene's analysis-only keys may differ from the snapshot's configuration."""
    free = RESTART_MAY_CHANGE + tuple(f"{problem.name}.{a}" for a in problem.analysis_only)
    for k, v in values.items():
        if v != before[k] and k not in free and not k.startswith("io."):
            raise ConfigError(f"restart: {k} cannot change when continuing a run (the "
                              f"snapshot has {before[k]!r}); start a new run instead")


def absolute_paths(values: dict[str, Any]) -> None:
    """Output-directory policy: a given outdir (and the restart file) are made absolute now, so
    a run does not depend on the working directory of whoever executes it. An empty outdir
    stays empty: the run claims a new runs/<problem>-<time> directory when it starts."""
    import os
    for key in ("run.outdir", "run.restart"):
        v = values.get(key)
        if v:
            values[key] = os.path.abspath(os.path.expanduser(v))


def _problem_default(problem, key: str, default: Any) -> Any:
    d = problem.DEFAULTS if isinstance(problem.DEFAULTS, dict) else {}
    return d.get(key, default)


def _build(section: str, schema: type, values: dict[str, Any]) -> Any:
    kwargs = {f.name: values[f"{section}.{f.name}"] for f in fields_of(schema)
              if f"{section}.{f.name}" in values}
    return schema(**kwargs)


def default_outdir(cfg: Config) -> Path:
    """Create and return a new run directory runs/<problem>-<date>-<time>[-k]; creating it is
    the claim, so two runs started in the same second never share one."""
    import time
    stamp = time.strftime("%Y%m%d-%H%M%S")
    base = Path("runs") / f"{cfg.problem}-{stamp}"
    p, n = base, 1
    Path("runs").mkdir(exist_ok=True)
    while True:
        try:
            p.mkdir(exist_ok=False)
            return p
        except FileExistsError:
            n += 1
            p = Path(f"{base}-{n}")
