"""Snapshots in the tools discs are analysed with: xarray and yt (both optional).

``xarray.open_dataset(snapshot, engine="h5netcdf")`` already opens a snapshot as it is
stored, every field on its own staggered dimensions. :func:`to_xarray` adds what a file
cannot: every field moved to the cell centres (so ``ds.vr + ds.vphi`` aligns), Cartesian
``x``, ``y`` for plotting the disc face-on, and the time as a coordinate for concatenation.
:func:`to_yt` hands the cell-centred fields to ``yt.load_uniform_grid`` as a polar dataset.

Moving to the centres (the discrete formulae; i, j index cells, f the face arrays):

- ``r_face`` -> cell: ``q_c[i] = q_f[i] + (q_f[i+1] - q_f[i]) (r_c[i] - r_f[i]) / (r_f[i+1] -
  r_f[i])``, linear in r. The outermost face (``r_f[nr]``) is not in the snapshot: its value
  is extrapolated linearly from the last two faces, so the outermost ring is approximate.
- ``phi_face`` -> cell: the same in phi, periodic (``q_f[nphi] = q_f[0]``), which on the
  uniform azimuthal grid is the mean of the two faces. Exact up to rounding.

A shearing-sheet snapshot (``grid_geometry = "sheet"``, docs/sheet.md) is Cartesian: the
dataset has dimensions ``x`` (radial, from the box centre) and ``y`` (azimuthal), with
``x_face``, ``y_face`` for the stored staggering and ``x_edge``, ``y_edge`` for every face,
lengths in H0, the sheet's units (Omega = Sigma0 = c_s0 = 1) and the frame as dataset
attributes (``omega_sheet``, ``q_shear``, ``shear`` = S = q_shear omega_sheet, ``lx``, ``ly``,
``boundary_shift`` = D = S Lx t mod Ly, ``frame``) and the background flow ``vy0 = -S x`` as a
coordinate on ``x`` (``vphi`` holds the deviation vy' = vy - vy0). Moving vx to the centres,
the face at x = +Lx/2, not stored, is the shearing image of the face at -Lx/2,
``vx(+Lx/2, y) = vx(-Lx/2, y + D)``, taken with the solver's own conservative remap
(:func:`gridisc.mesh.shearing.shift_row`), so the last column of cells is the mean of its two
faces as every other (exact for a field constant along y; to the remap's second-order error
otherwise).
"""
from __future__ import annotations

import os

import numpy as np

from gridisc.errors import GridiscError


def _snapshot(snapshot):
    from gridisc.io.snapshot import Snapshot, load
    return snapshot if isinstance(snapshot, Snapshot) else load(snapshot)


def _to_cells_r(q: np.ndarray, r_f: np.ndarray, r_c: np.ndarray) -> np.ndarray:
    nr = q.shape[0]
    if nr == 1:
        return q.copy()
    outer = q[-1] + (q[-1] - q[-2]) * (r_f[nr] - r_f[nr - 1]) / (r_f[nr - 1] - r_f[nr - 2])
    qf = np.concatenate([q, outer[None]], axis=0)
    w = ((r_c - r_f[:-1]) / (r_f[1:] - r_f[:-1]))[:, None]
    return qf[:-1] + (qf[1:] - qf[:-1]) * w


def _to_cells_phi(q: np.ndarray, phi_f: np.ndarray, phi_c: np.ndarray) -> np.ndarray:
    qf = np.concatenate([q, q[:, :1]], axis=1)
    w = ((phi_c - phi_f[:-1]) / (phi_f[1:] - phi_f[:-1]))[None, :]
    return qf[:, :-1] + (qf[:, 1:] - qf[:, :-1]) * w


def cell_centred(snapshot) -> dict[str, np.ndarray]:
    """Every field of a snapshot (a Snapshot or a path) at the cell centres, shape (nr, nphi)."""
    snap = _snapshot(snapshot)
    g = snap.grid
    out = {}
    for name, a in snap.fields.items():
        c = snap.centring[name]
        if c == "r_face":
            a = _to_cells_r(a, g["r_faces"], g["r_centres"])
        elif c == "phi_face":
            a = _to_cells_phi(a, g["phi_faces"], g["phi_centres"])
        out[name] = a
    return out


def _data_vars(snap, data, dims_of, centred: bool, defaults=None) -> dict:
    """xarray data variables (dims, array, attrs) of ``data``: the fields' attributes (the
    core fields' FIELD_ATTRS under the writer's own; ``defaults`` replace the core attrs
    where the writer kept the polar ones, as the sheet's units do), their centring, and their
    dims from ``dims_of`` (centring -> dims), the cell dims when ``centred``."""
    from gridisc.io.snapshot import FIELD_ATTRS
    out = {}
    for name, a in data.items():
        attrs = {**FIELD_ATTRS.get(name, {}), **snap.field_attrs.get(name, {})}
        if defaults and name in defaults and \
                attrs.get("units") == FIELD_ATTRS.get(name, {}).get("units"):
            attrs.update(defaults[name])          # the polar default, not the writer's
        attrs["centring"] = snap.centring[name]
        dims = dims_of[snap.centring[name]]
        if centred:
            dims = dims_of["cell"]
            if snap.centring[name] != "cell":
                attrs["centring"] = f"cell (moved from {snap.centring[name]})"
        out[name] = (dims, a, attrs)
    return out


def to_xarray(snapshot: "str | os.PathLike | object", *, centred: bool = True):
    """A snapshot (a Snapshot or a path) as an ``xarray.Dataset``.

    ``centred=True``: every field on (r, phi) at the cell centres (see the module docstring
    for how staggered fields are moved), with coordinates ``r``, ``phi``, ``x = r cos phi``,
    ``y = r sin phi``, the cell edges ``r_edge``, ``phi_edge`` and a scalar ``time``.
    ``centred=False``: the fields on their own dimensions, as stored (``r_face``,
    ``phi_face``). Attributes: the snapshot's root attributes, and each field's ``units``,
    ``long_name``, ``doc`` and ``centring``. A shearing-sheet snapshot has dimensions ``x``,
    ``y`` (``x_face``, ``y_face`` with ``centred=False``) and the frame in its attributes
    (module docstring).
    """
    try:
        import xarray as xr
    except ImportError:
        raise GridiscError("to_xarray needs xarray: pip install xarray") from None
    from gridisc.io.snapshot import CENTRINGS, _COORD_ATTRS, _planar_name
    snap = _snapshot(snapshot)
    g = snap.grid
    if g.get("geometry") == "sheet":
        return _sheet_dataset(xr, snap, centred)
    coords = {"r": g["r_centres"], "phi": g["phi_centres"], "r_edge": g["r_faces"],
              "phi_edge": g["phi_faces"]}
    if not centred:
        coords.update(r_face=g["r_inner_faces"], phi_face=g["phi_inner_faces"])
    planar = g.get("geometry") == "planar"
    cvars = {k: (k, v, {"units": _COORD_ATTRS[k][0], "long_name": _COORD_ATTRS[k][1]})
             for k, v in coords.items()}
    if planar:            # the tube's position, dimensionless (the snapshot's own r attrs)
        for k in [k for k in cvars if k.startswith("r")]:
            cvars[k][2].update(units="1", long_name=_planar_name(_COORD_ATTRS[k][1]))
    data = cell_centred(snap) if centred else snap.fields
    dvars = _data_vars(snap, data, CENTRINGS, centred)
    from gridisc.io.snapshot import PROFILE_ATTRS
    for name, v in snap.profiles.items():     # the scene's radial profiles, on r
        if np.shape(v) == (len(g["r_centres"]),):
            dvars[f"profile_{name}"] = ("r", np.asarray(v),
                                        {"long_name": name, **PROFILE_ATTRS.get(name, {})})
    ds = xr.Dataset(dvars, coords=cvars, attrs=dict(snap.attrs))
    if planar:
        # a planar grid's r is the position itself (its one phi cell, centred at pi, is no
        # angle): r cos(phi) drew the tube mirrored, x = -r (before 2026-12-25)
        return ds.assign_coords(time=((), snap.time, {"units": "1", "long_name": "time"}))
    r2, p2 = np.meshgrid(g["r_centres"], g["phi_centres"], indexing="ij")
    ds = ds.assign_coords(
        x=(("r", "phi"), r2 * np.cos(p2), {"units": "r0", "long_name": "x = r cos(phi)"}),
        y=(("r", "phi"), r2 * np.sin(p2), {"units": "r0", "long_name": "y = r sin(phi)"}),
        time=((), snap.time, {"units": "t0", "long_name": "time"}))
    return ds


# the sheet's units and field attributes live with the writer (gridisc/io/snapshot.py), which
# writes them into a sheet's snapshot since 2026-12-25; they translate older snapshots here
from gridisc.io.snapshot import (SHEET_FIELD_ATTRS, SHEET_UNITS_OF,  # noqa: E402
                                 SHEET_UNITS_SYSTEM)
_SHEET_DIMS = {"cell": ("x", "y"), "r_face": ("x_face", "y"), "phi_face": ("x", "y_face")}
_SHEET_COORDS = {   # name: (snapshot grid key, long name)
    "x": ("r_centres", "x of the cell centres (radial, from the box centre)"),
    "y": ("phi_centres", "y of the cell centres (azimuthal)"),
    "x_edge": ("r_faces", "x of the x faces (nx + 1)"),
    "y_edge": ("phi_faces", "y of the y faces (ny + 1)"),
    "x_face": ("r_inner_faces", "x of the inner x faces (where vx lives)"),
    "y_face": ("phi_inner_faces", "y of the inner y faces (where vy' lives)"),
}


def sheet_frame(snapshot) -> dict:
    """The frame of a shearing-sheet snapshot (a Snapshot or a path): ``omega_sheet``,
    ``q_shear``, ``shear`` (S = q_shear omega_sheet; the background flow is vy0 = -S x),
    ``lx``, ``ly`` and ``boundary_shift`` (D = S Lx t reduced to [0, Ly), the y offset of the
    image box at x + Lx: f(x + Lx, y) = f(x, y + D))."""
    from gridisc.mesh.shearing import boundary_shift
    snap = _snapshot(snapshot)
    g = snap.grid
    if g.get("geometry") != "sheet":
        raise GridiscError(f"{snap.path} is on a {g.get('geometry', 'cylindrical')} grid, not "
                           f"a shearing sheet")
    omega, q = float(g["omega_sheet"]), float(g["q_shear"])
    lx, ly = float(g["rmax"]) - float(g["rmin"]), float(g["ly"])
    return {"omega_sheet": omega, "q_shear": q, "shear": q * omega, "lx": lx, "ly": ly,
            "boundary_shift": boundary_shift(q * omega, lx, ly, snap.time)}


def sheet_cell_centred(snapshot) -> dict[str, np.ndarray]:
    """Every field of a shearing-sheet snapshot at the cell centres, shape (nx, ny): an x-face
    field is the mean of its two faces, the face at +Lx/2 the shearing image of the face at
    -Lx/2 (the solver's remap, :func:`gridisc.mesh.shearing.shift_row`); a y-face field the
    mean of its two faces (periodic)."""
    from gridisc.mesh.shearing import shift_row
    snap = _snapshot(snapshot)
    frame = sheet_frame(snap)
    g = snap.grid
    dy = frame["ly"] / len(g["phi_centres"])
    out = {}
    for name, a in snap.fields.items():
        c = snap.centring[name]
        if c == "r_face":
            image = np.empty(a.shape[1])
            shift_row(np.ascontiguousarray(a[0], dtype=np.float64),
                      -frame["boundary_shift"] / dy, 0.0, image)
            a = 0.5 * (a + np.concatenate([a[1:], image[None]], axis=0))
        elif c == "phi_face":
            a = 0.5 * (a + np.roll(a, -1, axis=1))
        out[name] = a
    return out


def _sheet_dataset(xr, snap, centred: bool):
    """:func:`to_xarray` of a shearing-sheet snapshot (module docstring)."""
    frame = sheet_frame(snap)
    g = snap.grid
    names = ("x", "y", "x_edge", "y_edge") + (() if centred else ("x_face", "y_face"))
    coords = {k: (k, np.asarray(g[_SHEET_COORDS[k][0]]),
                  {"units": "H0", "long_name": _SHEET_COORDS[k][1]}) for k in names}
    data = sheet_cell_centred(snap) if centred else snap.fields
    dvars = _data_vars(snap, data, _SHEET_DIMS, centred, SHEET_FIELD_ATTRS)
    for _, _, attrs in dvars.values():       # the operators' fields (the energy budgets)
        attrs["units"] = SHEET_UNITS_OF.get(attrs.get("units"), attrs.get("units"))
    attrs = {**snap.attrs, **frame, "units_system": SHEET_UNITS_SYSTEM,
             "frame": ("rotating at omega_sheet; x radial from the box centre, y azimuthal; "
                       "background flow vy0 = -shear x; vphi holds vy' = vy - vy0; "
                       "shearing-periodic: f(x + lx, y) = f(x, y + boundary_shift)")}
    ds = xr.Dataset(dvars, coords=coords, attrs=attrs)
    return ds.assign_coords(
        vy0=("x", -frame["shear"] * np.asarray(g["r_centres"]),
             {"units": "c_s0", "long_name": "background shear flow vy0 = -q_shear Omega x"}),
        time=((), snap.time, {"units": "1/Omega", "long_name": "time"}))


def to_yt(snapshot, **kwargs):
    """A snapshot (a Snapshot or a path) as a yt polar dataset (``yt.load_uniform_grid``).

    Fields, all cell-centred: ``density`` (Sigma: yt then computes the cell mass as
    Sigma r dr dphi dz with dz = 1), ``velocity_r``, ``velocity_theta`` (the azimuthal
    velocity in the grid's frame), ``velocity_z`` (zero), and every snapshot field under its
    own name. yt's "polar" axes are (r, theta, z); the radial cell widths come from the grid,
    so a log-spaced grid is exact. One code unit of length, mass and time is passed as 1 cm,
    1 g and 1 s: the numbers are code units, whatever label yt prints. ``kwargs`` go to
    ``load_uniform_grid`` (for example ``length_unit=(1.0, "au")``).
    """
    try:
        import yt
    except ImportError:
        raise GridiscError("to_yt needs yt: pip install yt") from None
    snap = _snapshot(snapshot)
    g = snap.grid
    if g.get("geometry", "cylindrical") != "cylindrical":
        raise GridiscError(f"to_yt: {snap.path} is on a {g.get('geometry')} grid; only a "
                           f"cylindrical (r, phi) grid maps to yt's polar geometry")
    cells = cell_centred(snap)
    nr, nphi = cells["sigma"].shape
    data = {name: a[:, :, None] for name, a in cells.items()}
    data["density"] = data["sigma"]
    data["velocity_r"] = data.get("vr", np.zeros((nr, nphi, 1)))
    data["velocity_theta"] = data.get("vphi", np.zeros((nr, nphi, 1)))
    data["velocity_z"] = np.zeros((nr, nphi, 1))
    r_f, phi_f = g["r_faces"], g["phi_faces"]
    args = dict(length_unit=1.0, mass_unit=1.0, time_unit=1.0, sim_time=snap.time,
                geometry="polar", periodicity=(False, True, False),
                bbox=np.array([[r_f[0], r_f[-1]], [phi_f[0], phi_f[-1]], [0.0, 1.0]]),
                cell_widths=[np.diff(r_f), np.diff(phi_f), np.ones(1)],
                dataset_name=str(snap.path))
    args.update(kwargs)
    return yt.load_uniform_grid(data, (nr, nphi, 1), **args)
