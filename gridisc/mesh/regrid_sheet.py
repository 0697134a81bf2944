"""Conservative prolongation of a shearing-sheet state onto a grid refined k times in x and y.

The sheet's half of ``restart=SNAP regrid=k`` (:func:`gridisc.mesh.regrid.prolong` calls it for
``grid.geometry=sheet``). The sheet (docs/sheet.md, "Conventions") is uniform: dx, dy, cell
area dA = dx dy (dA' = dA / k^2 on the fine grid), metric 1; fine cell (I, J) = (k i + m,
k j + n), 0 <= m, n < k, is a child of coarse cell (i, j), and the coarse faces are fine faces.
The children's offsets from the parent's centre are symmetric,

    ox_m = ((m + 1/2) / k - 1/2) dx,    oy_n = ((n + 1/2) / k - 1/2) dy,    sum_m ox_m = 0.

Across x = +-Lx/2 the neighbour of a row is the image row one box length away, shifted in y by
D = S Lx t (mod Ly), S = q_shear Omega, t the snapshot's time: the shearing-boundary fill of the
run itself (:func:`gridisc.mesh.shearing.fill_shearing_ghosts`, its conservative van Leer
remap), so a field that is smooth across the boundary gets its slopes there as anywhere else
(the blob of the ``sheet`` scene sits on it). In y the rows are periodic.

- **Sigma and e** (cell-centred): q'(I, J) = q(i, j) + s_x ox_m + s_y oy_n, with s_x, s_y the
  minmod of the two one-sided differences over dx (the image rows at the x edges) and dy
  (periodic). Each coarse cell's sum of q' dA' is q dA (the offsets sum to zero): mass and
  internal energy are kept to round-off, and minmod makes no new extremum.
- **vx** (x faces x_f[i], y centres): fine face k i + m is linear between the coarse faces i
  and i + 1, vx(i) (1 - m/k) + vx(i + 1) m/k (a fine face on a coarse face takes its value);
  face i1 (x = +Lx/2) is the image of face i0, shifted by -D. In y, vx sits at the cell
  centres and is reconstructed as Sigma is (conservative minmod). Then vx' += delta, one
  delta for the box, that makes its x momentum

      P = sum_ij (Sigma[i-1, j] + Sigma[i, j]) / 2 vx[i, j] dA      (faces i0 .. i1 - 1,

  Sigma[i0 - 1] the image row: the ZEUS face momentum) equal to the coarse box's to round-off.
  Without it P moves by O(dx^2) (the fine face densities differ from the coarse ones where
  Sigma has a slope). Not per column, as vy' is per row: a fine face's control volume is
  offset from its coarse face's by dx (k - 1) / (2 k), which telescopes along x, except across
  x = +-Lx/2, where a column continues into the image column shifted by D. Each column's P_j
  therefore differs between the grids by O(dx dy) (an O(1/nx) share of it, not O(dx^2)), and
  restoring it column by column would put a first-order error into vx.
- **vy'** (x centres, y faces; the deviation vy' = vy + S x): in x as Sigma (conservative
  minmod, image rows at the edges); in y linear between the coarse faces j and j + 1
  (periodic), vy'(j) (1 - n/k) + vy'(j + 1) n/k; then, per coarse row i, vy' += delta_i on its
  k fine rows so that the row's y momentum

      J_i = sum_j (Sigma[i, j-1] + Sigma[i, j]) / 2 vy'[i, j] dA

  (the history's ``angular_momentum`` on the sheet) equals the coarse row's to round-off: the
  analogue of the polar angular momentum per ring.
- **The shear flow's momentum is not kept.** The total y momentum with the shear flow,
  sum Sigma_f (vy' - S x_c) dA, books each cell's mass at its centre x_c; the fine grid books it
  at its children's centres, so it changes by exactly -S times the mass dipole the x slopes put
  into the rows, -S dx^3 dy (k^2 - 1) / (12 k^2) sum_ij s_x[i, j] (zero where Sigma is uniform
  in x). The fine grid's value is the better quadrature of the same linear Sigma (the integral
  of (Sigma + s_x (x - x_c)) (vy' - S x) over the cell has that term), and vy' is the momentum
  the scheme transports and the history records, so the deviation is the one restored.
- **Counters** (the other saved cell fields: e_cooled, e_floor, e_av_heat, e_pdv, per area):
  piecewise constant, so their totals are kept.
- **Energy**: the internal energy is kept to round-off; the kinetic energy of the deviation
  changes at the reconstruction's O(dx^2), as on the polar grid (``regrid.py``).

A grid one cell wide in y (ny = 1) stays one cell wide (refined in x only), as an
axisymmetric polar grid.
"""
from __future__ import annotations

import numpy as np

from gridisc.mesh.grid import Grid
from gridisc.mesh.shearing import boundary_shift, fill_shearing_ghosts


def _minmod(a, b):
    return np.where(a * b > 0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def _ky(grid: Grid, k: int) -> int:
    return k if grid.nphi > 1 else 1


def _offsets(k: int, d: float) -> np.ndarray:
    """The children's offsets from their parent's centre, symmetric (they sum to 0)."""
    return ((np.arange(k) + 0.5) / k - 0.5) * d


def with_images(a, grid: Grid, t: float) -> np.ndarray:
    """(nx + 2, ny): the active rows of ``a`` with one image row on each side at time t, the
    run's shearing-periodic ghost fill: row 0 is the last row shifted by +D, row nx + 1 the
    first shifted by -D (for an x-face field, face i1 = the image of face i0)."""
    nx, ny = a.shape
    ext = np.empty((nx + 2, ny))
    ext[1:-1] = a
    s = boundary_shift(grid.shear, grid.lx, grid.ly, t) / grid.dphi
    fill_shearing_ghosts(s, 0.0, 1, nx + 1, 1, ext, np.empty(ny + 1))
    return ext


def _slope_x(q, grid: Grid, t: float) -> np.ndarray:
    ext = with_images(q, grid, t)
    return _minmod(ext[1:-1] - ext[:-2], ext[2:] - ext[1:-1]) / grid.dr_c[grid.i0]


def _slope_y(q, dy: float) -> np.ndarray:
    if q.shape[1] < 3:
        return np.zeros_like(q)
    return _minmod(q - np.roll(q, 1, axis=1), np.roll(q, -1, axis=1) - q) / dy


def _linear_y(q, dy: float, ky: int) -> np.ndarray:
    """Each value's ky children in y, conservatively: q + s_y oy_n."""
    return np.repeat(q, ky, axis=1) + np.repeat(_slope_y(q, dy), ky, axis=1) * \
        np.tile(_offsets(ky, dy), q.shape[1])[None, :]


def _cell(q, coarse: Grid, k: int, t: float, linear: bool = True) -> np.ndarray:
    """A cell-centred field (nx, ny) onto the fine cells (module doc)."""
    q = np.asarray(q, dtype=np.float64)
    ky = _ky(coarse, k)
    if not linear:
        return np.repeat(np.repeat(q, k, axis=0), ky, axis=1)
    ox = np.tile(_offsets(k, coarse.dr_c[coarse.i0]), q.shape[0])[:, None]
    rows = np.repeat(q, k, axis=0) + np.repeat(_slope_x(q, coarse, t), k, axis=0) * ox
    # the y slopes are the parent's: the rows' x offsets are added to the parent's value
    sy = np.repeat(np.repeat(_slope_y(q, coarse.dphi), k, axis=0), ky, axis=1)
    return np.repeat(rows, ky, axis=1) + sy * np.tile(_offsets(ky, coarse.dphi),
                                                       q.shape[1])[None, :]


def _vx(vx, coarse: Grid, k: int, t: float) -> np.ndarray:
    """vx on the fine x faces before the columns' correction: linear in x between the coarse
    faces (face i1 the image of i0), conservative minmod in y."""
    ext = with_images(np.asarray(vx, dtype=np.float64), coarse, t)
    w = (np.arange(k) / k)[None, :, None]
    v = (ext[1:-1, None, :] * (1.0 - w) + ext[2:, None, :] * w).reshape(-1, vx.shape[1])
    return _linear_y(v, coarse.dphi, _ky(coarse, k))


def _vy(vy, coarse: Grid, k: int, t: float) -> np.ndarray:
    """vy' on the fine y faces before the rows' correction: conservative minmod in x (the
    image rows at the edges), linear in y between the coarse faces (periodic)."""
    vy = np.asarray(vy, dtype=np.float64)
    ox = np.tile(_offsets(k, coarse.dr_c[coarse.i0]), vy.shape[0])[:, None]
    rows = np.repeat(vy, k, axis=0) + np.repeat(_slope_x(vy, coarse, t), k, axis=0) * ox
    ky = _ky(coarse, k)
    n = np.arange(ky) / ky
    nxt = np.roll(rows, -1, axis=1)
    return (rows[:, :, None] * (1.0 - n) + nxt[:, :, None] * n).reshape(rows.shape[0], -1)


def _area(grid: Grid) -> float:
    return float(grid.vol_c[grid.i0] * grid.dphi)


def x_momentum(sigma, vx, grid: Grid, t: float) -> float:
    """The box's sum_ij (Sigma[i-1, j] + Sigma[i, j]) / 2 vx[i, j] dA over the x faces
    i0 .. i1 - 1 (active arrays; Sigma[i0 - 1] the image row at time t)."""
    ext = with_images(sigma, grid, t)
    return float(np.sum(0.5 * (ext[:-2] + ext[1:-1]) * vx)) * _area(grid)


def y_momentum_rows(sigma, vy, grid: Grid) -> np.ndarray:
    """Per row i, sum_j (Sigma[i, j-1] + Sigma[i, j]) / 2 vy'[i, j] dA (the history's
    angular_momentum of the sheet, row by row)."""
    return (0.5 * (np.roll(sigma, 1, axis=1) + sigma) * vy).sum(axis=1) * _area(grid)


def prolong_sheet(fields: dict[str, np.ndarray], centrings: dict[str, str], coarse: Grid,
                  fine: Grid, k: int, t: float) -> dict[str, np.ndarray]:
    """The evolved fields and the cell counters of a sheet snapshot at time t (active cells)
    on ``fine``, the grid refined k times (module doc)."""
    out: dict[str, np.ndarray] = {}
    sigma = np.asarray(fields["sigma"], dtype=np.float64)
    sigma_f = out["sigma"] = _cell(sigma, coarse, k, t)
    for name, a in fields.items():
        if name in ("sigma", "e") or centrings.get(name) != "cell" or name.startswith("g_"):
            continue
        out[name] = _cell(a, coarse, k, t, linear=False)                  # counters
    nx = sigma.shape[0]
    # vx: the box's x momentum restored by one additive delta
    vx = np.asarray(fields["vr"], dtype=np.float64)
    vx_f = _vx(vx, coarse, k, t)
    vx_f += (x_momentum(sigma, vx, coarse, t) - x_momentum(sigma_f, vx_f, fine, t)) / \
        x_momentum(sigma_f, np.ones_like(vx_f), fine, t)
    out["vr"] = vx_f
    if "vphi" in fields:
        # vy': per coarse row, the y momentum restored by one additive delta
        vy = np.asarray(fields["vphi"], dtype=np.float64)
        vy_f = _vy(vy, coarse, k, t)
        rho_y = 0.5 * (np.roll(sigma_f, 1, axis=1) + sigma_f)
        j_c = y_momentum_rows(sigma, vy, coarse)
        j_f = ((rho_y * vy_f).sum(axis=1) * _area(fine)).reshape(nx, k).sum(axis=1)
        w = (rho_y.sum(axis=1) * _area(fine)).reshape(nx, k).sum(axis=1)
        vy_f += np.repeat((j_c - j_f) / w, k)[:, None]
        out["vphi"] = vy_f
    out["e"] = _cell(fields["e"], coarse, k, t)
    return out
