"""Fragment detection in a 2D polar disc: candidates, their regions, energies, and a tracker.

Algorithm (docs/fragmentation.md, "Fragment detection", gives every threshold's reason):

1. Candidates: cells that are local maxima of Sigma over their 3x3 neighbourhood (periodic in
   phi, not across the radial edges) with Sigma > ``threshold`` med_phi(Sigma), the azimuthal
   MEDIAN of their own ring, taken from the highest peak down. The median, not the mean: a
   ring that breaks up into clumps raises its own mean (eight clumps of 3e-3 M_star on one
   ring lifted it until no peak stood 10 times above it) but not its median, while fewer
   than half of its cells are in clumps. Local maxima between ``bound_threshold`` and
   ``threshold`` times the median are candidates too, but are kept only if bound: an
   extended cold clump has a low peak contrast (7, say) and is still a fragment, while a
   warm spiral arm or an unbound overdensity of that contrast is not reported at all.
2. Region: the cells connected to the peak (8-neighbour flood fill, periodic in phi) with
   Sigma >= max(``contour`` Sigma_peak, med_phi(Sigma) of their ring), not already in a
   higher clump's region, and within a distance R of the peak; where that holds fewer than
   ``min_cells`` cells (a centrally condensed clump), down to contour^2 Sigma_peak,
   contour^3 Sigma_peak, ... until it holds min_cells (:func:`region_levels`). R is the Hill radius
   R_H = r_c (M_c / (3 M_star))^(1/3), found by iterating R <- R_H(M(R)) down from an upper
   bound (R_0 = r_peak / 2); M(R) grows with R, so the iteration decreases monotonically.
3. Energies of the region's cells (masses m_i = Sigma_i dA_i with the TRUE cell areas
   dA = (r_f[i+1]^2 - r_f[i]^2)/2 dphi; the solver's FFT quadrature Sigma r_c^2 du dphi differs
   from it by O(du^2), below 1e-4 relative at du = 0.02):

       E_kin  = sum_i 1/2 m_i |w_i - w_c|^2,   w_i = (v_r, v_phi,inertial - sqrt(GM/r_i)) in
                Cartesian components (the local Keplerian flow, i.e. the shear, removed),
                w_c the mass-weighted mean of w_i;
       E_th   = sum_i e_i dA_i                 (e: internal energy per unit area);
       E_grav = -1/2 sum_i sum_{j != i} G m_i m_j / sqrt(|x_i - x_j|^2 + eps_hat^2 r_i^2)
                (the solver's Plummer kernel, softening at the field point, self pair excluded).

   ``energy_ratio = (E_kin + E_th) / |E_grav|``; the clump is bound if it is < 1 (E_tot < 0)
   and it has at least ``min_cells`` cells.
4. :class:`FragmentTracker` follows clumps across outputs (matched within ``match_radius``
   Hill radii of their Keplerian-predicted position) and confirms one once it has stayed bound
   for ``bound_orbits`` local orbits 2 pi / Omega_K(r).

Python use (no matplotlib needed)::

    import gridisc
    from gridisc.analysis.fragments import find_clumps_in_snapshot, DetectorParams
    clumps = find_clumps_in_snapshot(gridisc.load("runs/frag/snapshots/snap_00040.h5"),
                                     DetectorParams(threshold=10))
    for c in clumps:
        print(c.r, c.phi, c.mass, c.energy_ratio, c.bound)
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from gridisc.errors import ConfigError
from gridisc.physics.point_mass import circular_velocity

G = 1.0      # code units (G = M_star = r0 = 1)


@dataclasses.dataclass(frozen=True)
class DetectorParams:
    """Thresholds of the detector (each one's reason in docs/fragmentation.md)."""
    threshold: float = 10.0     # candidate: local max of Sigma above threshold * med_phi(Sigma)
    contour: float = 0.5        # region grows down to contour * peak (or the ring median if higher)
    min_cells: int = 4          # fewer cells: unresolved, not a fragment
    bound_orbits: float = 1.0   # bound this many local orbits (2 pi / Omega_K(r)) to confirm
    match_radius: float = 2.0   # in Hill radii: same clump at the next output if within this
    bound_threshold: float = 5.0   # weaker local maxima (above this * median) kept if bound

    def __post_init__(self):
        if not self.threshold > 1:
            raise ConfigError(f"fragments threshold={self.threshold} must be > 1 (a clump is "
                              f"denser than its ring median)")
        if not 1 < self.bound_threshold <= self.threshold:
            raise ConfigError(f"fragments bound_threshold={self.bound_threshold} must be > 1 "
                              f"and <= threshold={self.threshold}")
        if not 0 < self.contour < 1:
            raise ConfigError(f"fragments contour={self.contour} must be in (0, 1)")
        if self.min_cells < 1:
            raise ConfigError(f"fragments min_cells={self.min_cells} must be >= 1")
        if not self.bound_orbits >= 0:
            raise ConfigError(f"fragments bound_orbits={self.bound_orbits} must be >= 0")
        if not self.match_radius > 0:
            raise ConfigError(f"fragments match_radius={self.match_radius} must be > 0")


@dataclasses.dataclass
class Clump:
    """One candidate with its energies (code units)."""
    r: float                    # mass-weighted centre
    phi: float
    mass: float                 # sum of Sigma dA over the region (true areas)
    peak_sigma: float
    energy_ratio: float         # (E_kin + E_th) / |E_grav|; bound if < 1
    bound: bool
    n_cells: int
    hill_radius: float          # r (m / (3 M_star))^(1/3)
    e_kin: float = 0.0
    e_th: float = 0.0
    e_grav: float = 0.0
    size: float = 0.0           # sqrt(region area / pi)
    i_peak: int = -1            # indices of the peak cell (active cells)
    j_peak: int = -1
    contour_used: float = 0.5   # the region's level / peak (region_levels: below contour
                                # for a condensed clump)

    def to_dict(self) -> dict:
        return plain_dict(self)


def plain_dict(clump) -> dict:
    """A clump dataclass as a dict of plain bools, ints and floats (JSON, the memo)."""
    d = dataclasses.asdict(clump)
    return {k: (bool(v) if isinstance(v, (bool, np.bool_)) else
                int(v) if isinstance(v, (int, np.integer)) else float(v))
            for k, v in d.items()}


def _local_maxima(sigma: np.ndarray) -> np.ndarray:
    """Mask of cells >= all 8 neighbours (phi periodic; beyond the radial edges: -inf)."""
    pad = np.full((sigma.shape[0] + 2, sigma.shape[1]), -np.inf)
    pad[1:-1] = sigma
    is_max = np.ones(sigma.shape, dtype=bool)
    for di in (-1, 0, 1):
        rows = pad[1 + di:pad.shape[0] - 1 + di]
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            is_max &= sigma >= (np.roll(rows, -dj, axis=1) if dj else rows)
    return is_max


def _flood(allowed: np.ndarray, seed: tuple[int, int], wrap: bool) -> np.ndarray:
    """Cells of ``allowed`` 8-connected to ``seed`` (iterated dilation; periodic in the second
    axis if ``wrap``, i.e. when the window is the whole ring)."""
    reg = np.zeros_like(allowed)
    reg[seed] = True
    while True:
        g = reg.copy()
        g[1:] |= reg[:-1]
        g[:-1] |= reg[1:]
        h = g.copy()
        h[:, 1:] |= g[:, :-1]
        h[:, :-1] |= g[:, 1:]
        if wrap:
            h[:, 0] |= g[:, -1]
            h[:, -1] |= g[:, 0]
        h &= allowed
        if np.array_equal(h, reg):
            return reg
        reg = h


def _pair_energy(x, y, m, soft2) -> float:
    """-1/2 sum_i sum_{j != i} G m_i m_j / sqrt(d_ij^2 + soft2_i), in row blocks."""
    n = len(m)
    total = 0.0
    block = max(1, 4_000_000 // max(n, 1))
    for a in range(0, n, block):
        b = min(n, a + block)
        d2 = (x[a:b, None] - x[None, :]) ** 2 + (y[a:b, None] - y[None, :]) ** 2
        d2 += soft2[a:b, None]
        d2[np.arange(b - a), np.arange(a, b)] = np.inf      # the self pair
        inv = 1.0 / np.sqrt(d2)
        total += float(m[a:b] @ (inv @ m))
    return -0.5 * G * total


def find_clumps(r_c, phi_c, r_f, sigma, vr_c, vphi_c, e, gamma, gm, eps_hat,
                params: DetectorParams = DetectorParams(), omega_frame=0.0,
                smoothing=0.0) -> list[Clump]:
    """All candidates with their energies, highest peak first.

    Arrays are the ACTIVE cells, cell-centred, shape (nr, nphi): ``sigma``, ``e`` (internal
    energy per area), ``vr_c`` and ``vphi_c`` (vphi in the grid frame; ``omega_frame`` makes
    it inertial, vphi + omega_frame r); ``r_c`` (nr,), ``phi_c`` (nphi,), ``r_f`` (nr + 1,)
    faces for the areas dA = (r_f[i+1]^2 - r_f[i]^2)/2 dphi. ``eps_hat``: the solver's
    Plummer softening eps = eps_hat r at the field point. ``gamma`` is checked only (e is
    already an energy). ``smoothing``: the star's point_mass.smoothing, whose circular speed
    is the background flow a clump's kinetic energy is measured against. See the module
    docstring for the formulas.
    """
    sigma = np.asarray(sigma, dtype=np.float64)
    nr, nphi = sigma.shape
    r_c, phi_c, r_f = (np.asarray(a, dtype=np.float64) for a in (r_c, phi_c, r_f))
    if r_c.shape != (nr,) or phi_c.shape != (nphi,) or r_f.shape != (nr + 1,):
        raise ValueError(f"find_clumps: r_c {r_c.shape}, phi_c {phi_c.shape}, r_f {r_f.shape} "
                         f"do not fit sigma {sigma.shape}")
    if not (gm > 0 and gamma > 1 and eps_hat >= 0):
        raise ConfigError(f"find_clumps needs gm > 0, gamma > 1, eps_hat >= 0 (got {gm}, "
                          f"{gamma}, {eps_hat})")
    if nphi < 3:
        return []
    dphi = 2.0 * math.pi / nphi
    area = 0.5 * (r_f[1:] ** 2 - r_f[:-1] ** 2) * dphi            # (nr,)
    ring = np.median(sigma, axis=1)                 # robust to the ring's own clumps
    cand = _local_maxima(sigma) & (sigma > params.bound_threshold * ring[:, None])
    ci, cj = np.nonzero(cand)
    order = np.argsort(-sigma[ci, cj], kind="stable")
    taken = np.zeros(sigma.shape, dtype=bool)
    cosp, sinp = np.cos(phi_c), np.sin(phi_c)
    clumps = []
    for k in order:
        i, j = int(ci[k]), int(cj[k])
        if taken[i, j]:
            continue
        ii, jj, level = _region(i, j, sigma, ring, taken, r_c, phi_c, area, gm, params)
        taken[ii, jj] = True
        c = _energies(ii, jj, i, j, sigma, vr_c, vphi_c, e, r_c, area, cosp, sinp,
                      gm, smoothing, eps_hat, omega_frame, params)
        c.contour_used = level
        if c.bound or sigma[i, j] > params.threshold * ring[i]:
            clumps.append(c)
    return clumps


def region_levels(peak: float, floor: float, params: DetectorParams):
    """The Sigma levels a clump's region is grown down to, in turn (both detectors): first
    ``contour`` x ``peak``; while the region at a level holds fewer than ``min_cells`` cells,
    the next level is ``contour`` times lower, down to ``floor`` (the median of the peak's
    own ring or row, below which no region goes). A centrally condensed clump (a collapsing
    one: Sigma ~ 1/(1 + d/a) with a below a cell) has fewer than ``min_cells`` cells above
    half its peak however massive it is, so it could never be bound, and a bound clump that
    collapsed lost its track; its envelope, min_cells cells or more, is judged instead.
    Before 2026-12-25 the region stopped at contour x peak (docs/fragmentation.md)."""
    level = params.contour * peak
    while True:
        yield level
        if level <= floor:
            return
        level = max(params.contour * level, floor)


def grown_region(region_at, peak: float, floor: float, params: DetectorParams):
    """(region, level / peak): ``region_at(level)`` (a tuple whose first item indexes the
    region's cells) at the first of :func:`region_levels` that gives ``min_cells`` cells, or
    at the last level (both detectors)."""
    for level in region_levels(peak, floor, params):
        region = region_at(level)
        if len(region[0]) >= params.min_cells:
            break
    return region, float(level / peak)


def _region(i, j, sigma, ring, taken, r_c, phi_c, area, gm, params):
    """(ii, jj, level) of the region of the peak (i, j): the contour flood fill, truncated at
    the Hill radius (iterated), grown as :func:`grown_region` says; ``level`` as a fraction
    of the peak."""
    (ii, jj), level = grown_region(
        lambda lv: _region_at(lv, i, j, sigma, ring, taken, r_c, phi_c, area, gm),
        sigma[i, j], ring[i], params)
    return ii, jj, level


def _region_at(level, i, j, sigma, ring, taken, r_c, phi_c, area, gm):
    """(ii, jj) index arrays of the region of the peak (i, j) down to ``level``: the flood
    fill, truncated at the Hill radius (iterated)."""
    nphi = sigma.shape[1]
    dphi = 2.0 * math.pi / nphi
    rp, pp = r_c[i], phi_c[j]
    R = 0.5 * rp
    prev = None
    for _ in range(30):
        # the window: rows with |r - rp| <= R, columns within R / (r dphi) cells
        i_lo = int(np.searchsorted(r_c, rp - R, side="left"))
        i_hi = int(np.searchsorted(r_c, rp + R, side="right"))
        rmin_w = max(r_c[i_lo], 1e-300)
        half = min((nphi - 1) // 2, int(math.ceil(R / (rmin_w * dphi))) + 1)
        wrap = 2 * half + 1 == nphi        # the window is the whole ring
        cols = (j + np.arange(-half, half + 1)) % nphi
        rows = np.arange(i_lo, i_hi)
        s = sigma[rows][:, cols]
        rr = r_c[rows][:, None]
        pw = phi_c[cols][None, :]
        d2 = rr * rr + rp * rp - 2.0 * rr * rp * np.cos(pw - pp)
        allowed = ((s >= np.maximum(level, ring[rows][:, None])) & (d2 <= R * R)
                   & ~taken[rows][:, cols])
        allowed[i - i_lo, half] = True
        reg = _flood(allowed, (i - i_lo, half), wrap)
        a, b = np.nonzero(reg)
        ii, jj = rows[a], cols[b]
        m_i = sigma[ii, jj] * area[ii]
        m = float(m_i.sum())
        x = float((m_i * r_c[ii] * np.cos(phi_c[jj])).sum()) / m
        y = float((m_i * r_c[ii] * np.sin(phi_c[jj])).sum()) / m
        r_hill = math.hypot(x, y) * (m / (3.0 * gm)) ** (1.0 / 3.0)
        key = (len(ii), m)
        if r_hill >= R or key == prev:
            return ii, jj
        prev, R = key, r_hill
    return ii, jj


def _energies(ii, jj, i, j, sigma, vr_c, vphi_c, e, r_c, area, cosp, sinp, gm, smoothing,
              eps_hat, omega_frame, params) -> Clump:
    r = r_c[ii]
    c, s = cosp[jj], sinp[jj]
    m = sigma[ii, jj] * area[ii]
    mass = float(m.sum())
    x, y = r * c, r * s
    xc, yc = float(m @ x) / mass, float(m @ y) / mass
    rc = math.hypot(xc, yc)
    wr = vr_c[ii, jj]
    wp = vphi_c[ii, jj] + omega_frame * r - circular_velocity(r, gm, smoothing)
    wx, wy = wr * c - wp * s, wr * s + wp * c
    wx = wx - float(m @ wx) / mass
    wy = wy - float(m @ wy) / mass
    e_kin = 0.5 * float(m @ (wx * wx + wy * wy))
    e_th = float(e[ii, jj] @ area[ii])
    e_grav = _pair_energy(x, y, m, (eps_hat * r) ** 2) if len(m) > 1 else 0.0
    ratio = (e_kin + e_th) / abs(e_grav) if e_grav < 0 else math.inf
    return Clump(r=rc, phi=math.atan2(yc, xc) % (2 * math.pi), mass=mass,
                 peak_sigma=float(sigma[i, j]), energy_ratio=float(ratio),
                 bound=bool(ratio < 1.0 and len(m) >= params.min_cells), n_cells=int(len(m)),
                 hill_radius=rc * (mass / (3.0 * gm)) ** (1.0 / 3.0), e_kin=e_kin, e_th=e_th,
                 e_grav=e_grav, size=math.sqrt(float(area[ii].sum()) / math.pi),
                 i_peak=int(i), j_peak=int(j))


def _cfg(snap, section: str, key: str) -> Any:
    try:
        return snap.config[section][key]["value"]
    except (KeyError, TypeError):
        return None


def snapshot_arrays(snap) -> dict[str, Any]:
    """The cell-centred arrays and constants find_clumps needs, from a gridisc snapshot."""
    g = snap.grid
    nr = len(g["r_centres"])
    vr = np.asarray(snap.fields["vr"], dtype=np.float64)
    if snap.centring.get("vr") == "r_face":
        vr_c = np.empty_like(vr)
        vr_c[:-1] = 0.5 * (vr[:-1] + vr[1:])
        vr_c[-1] = vr[-1]          # the outer face is not saved: one-sided at the last cell
    else:
        vr_c = vr
    vphi = np.asarray(snap.fields["vphi"], dtype=np.float64)
    vphi_c = 0.5 * (vphi + np.roll(vphi, -1, axis=1)) \
        if snap.centring.get("vphi") == "phi_face" else vphi
    gm = _cfg(snap, "point_mass", "gm")
    if gm is None:
        raise ConfigError(f"{snap.path}: no point_mass.gm in the snapshot's config; fragment "
                          f"detection needs the star's G M")
    gamma = _cfg(snap, "eos", "gamma")
    if gamma is None:
        raise ConfigError(f"{snap.path}: no eos.gamma in the snapshot's config")
    eps_hat = snap.attrs.get("self_gravity_eps")
    if eps_hat is None:
        eps_h, h = _cfg(snap, "self_gravity", "eps_h"), _cfg(snap, "self_gravity", "h")
        if eps_h is None or h is None:
            raise ConfigError(f"{snap.path}: no self_gravity_eps attribute and no "
                              f"self_gravity.eps_h, h in the config: the run has no "
                              f"self-gravity, so its clumps' binding energy is undefined")
        eps_hat = eps_h * h
    assert vr_c.shape[0] == nr
    return dict(r_c=g["r_centres"], phi_c=g["phi_centres"], r_f=g["r_faces"],
                sigma=snap.fields["sigma"], vr_c=vr_c, vphi_c=vphi_c, e=snap.fields["e"],
                gamma=float(gamma), gm=float(gm), eps_hat=float(eps_hat),
                omega_frame=float(g.get("omega_frame", 0.0) or 0.0),
                smoothing=float(_cfg(snap, "point_mass", "smoothing") or 0.0))


def find_clumps_in_snapshot(snap, params: DetectorParams = DetectorParams()) -> list[Clump]:
    """:func:`find_clumps` on a ``gridisc.load(...)`` snapshot (a 1D snapshot has none)."""
    if "vphi" not in snap.fields or snap.fields["sigma"].shape[1] < 3:
        return []
    a = snapshot_arrays(snap)
    return find_clumps(params=params, **a)



class FragmentTracker:
    """Follows candidates across outputs; its state is JSON-able (it lives in the scene memo).

    Only bound candidates are tracked (an unbound one would only reset its streak), which
    keeps the state small when spiral arms throw up hundreds of candidates.
    Each output, :meth:`update` matches the new clumps to the tracks of the previous output:
    a track's position is advanced on its Keplerian orbit (phi += (Omega_K(r) - omega_frame)
    dt) and a clump within ``match_radius`` Hill radii (the larger of the two; at least its
    region's size) is the same clump (greedy, nearest pair first). A track is *bound since*
    the first output of its current unbroken run of bound outputs; it is *confirmed* once
    t - t_first_bound >= ``bound_orbits`` 2 pi / Omega_K(r). A confirmed track stays in the
    record if it is later lost (``alive`` false); an unconfirmed lost track is dropped.
    :attr:`first_fragment_time` is the t_first_bound of the earliest confirmed fragment (when
    it became bound for good), and ``t_confirmed`` says when that was known.
    """

    def __init__(self, params: DetectorParams = DetectorParams()):
        self.params = params
        self.tracks: list[dict] = []
        self.next_id = 0
        self.t_last: float | None = None

    def update(self, t: float, clumps, gm: float, omega_frame: float = 0.0) -> None:
        t = float(t)
        new = [c.to_dict() if isinstance(c, Clump) else dict(c) for c in clumps]
        new = [c for c in new if c["bound"]]      # an unbound candidate breaks no streak
        live = [k for k, tr in enumerate(self.tracks) if tr["alive"]]
        pairs = []
        for k in live:
            tr = self.tracks[k]
            at = self._predicted(tr, t - tr["t_last"], gm, omega_frame)
            for n, c in enumerate(new):
                d = self._offset(at, c)
                reach = self.params.match_radius * max(tr["hill_radius"], c["hill_radius"],
                                                       _size(tr), _size(c))
                if d <= reach:
                    pairs.append((d, k, n))
        used_t, used_c = set(), set()
        for d, k, n in sorted(pairs):
            if k in used_t or n in used_c:
                continue
            used_t.add(k)
            used_c.add(n)
            self._advance(self.tracks[k], new[n], t, gm)
        for k in live:
            if k not in used_t:
                self.tracks[k]["alive"] = False
        for n, c in enumerate(new):
            if n not in used_c:
                tr = {"id": self.next_id, "t_first_seen": t, "t_first_bound": None,
                      "confirmed": False, "t_confirmed": None, "alive": True, "n_outputs": 0}
                self.next_id += 1
                self._advance(tr, c, t, gm)
                self.tracks.append(tr)
        self.tracks = [tr for tr in self.tracks if tr["alive"] or tr["confirmed"]]
        self.t_last = t

    def _advance(self, tr: dict, c: dict, t: float, gm: float) -> None:
        tr.update(c)
        tr["t_last"] = t
        tr["alive"] = True
        tr["n_outputs"] += 1
        if c["bound"]:
            if tr["t_first_bound"] is None:
                tr["t_first_bound"] = t
            orbit = self._orbit(c, gm)
            if (not tr["confirmed"] and
                    t - tr["t_first_bound"] >= self.params.bound_orbits * orbit * (1 - 1e-12)):
                tr["confirmed"], tr["t_confirmed"] = True, t
        elif not tr["confirmed"]:
            tr["t_first_bound"] = None

    # the geometry, apart for a tracker on another grid (the shearing sheet's,
    # gridisc.analysis.sheet_fragments.SheetTracker)
    def _predicted(self, tr: dict, dt: float, gm: float, omega_frame: float):
        """Where the track's clump should be dt later: (x, y), advanced on its Keplerian orbit
        phi += (Omega_K(r) - omega_frame) dt."""
        phi = tr["phi"] + (math.sqrt(gm / tr["r"] ** 3) - omega_frame) * dt
        return tr["r"] * math.cos(phi), tr["r"] * math.sin(phi)

    def _offset(self, at, c: dict) -> float:
        """The distance of clump ``c`` from the predicted place ``at``."""
        x, y = at
        return math.hypot(c["r"] * math.cos(c["phi"]) - x, c["r"] * math.sin(c["phi"]) - y)

    def _orbit(self, c: dict, gm: float) -> float:
        """The local orbit 2 pi / Omega_K(r) at the clump (the unit of bound_orbits)."""
        return 2.0 * math.pi / math.sqrt(gm / c["r"] ** 3)

    def confirmed(self) -> list[dict]:
        """The confirmed fragments (their last clump's values, id, t_first_bound,
        t_confirmed, alive), in order of confirmation."""
        out = [dict(tr) for tr in self.tracks if tr["confirmed"]]
        return sorted(out, key=lambda d: (d["t_confirmed"], d["id"]))

    @property
    def first_fragment_time(self) -> float | None:
        c = self.confirmed()
        return min(d["t_first_bound"] for d in c) if c else None

    def to_json(self) -> dict:
        return {"tracks": [dict(tr) for tr in self.tracks], "next_id": self.next_id,
                "t_last": self.t_last}

    @classmethod
    def from_json(cls, d: dict | None, params: DetectorParams = DetectorParams()
                  ) -> "FragmentTracker":
        tr = cls(params)
        d = d or {}
        tr.tracks = [dict(x) for x in d.get("tracks", [])]
        tr.next_id = int(d.get("next_id", 0))
        tr.t_last = d.get("t_last")
        return tr


def _size(c: dict) -> float:
    """A clump's region size (the radius of a disc of its area), the matching floor for clumps
    whose Hill radius is below the grid's resolution."""
    return float(c.get("size", 0.0))
