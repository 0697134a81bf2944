"""The step slots, in step order: the one list that decides the order of a step.

Every operator names one slot (``Operator.slot``, checked when its class is defined); each slot
holds at most one operator of a scene. An operator split in two around other sources (hill, a
Strang splitting around the velocity kicks) names its second slot too (``second_slot``), and
:meth:`Operator.apply_second` runs there. The documented step order (the integrator's docstring,
``docs/zeus_scheme.md``, ``docs/disc_2d.md``) is :func:`step_order`'s text, and a test keeps
each copy equal to it. Adding a slot is adding its name to one group here, at its place in
the step (``docs/adding_an_operator.md``).
"""
from __future__ import annotations

SOURCE_SLOTS = ("hill", "self_gravity", "point_mass", "indirect_term", "forces",
                "artificial_viscosity", "hill_close", "compression_work", "beta_cooling")
TRANSPORT_SLOTS = ("transport_r", "azimuthal_transport")
AFTER_SLOTS = ("wave_damping",)
SLOTS = SOURCE_SLOTS + TRANSPORT_SLOTS + AFTER_SLOTS

#: one step, in order: (group, its slots, what happens around them); a group without slots
#: is a pass of the boundary conditions over the evolved fields' ghost cells
GROUPS = (
    ("boundaries", (), "the ghost cells of the evolved fields"),
    ("sources", SOURCE_SLOTS, "the gravity accumulators gr, gphi reset to their static part "
     "(point_mass), then each gravity operator ADDS its face accelerations; every source "
     "acts with the full dt, except hill: half of its rotation first, on the ghost rows the "
     "boundary pass just filled, and the other half after the velocity kicks (Strang)"),
    ("boundaries", (), "again"),
    ("transport", TRANSPORT_SLOTS, "the two sweeps swap order every step; boundaries after "
     "each"),
    ("after", AFTER_SLOTS, "then boundaries"),
)


def unknown_slot(who: str, slot: str) -> str:
    """The one-line message for an operator that names no slot of :data:`SLOTS`."""
    import difflib
    close = difflib.get_close_matches(slot, SLOTS, n=1)
    hint = f" (did you mean {close[0]}?)" if close else ""
    return (f"{who}: unknown slot {slot!r}{hint}; the slots, in step order: "
            f"{', '.join(SLOTS)} (gridisc/engine/slots.py)")


def one_per_slot(operators, where: str) -> dict[str, object]:
    """slot -> the operator in it, for operators with ``name`` and ``slot`` (classes or
    instances); two in one slot is a one-line ConfigError naming both."""
    from gridisc.errors import ConfigError
    taken: dict[str, object] = {}
    for op in operators:
        for slot in (op.slot, getattr(op, "second_slot", None)):
            if slot is None:
                continue
            if slot in taken:
                raise ConfigError(f"{where}{taken[slot].name} and {op.name} both claim the "
                                  f"{slot} slot; declare only one of them")
            taken[slot] = op
    return taken


def step_order(registry: dict | None = None) -> str:
    """The step order as text (the documented copies are this text): each group, its slots
    in order and, given the operator registry (name -> class), the operators that can fill
    each slot. Only the operators a scene declares run."""
    import textwrap
    by_slot: dict[str, list[str]] = {}
    for name, cls in (registry or {}).items():
        by_slot.setdefault(cls.slot, []).append(name)
        if getattr(cls, "second_slot", None):
            by_slot.setdefault(cls.second_slot, []).append(f"{name} (second half)")
    lines = []
    for group, slots, what in GROUPS:
        filled = " -> ".join(" | ".join(sorted(by_slot.get(s, [s]))) for s in slots)
        text = f"{filled} ({what})" if filled else what
        lines += textwrap.wrap(text, 88, initial_indent=f"{group + ':':<12}",
                               subsequent_indent=" " * 12, break_on_hyphens=False)
    return "\n".join(lines)
