"""Helpers to declare typed, documented parameters on frozen dataclasses.

A parameter is a dataclass field whose metadata carries its doc string, unit, allowed choices
and range. The schema is the single source of the ``describe`` output, the docs tables and the
validation of user input (see :mod:`gridisc.config`).
"""
from __future__ import annotations

import dataclasses
from typing import Any


def param(default: Any, doc: str, *, unit: str = "", choices: tuple | None = None,
          lo: float | None = None, hi: float | None = None,
          lo_open: bool = False, hi_open: bool = False) -> Any:
    """A dataclass field with documentation and validation metadata.

    ``lo``/``hi`` bound the value (inclusive unless ``lo_open``/``hi_open``); ``choices`` lists
    the allowed values of a string parameter.
    """
    meta = dict(doc=doc, unit=unit, choices=choices, lo=lo, hi=hi, lo_open=lo_open,
                hi_open=hi_open)
    if isinstance(default, (list, tuple)):
        return dataclasses.field(default_factory=lambda: tuple(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def fields_of(schema) -> list[dataclasses.Field]:
    return list(dataclasses.fields(schema)) if schema is not None else []


def default_of(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return None
