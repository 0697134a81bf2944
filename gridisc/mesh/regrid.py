"""Conservative prolongation of a staggered polar state onto a grid refined by an integer factor.

(A shearing sheet, ``grid.geometry=sheet``, is prolonged by :mod:`gridisc.mesh.regrid_sheet`,
which :func:`prolong` calls: Cartesian, with the shearing-periodic images at the x edges.)

``restart=SNAP regrid=k`` continues a run on a grid with k times the cells in r and in phi
(the faces of the coarse grid are faces of the fine one: a log grid of k nr cells between
the same edges subdivides each coarse cell into k equal steps of ln r). Fine cell (I, J) =
(k i + m, k j + n) is a child of coarse cell (i, j). V = vol_c dphi is a cell's area.

- **Sigma and e** (cell-centred): a conservative linear reconstruction,

      q'(I, J) = q(i, j) + s_x (x'_I - xbar_i) + s_phi (phi'_J - phi_j),

  x = ln r on a log grid (r on a uniform one), s_x and s_phi minmod slopes of the coarse
  neighbours (0 at the radial edges; periodic in phi), x'_I the children's centres and xbar_i
  = sum_m V'_m x'_m / sum_m V'_m their area-weighted mean, so sum over children of q' V' =
  q V exactly (the phi offsets of the children are symmetric). Mass and internal energy are
  kept to round-off; minmod makes no new extremum, so Sigma stays positive.
- **vr** (inner radial faces): a fine face on a coarse face takes its value; the k - 1 faces
  inside a coarse cell are linear in r between its two faces (the outer edge face from the
  boundary condition); in phi, piecewise constant.
- **vphi** (inner azimuthal faces): through the specific angular momentum l = (vphi + Omega_f
  r) r, linear in r inside each ring (minmod slope over the rings), linear in phi between the
  coarse faces, and then, per coarse ring, l' += delta with one delta that makes the ring's
  angular momentum sum_faces (Sigma_j-1 + Sigma_j)/2 l V (the history's definition) equal to
  the coarse ring's to round-off.
- **Energy**: the internal energy, the energy ZEUS evolves, is conserved to round-off (e is
  reconstructed as Sigma is). The kinetic energy is not: the coarse grid books a cell's mass
  at its centre r_c, the fine one at its children's centres, so a Keplerian ring's kinetic
  energy changes at O(du^2) (and angular momentum, kept exact, fixes the velocities). It is
  no conserved variable of the scheme, and in a disc it outweighs the internal energy by
  (v_K / c_s)^2 ~ 10^3: moving the difference into e would cool or heat a cold disc by tens of
  per cent, so it is measured instead (:func:`kinetic_energy`; docs/fragmentation.md).
- **Counters** (other cell fields a snapshot saves: e_cooled, e_floor, e_av_heat, e_pdv, per
  area): piecewise constant, so their totals are kept.

Fields on other centrings that snapshots save (the self-gravity's faces) are not evolved: the
run recomputes them.
"""
from __future__ import annotations

import numpy as np

from gridisc.errors import ConfigError
from gridisc.mesh.boundaries import RadialBoundaries
from gridisc.mesh.grid import Grid
from gridisc.mesh.regrid_sheet import prolong_sheet


def refined(grid: Grid, k: int) -> Grid:
    """The grid with k times the cells in r and phi between the same edges (an axisymmetric
    grid, nphi = 1, stays axisymmetric)."""
    return Grid(grid.nr * k, grid.rmin, grid.rmax, nphi=grid.nphi * _kphi(grid, k),
                spacing=grid.spacing, geometry=grid.geometry, omega_frame=grid.omega_frame,
                ly=grid.ly, omega_sheet=grid.omega_sheet, q_shear=grid.q_shear)


def _kphi(grid: Grid, k: int) -> int:
    return k if grid.nphi > 1 else 1


def _minmod(a, b):
    return np.where(a * b > 0, np.sign(a) * np.minimum(np.abs(a), np.abs(b)), 0.0)


def _x(grid: Grid, r):
    return np.log(r) if grid.spacing == "log" else np.asarray(r)


def _children(coarse: Grid, fine: Grid, k: int):
    """(areas V'_I of the fine rings, per coarse ring the area-weighted mean xbar of its
    children's x, the children's x'), active rings."""
    a0, a1 = fine.i0, fine.i1
    v_f = fine.vol_c[a0:a1] * fine.dphi                    # (k nr,)
    x_f = _x(fine, fine.r_c[a0:a1])
    v = v_f.reshape(coarse.nr, k)
    xbar = (v * x_f.reshape(coarse.nr, k)).sum(axis=1) / v.sum(axis=1)
    return v_f, xbar, x_f


def _prolong_cell(q, coarse: Grid, fine: Grid, k: int, linear: bool = True):
    """A cell-centred field (nr, nphi) onto the fine cells, conservatively (module doc)."""
    q = np.asarray(q, dtype=np.float64)
    nr, nphi = q.shape
    kp = _kphi(coarse, k)
    out = np.repeat(np.repeat(q, k, axis=0), kp, axis=1)
    if not linear:
        return out
    _, xbar, x_f = _children(coarse, fine, k)
    if nr > 2:
        d = np.diff(q, axis=0) / np.diff(xbar)[:, None]
        s_x = np.zeros_like(q)
        s_x[1:-1] = _minmod(d[:-1], d[1:])
        out += np.repeat(np.repeat(s_x, k, axis=0), kp, axis=1) * \
            (x_f - np.repeat(xbar, k))[:, None]
    if nphi > 2:
        dphi = coarse.dphi
        s_p = _minmod((q - np.roll(q, 1, axis=1)) / dphi, (np.roll(q, -1, axis=1) - q) / dphi)
        off = ((np.arange(k) + 0.5) / k - 0.5) * dphi          # symmetric: sums to 0
        out += np.repeat(np.repeat(s_p, k, axis=0), k, axis=1) * np.tile(off, nphi)[None, :]
    return out


def _full(grid: Grid, active: np.ndarray) -> np.ndarray:
    a = np.zeros((grid.n, active.shape[1]))
    a[grid.active] = active
    return a


def _vr_faces(vr_active, grid: Grid, inner: str, outer: str) -> np.ndarray:
    """vr on the faces i0..i1 (nr + 1 rows): the active inner faces and the outer edge face
    the boundary condition gives."""
    full = _full(grid, vr_active)
    RadialBoundaries(grid, inner, outer, {"vr": "face"}, {"vr": -1}).apply({"vr": full})
    return full[grid.i0:grid.i1 + 1]


def prolong(fields: dict[str, np.ndarray], centrings: dict[str, str], coarse: Grid, k: int,
            inner: str, outer: str, t: float = 0.0) -> tuple[Grid, dict[str, np.ndarray]]:
    """The fine grid and the fields of a snapshot (active cells; ``centrings`` as saved)
    prolonged onto it, conserving mass, angular momentum and internal energy (module doc).
    Only the evolved fields and the cell counters are returned. ``t`` is the snapshot's time:
    a shearing sheet's images across x = +-Lx/2 stand at it (:mod:`gridisc.mesh.regrid_sheet`,
    which prolongs a sheet); a polar grid does not use it."""
    if k < 2:
        raise ConfigError(f"run.regrid={k}: refine by an integer factor >= 2")
    if "fixed" in (inner, outer):
        raise ConfigError("run.regrid: a fixed boundary holds the coarse grid's ghost values; "
                          "regrid a run with reflecting, outflow or open boundaries")
    fine = refined(coarse, k)
    if coarse.geometry == "sheet":
        return fine, prolong_sheet(fields, centrings, coarse, fine, k, t)
    out: dict[str, np.ndarray] = {}
    sigma = np.asarray(fields["sigma"], dtype=np.float64)
    out["sigma"] = _prolong_cell(sigma, coarse, fine, k)
    for name, a in fields.items():
        if name in ("sigma", "e") or centrings.get(name) != "cell" or name.startswith("g_"):
            continue
        out[name] = _prolong_cell(a, coarse, fine, k, linear=False)       # counters
    # vr: fine faces on the coarse faces, linear in r between them
    vr_c = _vr_faces(np.asarray(fields["vr"], dtype=np.float64), coarse, inner, outer)
    rf_c, rf_f = coarse.r_f[coarse.i0:coarse.i1 + 1], fine.r_f[fine.i0:fine.i1 + 1]
    t = (rf_f[:-1] - np.repeat(rf_c[:-1], k)) / np.repeat(np.diff(rf_c), k)
    lo, hi = np.repeat(vr_c[:-1], k, axis=0), np.repeat(vr_c[1:], k, axis=0)
    out["vr"] = np.repeat((1.0 - t)[:, None] * lo + t[:, None] * hi, _kphi(coarse, k), axis=1)
    vphi_f = None
    if "vphi" in fields:
        vphi_f = _prolong_vphi(np.asarray(fields["vphi"], dtype=np.float64), sigma,
                               out["sigma"], coarse, fine, k)
        out["vphi"] = vphi_f
    out["e"] = _prolong_cell(np.asarray(fields["e"], dtype=np.float64), coarse, fine, k)
    return fine, out


def kinetic_energy(sigma, vr_faces, vphi, grid: Grid) -> float:
    """sum 1/2 Sigma (vr_c^2 + vphi_c^2) V with the face-averaged cell velocities (the
    history's e_kin), of active arrays; ``vr_faces`` holds the nr + 1 faces i0..i1."""
    vr_c = 0.5 * (vr_faces[:-1] + vr_faces[1:])
    k = vr_c * vr_c
    if vphi is not None:
        w = 0.5 * (vphi + np.roll(vphi, -1, axis=1))
        k = k + w * w
    return float(np.sum(0.5 * sigma * k * (grid.vol_c[grid.active] * grid.dphi)[:, None]))


def _prolong_vphi(vphi, sigma, sigma_f, coarse: Grid, fine: Grid, k: int) -> np.ndarray:
    """vphi on the fine phi faces through l = (vphi + Omega_f r) r, with the ring's angular
    momentum corrected to the coarse ring's (module doc)."""
    nr, nphi = vphi.shape
    om = coarse.omega_frame
    r = coarse.r_c[coarse.active]
    r_fn = fine.r_c[fine.active]
    ell = (vphi + om * r[:, None]) * r[:, None]
    # radially: linear in r inside each ring, minmod slope over the rings
    s = np.zeros_like(ell)
    if nr > 2:
        d = np.diff(ell, axis=0) / np.diff(r)[:, None]
        s[1:-1] = _minmod(d[:-1], d[1:])
    dr = r_fn - np.repeat(r, k)
    ell_r = np.repeat(ell, k, axis=0) + np.repeat(s, k, axis=0) * dr[:, None]   # (k nr, nphi)
    # in phi: linear between the coarse faces J and J + 1 (periodic)
    kp = _kphi(coarse, k)
    n = np.arange(kp) / kp
    nxt = np.roll(ell_r, -1, axis=1)
    ell_f = (ell_r[:, :, None] * (1.0 - n) + nxt[:, :, None] * n).reshape(k * nr, kp * nphi)
    # each coarse ring's angular momentum, sum_faces (Sigma_j-1 + Sigma_j)/2 l V, restored
    v_c = coarse.vol_c[coarse.active] * coarse.dphi
    v_f = fine.vol_c[fine.active] * fine.dphi
    rho_c = 0.5 * (np.roll(sigma, 1, axis=1) + sigma)
    rho_f = 0.5 * (np.roll(sigma_f, 1, axis=1) + sigma_f)
    j_c = (rho_c * ell).sum(axis=1) * v_c
    w = rho_f.sum(axis=1) * v_f
    j_f = ((rho_f * ell_f).sum(axis=1) * v_f).reshape(nr, k).sum(axis=1)
    delta = (j_c - j_f) / w.reshape(nr, k).sum(axis=1)
    ell_f += np.repeat(delta, k)[:, None]
    return ell_f / r_fn[:, None] - om * r_fn[:, None]
