"""Outputs: self-describing HDF5 snapshots (:mod:`.snapshot`), the history (:mod:`.history`),
atomic files (:mod:`.files`), and xarray/yt interop (:mod:`.interop`).

The names below are loaded on first use, so importing one submodule loads no other.
"""
from __future__ import annotations

#: public name -> the submodule that defines it
_PUBLIC = {"History": "history", "load_history": "history", "read_history": "history",
           "atomic_write_bytes": "files", "atomic_write_text": "files",
           "clean_stale_temporaries": "files", "Snapshot": "snapshot", "load": "snapshot",
           "snapshots_in": "snapshot", "write_json": "snapshot", "write_snapshot": "snapshot"}


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib
        return getattr(importlib.import_module(f"{__name__}.{_PUBLIC[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = sorted(_PUBLIC)
