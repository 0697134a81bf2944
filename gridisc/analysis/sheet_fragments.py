"""Bound clumps in the shearing sheet: candidates, their regions, energies, and a tracker.

The sheet's version of :mod:`gridisc.analysis.fragments` (the same thresholds,
:class:`~gridisc.analysis.fragments.DetectorParams`; docs/sheet.md, "The bound-clump
detector"). Arrays are the ACTIVE cells ``[i_x, j_y]``, cell-centred; x_c[i] = -Lx/2 +
(i + 1/2) dx, y_c[j] = (j + 1/2) dy; the background flow is vy0 = -S x, S = q Omega, and a
field is shearing-periodic, f(x + Lx, y) = f(x, y + D), D = S Lx t mod Ly.

1. Candidates: local maxima of Sigma over their 3x3 neighbourhood, periodic in y and
   shearing-periodic in x: the row beyond x = +Lx/2 is row 0 read at y + D, the row below
   x = -Lx/2 the last row at y - D, each shifted by the NEAREST whole number of cells,
   s = round(D / dy) (detection only: a peak is compared with cells at most dy/2 off their
   true images). Above ``threshold`` times the median of their own x row (the sheet's
   ring) they are reported; between ``bound_threshold`` and ``threshold`` kept only if
   bound, from the highest peak down, as the polar detector does.
2. Region: the cells 8-connected to the peak (flood fill across both boundaries, with the
   same whole-cell shift across x = +-Lx/2) with Sigma >= max(``contour`` Sigma_peak, the
   median of their row), not in a higher clump's region, and within R of the peak, by the
   cells' EXACT positions (an image cell seen across x = +-Lx/2 sits at (x_c + k Lx,
   y_c - k D)); where that holds fewer than ``min_cells`` cells (a condensed clump), down
   to contour^2 Sigma_peak, ... as the polar detector does. R is the sheet's Hill radius, iterated down as in the polar detector from
   R_0 = min(Lx / 2, Ly / 2, R_H of the box's whole mass). In the frame rotating at Omega,
   a point at rest on the x axis of a mass M feels the tide 2 q Omega^2 x and the pull
   G M / x^2, which balance at

       R_H = (G M / (2 q Omega^2))^(1/3) = (G M / ((4 - kappa^2 / Omega^2) Omega^2))^(1/3)

   (kappa^2 = 2 (2 - q) Omega^2, so 4 Omega^2 - kappa^2 = 2 q Omega^2; (G M / (3 Omega^2))^(1/3)
   at q = 3/2; no tide, no limit, at q = 0).
3. Energies of the region's cells (m_i = Sigma_i dx dy):

       E_kin  = sum_i 1/2 m_i |w_i - w_c|^2,  w_i = (vx_i, vy'_i), w_c their mass-weighted mean;
       E_th   = sum_i e_i dx dy;
       E_grav = 1/2 sum_i m_i Phi_i - 1/2 psi0 M^2,

   with vy' = vy + S x the deviation from the background at the cell. Relative to the clump,
   what is removed from the total velocity v_i = (vx_i, vy'_i - S x_i) is its bulk motion and
   the background shear across it, -S (x_i - x_c): v_i - v_c - (0, -S (x_i - x_c)) =
   w_i - w_c exactly, for x_c the region's centre of mass (the polar detector removes the
   local Keplerian flow cell by cell, the same thing). Phi is the field of the region's Sigma
   alone (zero elsewhere), solved by the sheet's own solver (gridisc.gravity.sheet.
   SheetGravity, its softening included) at the look's time. Its K = 0 mode is removed, so
   Phi is that of the region less a uniform sheet of the same mass, together with the
   region's shearing-periodic images. For a clump small against the box that adds
   1/2 psi0 M^2 to the isolated clump's energy, psi0 = lim_{r->0} [P(r) - P_iso(r)] of a unit
   mass (P: the periodic, neutralised potential; P_iso: the same kernel in the open plane;
   psi0 = 3.900265 G / L on an unsheared square box, the square lattice's Madelung
   constant): a constant potential, which binds nothing. It is taken out
   (:func:`self_image_potential`), so E_grav is the isolated clump's to the images' tidal
   remainder, O((a / L)^3) of it (about 10 (a / L)^3, measured on a Gaussian disc in
   tests/test_sheet_fragments.py), a the clump's size.

   ``energy_ratio`` = (E_kin + E_th) / |E_grav|; bound below 1 with at least ``min_cells``
   cells.
4. :class:`SheetTracker` follows bound clumps between looks with the shear prediction
   (x stays, y moves by -S x dt), matches within ``match_radius`` Hill radii (or region
   sizes) through the shearing images, and confirms a clump bound for ``bound_orbits``
   orbits 2 pi / Omega (the polar FragmentTracker with the sheet's geometry).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy import ndimage

from gridisc.analysis.fragments import (DetectorParams, FragmentTracker, grown_region,
                                        plain_dict)
from gridisc.errors import ConfigError

_DEFAULTS = DetectorParams()
_EIGHT = np.ones((3, 3), dtype=bool)


@dataclasses.dataclass
class SheetClump:
    """One candidate with its energies (the sheet's units)."""
    x: float                    # mass-weighted centre, in [-Lx/2, Lx/2) x [0, Ly)
    y: float
    mass: float                 # sum of Sigma dx dy over the region
    peak_sigma: float
    energy_ratio: float         # (E_kin + E_th) / |E_grav|; bound if < 1
    bound: bool
    n_cells: int
    hill_radius: float          # (G m / (2 q Omega^2))^(1/3)
    e_kin: float = 0.0
    e_th: float = 0.0
    e_grav: float = 0.0
    size: float = 0.0           # sqrt(region area / pi)
    vx: float = 0.0             # bulk velocity, mass-weighted (vx, vy') over the region
    vy: float = 0.0
    i_peak: int = -1
    j_peak: int = -1
    contour_used: float = 0.5   # the region's level / peak (below contour: a condensed clump)

    def to_dict(self) -> dict:
        return plain_dict(self)


def hill_radius(g: float, mass: float, omega: float, q: float) -> float:
    """R_H = (G M / (2 q Omega^2))^(1/3) (module docstring); inf without shear."""
    if q <= 0.0:
        return math.inf
    return (g * max(mass, 0.0) / (2.0 * q * omega * omega)) ** (1.0 / 3.0)


def image_shift(field, t: float) -> float:
    """D = S Lx t mod Ly, in [0, Ly): f(x + Lx, y) = f(x, y + D)."""
    return (field.shear * field.lx * t) % field.ly


def local_maxima(sigma: np.ndarray, shift: int) -> np.ndarray:
    """Mask of cells >= all 8 neighbours: periodic in y; beyond x = +Lx/2 the row 0 at
    j + shift, below x = -Lx/2 the last row at j - shift (a whole-cell shearing image)."""
    nx = sigma.shape[0]
    pad = np.empty((nx + 2, sigma.shape[1]))
    pad[1:-1] = sigma
    pad[0] = np.roll(sigma[-1], shift)          # pad[0, j] = sigma[nx-1, j - shift]
    pad[-1] = np.roll(sigma[0], -shift)         # pad[-1, j] = sigma[0, j + shift]
    is_max = np.ones(sigma.shape, dtype=bool)
    for di in (-1, 0, 1):
        rows = pad[1 + di:nx + 1 + di]
        for dj in (-1, 0, 1):
            if di or dj:
                is_max &= sigma >= (np.roll(rows, -dj, axis=1) if dj else rows)
    return is_max


def self_image_potential(field, t: float) -> float:
    """psi0 = lim_{r->0} [P(r) - P_iso(r)] for a unit mass (module docstring), from a
    Gaussian of width s: psi(s) = (1/A) sum_{K != 0} G(K) e^{-K^2 s^2} + G int_0^inf
    e^{-k^2 s^2} F(k eps) dk, twice the periodic less the open-plane self-energy of a unit
    Gaussian (Parseval; G(K) = -2 pi G F(|K| eps) / |K| the solver's Green's function, on
    the continuous sheared lattice K = (2 pi m / Lx + e k_y, 2 pi n / Ly), e the strain),
    psi(s) = psi0 + O(s^2); s = min(Lx, Ly) / 64, extrapolated (4 psi(s) - psi(2 s)) / 3."""
    from scipy.integrate import quad
    lx, ly, g, eps = field.lx, field.ly, field.g, field.eps
    strain = field.strain(t)
    s = min(lx, ly) / 64.0
    kmax = 6.2 / s                                  # exp(-(kmax s)^2) ~ 2e-17
    mm = int(kmax * (1.0 + abs(strain)) * lx / (2.0 * math.pi)) + 2   # |K_x| <= kmax
    nn = int(kmax * ly / (2.0 * math.pi)) + 1
    ky = (2.0 * math.pi / ly) * np.arange(-nn, nn + 1)[None, :]
    kx = (2.0 * math.pi / lx) * np.arange(-mm, mm + 1)[:, None] + strain * ky
    k = np.hypot(kx, ky)
    zero = k == 0.0                                 # K = 0: removed
    k[zero] = 1.0
    green = -2.0 * math.pi * g * _softening(field.softening, k * eps) / k
    green[zero] = 0.0

    def psi(w):
        periodic = float(np.sum(green * np.exp(-(k * w) ** 2))) / (lx * ly)
        if field.softening == "none":
            plane = math.sqrt(math.pi) / (2.0 * w)
        else:
            plane = quad(lambda q: math.exp(-(q * w) ** 2) *
                         float(_softening(field.softening, q * eps)), 0.0, np.inf)[0]
        return periodic + g * plane
    return (4.0 * psi(s) - psi(2.0 * s)) / 3.0


def _softening(kind: str, x):
    """The solver's softening factor F (gridisc.gravity.sheet)."""
    if kind == "rational":
        return 1.0 / (1.0 + x)
    if kind == "exponential":
        return np.exp(-x)
    return np.ones_like(x)


def region_energy(field, sigma_region: np.ndarray, t: float, psi0: float) -> float:
    """E_grav = 1/2 sum Sigma Phi dx dy - 1/2 psi0 M^2 of a field that is zero outside the
    region (module docstring): the isolated region's energy with the sheet's kernel."""
    mass = float(np.sum(sigma_region)) * field.dx * field.dy
    return field.energy(sigma_region, t) - 0.5 * psi0 * mass * mass


def find_sheet_clumps(sigma, vx, vy, e, field, t: float, omega: float,
                      params: DetectorParams = _DEFAULTS) -> list[SheetClump]:
    """All candidates with their energies, highest peak first (module docstring).

    ``sigma``, ``e`` (internal energy per area), ``vx`` and ``vy`` (the deviation vy'), all
    cell-centred on the active (nx, ny) cells; ``field``: the run's
    :class:`~gridisc.gravity.sheet.SheetGravity` (its grid, G and softening); ``t``: the
    time (the shearing images); ``omega``: the frame's Omega (q = field.shear / omega).
    """
    sigma = np.asarray(sigma, dtype=np.float64)
    if sigma.shape != (field.nx, field.ny):
        raise ValueError(f"find_sheet_clumps: sigma {sigma.shape} is not the field's grid "
                         f"({field.nx}, {field.ny})")
    if not omega > 0:
        raise ConfigError(f"find_sheet_clumps needs Omega > 0 (got {omega})")
    d_img = image_shift(field, t)
    shift = round(d_img / field.dy) % field.ny
    row_median = np.median(sigma, axis=1)
    cand = local_maxima(sigma, shift) & (sigma > params.bound_threshold * row_median[:, None])
    ci, cj = np.nonzero(cand)
    if not len(ci):
        return []
    order = np.argsort(-sigma[ci, cj], kind="stable")
    geo = _Geometry(field, d_img, shift, omega, row_median,
                    float(np.sum(sigma)) * field.dx * field.dy)
    psi0 = self_image_potential(field, t)
    taken = np.zeros(sigma.shape, dtype=bool)
    clumps = []
    for k in order:
        i, j = int(ci[k]), int(cj[k])
        if taken[i, j]:
            continue
        rows, cols, xs, ys, level = geo.region(i, j, sigma, taken, params)
        taken[rows, cols] = True
        c = _energies(rows, cols, xs, ys, i, j, sigma, vx, vy, e, field, t, psi0, geo,
                      params)
        c.contour_used = level
        if c.bound or sigma[i, j] > params.threshold * row_median[i]:
            clumps.append(c)
    return clumps


class _Geometry:
    """The sheet's windows around a peak: unwrapped rows ii = i + k nx (k = -1, 0, 1, the
    strip beyond each x boundary), each cell mapped to its actual cell (row ii - k nx, column
    jj + k s mod ny) and placed at its exact image position (x_c + k Lx, y_c - k D)."""

    def __init__(self, field, d_img, shift, omega, row_median, box_mass):
        self.f, self.d, self.s, self.omega, self.med = field, d_img, shift, omega, row_median
        self.q = field.shear / omega
        self.y_c = (np.arange(field.ny) + 0.5) * field.dy
        # the first radius: half the box, or the Hill radius of the box's whole mass if
        # smaller (no region can have more: the iteration ends where it would from L/2)
        self.r0 = min(0.5 * min(field.lx, field.ly),
                      hill_radius(field.g, box_mass, omega, self.q))

    def window(self, i, j, radius):
        f = self.f
        wx = min((f.nx - 1) // 2, math.ceil(radius / f.dx))
        wy = min((f.ny - 1) // 2, math.ceil(radius / f.dy))
        ii = i + np.arange(-wx, wx + 1)
        strip = np.floor_divide(ii, f.nx)
        rows = ii - strip * f.nx
        cols = (j + np.arange(-wy, wy + 1)[None, :] + strip[:, None] * self.s) % f.ny
        xs = (f.x_c[rows] + strip * f.lx)[:, None] * np.ones((1, 2 * wy + 1))
        y0 = self.y_c[j]
        ys = y0 + np.remainder(self.y_c[cols] - strip[:, None] * self.d - y0 + 0.5 * f.ly,
                               f.ly) - 0.5 * f.ly
        return rows[:, None] * np.ones_like(cols), cols, xs, ys, (wx, wy)

    def region(self, i, j, sigma, taken, params):
        """(rows, cols, x, y, level) of the region of the peak (i, j): the contour flood fill
        in the window, truncated at the Hill radius (iterated down), at the first of the
        polar detector's levels that gives min_cells cells (or the last:
        :func:`~gridisc.analysis.fragments.grown_region`); ``level`` as a fraction of the
        peak."""
        out, level = grown_region(lambda lv: self._region_at(lv, i, j, sigma, taken),
                                  sigma[i, j], self.med[i], params)
        return (*out, level)

    def _region_at(self, level, i, j, sigma, taken):
        """(rows, cols, x, y) of the region of the peak (i, j) down to ``level``."""
        f = self.f
        xp, yp = f.x_c[i], self.y_c[j]
        radius = self.r0
        prev = None
        for _ in range(30):
            rows, cols, xs, ys, seed = self.window(i, j, radius)
            s = sigma[rows, cols]
            d2 = (xs - xp) ** 2 + (ys - yp) ** 2
            allowed = ((s >= np.maximum(level, self.med[rows])) & (d2 <= radius * radius)
                       & ~taken[rows, cols])
            allowed[seed] = True
            labels, _ = ndimage.label(allowed, structure=_EIGHT)   # 8-connected parts
            reg = labels == labels[seed]
            out = rows[reg], cols[reg], xs[reg], ys[reg]
            m_i = sigma[out[0], out[1]] * (f.dx * f.dy)
            m = float(m_i.sum())
            r_hill = hill_radius(f.g, m, self.omega, self.q)
            key = (len(m_i), m)
            if r_hill >= radius or key == prev:
                return out
            prev, radius = key, r_hill
        return out


def _energies(rows, cols, xs, ys, i, j, sigma, vx, vy, e, field, t, psi0, geo,
              params) -> SheetClump:
    da = field.dx * field.dy
    m = sigma[rows, cols] * da
    mass = float(m.sum())
    xc, yc = float(m @ xs) / mass, float(m @ ys) / mass
    wx, wy = vx[rows, cols], vy[rows, cols]
    ux, uy = float(m @ wx) / mass, float(m @ wy) / mass
    e_kin = 0.5 * float(m @ ((wx - ux) ** 2 + (wy - uy) ** 2))
    e_th = float(np.sum(e[rows, cols])) * da
    reg = np.zeros(sigma.shape)
    reg[rows, cols] = sigma[rows, cols]
    e_grav = region_energy(field, reg, t, psi0)
    ratio = (e_kin + e_th) / abs(e_grav) if e_grav < 0 else math.inf
    # the centre back into the box: an image point (X, Y) beyond x = +-Lx/2 is (X -+ Lx, Y +- D)
    k = math.floor((xc + 0.5 * field.lx) / field.lx)
    xc, yc = xc - k * field.lx, (yc + k * geo.d) % field.ly
    return SheetClump(x=xc, y=yc, mass=mass, peak_sigma=float(sigma[i, j]),
                      energy_ratio=float(ratio),
                      bound=bool(ratio < 1.0 and len(m) >= params.min_cells),
                      n_cells=len(m), hill_radius=hill_radius(field.g, mass, geo.omega,
                                                                   geo.q),
                      e_kin=e_kin, e_th=e_th, e_grav=e_grav,
                      size=math.sqrt(len(m) * da / math.pi), vx=ux, vy=uy, i_peak=int(i),
                      j_peak=int(j))


class SheetTracker(FragmentTracker):
    """:class:`~gridisc.analysis.fragments.FragmentTracker` on the sheet: a track is
    predicted at (x, y - S x dt) (carried by the background shear; its own motion is not
    predicted), a clump's distance from it is the nearest over its shearing images
    (x + k Lx, y - k D(t) + n Ly), and ``bound_orbits`` counts orbits 2 pi / Omega. State
    JSON-able as the polar tracker's (:meth:`to_json`; :meth:`from_json` takes the sheet)."""

    def __init__(self, params: DetectorParams, lx: float, ly: float, shear: float,
                 omega: float):
        super().__init__(params)
        self.lx, self.ly, self.shear, self.omega = lx, ly, shear, omega
        self._d_img = 0.0

    def update(self, t: float, clumps, gm: float = 1.0, omega_frame: float = 0.0) -> None:
        """One look at time ``t`` (``gm``, ``omega_frame``: unused on the sheet)."""
        self._d_img = (self.shear * self.lx * float(t)) % self.ly
        super().update(t, [c.to_dict() if isinstance(c, SheetClump) else c for c in clumps],
                       gm, omega_frame)

    def _predicted(self, tr, dt, gm, omega_frame):
        return tr["x"], (tr["y"] - self.shear * tr["x"] * dt) % self.ly

    def _offset(self, at, c):
        x, y = at
        best = math.inf
        for k in (-1, 0, 1):
            dy = math.remainder(c["y"] - k * self._d_img - y, self.ly)
            best = min(best, math.hypot(c["x"] + k * self.lx - x, dy))
        return best

    def _orbit(self, c, gm):
        return 2.0 * math.pi / self.omega

    @classmethod
    def from_json(cls, d, params: DetectorParams = _DEFAULTS, lx: float = 1.0,
                  ly: float = 1.0, shear: float = 1.5, omega: float = 1.0) -> SheetTracker:
        tr = cls(params, lx, ly, shear, omega)
        d = d or {}
        tr.tracks = [dict(x) for x in d.get("tracks", [])]
        tr.next_id = int(d.get("next_id", 0))
        tr.t_last = d.get("t_last")
        return tr


# -- the scene's looks and verdict (problems/sheet.py) --------------------------------------

def look(sol, params, memo, field, dt_look: float) -> None:
    """The detector on this state and the tracker's update, in the memo (``tracker``,
    ``candidates``, ``bound_seen``); asks the run to stop once a fragment is confirmed
    (``stop_on_fragment``). ``dt_look``: the code time between two looks (the tracking
    check's interval)."""
    from gridisc.analysis.fragmentation import detector_params, look_interval
    det = detector_params(params)
    dt_look = look_interval(memo, sol.t, dt_look)        # what the tracker had to bridge
    omega = sol.config.grid.omega_sheet
    clumps = find_sheet_clumps(sol.sigma, sol.vr, sol.vphi, sol.p / (sol.gamma - 1.0), field,
                               sol.t, omega, det)
    tracker = SheetTracker.from_json(memo.get("tracker"), det, field.lx, field.ly,
                                     field.shear, omega)
    memo["candidates"] = [c.to_dict() for c in clumps]
    tracker.update(sol.t, memo["candidates"])
    memo["tracker"] = tracker.to_json()
    # can the tracker follow them? It predicts the shear's motion only: a bound clump's own
    # bulk velocity (vx, vy') carries it |w_c| dt_look off the prediction, which must stay
    # within the tracker's reach, match_radius max(R_H, size)
    drift = [math.hypot(c.vx, c.vy) * dt_look /
             (det.match_radius * max(c.hill_radius, c.size)) for c in clumps if c.bound]
    if drift:
        seen = memo.setdefault("bound_seen", {"looks": 0, "drift_over_reach": 0.0})
        seen["looks"] += 1
        seen["drift_over_reach"] = max(seen["drift_over_reach"], max(drift))
    if params.stop_on_fragment and tracker.confirmed() and "stop" not in memo:
        memo["stop"] = f"a fragment was confirmed at t={sol.t:.6g} (stop_on_fragment=true)"


def verdict(sol, params, memo, looks_per_orbit: float) -> dict:
    """The fragmentation scene's fragment keys for the sheet: ``fragmented`` (a confirmed
    fragment, or a collapse (run.dt_floor) with a bound candidate at the last look, as the
    polar verdict), ``t_fragment`` (the earliest confirmed fragment's t_first_bound, or the
    collapse's time), ``t_fragment_orbits``, ``clumps`` (the confirmed fragments, or the
    bound candidates of the collapse), ``n_clumps``, ``collapsed`` and ``tracking_resolved``
    (None: no bound candidate seen; else whether every bound candidate's drift off the shear
    prediction between looks stayed within the tracker's reach, with a note saying how many
    looks per orbit would do when it did not)."""
    from gridisc.analysis.fragmentation import (detector_params, fragment_outcome,
                                                track_verdict, tracking_note)
    omega = sol.config.grid.omega_sheet
    tracker = SheetTracker.from_json(memo.get("tracker"), detector_params(params),
                                     omega=omega)
    fragmented, t_frag, clumps, collapsed = fragment_outcome(tracker, memo, sol.t)
    orbit = 2.0 * math.pi / omega
    out = {"fragmented": fragmented, "t_fragment": t_frag,
           "t_fragment_orbits": None if t_frag is None else t_frag / orbit,
           "clumps": clumps, "n_clumps": len(clumps), "collapsed": collapsed,
           **track_verdict(tracker, fragmented, collapsed, sol.t)}
    seen = memo.get("bound_seen")
    if not seen:
        out["tracking_resolved"] = None
        return out
    x = float(seen["drift_over_reach"])
    out.update({"bound_candidate_looks": int(seen["looks"]), "drift_over_reach": x,
                "tracking_resolved": bool(x <= 1.0)})
    if x > 1.0:
        need = math.ceil(looks_per_orbit * x)
        gap = (f"their own motion carried them up to {x:.2g} times the tracker's reach "
               f"between looks")
        out["tracking_note"] = tracking_note(seen["looks"], gap, need, fragmented)
    return out
