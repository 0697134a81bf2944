"""Typed, layered configuration.

Layers, lowest first: code defaults (the dataclass schemas) < the problem's ``DEFAULTS`` <
``config=file.toml`` (each file a layer: a later file over an earlier one) < the command line
(or, on restart, the snapshot's configuration < the command line). The keys a scene's
``DEFAULTS`` derives from its own keys (its ``DERIVED``) are the scene's: a file or the command
line may give one only at the derived value (:mod:`gridisc.config.derived`). A key is ``section.key=value``; a bare ``key=value`` is accepted when exactly one
active section has that key. Only the sections of the active scene (its problem section, the
operators its physics declares, the chosen solver) are accepted: a parameter of an inactive
operator is an error that names the switch.

The result is a :class:`Config`: one frozen dataclass per active section, plus the source of
every value.
"""
from __future__ import annotations

import dataclasses
import difflib
from pathlib import Path
from typing import Any

from gridisc.errors import ConfigError
from gridisc.config import derived
from gridisc.config.params import default_of, fields_of
from gridisc.config.schema import RESTART_MAY_CHANGE, SOLVERS, Config, Run
from gridisc.config.convert import (_type_of, check_range, choice_error, convert, load_toml,
                                    shown)


class _Keys:
    """The keys of the active sections, with bare-key lookup and suggestions."""

    def __init__(self, active: dict[str, type], inactive: dict[str, str],
                 derived=frozenset()):
        self.active = active
        self.inactive = inactive          # section -> why it is inactive
        self.full = {f"{s}.{f.name}": (s, f) for s, sch in active.items()
                     for f in fields_of(sch)}
        self.bare: dict[str, list[str]] = {}
        for full in self.full:
            self.bare.setdefault(full.split(".", 1)[1], []).append(full)
        # a bare key that names a key the scene derives and another one means the other: the
        # derived key takes only its derived value (config.derived), so it is never the one a
        # user sets (the sheet's softening= had read "ambiguous: sheet.softening,
        # sheet_gravity.softening" before 2026-12-25, and the second is refused when set)
        for name, cands in self.bare.items():
            free = [c for c in cands if c not in derived]
            if len(cands) > 1 and len(free) == 1:
                self.bare[name] = free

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


def _fixed_derived(problem) -> frozenset:
    """The keys the scene derives and that take no other value (config.derived: those its
    DERIVED names scene keys for; a key declared None there may be given, and wins)."""
    return frozenset(k for k, v in problem.derived.items() if v is not None)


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
    layers = _layers(argv_pairs, base_layer, base_source)
    problem, solver = _scene_and_solver(layers)
    pparams = _scene_params(problem, solver, layers)
    physics = _physics(problem, pparams)
    sections = _ActiveSections(problem, solver, physics)
    derived_values = _derived_values(problem, pparams)     # once: the layers and the notes
    values = _key_values(problem, derived_values, sections, layers)
    return _config(problem, derived_values, physics, sections, values)


# the steps of resolve, in their order ------------------------------------------------------

@dataclasses.dataclass
class _Layers:
    """The layers as given: the command line, the config files, and on a restart the
    snapshot's configuration (the base layer, which replaces the defaults and any file)."""
    cli: list[tuple[str, str]]
    files: list[str]
    restart: str                           # the restart snapshot given ('' for a new run)
    file_layers: list[tuple[dict[str, Any], str]]   # each file's keys and source, in order
    base_layer: dict[str, Any] | None
    base_source: str


def _layers(argv_pairs: list[tuple[str, str]], base_layer: dict[str, Any] | None,
            base_source: str) -> _Layers:
    """Split the words into the command line and the config files, read the files and, on a
    restart, the snapshot's configuration (a restart takes no config file)."""
    cli = [(k, v) for k, v in argv_pairs if k != "config"]
    files = [v for k, v in argv_pairs if k == "config"]
    restart = _restart_given(cli)
    if restart and files:
        raise ConfigError("config= cannot be combined with restart=: a restart continues the "
                          "snapshot's own configuration (change tmax, io.* or threads on the "
                          "command line)")
    if restart and base_layer is None:
        base_layer, base_source = restart_layer(restart)
    return _Layers(cli=cli, files=files, restart=restart, file_layers=_file_layers(files),
                   base_layer=base_layer, base_source=base_source)


def _restart_given(cli: list[tuple[str, str]]) -> str:
    """The snapshot restart= names (the last one given), or ''."""
    restarts = [v for k, v in cli if k in ("restart", "run.restart")]
    return restarts[-1] if restarts else ""


def _file_layers(files: list[str]) -> list[tuple[dict[str, Any], str]]:
    """The config files, each a layer of its own with its source (applied in order, so a
    later file's key wins over an earlier file's, however each spells it: ``[sheet] n`` and
    a bare ``n`` are one key; restart= is not theirs to give)."""
    layers = []
    for path in files:
        layer = load_toml(path)
        if any(k in ("restart", "run.restart") and v for k, v in layer.items()):
            raise ConfigError("restart= goes on the command line, not in a config file")
        layers.append((layer, f"file {path}"))
    return layers


def _early(names: tuple[str, ...], default: str, layers: _Layers) -> str:
    """A value needed before the keys are known (the scene, the solver): the last one on the
    command line, else the file's, else the snapshot's."""
    for k, v in reversed(layers.cli):
        if k in names:
            return v
    for layer in [f for f, _ in reversed(layers.file_layers)] + [layers.base_layer or {}]:
        for n in names:
            if n in layer:
                return str(layer[n])
    return default


def _scene_and_solver(layers: _Layers) -> tuple[Any, str]:
    """The scene (problem=) and the solver (solver=, else the scene's default)."""
    from gridisc.scene import loader as scenes
    problem = scenes.get(_early(("problem", "run.problem"), Run.problem, layers))
    solver = _early(("solver", "run.solver"),
                    str(_problem_default(problem, "run.solver", Run.solver)), layers)
    if solver not in SOLVERS:
        raise choice_error("solver", solver, SOLVERS)
    if layers.restart and layers.base_layer is not None:
        # before any key is read: the snapshot's keys are of its own scene and solver
        base = layers.base_layer
        check_restart_changes(problem, {"run.problem": base.get("run.problem", problem.name),
                                        "run.solver": base.get("run.solver", solver)},
                              {"run.problem": problem.name, "run.solver": solver})
    return problem, solver


def _scene_params(problem, solver: str, layers: _Layers) -> Any:
    """The scene's own section first (code defaults < the file, or the snapshot < the command
    line): its parameters may select the physics and the scene's DEFAULTS. Every key is
    checked against the sections of the physics the scene declares."""
    from gridisc.engine.contract import active_sections, check_slots
    declared = problem.declared_physics
    check_slots(problem, tuple(dict.fromkeys(declared)), slots=False)
    active0, inactive0, schemas0 = active_sections(problem, solver, declared)
    keys0 = _Keys(active0, inactive0, _fixed_derived(problem))
    pvals: dict[str, Any] = {}
    if problem.Params is not None:
        pvals = {f"{problem.name}.{f.name}": default_of(f) for f in fields_of(problem.Params)}
        lower = [(layers.base_layer, layers.base_source)] if layers.base_layer is not None \
            else layers.file_layers

        def apply(pairs, source: str) -> None:
            for k, v in pairs:
                key = _resolve_key(keys0, k, schemas0, source)
                if key.startswith(problem.name + "."):
                    _, f = keys0.full[key]
                    pvals[key] = convert(v, _type_of(problem.Params, f.name), key)
                    check_range(f, pvals[key], key)      # before its values select physics
        for layer, source in lower:
            apply(layer.items(), source)
        before = dict(pvals)                             # on a restart: the snapshot's
        apply(layers.cli, "command line")
        if layers.restart and layers.base_layer is not None:
            # said before the snapshot's keys meet the sections of another set of physics
            _check_scene_keys_kept(problem, before, pvals)
    return _build(problem.name, problem.Params, pvals) if problem.Params else None


def _check_scene_keys_kept(problem, before: dict[str, Any], after: dict[str, Any]) -> None:
    """On a restart the scene's own keys stay the snapshot's (but for its analysis-only
    ones); for a key that selects physics (``disc.sg``) the error says so."""
    changed = _changed(problem, before, after)
    if not changed:
        return
    k = changed[0]
    ran = problem.physics_for(_build(problem.name, problem.Params, before))
    asked = problem.physics_for(_build(problem.name, problem.Params, after))
    parts = [f"{who} {', '.join(ns)}" for who, ns in
             (("the snapshot's run has", [n for n in ran if n not in asked]),
              ("this one would have", [n for n in asked if n not in ran])) if ns]
    what = f"; it selects the physics: {' and '.join(parts)}" if parts else ""
    # a scene key the run's end is derived from: the restart's own tmax= is the way on
    # (only a key that sets nothing else: the sheet's relax_orbits also sets the cooling)
    name = k.split(".", 1)[-1]
    sets = [d for d, keys in problem.derived.items() if keys and name in keys]
    sets_tmax = sets == ["run.tmax"]
    how = ("; to run it on, give the restart tmax= (run.tmax, in code time)" if sets_tmax
           else "; start a new run instead")
    raise ConfigError(f"restart: {k} cannot change when continuing a run (the snapshot has "
                      f"{shown(before[k])}{what}){how}")


def _physics(problem, pparams: Any) -> list[str]:
    """The operators the scene's parameters select, their slots checked, in the step order."""
    from gridisc.engine.contract import check_slots, sort_by_slot
    physics = problem.physics_for(pparams)
    check_slots(problem, physics)
    return sort_by_slot(physics)


def _resolve_key(keys: "_Keys", raw_key: str, schemas: dict[str, type], source: str) -> str:
    """``keys.resolve``, with the file named in its error when the key came from a config
    file: the user did not type it (a run's own config.toml with ``cooling=false`` read
    "beta_cooling.beta: ... not active" before 2026-12-25, a key the command never gave)."""
    try:
        return keys.resolve(raw_key, schemas)
    except ConfigError as exc:
        if not source.startswith("file "):
            raise
        raise ConfigError(f"{exc} (the key is in {source})") from None


class _ActiveSections:
    """The sections of the scene, its physics and its solver (with their keys), and the
    inactive ones (with why, for the error a key of theirs gets)."""

    def __init__(self, problem, solver: str, physics):
        from gridisc.engine.contract import active_sections
        self.active, inactive, self.inactive_schemas = active_sections(problem, solver, physics)
        self.keys = _Keys(self.active, inactive, _fixed_derived(problem))


class _Values:
    """The value of every active key and where it came from, layer over layer."""

    def __init__(self, sections: _ActiveSections):
        self.sections = sections
        # layer 0: code defaults
        self.values: dict[str, Any] = {k: default_of(f)
                                       for k, (s, f) in sections.keys.full.items()}
        self.code_defaults = dict(self.values)
        self.sources: dict[str, str] = {k: "default" for k in sections.keys.full}

    def apply(self, layer: dict[str, Any], source: str) -> None:
        keys = self.sections.keys
        given: dict[str, str] = {}            # this layer's keys, as they were spelt
        for raw_key, raw in layer.items():
            key = _resolve_key(keys, raw_key, self.sections.inactive_schemas, source)
            if key in given:
                raise ConfigError(f"{key} is given twice ({given[key]}= and {raw_key}= are "
                                  f"one key); give it once")
            given[key] = raw_key
            sec, f = keys.full[key]
            typ = _type_of(self.sections.active[sec], f.name)
            val = convert(raw, typ, key)
            check_range(f, val, key)
            self.values[key] = val
            self.sources[key] = source


def _derived_values(problem, pparams: Any) -> dict[str, Any]:
    """What the scene's DEFAULTS give for its final keys (the values derived keys derive)."""
    defaults = problem.DEFAULTS
    return dict(defaults(pparams) if callable(defaults) else defaults)


def _key_values(problem, derived_values: dict[str, Any], sections: _ActiveSections,
                layers: _Layers) -> _Values:
    """The layers over the code defaults: on a restart the snapshot's configuration, then the
    command line (which may change only what a restart may); else the scene's DEFAULTS, the
    files, the command line."""
    vals = _Values(sections)
    if layers.base_layer is not None:
        vals.apply(layers.base_layer, layers.base_source)
        before = dict(vals.values)
        vals.apply(dict(layers.cli), "command line")
        if layers.restart:
            check_restart_changes(problem, before, vals.values)
            regrid_policy(vals.values, vals.sources)
        return vals
    # layer 1: the problem's DEFAULTS, which may depend on the problem's own parameters
    vals.apply(dict(derived_values), f"problem {problem.name}")
    for layer, source in layers.file_layers:
        vals.apply(layer, source)
    vals.apply(dict(layers.cli), "command line")
    # a derived key given at another value than the scene's keys derive: refused (it won
    # silently before 2026-12-25, and the run recorded keys it did not run with)
    derived.check(problem, derived_values, vals.values, vals.sources, vals.code_defaults)
    if vals.values.get("run.regrid", 1) != 1:
        raise ConfigError(f"run.regrid={vals.values['run.regrid']} refines a snapshot's grid: "
                          f"it needs restart=SNAP (and a new outdir=)")
    return vals


def _config(problem, derived_values: dict[str, Any], physics, sections: _ActiveSections,
            vals: _Values) -> Config:
    """The policies on the values, one frozen section each, then the checks: the scene's own
    first (they name the scene's fix), then its operators' requirements."""
    from gridisc.engine.contract import check_requirements
    absolute_paths(vals.values)
    built = {s: _build(s, sch, vals.values) for s, sch in sections.active.items()}
    cfg = Config(sections=built, sources=vals.sources, physics=tuple(physics),
                 derived=derived.commented(problem, derived_values,
                                           vals.values, vals.sources, vals.code_defaults))
    problem.validate(cfg)
    check_requirements(problem, physics, built)
    from gridisc.reference.schema import check_solver_keys
    check_solver_keys(cfg)          # keys a reference solver's active sections do not use
    return cfg


# the policies resolve applies, each a function of its own ---------------------------------

def restart_layer(path: str) -> tuple[dict[str, Any], str]:
    """Restart policy, first half: the snapshot's configuration replaces the defaults, the
    scene's DEFAULTS and any file (reads the snapshot: the one file access of resolve)."""
    from gridisc.io.snapshot import load
    snap = load(path)
    layer = {k: v for k, v in snap.config_values().items()
             if k not in ("run.restart", "run.outdir", "run.overwrite", "run.regrid")}
    return layer, f"restart {path}"


def regrid_policy(values: dict[str, Any], sources: dict[str, str]) -> None:
    """Restart policy for run.regrid = k > 1: the grid has k times the snapshot's cells in r
    and in phi (the state is prolonged onto it, gridisc.mesh.regrid), recorded as such."""
    k = values.get("run.regrid", 1)
    if k == 1:
        return
    if not values.get("run.outdir"):
        raise ConfigError(f"run.regrid={k}: give a new outdir= for the refined run (the "
                          f"snapshot's own run keeps its grid)")
    if values.get("run.solver", "zeus") != "zeus":
        # (an HLLC snapshot holds the Godunov solver's conserved state, which the ZEUS
        # fields' prolongation does not read: before 2026-12-25 an internal shape error)
        raise ConfigError(f"run.regrid={k} refines a ZEUS run's state; this snapshot's run "
                          f"has solver={values['run.solver']}: rerun it at the finer grid")
    for key in ("grid.nr", "grid.nphi"):
        if key == "grid.nphi" and values[key] == 1:
            continue                          # an axisymmetric run stays axisymmetric
        values[key] = values[key] * k
        sources[key] = f"{sources[key]}, refined x{k} (run.regrid)"


def check_restart_changes(problem, before: dict[str, Any], values: dict[str, Any]) -> None:
    """Restart policy, second half: only tmax, max_steps, threads, outdir, overwrite, io.* and
    the scene's analysis-only keys may differ from the snapshot's configuration."""
    changed = _changed(problem, before, values)
    if changed:
        k = changed[0]
        raise ConfigError(f"restart: {k} cannot change when continuing a run (the "
                          f"snapshot has {shown(before[k])}); start a new run instead")


def _changed(problem, before: dict[str, Any], values: dict[str, Any]) -> list[str]:
    """The keys of ``values`` that differ from ``before`` and a restart may not change."""
    free = RESTART_MAY_CHANGE + tuple(f"{problem.name}.{a}" for a in problem.analysis_only)
    return [k for k, v in values.items()
            if v != before[k] and k not in free and not k.startswith("io.")]


def absolute_paths(values: dict[str, Any]) -> None:
    """Output-directory policy: a given outdir (and the restart file) are made absolute now, so
    a run does not depend on the working directory of whoever executes it. An empty outdir
    stays empty: the run claims a new runs/<problem>-<time> directory when it starts."""
    import os
    for key in ("run.outdir", "run.restart"):
        v = values.get(key)
        if v:
            values[key] = os.path.abspath(os.path.expanduser(v))


def key_type(cfg: Config, key: str) -> tuple[str, Any]:
    """The full name (``section.key``) of a bare or dotted ``key`` of ``cfg``, and the type
    its schema gives it (``float``; an optional one as its inner type). A key that is not
    one of ``cfg``'s, or is ambiguous, is a ConfigError."""
    import typing
    names = [k for k in cfg.sources if k == key or ("." not in key and
                                                    k.split(".", 1)[1] == key)]
    if len(names) != 1:
        raise ConfigError(f"{key} is not one key of this configuration ("
                          f"{', '.join(names) or 'none'})")
    sec, name = names[0].split(".", 1)
    typ = _type_of(type(cfg.get(sec)), name)
    args = [a for a in typing.get_args(typ) if a is not type(None)]
    if type(None) in typing.get_args(typ) and len(args) == 1:
        typ = args[0]
    return names[0], typ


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
