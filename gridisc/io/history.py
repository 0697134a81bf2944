"""The history: a CSV time series, appended to as the run goes, that pandas reads in one line.

``history.csv`` has a header row with the column names, then one row per recorded step;
``pandas.read_csv("history.csv")`` reads it (or :func:`load_history`). The units and long names
of the columns are in the sidecar ``history.columns.json``:
``{"columns": {"t": {"units": "t0", "long_name": "time"}, ...}}``.

- The column set is fixed by the first row written (the header is written with it). A later
  row with a new column rewrites the file once with the wider header (earlier rows get empty
  cells); a row that lacks a column gets an empty cell.
- :meth:`History.write` appends the rows added since the last write; it never rewrites the
  file. If an append fails (disk full), the file is cut back to its last complete row and an
  :class:`~gridisc.errors.OutputError` is raised.
- :meth:`History.resume` (a restart from step n) rewrites the file once with the rows up to n
  of the run being continued; later writes append.
"""
from __future__ import annotations

import csv
import io
import json
import logging
import os
from pathlib import Path
from typing import Any

import numpy as np

from gridisc.errors import GridiscError
from gridisc.io.files import atomic_write_text, output_error

log = logging.getLogger("gridisc")

# units of energies and angular momenta in code units (G = M_star = r0 = 1, t0 = 1/Omega(r0)),
# shared by the core columns and the operators' (Operator.history_units)
U_ENERGY = "M_star r0^2 t0^-2"
U_ANGMOM = "M_star r0^2 t0^-1"

# units and long names of the core columns
COLUMNS: dict[str, dict[str, str]] = {
    "step": {"units": "1", "long_name": "step number"},
    "t": {"units": "t0", "long_name": "time"},
    "dt": {"units": "t0", "long_name": "time step that led to this row"},
    "limiter": {"units": "", "long_name": "time-step term that bound dt (output_time: the "
                "step was cut short to land on an output time; retry: halved after an "
                "unphysical state)"},
    "mass": {"units": "M_star", "long_name": "total mass"},
    "e_int": {"units": U_ENERGY, "long_name": "total internal energy"},
    "e_kin": {"units": U_ENERGY,
              "long_name": "total kinetic energy in the grid's frame"},
    "angular_momentum": {"units": U_ANGMOM,
                         "long_name": "total angular momentum (inertial frame)"},
}


def sidecar(path: Path) -> Path:
    """The units file of a history file: history.csv -> history.columns.json."""
    path = Path(path)
    return path.with_name(path.stem + ".columns.json")


def read_history(path: str | os.PathLike) -> tuple[list[str], list[list[str]]]:
    """The header and the rows (as strings) of a history file.

    A last line without its newline is the trace of an interrupted append and is dropped; any
    other malformed line raises GridiscError naming it. Nothing is changed on disk.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise GridiscError(f"cannot read the history {path}: {exc}") from None
    lines = text.split("\n")
    if lines and lines[-1] != "":
        lines[-1] = ""                 # an interrupted append: not a row
    lines = lines[:-1]
    if not lines:
        raise GridiscError(f"the history {path} is empty (no header row)")
    header = next(csv.reader([lines[0]]))
    if not header or header[0] != "step" or len(set(header)) != len(header):
        raise GridiscError(f"the history {path} has no valid header (it must start with "
                           f"'step' and name each column once): {lines[0][:80]!r}")
    rows = []
    for n, row in enumerate(csv.reader(lines[1:]), start=2):
        try:
            if len(row) != len(header):
                raise ValueError(f"{len(row)} values for {len(header)} columns")
            int(row[0])
        except ValueError as exc:
            raise GridiscError(f"the history {path} is garbled at line {n}: {exc}") from None
        rows.append(row)
    return header, rows


def _csv(rows: list[list[Any]]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue()


def _cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, (float, np.floating)):
        return repr(float(v))          # shortest exact form; nan and inf as pandas reads them
    return v


class History:
    """The time series: rows added every ``every`` steps, appended to ``path`` on write()."""

    def __init__(self, path: Path, every: int, columns: dict[str, dict[str, str]] | None = None):
        self.path, self.every = Path(path), every
        self.rows: list[dict[str, Any]] = []      # added since the last write
        self.columns: list[str] | None = None     # fixed when the header is written
        self.info: dict[str, dict[str, str]] = {k: dict(v) for k, v in COLUMNS.items()}
        self.info.update(columns or {})

    def declare(self, name: str, units: str, long_name: str = "") -> None:
        """Units and long name of a column, for the sidecar (before its first write)."""
        self.info[name] = {"units": units, "long_name": long_name or name}

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)

    def resume(self, step: int, source: Path | None = None, expect_row: bool = True) -> None:
        """Continue a run at ``step``: rewrite the history once with the rows up to ``step``
        of ``source`` (the continued run's history file; default: this one). Later rows of the
        earlier run are dropped. No source file: start a new history. ``expect_row``: a
        snapshot's step has a row (a checkpoint's need not: it adds none)."""
        source = Path(source) if source is not None else self.path
        if not source.exists():
            return
        header, rows = read_history(source)
        kept = [r for r in rows if int(r[0]) <= step]
        if not kept or (expect_row and int(kept[-1][0]) != step):
            # every snapshot step has a row, so the history lacks rows the snapshot has seen
            log.warning("history %s has no row at the restart step %d (last: %s); it is "
                        "incomplete before the restart", source, step,
                        kept[-1][0] if kept else "none")
        src_info = sidecar(source)
        if src_info.exists():
            try:
                old = json.loads(src_info.read_text()).get("columns", {})
                self.info = {**old, **self.info}
            except (OSError, ValueError):
                pass                    # a damaged sidecar: the defaults stand
        self._rewrite(header, kept)

    def _rewrite(self, header: list[str], rows: list[list[str]]) -> None:
        atomic_write_text(self.path, _csv([header, *rows]))
        self.columns = list(header)
        self._write_sidecar()

    def _write_sidecar(self) -> None:
        cols = {c: self.info.get(c, {"units": "", "long_name": c}) for c in self.columns}
        lines = ",\n".join(f"  {json.dumps(c)}: {json.dumps(v)}" for c, v in cols.items())
        from gridisc.version import code_version
        head = json.dumps({"format": "gridisc-history", "format_version": 1,
                           "gridisc_version": code_version(),
                           "read_with": f"pandas.read_csv({self.path.name!r})"})[:-1]
        atomic_write_text(sidecar(self.path), f'{head},\n "columns": {{\n{lines}\n }}\n}}\n')

    def write(self) -> None:
        """Append the rows added since the last write (the first write makes the header)."""
        if not self.rows:
            return
        if self.columns is None:
            cols = list(dict.fromkeys(k for r in self.rows for k in r))
            atomic_write_text(self.path, _csv([cols, *self._cells(self.rows, cols)]))
            self.columns = cols
            self._write_sidecar()
            self.rows = []
            return
        new = [k for r in self.rows for k in r if k not in self.columns]
        if new:
            new = list(dict.fromkeys(new))
            log.info("history: new column(s) %s; rewriting %s once with them", new, self.path)
            header, old = read_history(self.path)
            self._rewrite(header + new, [r + [""] * len(new) for r in old])
        self._append(_csv(self._cells(self.rows)))
        self.rows = []

    def _cells(self, rows: list[dict[str, Any]], cols: list[str] | None = None
               ) -> list[list[Any]]:
        return [[_cell(r.get(c)) for c in (cols or self.columns)] for r in rows]

    def _append(self, text: str) -> None:
        data = text.encode()
        try:
            with open(self.path, "r+b") as fh:
                fh.seek(0, os.SEEK_END)
                size = fh.tell()
                try:
                    fh.write(data)
                    fh.flush()
                except OSError:
                    fh.truncate(size)           # back to the last complete row
                    raise
        except OSError as exc:
            raise output_error(self.path, exc) from None


def load_history(path: str | os.PathLike, *, pandas: bool | None = None):
    """The history of a run (its directory, or the history file itself).

    Returns a pandas DataFrame if pandas is installed (``pandas=None``) or asked for
    (``pandas=True``), with the units of each column in ``df.attrs["units"]``; otherwise a dict
    of numpy arrays (``step`` as int, ``limiter`` as str, the rest as float) with the units in
    ``d["units"]`` -- a dict, not an array.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "history.csv"
    if not p.exists():
        raise GridiscError(f"no history file {p}")
    units = {}
    if sidecar(p).exists():
        try:
            cols = json.loads(sidecar(p).read_text())["columns"]
            units = {k: v.get("units", "") for k, v in cols.items()}
        except (OSError, ValueError, KeyError, AttributeError):
            pass
    if pandas is not False:
        try:
            import pandas as pd
        except ImportError:
            if pandas:
                raise
        else:
            df = pd.read_csv(p)
            df.attrs["units"] = units
            return df
    header, rows = read_history(p)
    cols = list(zip(*rows)) if rows else [()] * len(header)
    out: dict[str, Any] = {}
    for name, values in zip(header, cols):
        if name == "step":
            out[name] = np.array(values, dtype=np.int64)
            continue
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in values])
        except ValueError:
            out[name] = np.array(values, dtype=str)
    out["units"] = units
    return out
