"""The solver table: the one list of solver names, each with the class that advances a scene.

``zeus`` is the production solver; ``hllc`` and ``exact`` are the independent references of
:mod:`gridisc.reference`, imported only when chosen. This module imports nothing at load time,
so the config schema can take its names from here.

A solver offers: ``grid``, ``eos``, ``max_dt(t, step) -> (dt, limiter)``, ``advance(dt,
step)``, ``fields() -> {name: (active array, centring)}``, ``load_fields(...)``,
``solution(t)`` (cell-centred primitives for the scene's analysis), ``diagnostics()``,
``warmup()`` and ``extra_results()``.
"""
from __future__ import annotations

import importlib

#: name -> (module, class, what it is): the one place solver names are written
SOLVERS: dict[str, tuple[str, str, str]] = {
    "zeus": ("gridisc.engine.zeus", "ZeusSolver", "production"),
    "hllc": ("gridisc.reference.adapter", "HllcAdapter", "Godunov reference"),
    "exact": ("gridisc.reference.adapter", "ExactAdapter",
              "exact Riemann solution, riemann scene only"),
}


def solver_doc() -> str:
    """``zeus (production), hllc (...) or exact (...)``: the table as one phrase."""
    parts = [f"{n} ({what})" for n, (_, _, what) in SOLVERS.items()]
    return ", ".join(parts[:-1]) + " or " + parts[-1]


def solver_class(name: str) -> type:
    """The class of a solver of the table (its module imported now)."""
    module, cls, _ = SOLVERS[name]
    return getattr(importlib.import_module(module), cls)


def make_solver(cfg, problem):
    """Build the run's solver (the memory estimate is checked before anything is allocated)."""
    from gridisc.engine.comm import world
    from gridisc.engine.memory import check_memory
    check_memory(cfg)
    comm = world()
    if comm.size > 1:             # launched on many MPI ranks (docs/parallel.md)
        # by name, as the table's classes: this module imports no solver at load time
        decomposed = importlib.import_module("gridisc.engine.decomposed")
        decomposed.check_decomposable(cfg, problem, comm.size)
        return decomposed.DecomposedZeusSolver(cfg, problem)
    return solver_class(cfg.run.solver)(cfg, problem)
