"""Outputs: self-describing HDF5 snapshots (:mod:`.snapshot`), the history (:mod:`.history`),
atomic files (:mod:`.files`), and xarray/yt interop (:mod:`.interop`)."""
from __future__ import annotations

from gridisc.io.files import atomic_write_bytes, atomic_write_text, clean_stale_temporaries
from gridisc.io.history import History, load_history, read_history
from gridisc.io.snapshot import Snapshot, load, snapshots_in, write_json, write_snapshot

__all__ = ["History", "Snapshot", "atomic_write_bytes", "atomic_write_text",
           "clean_stale_temporaries", "load", "load_history", "read_history", "snapshots_in",
           "write_json", "write_snapshot"]
