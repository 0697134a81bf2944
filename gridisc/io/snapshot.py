"""Self-describing outputs: HDF5 snapshots that h5py, xarray and gridisc.load all read.

A snapshot, format version 2, is one HDF5 file in the netCDF-4 layout, so that
``xarray.open_dataset(path, engine="h5netcdf")`` opens it with no arguments:

- root attributes: ``format`` ("gridisc-snapshot"), ``format_version`` (2), ``time``,
  ``step``, ``units_system``, ``gridisc_version``, ``problem``, ``solver``, ``physics`` (a JSON
  list), ``config`` (the resolved configuration as JSON, with the source of every value), any
  other run metadata, and the grid description as ``grid_<key>`` (``grid_nr``, ``grid_spacing``,
  ...);
- root coordinates, each an HDF5 dimension scale: ``r`` (cell centres, nr), ``r_face`` (inner
  radial faces, nr), ``r_edge`` (all radial faces, nr + 1), ``phi``, ``phi_face``, ``phi_edge``
  (likewise in azimuth);
- root fields, one dataset each, shape (nr, nphi), with the dimensions of their centring
  (``cell``: (r, phi); ``r_face``: (r_face, phi); ``phi_face``: (r, phi_face)) and the
  attributes ``centring``, ``units``, ``long_name`` and ``doc``;
- root profiles (optional): the scene's radial profiles at this output (its ``on_output``),
  datasets ``profile_<name>`` over ``r`` with the attribute ``kind = "profile"``;
- ``solver_state/`` (optional): what a solver needs beyond the fields to continue exactly.

Units are code units, G = M_star = r0 = 1, with t0 = 1/Omega(r0) (one orbit at r0 is 2 pi).
Format version 1 (fields in ``fields/``, dimension scales in ``grid/``) is still read.

:func:`load` is the one front door back: it takes a snapshot file or a run directory.
The file is built in memory and written with one atomic write (see :mod:`gridisc.io.files`), so a
failing disk surfaces as an :class:`~gridisc.errors.OutputError` and never inside HDF5.
"""
from __future__ import annotations

import dataclasses
import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from gridisc.errors import GridiscError
from gridisc.io.files import (atomic_write_bytes, atomic_write_text, output_error)
from gridisc.io.history import History, load_history, read_history  # noqa: F401

FORMAT = "gridisc-snapshot"
FORMAT_VERSION = 2
UNITS_SYSTEM = ("code units: G = M_star = r0 = 1; t0 = (r0^3 / (G M_star))^(1/2) = "
                "1/Omega(r0), so one orbit at r0 lasts 2 pi t0")

# centring -> (radial dimension, azimuthal dimension): one vocabulary with the writers
CENTRINGS = {"cell": ("r", "phi"), "r_face": ("r_face", "phi"), "phi_face": ("r", "phi_face")}

# the core fields' attributes, used when a writer does not declare them
FIELD_ATTRS: dict[str, dict[str, str]] = {
    "sigma": {"units": "M_star r0^-2", "long_name": "surface density",
              "doc": "surface density"},
    "e": {"units": "M_star t0^-2", "long_name": "internal energy per unit area",
          "doc": "internal energy per unit area"},
    "vr": {"units": "r0 t0^-1", "long_name": "radial velocity",
           "doc": "radial velocity, on the inner radial face of the cell"},
    "vphi": {"units": "r0 t0^-1", "long_name": "azimuthal velocity (in the grid's frame)",
             "doc": "azimuthal velocity in the grid's frame, on the inner azimuthal face of "
                    "the cell"},
    "gr": {"units": "r0 t0^-2", "long_name": "radial gravitational acceleration",
           "doc": "radial gravitational acceleration, on the inner radial face"},
    "gphi": {"units": "r0 t0^-2", "long_name": "azimuthal gravitational acceleration",
             "doc": "azimuthal gravitational acceleration, on the inner azimuthal face"},
}

_COORD_ATTRS = {
    "r": ("r0", "radius of the cell centres"), "r_face": ("r0", "radius of the inner radial faces"),
    "r_edge": ("r0", "radius of the radial faces (nr + 1)"),
    "phi": ("rad", "azimuth of the cell centres"),
    "phi_face": ("rad", "azimuth of the inner azimuthal faces"),
    "phi_edge": ("rad", "azimuth of the azimuthal faces (nphi + 1)"),
}
# the coordinates on a shearing sheet (grid geometry "sheet"): the same datasets, x and y
_SHEET_COORD_ATTRS = {
    "r": ("H0", "x of the cell centres (radial, from the box centre)"),
    "r_face": ("H0", "x of the inner x faces (where vx lives)"),
    "r_edge": ("H0", "x of the x faces (nx + 1)"),
    "phi": ("H0", "y of the cell centres (azimuthal)"),
    "phi_face": ("H0", "y of the inner y faces (where vy' lives)"),
    "phi_edge": ("H0", "y of the y faces (ny + 1)"),
}
# the sheet's units (problems/sheet.py: Omega = Sigma0 = c_s0 = 1, so H0 = c_s0 / Omega = 1)
SHEET_UNITS_SYSTEM = ("shearing-sheet units: Omega = Sigma0 = c_s0 = 1 (c_s0 the adiabatic sound "
                      "speed of the uniform state), so lengths are in H0 = c_s0 / Omega and "
                      "times in 1 / Omega; one orbit lasts 2 pi")
# the disc's units an operator's field is given in, as the sheet's (its energy budgets,
# energy per area in M_star t0^-2: in M_star r0^2 t0^-2 per r0^2), and a profile's
# (before 2026-12-25 a sheet's snapshot kept the disc's strings; to_xarray translated them)
SHEET_UNITS_OF = {"M_star t0^-2": "Sigma0 c_s0^2", "M_star r0^-2": "Sigma0", "r0": "H0",
                  "r0 t0^-1": "c_s0", "r0 t0^-2": "c_s0 Omega", "t0": "1/Omega"}
# the core fields on the sheet, replacing the polar defaults (a writer's own attrs are kept)
SHEET_FIELD_ATTRS: dict[str, dict[str, str]] = {
    "sigma": {"units": "Sigma0", "long_name": "surface density"},
    "e": {"units": "Sigma0 c_s0^2", "long_name": "internal energy per unit area"},
    "vr": {"units": "c_s0", "long_name": "x velocity vx",
           "doc": "radial (x) velocity, on the inner x face of the cell"},
    "vphi": {"units": "c_s0", "long_name": "y velocity deviation vy' = vy + q_shear Omega x",
             "doc": "azimuthal (y) velocity less the background shear flow vy0 = -q_shear "
                    "Omega x, on the inner y face of the cell"},
    "gr": {"units": "c_s0 Omega", "long_name": "x gravitational acceleration",
           "doc": "x gravitational acceleration, on the inner x face"},
    "gphi": {"units": "c_s0 Omega", "long_name": "y gravitational acceleration",
             "doc": "y gravitational acceleration, on the inner y face"},
}
# a planar tube (grid.geometry=planar: the riemann scene's shock tubes) has no star and no
# azimuth: its core fields under their own names (before 2026-12-25 a tube's density was
# "surface density, M_star r0^-2")
PLANAR_UNITS_SYSTEM = ("planar tube (grid.geometry=planar): dimensionless code units, x along "
                       "the tube; no star, so G = M_star = r0 = 1 sets nothing")
PLANAR_FIELD_ATTRS: dict[str, dict[str, str]] = {
    "sigma": {"units": "1", "long_name": "density (mass per unit length of the tube)",
              "doc": "density"},
    "e": {"units": "1", "long_name": "internal energy per unit length",
          "doc": "internal energy per unit length"},
    "vr": {"units": "1", "long_name": "velocity along x",
           "doc": "velocity along the tube (where: the centring attribute)"},
}
_RESERVED = set(_COORD_ATTRS) | {"solver_state", "grid", "fields"}


def _planar_name(long_name: str) -> str:
    """A radial coordinate's long name for a planar tube's position."""
    return long_name.replace("radius", "position x").replace("radial faces", "faces")


# the units and names of the scenes' radial profiles (the fragmentation scene's
# on_output): before 2026-12-25 they were written with no units
PROFILE_ATTRS: dict[str, dict[str, str]] = {
    "sigma_mean": {"units": "M_star r0^-2", "long_name": "ring mean of Sigma"},
    "q": {"units": "1", "long_name": "Toomre Q of the ring, from its mean Sigma and mean e "
          "(Keplerian kappa)"},
    "alpha_reyn": {"units": "1", "long_name": "Reynolds stress alpha of the ring"},
    "alpha_grav": {"units": "1", "long_name": "gravitational stress alpha of the ring"},
}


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


def _field_specs(fields: dict[str, tuple], shape: tuple[int, int], sheet: bool = False,
                 planar: bool = False) -> dict[str, tuple[np.ndarray, str, dict[str, Any]]]:
    """name -> (array, centring, attrs), from (array, centring) or (array, centring, attrs);
    attrs not given come from FIELD_ATTRS (SHEET_FIELD_ATTRS on a ``sheet``, where a unit
    given in the disc's code units is written as the sheet's, SHEET_UNITS_OF); on a
    ``planar`` tube the core fields take PLANAR_FIELD_ATTRS over the writer's polar ones."""
    out = {}
    for name, spec in fields.items():
        a, centring, *rest = spec
        if centring not in CENTRINGS:
            raise ValueError(f"field {name!r}: centring {centring!r} is not one of "
                             f"{', '.join(CENTRINGS)}")
        if name in _RESERVED:
            raise ValueError(f"field name {name!r} is reserved in snapshots")
        a = np.ascontiguousarray(a)
        if a.shape != shape:
            raise ValueError(f"field {name!r} has shape {a.shape}, not the active {shape}")
        attrs = {"doc": "", "units": "", "long_name": name,
                 **(SHEET_FIELD_ATTRS if sheet else FIELD_ATTRS).get(name, {})}
        attrs.update((rest[0] if rest else None) or {})
        if planar:
            attrs.update(PLANAR_FIELD_ATTRS.get(name, {}))
        if sheet:
            attrs["units"] = SHEET_UNITS_OF.get(attrs["units"], attrs["units"])
        attrs.pop("centring", None)            # the tuple's centring is the one written
        out[name] = (a, centring, attrs)
    return out


def _attr(v: Any) -> Any:
    """A value HDF5 (and netCDF) can hold as an attribute; containers and None as JSON."""
    if v is None or isinstance(v, (dict, list, tuple)):
        return json.dumps(v, default=_jsonable)
    return v


def _snapshot_image(grid, specs, time, step, meta, solver_state, profiles) -> memoryview:
    import h5py
    buf = io.BytesIO()
    with h5py.File(buf, "w", track_order=True) as f:     # datasets in writing order
        f.attrs["format"] = FORMAT
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["time"] = float(time)
        f.attrs["step"] = int(step)
        geometry = getattr(grid, "geometry", "cylindrical")
        sheet = geometry == "sheet"
        f.attrs["units_system"] = SHEET_UNITS_SYSTEM if sheet else \
            PLANAR_UNITS_SYSTEM if geometry == "planar" else UNITS_SYSTEM
        for k, v in meta.items():
            f.attrs[k] = _attr(v)
        for k, v in grid.describe().items():
            f.attrs[f"grid_{k}"] = _attr(v)
        i0, i1 = grid.i0, grid.i1
        coords = {"r": grid.r_c[i0:i1], "r_face": grid.r_f[i0:i1], "r_edge": grid.r_f[i0:i1 + 1],
                  "phi": grid.phi_c, "phi_face": grid.phi_f[:-1], "phi_edge": grid.phi_f}
        planar = geometry == "planar"
        for name, v in coords.items():
            d = f.create_dataset(name, data=np.asarray(v, dtype=np.float64))
            d.make_scale(name)
            units, long_name = (_SHEET_COORD_ATTRS if sheet else _COORD_ATTRS)[name]
            if planar and name.startswith("r"):
                long_name, units = _planar_name(long_name), "1"
            d.attrs["units"], d.attrs["long_name"] = units, long_name
        for name, (a, centring, attrs) in specs.items():
            d = f.create_dataset(name, data=a)
            d.attrs["centring"] = centring
            for k, v in attrs.items():
                d.attrs[k] = _attr(v)
            for axis, dim in enumerate(CENTRINGS[centring]):
                d.dims[axis].attach_scale(f[dim])
        for name, v in (profiles or {}).items():
            v = np.asarray(v, dtype=np.float64)
            if v.shape != (i1 - i0,):
                raise ValueError(f"profile {name!r} has shape {v.shape}, not ({i1 - i0},)")
            d = f.create_dataset(f"profile_{name}", data=v)
            d.attrs["kind"] = "profile"
            d.attrs["long_name"] = name
            for k, a in PROFILE_ATTRS.get(name, {}).items():
                d.attrs[k] = SHEET_UNITS_OF.get(a, a) if sheet and k == "units" else a
            d.dims[0].attach_scale(f["r"])
        if solver_state:
            sg = f.create_group("solver_state")
            for k, v in solver_state.items():
                sg.create_dataset(k, data=v)
    return buf.getbuffer()


def write_snapshot(path: Path, *, grid, fields: dict[str, tuple], time: float, step: int,
                   meta: dict[str, Any], solver_state: dict[str, Any] | None = None,
                   profiles: dict[str, np.ndarray] | None = None) -> None:
    """Write one snapshot atomically.

    ``fields`` maps name -> (active array, centring) or (active array, centring, attrs), with
    centring one of ``cell``, ``r_face``, ``phi_face`` and attrs a dict that may carry
    ``doc``, ``units`` and ``long_name`` (the core fields have defaults, FIELD_ATTRS).
    ``meta`` holds the other root attributes (containers are stored as JSON); ``profiles``
    maps name -> a radial profile over the active cells (nr,).
    Raises :class:`~gridisc.errors.OutputError` if the file cannot be built or written; then
    no file (and no temporary file) is left at ``path`` and earlier outputs are untouched.
    """
    path = Path(path)
    geometry = getattr(grid, "geometry", "cylindrical")
    specs = _field_specs(fields, (grid.i1 - grid.i0, len(grid.phi_c)), geometry == "sheet",
                         geometry == "planar")
    try:
        image = _snapshot_image(grid, specs, time, step, meta, solver_state, profiles)
    except (OSError, RuntimeError, MemoryError) as exc:
        raise output_error(path, exc) from None
    atomic_write_bytes(path, image)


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
    field_attrs: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)
    profiles: dict[str, np.ndarray] = dataclasses.field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.fields[name]

    def config_values(self) -> dict[str, Any]:
        """Flat {"section.key": value} of the resolved configuration."""
        return {f"{s}.{k}": d["value"] for s, keys in self.config.items() for k, d in keys.items()}


def snapshot_number(path: Path) -> int:
    """N of ``snap_N.h5`` (-1 for a name of another form)."""
    tail = Path(path).stem.split("_", 1)[-1]
    return int(tail) if tail.isdigit() else -1


def snapshots_in(run_dir: Path) -> list[Path]:
    """The run's numbered snapshots in the order of their numbers (past snap_99999 the
    names' text order is not theirs)."""
    return sorted(Path(run_dir, "snapshots").glob("snap_*.h5"),
                  key=lambda p: (snapshot_number(p), p.name))


def _plain(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, bytes):
        return v.decode()
    return v


def _read_v2(f) -> tuple[dict, dict, dict, dict]:
    import h5py
    grid = {"r_centres": f["r"][()], "r_inner_faces": f["r_face"][()],
            "r_faces": f["r_edge"][()], "phi_centres": f["phi"][()],
            "phi_inner_faces": f["phi_face"][()], "phi_faces": f["phi_edge"][()]}
    grid.update({k[5:]: _plain(v) for k, v in f.attrs.items() if k.startswith("grid_")})
    fields, centring, fattrs = {}, {}, {}
    for k, d in f.items():
        if isinstance(d, h5py.Dataset) and "centring" in d.attrs:
            fields[k] = d[()]
            centring[k] = str(d.attrs["centring"])
            fattrs[k] = {a: _plain(v) for a, v in d.attrs.items()
                         if a not in ("centring", "DIMENSION_LIST")}
    return grid, fields, centring, fattrs


def _read_v1(f) -> tuple[dict, dict, dict, dict]:
    grid = {k: f["grid"][k][()] for k in f["grid"]}
    grid.update({k: _plain(v) for k, v in f["grid"].attrs.items()})
    fields = {k: f["fields"][k][()] for k in f["fields"]}
    centring = {k: str(f["fields"][k].attrs["centring"]) for k in f["fields"]}
    fattrs = {k: {**FIELD_ATTRS.get(k, {}), "doc": str(f["fields"][k].attrs.get("doc", ""))}
              for k in f["fields"]}
    return grid, fields, centring, fattrs


def load(path: str | os.PathLike) -> Snapshot:
    """Read a snapshot file (format 1 or 2), or the last snapshot of a run directory."""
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
    except Exception as exc:        # h5py's other errors on a damaged file header
        raise GridiscError(f"{p} is damaged or not a readable HDF5 file: "
                           f"{type(exc).__name__}: {exc}") from None
    try:
        with f:
            return _load_open(f, p)
    except GridiscError:
        raise
    except MemoryError:
        raise GridiscError(f"{p} is damaged: it declares arrays too large to read") from None
    except Exception as exc:
        # a bit-flipped file can make h5py raise OSError, KeyError, RuntimeError,
        # ValueError, TypeError, ... anywhere in the read
        raise GridiscError(f"{p} is damaged or incomplete: {type(exc).__name__}: "
                           f"{exc}") from None


def _load_open(f, p: Path) -> Snapshot:
    """The snapshot in the open file ``f`` (``p`` its path, for messages)."""
    import h5py
    if f.attrs.get("format") != FORMAT:
        raise GridiscError(f"{p} is not a gridisc snapshot (format attribute "
                           f"{f.attrs.get('format')!r})")
    version = int(f.attrs["format_version"])
    if version > FORMAT_VERSION:
        raise GridiscError(f"{p} has format version {version}, newer than this gridisc "
                           f"reads ({FORMAT_VERSION}); upgrade gridisc")
    try:
        attrs = {k: _plain(v) for k, v in f.attrs.items()}
        grid, fields, centring, fattrs = (_read_v2 if version >= 2 else _read_v1)(f)
        sstate = {k: f["solver_state"][k][()] for k in f["solver_state"]} \
            if "solver_state" in f else {}
        profiles = {k[len("profile_"):]: d[()] for k, d in f.items()
                    if isinstance(d, h5py.Dataset) and d.attrs.get("kind") == "profile"}
        cfg = json.loads(attrs["config"])
        physics = tuple(json.loads(attrs["physics"]))
    except (OSError, KeyError, ValueError) as exc:
        raise GridiscError(f"{p} is damaged or incomplete: {exc}") from None
    return Snapshot(path=p, time=float(attrs["time"]), step=int(attrs["step"]),
                problem=str(attrs["problem"]), solver=str(attrs["solver"]),
                physics=physics, config=cfg["config"], grid=grid, fields=fields,
                centring=centring, attrs=attrs, solver_state=sstate, field_attrs=fattrs,
                profiles=profiles)
