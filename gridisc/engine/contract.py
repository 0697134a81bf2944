"""The scene and operator contract checked before anything is built: which config sections
a scene activates under a solver, every operator's requirements, and the slot order.

config.resolve imports this module; it imports nothing of config but the schemas."""
from __future__ import annotations

from gridisc.config.schema import CORE_SECTIONS
from gridisc.engine.slots import SLOTS, one_per_slot
from gridisc.errors import ConfigError
from gridisc.physics import REGISTRY
from gridisc.reference.schema import HllcSection


def active_sections(problem, solver: str, physics: tuple[str, ...]):
    """The config sections of a scene with the given physics under a solver, and why each
    other one is inactive."""
    if solver not in problem.solvers:
        raise ConfigError(f"solver={solver} cannot run problem {problem.name}: it supports "
                          f"solver={', '.join(problem.solvers)}")
    active: dict[str, type] = dict(CORE_SECTIONS)
    if problem.Params is not None:
        active[problem.name] = problem.Params
    inactive: dict[str, str] = {}
    schemas: dict[str, type] = {"hllc": HllcSection}
    declared = ", ".join(physics) or "none"
    for n, cls in REGISTRY.items():
        if cls.Params is None:
            continue
        schemas[n] = cls.Params
        if n not in physics:
            switch = problem.switches.get(n)
            if switch:
                inactive[n] = f"{n} is not active in problem {problem.name}: set {switch} to use it"
            else:
                inactive[n] = (f"{n} is not active: problem {problem.name} uses the physics "
                               f"({declared})")
        elif solver == "zeus" or (solver == "hllc" and n == "point_mass"):
            active[n] = cls.Params
        else:
            inactive[n] = f"{n} is a ZEUS operator; solver={solver} does not use it"
    if solver == "hllc":
        active["hllc"] = HllcSection
    else:
        inactive["hllc"] = "the hllc section is used only with solver=hllc"
    inactive_schemas = {k: v for k, v in schemas.items() if k not in active}
    return active, inactive, inactive_schemas


def check_requirements(problem, physics: tuple[str, ...], sections) -> None:
    """Each operator's declared requirements hold for the scene's physics (e.g. ``forces`` in
    cylindrical geometry needs a gravity operator); one-line ConfigErrors otherwise."""
    for n in physics:
        REGISTRY[n].check_physics(tuple(physics), sections, problem.name)


def sort_by_slot(physics) -> tuple[str, ...]:
    """Operator names in step order (the order in which they are built and recorded)."""
    return tuple(sorted(dict.fromkeys(physics), key=lambda n: SLOTS.index(REGISTRY[n].slot)))


def check_slots(problem, physics: tuple[str, ...], slots: bool = True) -> None:
    """Every name is a known operator, and (``slots``) each step slot holds at most one of
    them (e.g. transport_phi | orbital_advection)."""
    for n in physics:
        if n not in REGISTRY:
            raise ConfigError(f"problem {problem.name} uses unknown physics {n!r}; known: "
                              f"{', '.join(REGISTRY)}")
    if slots:
        one_per_slot([REGISTRY[n] for n in physics], f"problem {problem.name}: ")
