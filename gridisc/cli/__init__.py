"""The command line: ``python -m gridisc``, its commands, the error table and the benches."""
from __future__ import annotations

from gridisc.cli.main import main

__all__ = ["main"]
