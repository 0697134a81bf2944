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

import dataclasses
import difflib
import json
import math
import tomllib
import typing
from pathlib import Path
from typing import Any

from gridisc.errors import ConfigError
from gridisc.params import default_of, fields_of, param

SOLVERS = ("zeus", "hllc", "exact")
BOUNDARIES = ("reflecting", "outflow", "open", "fixed")


@dataclasses.dataclass(frozen=True)
class Run:
    """What to run and for how long."""
    problem: str = param("shock", "scene to run: a module problems/<name>.py")
    solver: str = param("zeus", "solver: zeus (production), hllc (Godunov reference) or "
                        "exact (exact Riemann solution, riemann scene only)", choices=SOLVERS)
    tmax: float = param(1.0, "end time of the run", unit="code time (2pi = one orbit at r0)",
                        lo=0.0, lo_open=True)
    cfl: float = param(0.5, "Courant number C in dt = C / sqrt(sum_k 1/dt_k^2)",
                       lo=0.0, hi=1.0, lo_open=True)
    max_steps: int = param(10_000_000, "stop with an error after this many steps", lo=1)
    outdir: str = param("", "output directory; empty: a new directory under runs/")
    overwrite: bool = param(False, "allow writing into an existing run directory")
    restart: str = param("", "snapshot file to continue from (continues exactly)")
    threads: int = param(1, "numba threads for the 2D kernels (rows in parallel; the result "
                         "does not depend on it)", lo=1)
    retries: int = param(3, "times a step that produced an unphysical state is retried with "
                         "half the time step before the run fails (counted in the summary)",
                         lo=0, hi=20)
    checkpoint_every: float = param(0.0, "write a checkpoint snapshot every this many minutes "
                                    "of wall-clock time (0: only at the output times)",
                                    unit="min", lo=0.0)
    dt_floor: float = param(0.0, "stop cleanly (a final snapshot, the scene's verdict) when the "
                            "time step falls below this fraction of its initial value, as in a "
                            "collapse; 0: never", lo=0.0, hi=1.0, hi_open=True)
    seed: int = param(0, "seed of the run's random generator (initial noise; recorded in "
                      "every output, so a run is reproducible)", lo=0)


@dataclasses.dataclass(frozen=True)
class GridSection:
    """The mesh: a polar (r, phi) grid, or a planar line for shock tubes."""
    geometry: str = param("cylindrical", "cylindrical (r, phi) or planar (x)",
                          choices=("cylindrical", "planar"))
    nr: int = param(1000, "number of radial (or x) cells", lo=4)
    nphi: int = param(1, "number of azimuthal cells; 1 = axisymmetric 1D", lo=1)
    rmin: float = param(0.5, "inner edge of the grid", unit="r0")
    rmax: float = param(1.5, "outer edge of the grid", unit="r0")
    spacing: str = param("uniform", "radial spacing", choices=("uniform", "log"))
    omega_frame: float = param(0.0, "angular velocity of the rotating frame (vphi is measured "
                               "in it; angular momentum is transported in the inertial frame)",
                               unit="Omega0")


@dataclasses.dataclass(frozen=True)
class Boundary:
    """Radial boundary conditions (the azimuth is periodic)."""
    inner: str = param("reflecting", "inner radial boundary", choices=BOUNDARIES)
    outer: str = param("reflecting", "outer radial boundary", choices=BOUNDARIES)


@dataclasses.dataclass(frozen=True)
class Eos:
    """Ideal-gas equation of state, P = (gamma - 1) e."""
    gamma: float = param(1.4, "adiabatic index", lo=1.0, lo_open=True)


@dataclasses.dataclass(frozen=True)
class Io:
    """Outputs."""
    dt_out: float = param(0.0, "time between snapshots; 0 = only the initial and final ones",
                          unit="code time", lo=0.0)
    history_every: int = param(10, "record a history row every this many steps", lo=1)
    progress_s: float = param(10.0, "seconds between progress lines when not on a terminal",
                              unit="s", lo=0.0, lo_open=True)


# what a restart may change and still continue the same run (plus every io.* key)
RESTART_MAY_CHANGE = ("run.tmax", "run.max_steps", "run.outdir", "run.overwrite",
                      "run.restart", "run.threads", "run.retries", "run.checkpoint_every",
                      "run.dt_floor")

CORE_SECTIONS: dict[str, type] = {"run": Run, "grid": GridSection, "boundary": Boundary,
                                  "eos": Eos, "io": Io}


@dataclasses.dataclass(frozen=True)
class Config:
    """A resolved configuration: one frozen dataclass per active section."""
    sections: dict[str, Any]
    sources: dict[str, str]          # "section.key" -> where the value came from
    physics: tuple[str, ...]         # the scene's declared physics (ZEUS operators)

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def get(self, section: str) -> Any:
        return self.sections.get(section)

    @property
    def problem(self) -> str:
        return self.sections["run"].problem

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return {s: dataclasses.asdict(v) for s, v in self.sections.items()}

    def with_sources(self) -> dict[str, dict[str, dict[str, Any]]]:
        return {s: {k: {"value": v, "source": self.sources[f"{s}.{k}"]}
                    for k, v in d.items()} for s, d in self.as_dict().items()}

    def to_json(self) -> str:
        return json.dumps({"physics": list(self.physics), "config": self.with_sources()},
                          indent=1)

    def to_toml(self) -> str:
        """A TOML file that reproduces this configuration with ``config=<file>``."""
        out = []
        for s, d in self.as_dict().items():
            out.append(f"[{s}]")
            for k, v in d.items():
                if v is None or (s, k) == ("run", "restart"):
                    continue
                out.append(f"{k} = {_toml_value(v)}")
            out.append("")
        return "\n".join(out)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(str(v))


# ---------------------------------------------------------------------------------------------
# parsing and conversion

def parse_argv(args: list[str]) -> list[tuple[str, str]]:
    """Split ``key=value`` words; anything else, or a key given twice (except ``config=``,
    whose files stack), is an error. The one word parser is :mod:`gridisc.words`."""
    from gridisc.words import split_words
    return split_words(args)


def load_toml(path: str) -> dict[str, Any]:
    """Read a config file into a flat {"section.key": value} dict."""
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config file {path!r} does not exist") from None
    except IsADirectoryError:
        raise ConfigError(f"config file {path!r} is a directory, not a TOML file") from None
    except UnicodeDecodeError:          # a binary file: tomllib decodes it as UTF-8 first
        raise ConfigError(f"config file {path!r} is not a text (TOML) file") from None
    except (OSError, ValueError) as exc:    # TOMLDecodeError is a ValueError
        raise ConfigError(f"config file {path!r} cannot be read: {exc}") from None
    flat: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, dict):
            for kk, vv in v.items():
                flat[f"{k}.{kk}"] = vv
        else:
            flat[k] = v
    return flat


def _type_of(schema: type, name: str) -> Any:
    return typing.get_type_hints(schema)[name]


def convert(value: Any, typ: Any, key: str) -> Any:
    """Convert a command-line string or a TOML value to the schema type ``typ``."""
    origin = typing.get_origin(typ)
    args = typing.get_args(typ)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)) and \
            type(None) in args:
        if value is None or (isinstance(value, str) and value.lower() in ("none", "")):
            return None
        inner = [a for a in args if a is not type(None)][0]
        return convert(value, inner, key)
    if origin is tuple:
        inner = args[0]
        if isinstance(value, str):
            items = [x for x in value.replace(" ", "").split(",") if x]
        elif isinstance(value, (list, tuple)):
            items = list(value)
        else:
            items = [value]
        return tuple(convert(x, inner, key) for x in items)
    try:
        if typ is bool:
            if isinstance(value, bool):
                return value
            if isinstance(value, str) and value.lower() in ("true", "yes", "1", "on"):
                return True
            if isinstance(value, str) and value.lower() in ("false", "no", "0", "off"):
                return False
            raise ValueError
        if typ is int:
            if isinstance(value, bool) or (isinstance(value, float) and not value.is_integer()):
                raise ValueError
            return int(value) if not isinstance(value, str) else int(value.replace("_", ""))
        if typ is float:
            if isinstance(value, bool):
                raise ValueError
            out = float(value)
            if not math.isfinite(out):
                raise ValueError
            return out
        if typ is str:
            if not isinstance(value, str):
                raise ValueError
            return value
    except (TypeError, ValueError):
        name = getattr(typ, "__name__", str(typ))
        raise ConfigError(f"{key}={value!r} is not a valid {name}") from None
    raise ConfigError(f"{key}: unsupported parameter type {typ}")


def nearest(word: str, options) -> str | None:
    """The option closest to ``word`` (case-insensitive), or None if none is close."""
    opts = [str(o) for o in options]
    low = {o.lower(): o for o in opts}
    if str(word).lower() in low:
        return low[str(word).lower()]
    close = difflib.get_close_matches(str(word).lower(), list(low), n=1, cutoff=0.6)
    return low[close[0]] if close else None


def choice_error(key: str, value: Any, choices) -> ConfigError:
    """``key=value is not one of ...; did you mean X?`` for a value outside ``choices``."""
    near = nearest(value, choices)
    hint = f"; did you mean {key}={near}?" if near is not None else ""
    return ConfigError(f"{key}={value!r} is not one of {', '.join(map(str, choices))}{hint}")


def check_range(f: dataclasses.Field, value: Any, key: str) -> None:
    m = f.metadata
    if value is None:
        return
    vals = value if isinstance(value, tuple) else (value,)
    for v in vals:
        if m.get("choices") and v not in m["choices"]:
            raise choice_error(key, v, m["choices"])
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            lo, hi = m.get("lo"), m.get("hi")
            if lo is not None and (v < lo or (m.get("lo_open") and v == lo)):
                op = ">" if m.get("lo_open") else ">="
                raise ConfigError(f"{key}={v} is out of range: it must be {op} {lo}")
            if hi is not None and (v > hi or (m.get("hi_open") and v == hi)):
                op = "<" if m.get("hi_open") else "<="
                raise ConfigError(f"{key}={v} is out of range: it must be {op} {hi}")


# ---------------------------------------------------------------------------------------------
# resolution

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
    from gridisc import problems as problem_registry
    from gridisc.solvers import active_sections, check_requirements, check_slots, sort_by_slot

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
    from gridisc.io import load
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


def describe(cfg: Config) -> str:
    """Every valid key of the active scene: the value it takes (with no overrides: its
    default), where that came from (and the code default if the scene changed it), its unit
    and its doc."""
    lines = []
    for sec, obj in cfg.sections.items():
        doc = (type(obj).__doc__ or "").strip().splitlines()[0] if type(obj).__doc__ else ""
        lines.append(f"[{sec}]  {doc}")
        for f in dataclasses.fields(obj):
            key = f"{sec}.{f.name}"
            v = getattr(obj, f.name)
            unit = f" [{f.metadata.get('unit')}]" if f.metadata.get("unit") else ""
            src = cfg.sources[key]
            code_default = default_of(f)
            if src != "default":
                src += f"; code default {code_default!r}"
            lines.append(f"  {key:<34} = {v!r:<14} ({src}){unit}")
            lines.append(f"      {f.metadata.get('doc', '')}{_allowed(f)}")
        lines.append("")
    return "\n".join(lines)


def _allowed(f: dataclasses.Field) -> str:
    """``; one of: a, b`` for a choice parameter, ``; range: > 0`` for a bounded number."""
    m = f.metadata
    if m.get("choices"):
        return f"; one of: {', '.join(map(str, m['choices']))}"
    lo, hi = m.get("lo"), m.get("hi")
    parts = []
    if lo is not None:
        parts.append(f"{'>' if m.get('lo_open') else '>='} {lo:g}")
    if hi is not None:
        parts.append(f"{'<' if m.get('hi_open') else '<='} {hi:g}")
    return f"; range: {' and '.join(parts)}" if parts else ""


def describe_markdown(sections: dict[str, type]) -> str:
    """Markdown tables of the given schemas (defaults, units, docs), for docs/parameters.md."""
    lines = []
    for sec, schema in sections.items():
        doc = (schema.__doc__ or "").strip().splitlines()[0]
        lines += [f"### `{sec}`", "", doc, "", "| key | default | unit | meaning |",
                  "| --- | --- | --- | --- |"]
        for f in fields_of(schema):
            m = f.metadata
            extra = f" (one of {', '.join(m['choices'])})" if m.get("choices") else ""
            lines.append(f"| `{sec}.{f.name}` | `{default_of(f)!r}` | {m.get('unit', '')} | "
                         f"{m.get('doc', '')}{extra} |")
        lines.append("")
    return "\n".join(lines)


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
