"""Operators: one effect each. A scene declares its physics by name; only those are built.

Every module in this package is imported here, and each :class:`~gridisc.physics.base.Operator`
subclass with a ``name`` registers itself in :data:`REGISTRY` (see ``docs/adding_an_operator.md``):
adding an operator is adding a file. Importing a module must stay cheap (no FFT library, no
planning): that happens when an operator is built.
"""
from __future__ import annotations

import importlib
import pkgutil

from gridisc.physics.base import REGISTRY, BuildContext, Operator
from gridisc.mesh.fields import FieldSpec

for _m in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if _m != "base" and not _m.startswith("_"):
        importlib.import_module(f"{__name__}.{_m}")

__all__ = ["Operator", "REGISTRY", "BuildContext", "FieldSpec"]
