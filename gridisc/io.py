"""Self-describing outputs: HDF5 snapshots, the history table, the run summary.

A snapshot (one HDF5 file, written atomically: temporary file, then rename) holds

- root attributes: ``format`` ("gridisc-snapshot"), ``format_version``, ``gridisc_version``,
  ``problem``, ``solver``, ``physics``, ``time``, ``step``, ``config`` (the resolved
  configuration as JSON, with the source of every value);
- ``grid/``: ``r_faces`` (nr+1), ``r_centres`` (nr), ``phi_faces``, ``phi_centres`` as
  dimension scales, and the grid description as attributes;
- ``fields/``: one dataset per evolved field, shape (nr, nphi), with its ``centring``
  ("cell", "r_face": the inner radial face, "phi_face": the inner azimuthal face) and ``doc``;
- ``profiles/`` (optional): the scene's radial profiles at this output (its ``on_output``);
- ``solver_state/`` (optional): what a solver needs beyond the fields to continue exactly.

:func:`load` is the one front door back: it takes a snapshot file or a run directory.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .errors import GridiscError
from .state import FIELDS

FORMAT = "gridisc-snapshot"
FORMAT_VERSION = 1


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def finite_json(obj: Any) -> Any:
    """A copy with every NaN or infinity replaced by None (JSON has no such numbers)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_json(v) for v in obj]
    return obj


def write_json(path: Path, obj: Any) -> None:
    text = json.dumps(finite_json(obj), indent=1, default=_jsonable, allow_nan=False)
    atomic_write_text(path, text + "\n")


def _jsonable(o: Any) -> Any:
    if isinstance(o, np.generic):
        return finite_json(o.item())
    if isinstance(o, np.ndarray):
        return finite_json(o.tolist())
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o)}")


def write_snapshot(path: Path, *, grid, fields: dict[str, tuple[np.ndarray, str]], time: float,
                   step: int, meta: dict[str, Any], solver_state: dict[str, Any] | None = None,
                   profiles: dict[str, np.ndarray] | None = None) -> None:
    import h5py
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["time"] = float(time)
            f.attrs["step"] = int(step)
            for k, v in meta.items():
                f.attrs[k] = v if not isinstance(v, (dict, list, tuple)) else json.dumps(v)
            g = f.create_group("grid")
            for k, v in grid.describe().items():
                g.attrs[k] = v
            i0, i1 = grid.i0, grid.i1
            scales = {
                "r_centres": grid.r_c[i0:i1], "r_faces": grid.r_f[i0:i1 + 1],
                "r_inner_faces": grid.r_f[i0:i1], "phi_centres": grid.phi_c,
                "phi_inner_faces": grid.phi_f[:-1], "phi_faces": grid.phi_f,
            }
            for k, v in scales.items():
                d = g.create_dataset(k, data=v)
                if k != "r_faces" and k != "phi_faces":
                    d.make_scale(k)
            fg = f.create_group("fields")
            for name, (a, centring) in fields.items():
                d = fg.create_dataset(name, data=np.ascontiguousarray(a))
                d.attrs["centring"] = centring
                d.attrs["doc"] = getattr(FIELDS.get(name), "doc", "")
                d.dims[0].attach_scale(g["r_inner_faces" if centring == "r_face" else "r_centres"])
                d.dims[1].attach_scale(g["phi_inner_faces" if centring == "phi_face"
                                         else "phi_centres"])
            if profiles:
                pg = f.create_group("profiles")
                for k, v in profiles.items():
                    d = pg.create_dataset(k, data=np.asarray(v, dtype=np.float64))
                    if d.ndim == 1 and d.shape[0] == i1 - i0:
                        d.dims[0].attach_scale(g["r_centres"])
            if solver_state:
                sg = f.create_group("solver_state")
                for k, v in solver_state.items():
                    sg.create_dataset(k, data=v)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


@dataclasses.dataclass
class Snapshot:
    """A snapshot read back: fields (active cells) with their centring, grid, config, time."""
    path: Path
    time: float
    step: int
    problem: str
    solver: str
    physics: tuple[str, ...]
    config: dict[str, dict[str, dict[str, Any]]]      # section -> key -> {value, source}
    grid: dict[str, Any]
    fields: dict[str, np.ndarray]
    centring: dict[str, str]
    attrs: dict[str, Any]
    solver_state: dict[str, np.ndarray]
    profiles: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def config_values(self) -> dict[str, Any]:
        """Flat {"section.key": value} of the resolved configuration."""
        return {f"{s}.{k}": d["value"] for s, keys in self.config.items() for k, d in keys.items()}


def snapshots_in(run_dir: Path) -> list[Path]:
    return sorted(Path(run_dir, "snapshots").glob("snap_*.h5"))


def load(path: str | os.PathLike) -> Snapshot:
    """Read a snapshot file, or the last snapshot of a run directory."""
    import h5py
    p = Path(path)
    if p.is_dir():
        snaps = snapshots_in(p)
        if not snaps:
            raise GridiscError(f"{p} is a directory with no snapshots/snap_*.h5 in it")
        p = snaps[-1]
    if not p.exists():
        near = sorted(p.parent.glob("*.h5"))[:5] if p.parent.exists() else []
        hint = f"; files there: {', '.join(x.name for x in near)}" if near else ""
        raise GridiscError(f"no such snapshot: {p}{hint}")
    try:
        f = h5py.File(p, "r")
    except OSError as exc:
        raise GridiscError(f"{p} is not an HDF5 file: {exc}") from None
    with f:
        if f.attrs.get("format") != FORMAT:
            raise GridiscError(f"{p} is not a gridisc snapshot (format attribute "
                               f"{f.attrs.get('format')!r})")
        if int(f.attrs["format_version"]) > FORMAT_VERSION:
            raise GridiscError(f"{p} has format version {f.attrs['format_version']}, newer than "
                               f"this gridisc reads ({FORMAT_VERSION}); upgrade gridisc")
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in f.attrs.items()}
        grid = {k: f["grid"][k][()] for k in f["grid"]}
        grid.update(dict(f["grid"].attrs))
        fields = {k: f["fields"][k][()] for k in f["fields"]}
        centring = {k: str(f["fields"][k].attrs["centring"]) for k in f["fields"]}
        profiles = {k: f["profiles"][k][()] for k in f["profiles"]} if "profiles" in f else {}
        sstate = {k: f["solver_state"][k][()] for k in f["solver_state"]} \
            if "solver_state" in f else {}
    cfg = json.loads(attrs["config"])
    return Snapshot(path=p, time=float(attrs["time"]), step=int(attrs["step"]),
                    problem=str(attrs["problem"]), solver=str(attrs["solver"]),
                    physics=tuple(json.loads(attrs["physics"])), config=cfg["config"],
                    grid=grid, fields=fields, centring=centring, attrs=attrs,
                    solver_state=sstate, profiles=profiles)


class History:
    """The time series: one row every ``every`` steps, written as CSV with each snapshot."""

    def __init__(self, path: Path, every: int):
        self.path, self.every = Path(path), every
        self.rows: list[dict[str, Any]] = []

    def add(self, row: dict[str, Any]) -> None:
        self.rows.append(row)

    def resume(self, step: int, source: Path | None = None) -> None:
        """Keep the rows of an earlier run (its history file ``source``) up to ``step``."""
        source = Path(source) if source is not None else self.path
        if not source.exists():
            return
        with open(source, newline="") as fh:
            for r in csv.DictReader(fh):
                if int(r["step"]) <= step:
                    self.rows.append({k: (v if k == "limiter" else int(v) if k == "step"
                                          else float(v)) for k, v in r.items()})

    def write(self) -> None:
        if not self.rows:
            return
        cols = list(self.rows[0])
        lines = [",".join(cols)]
        for r in self.rows:
            lines.append(",".join(_fmt(r.get(c, "")) for c in cols))
        atomic_write_text(self.path, "\n".join(lines) + "\n")


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return repr(v)
    return str(v)
