"""Typed, layered configuration: schemas (:mod:`.schema`), conversion (:mod:`.convert`),
resolution of the layers (:mod:`.resolve`), ``describe`` (:mod:`.describe`), the runtime
parameter helper (:mod:`.params`) and the one ``key=value`` word parser (:mod:`.words`).

The public front doors ``gridisc.config.resolve`` and ``gridisc.config.parse_argv`` stay here.
"""
from __future__ import annotations

from gridisc.config.convert import choice_error, convert, parse_argv
from gridisc.config.describe import describe, describe_markdown
from gridisc.config.resolve import default_outdir, resolve
from gridisc.config.schema import CORE_SECTIONS, RESTART_MAY_CHANGE, Config

__all__ = ["CORE_SECTIONS", "RESTART_MAY_CHANGE", "Config", "choice_error", "convert",
           "default_outdir", "describe", "describe_markdown", "parse_argv", "resolve"]
