"""Scenes: the loader and contract of the scene modules (the shipped ones live in the
top-level ``problems/`` folder), and the equilibrium helpers their initial states use."""
from __future__ import annotations

from gridisc.config.params import param

__all__ = ["param"]
