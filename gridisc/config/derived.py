"""Derived keys: the keys a scene's ``DEFAULTS(params)`` computes from the scene's own keys.

A scene declares them next to its ``DEFAULTS``::

    DERIVED = {"run.tmax": ("orbits", "relax_orbits"),   # the scene keys to set instead
               "grid.nphi": None}                        # derived, but a given value wins

A key declared with scene keys is the scene's to set: a config file or the command line may
give it only at the value the scene derives from its *final* keys (so a run's own old
``config.toml``, which holds it at that value, still runs), else resolve refuses it in one
line that names the key, where it was given, the scene's value and the scene key to set
instead. Before this check (2026-12-25) a given value silently won, and a run recorded its
scene keys (``sheet.Q=2``) while running another configuration (G from ``Q=1``). A key
declared ``None`` is derived but may be overridden on purpose (a documented override:
``fragmentation``'s ``grid.nphi``, ``riemann``'s ``run.tmax``).

A run's ``config.toml`` writes the derived keys as comments where they hold the value the
scene's keys derive (and the free ones when the scene set them), so that
``config=run/config.toml Q=2`` derives them anew; a restart's or a regrid's derived key at
another value (``tmax=``, ``regrid=2``'s ``grid.nr``) stays written, so that the file re-run
is refused by name. ``config.json`` keeps every value with its source.
"""
from __future__ import annotations

import math
from typing import Any

from gridisc.errors import ConfigError
from gridisc.config.convert import shown

#: a float given for a derived key is the scene's value when it is within this relative
#: distance of it: the same number computed in another order (2 pi orbits by hand, or a
#: value passed through another tool's printing) differs by a few ulps (~1e-16), while any
#: change a user means is many orders larger
REL_TOL = 1e-12


def same(given: Any, derived: Any) -> bool:
    """Whether a given value is the value the scene derives (floats to :data:`REL_TOL`)."""
    if isinstance(given, float) and isinstance(derived, (int, float)) and \
            not isinstance(derived, bool):
        return math.isclose(given, derived, rel_tol=REL_TOL, abs_tol=0.0)
    return given == derived


def scene_keys_text(problem, scene_keys: tuple[str, ...]) -> str:
    """``sheet.n (or sheet.nx)``: the scene keys a derived key is set with."""
    names = [f"{problem.name}.{k}" for k in scene_keys]
    return names[0] + (f" (or {', '.join(names[1:])})" if names[1:] else "")


def check(problem, derived_values: dict[str, Any], values: dict[str, Any],
          sources: dict[str, str], code_defaults: dict[str, Any]) -> None:
    """Refuse a derived key given (in a file or on the command line) at a value other than
    the one the scene derives from its final keys (``derived_values``: its ``DEFAULTS``; a
    key the scene sets only under a switch derives the code default without it)."""
    mine = f"problem {problem.name}"
    for key, scene_keys in problem.derived.items():
        if scene_keys is None or key not in values or sources[key] in (mine, "default"):
            continue
        want = derived_values.get(key, code_defaults[key])
        if same(values[key], want):
            continue
        where = sources[key]
        fix = scene_keys_text(problem, scene_keys)
        leave = "remove it from the file" if where.startswith("file ") else "leave it out"
        raise ConfigError(f"{key}={shown(values[key])} ({where}) is derived by problem "
                          f"{problem.name} from its own keys, which give {shown(want)}: set "
                          f"{fix} instead and {leave}")


def commented(problem, derived_values: dict[str, Any], values: dict[str, Any],
              sources: dict[str, str], code_defaults: dict[str, Any]) -> dict[str, str]:
    """The keys a run's ``config.toml`` writes as comments, each with its note: a derived key
    at the value the scene's final keys derive (``derived_values``: its ``DEFAULTS``), which
    the file re-run derives again (from other scene keys, anew), and of the free ones only
    those the scene set (a given one is the user's, and stays). A derived key at another
    value (a restart's tmax=, a regrid's grid.nr: the scene keys no longer derive it) is
    written as it is, so that the file re-run is refused by name rather than silently
    deriving another run (commented whatever its value, 2026-12-25 morning)."""
    mine = f"problem {problem.name}"
    out = {}
    for key, scene_keys in problem.derived.items():
        if key not in sources:
            continue
        if scene_keys is not None:
            if same(values[key], derived_values.get(key, code_defaults[key])):
                out[key] = (f"derived by problem {problem.name} from "
                            f"{scene_keys_text(problem, scene_keys)}")
        elif sources[key] == mine:
            out[key] = (f"derived by problem {problem.name} from its keys (a value given "
                        f"here would override it)")
    return out
