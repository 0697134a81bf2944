"""Reference 1D Godunov solver: MUSCL-Hancock with the HLLC flux, planar or cylindrical-radial.

Equations (gas surface density Sigma, written ``rho``; per unit area in cylindrical geometry):

    planar:       d_t U + d_x F = 0,  U = (rho, rho u, E),  F = (rho u, rho u^2 + p, (E + p) u)
    cylindrical:  d_t U + (1/r) d_r (r F) = S,  U = (rho, rho u, E, rho r vphi),
                  F = (rho u, rho u^2 + p, (E + p) u, rho u r vphi),
                  S = (0, p/r + rho vphi^2/r - rho GM/r^2, rho u (vphi^2/r - GM/r^2), 0)

with E = p/(gamma-1) + rho u^2/2 in both geometries: in cylindrical geometry E excludes the
azimuthal kinetic energy rho vphi^2/2 (carried by the angular momentum instead), so the
centrifugal force does work u rho vphi^2/r on E. The gravity terms are present only when ``gm``
is given (``gm=None``: none). See docs/reference_solvers.md for the discretisation.

Typical use::

    s = HLLCSolver(np.linspace(0, 1, 401), gamma=1.4)
    s.set_state(rho, u, p)
    s.advance(0.2)
    out = s.primitives()
"""

import math

import numpy as np

from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.reference import hllc_kernels as hk

_GEOMETRIES = ("planar", "cylindrical")
_LIMITERS = {"minmod": hk.MINMOD, "vanleer": hk.VANLEER, "mc": hk.MC}
_BOUNDARIES = {"outflow": hk.OUTFLOW, "reflecting": hk.REFLECTING, "open": hk.OPEN,
               "fixed": hk.FIXED}


def _choice(name, value, options):
    if value not in options:
        choices = ", ".join(map(repr, options))
        raise ConfigError(f"unknown {name} {value!r}; choose one of {choices}")
    return value


def _positive_float(name, value, upper=math.inf):
    value = float(value)
    if not (math.isfinite(value) and 0.0 < value <= upper):
        raise ConfigError(f"{name} must be finite, > 0 and <= {upper}, got {value!r}")
    return value


class HLLCSolver:
    """Second-order finite-volume Godunov solver (MUSCL-Hancock + HLLC) on a 1D grid.

    Parameters
    ----------
    x_faces : increasing array of nr + 1 face positions (radii in cylindrical geometry, >= 0;
        any spacing, e.g. logarithmic). Cell centres are the face midpoints.
    geometry : "planar" or "cylindrical" (axisymmetric radial; face area r_f, volume
        (r_out^2 - r_in^2)/2 per radian; vphi carried via the angular momentum rho r vphi).
    gamma : ratio of specific heats, > 1.
    limiter : "mc" (default), "vanleer" or "minmod"; applied to the primitive variables.
    cfl : Courant number of :meth:`max_dt`, in (0, 1].
    gm : G M of a point mass at r = 0 (cylindrical only); None for no gravity.
    inner, outer : boundary kinds "outflow", "reflecting", "open" or "fixed".
    ng : ghost cells each side (>= 1; only the first layer enters the update).

    Attributes: ``x_faces``, ``x_c`` (active cells), ``time``, ``nsteps`` and ``n_fallback``, the
    number of cell-steps computed at first order because the second-order reconstruction or
    update was not positive.
    """

    def __init__(self, x_faces, *, geometry="planar", gamma, limiter="mc", cfl=0.5, gm=None,
                 inner="outflow", outer="outflow", ng=2):
        self.geometry = _choice("geometry", geometry, _GEOMETRIES)
        self.limiter = _choice("limiter", limiter, tuple(_LIMITERS))
        self.inner = _choice("inner boundary", inner, tuple(_BOUNDARIES))
        self.outer = _choice("outer boundary", outer, tuple(_BOUNDARIES))
        gamma = float(gamma)
        if not math.isfinite(gamma) or gamma <= 1.0:
            raise ConfigError(f"gamma must be a finite number > 1, got {gamma!r}")
        self.gamma = gamma
        self.cfl = _positive_float("cfl", cfl, 1.0)
        self.cyl = int(self.geometry == "cylindrical")
        if gm is not None:
            if not self.cyl:
                raise ConfigError("gm (point-mass gravity at r = 0) needs geometry='cylindrical'; "
                                  "remove gm for a planar run")
            gm = float(gm)
            if not math.isfinite(gm) or gm < 0.0:
                raise ConfigError(f"gm must be finite and >= 0, got {gm!r}")
        self.gm = gm
        if isinstance(ng, bool) or int(ng) != ng or ng < 1:
            raise ConfigError(f"ng (ghost cells per side) must be an integer >= 1, got {ng!r}")
        ng = int(ng)
        faces = np.array(x_faces, dtype=float)
        if faces.ndim != 1 or faces.size < 2:
            raise ConfigError("x_faces must be a 1D array of at least 2 face positions")
        if not np.all(np.isfinite(faces)) or np.any(np.diff(faces) <= 0.0):
            raise ConfigError("x_faces must be finite and strictly increasing")
        if self.cyl and faces[0] < 0.0:
            raise ConfigError(f"cylindrical radii must be >= 0, got x_faces[0] = {faces[0]!r}")
        nr = faces.size - 1
        if nr < ng:
            raise ConfigError(f"need at least ng = {ng} active cells, got {nr}")
        self.nr, self.ng = nr, ng
        self.nvar = 3 + self.cyl
        self.x_faces = faces
        self.x_c = 0.5 * (faces[1:] + faces[:-1])
        self._build_geometry()
        n, nv = nr + 2 * ng, hk.NVAR  # kernels always carry 4 rows (vphi = 0 in planar runs)
        self._u = np.zeros((nv, n))
        self._u_new = np.zeros((nv, n))
        self._w = np.zeros((nv, n))
        self._w_new = np.zeros((nv, n))
        self._crossing = None              # the state's crossing time, once computed
        self._wh = np.zeros((nv, n))
        self._slopes = np.zeros((nv, n))
        self._wl = np.zeros((nv, n + 1))
        self._wr = np.zeros((nv, n + 1))
        self._flux = np.zeros((nv, n + 1))
        self._first = np.zeros(n, dtype=np.int8)
        self._bad = np.zeros(n, dtype=np.int8)
        self._ghost_in = np.zeros((nv, ng))
        self._ghost_out = np.zeros((nv, ng))
        self._bsum = np.zeros((2, nv))
        self._codes = (_BOUNDARIES[self.inner], _BOUNDARIES[self.outer], _LIMITERS[self.limiter])
        self._has_state = False
        self.time, self.nsteps, self.n_fallback = 0.0, 0, 0

    def _build_geometry(self):
        """Face areas, volumes and spacings over the grid with ghosts (widths mirrored)."""
        nr, ng = self.nr, self.ng
        i0, i1 = ng, ng + nr
        dx = np.diff(self.x_faces)
        dx_all = np.concatenate([dx[:ng][::-1], dx, dx[nr - ng:][::-1]])
        f_all = np.concatenate([[self.x_faces[0] - dx_all[:ng].sum()], dx_all]).cumsum()
        f_all[i0:i1 + 1] = self.x_faces  # exact active faces
        xc = 0.5 * (f_all[1:] + f_all[:-1])
        n = nr + 2 * ng
        self._dx = dx_all
        self._cm = np.ones(n)
        self._cp = np.ones(n)
        self._cm[1:] = dx_all[1:] / (xc[1:] - xc[:-1])
        self._cp[:-1] = dx_all[:-1] / (xc[1:] - xc[:-1])
        self._inv_r = np.zeros(n)
        self._grav = np.zeros(n)
        if self.cyl:
            r_f = f_all
            self._area = r_f.copy()
            self._area_l = r_f * r_f
            vol = 0.5 * (r_f[1:] ** 2 - r_f[:-1] ** 2)
            self._inv_r[i0:i1] = 1.0 / xc[i0:i1]
            if self.gm is not None:  # gm = None: the array stays 0, no gravity term is added
                self._grav[i0:i1] = self.gm / xc[i0:i1] ** 2
        else:  # planar: unit areas, no curvature or gravity terms (inv_r = grav = 0)
            self._area = np.ones(n + 1)
            self._area_l = np.zeros(n + 1)
            vol = dx_all.copy()
        self._vol = vol[i0:i1].copy()
        self._inv_vol = np.zeros(n)
        self._inv_vol[i0:i1] = 1.0 / vol[i0:i1]

    # ------------------------------------------------------------------ state
    def _check_field(self, name, value, positive):
        a = np.array(value, dtype=float)
        if a.shape != (self.nr,):
            raise ConfigError(f"{name} must have shape ({self.nr},) (active cells), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"{name} must be finite")
        if positive and np.any(a <= 0.0):
            raise ConfigError(f"{name} must be > 0 everywhere (min {float(a.min())!r}); "
                              "the HLLC reference solver does not handle vacuum")
        return a

    def _ghost_states(self, side, given, edge):
        if given is None:
            return np.repeat(edge[:, None], self.ng, axis=1)
        if (self.inner if side == "inner" else self.outer) != "fixed":
            raise ConfigError(f"{side}_ghost is only used by a 'fixed' {side} boundary")
        if len(given) != self.nvar:
            names = "rho, u, p, vphi" if self.cyl else "rho, u, p"
            raise ConfigError(f"{side}_ghost must be {self.nvar} values ({names})")
        g = np.zeros((hk.NVAR, self.ng))
        g[: self.nvar] = [np.broadcast_to(np.asarray(q, dtype=float), (self.ng,)) for q in given]
        if not np.all(np.isfinite(g)) or np.any(g[0] <= 0.0) or np.any(g[2] <= 0.0):
            raise ConfigError(f"{side}_ghost must be finite with rho > 0 and p > 0")
        return g

    def set_state(self, rho, u, p, vphi=None, *, inner_ghost=None, outer_ghost=None):
        """Set the active cells from cell-centred primitives; resets time and counters.

        ``vphi`` is required in cylindrical geometry and refused in planar. For a "fixed"
        boundary, ``inner_ghost`` / ``outer_ghost`` = (rho, u, p[, vphi]) (scalars or arrays of
        length ng, ordered by increasing x) give the ghost states held for the whole run; by
        default the fixed ghosts are copies of the initial edge cell.
        """
        rho = self._check_field("rho", rho, True)
        u = self._check_field("u", u, False)
        p = self._check_field("p", p, True)
        if self.cyl and vphi is None:
            raise ConfigError("cylindrical geometry needs vphi in set_state")
        if not self.cyl and vphi is not None:
            raise ConfigError("vphi is only used in cylindrical geometry")
        i0, i1 = self.ng, self.ng + self.nr
        w = self._w
        w[0, i0:i1], w[1, i0:i1], w[2, i0:i1] = rho, u, p
        self._u[0, i0:i1] = rho
        self._u[1, i0:i1] = rho * u
        self._u[2, i0:i1] = p / (self.gamma - 1.0) + 0.5 * rho * u * u
        if self.cyl:
            vphi = self._check_field("vphi", vphi, False)
            w[3, i0:i1] = vphi
            self._u[3, i0:i1] = rho * self.x_c * vphi
        self._ghost_in[:] = self._ghost_states("inner", inner_ghost, w[:, i0])
        self._ghost_out[:] = self._ghost_states("outer", outer_ghost, w[:, i1 - 1])
        self._bsum[:] = 0.0
        self.time, self.nsteps, self.n_fallback = 0.0, 0, 0
        self._has_state = True
        self._crossing = None

    def _require_state(self):
        if not self._has_state:
            raise ConfigError("call set_state before stepping or reading the solver")

    # ------------------------------------------------------------------ stepping
    def max_dt(self):
        """CFL time step cfl * min_i dx_i / (|u_i| + c_i) over active cells."""
        self._require_state()
        return self.cfl * self._crossing_time()

    def _crossing_time(self):
        """min_i dx_i / (|u_i| + c_i) of the current state, computed once per state (set_state,
        set_raw_state and each step forget it), so that ``step(max_dt())`` pays for it once."""
        if self._crossing is None:
            i0, i1 = self.ng, self.ng + self.nr
            self._crossing = hk.min_crossing_time(self._w, self._dx, self.gamma, i0, i1)
        return self._crossing

    def step(self, dt):
        """Advance by one MUSCL-Hancock step of length dt (stable for dt <= max_dt()).

        A dt past the scheme's stability bound, Courant number 1 (max_dt() / cfl: a wave would
        cross a whole cell in the step), is refused with a ConfigError and the state left as
        it was (before 2026-12-25 it was taken, and its result was wrong without a word).

        Positivity: a cell whose reconstructed or half-step face density or pressure is not > 0
        is done at first order (zero slopes, no predictor). If the update still leaves a cell with
        rho <= 0, p <= 0 or a non-finite value, the step is redone from the old state with that
        cell and its two neighbours at first order, until it succeeds; if the offending cells are
        already all first order, PhysicalStateError is raised and the state is left at the start
        of the step. Each cell-step done at first order adds one to ``n_fallback``.
        """
        self._require_state()
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0.0):
            raise ConfigError(f"dt must be finite and > 0, got {dt!r}")
        bound = self._crossing_time()
        if dt > bound * (1.0 + 1e-12):       # (the bound's own rounding is no violation)
            raise ConfigError(f"HLLC step dt={dt!r} at t={float(self.time)!r} is past the "
                              f"stability bound, Courant number 1 ({bound!r}); step with "
                              f"dt <= max_dt() = {float(self.max_dt())!r}")
        self._step(dt)

    def _step(self, dt):
        """:meth:`step` with a dt already checked (``advance``'s: at most max_dt())."""
        ng, nr, cyl, g = self.ng, self.nr, self.cyl, self.gamma
        i0, i1 = ng, ng + nr
        bc_in, bc_out, lim = self._codes
        w, wl, wr, wh, flux = self._w, self._wl, self._wr, self._wh, self._flux
        first = self._first
        hk.fill_ghosts(self._ghost_in, self._ghost_out, bc_in, bc_out, ng, i0, i1, w)
        first[:] = 0
        while True:
            n_first = hk.reconstruct_predict(w, self._dx, self._cm, self._cp, self._inv_r,
                                             self._grav, first, g, dt, lim, i0, i1,
                                             self._slopes, wl, wr, wh)
            hk.fill_boundary_faces(w, bc_in, bc_out, i0, i1, wl, wr)
            hk.compute_hllc_fluxes(wl, wr, g, i0, i1 + 1, flux)
            n_bad = hk.update_conserved(self._u, flux, wh, self._area, self._area_l, self._inv_vol,
                                        self._inv_r, self._grav, g, dt, cyl, i0, i1,
                                        self._u_new, self._w_new, self._bad)
            if n_bad == 0:
                break
            self._widen_first_order(dt)
        hk.add_boundary_fluxes(flux, self._area, self._area_l, dt, i0, i1, self._bsum)
        self._u, self._u_new = self._u_new, self._u
        self._w, self._w_new = self._w_new, self._w
        self._crossing = None
        self.n_fallback += n_first
        self.time += dt
        self.nsteps += 1

    def _widen_first_order(self, dt):
        """After a non-positive update: mark the bad cells and their neighbours first order."""
        i0, i1 = self.ng, self.ng + self.nr
        bad = np.flatnonzero(self._bad[i0:i1]) + i0
        cells = np.unique(np.clip(np.concatenate([bad - 1, bad, bad + 1]), i0, i1 - 1))
        new = cells[self._first[cells] == 0]
        if new.size == 0:
            x = self.x_c[bad - i0]
            raise PhysicalStateError(
                f"HLLC step dt={float(dt)!r} at t={float(self.time)!r} gave non-positive "
                f"density or pressure at {bad.size} cell(s) (first at x={float(x[0])!r}) even "
                f"at first order; reduce dt (max_dt() = {float(self.max_dt())!r})"
            )
        self._first[new] = 1

    def advance(self, t_end, max_steps=10**7):
        """Step with dt = min(max_dt(), t_end - time) until time = t_end; returns steps taken."""
        self._require_state()
        t_end = float(t_end)
        taken = 0
        while self.time < t_end:
            if taken >= max_steps:
                raise PhysicalStateError(f"advance: {max_steps} steps taken before t_end={t_end!r}")
            dt = min(self.max_dt(), t_end - self.time)
            last = dt == t_end - self.time
            self._step(dt)
            if last:
                self.time = t_end
            taken += 1
        return taken

    # ------------------------------------------------------------------ restart
    def raw_state(self):
        """Copies of everything needed to continue the run bit for bit: 'u' (conserved) and 'w'
        (primitive) rows of the active cells, the fixed-ghost states, the boundary-flux sums and
        'time', 'nsteps', 'n_fallback'. Restore with :meth:`set_raw_state`."""
        self._require_state()
        i0, i1 = self.ng, self.ng + self.nr
        return {"u": self._u[:, i0:i1].copy(), "w": self._w[:, i0:i1].copy(),
                "ghost_in": self._ghost_in.copy(), "ghost_out": self._ghost_out.copy(),
                "boundary_flux_sums": self._bsum.copy(), "time": float(self.time),
                "nsteps": int(self.nsteps), "n_fallback": int(self.n_fallback)}

    def set_raw_state(self, state):
        """Restore a state saved by :meth:`raw_state` on a solver built with the same arguments."""
        i0, i1 = self.ng, self.ng + self.nr
        arrays = {"u": self._u[:, i0:i1], "w": self._w[:, i0:i1], "ghost_in": self._ghost_in,
                  "ghost_out": self._ghost_out, "boundary_flux_sums": self._bsum}
        for key, target in arrays.items():
            if key not in state:
                raise ConfigError(f"raw HLLC state lacks {key!r}")
            value = np.asarray(state[key], dtype=float)
            if value.shape != target.shape:
                raise ConfigError(f"raw HLLC state {key!r} has shape {value.shape}, this solver "
                                  f"needs {target.shape} (built with other faces or ng?)")
            target[...] = value
        self.time = float(state["time"])
        self.nsteps = int(state["nsteps"])
        self.n_fallback = int(state["n_fallback"])
        self._has_state = True
        self._crossing = None

    # ------------------------------------------------------------------ output
    def primitives(self):
        """Copies of the active-cell primitives: 'rho', 'u', 'p' (and 'vphi' if cylindrical)."""
        self._require_state()
        i0, i1 = self.ng, self.ng + self.nr
        names = ("rho", "u", "p", "vphi")[: self.nvar]
        return {name: self._w[k, i0:i1].copy() for k, name in enumerate(names)}

    def conserved_totals(self):
        """Volume integrals sum_i V_i U_i of the conserved variables over the active cells.

        Planar: 'mass', 'momentum', 'energy' (per unit cross-section). Cylindrical (per radian):
        'mass', 'energy' (of E, which excludes the azimuthal kinetic energy), 'energy_phi'
        (sum V rho vphi^2/2) and 'angular_momentum'.
        """
        self._require_state()
        i0, i1 = self.ng, self.ng + self.nr
        vu = self._vol * self._u[: self.nvar, i0:i1]
        if not self.cyl:
            return {"mass": vu[0].sum(), "momentum": vu[1].sum(), "energy": vu[2].sum()}
        e_phi = 0.5 * self._vol * self._w[0, i0:i1] * self._w[3, i0:i1] ** 2
        return {"mass": vu[0].sum(), "energy": vu[2].sum(), "energy_phi": e_phi.sum(),
                "angular_momentum": vu[3].sum()}

    def boundary_fluxes(self):
        """Time-integrated fluxes sum dt A F through the (inner, outer) boundary faces.

        Keys as in :meth:`conserved_totals` ('mass', 'momentum' or -, 'energy',
        'angular_momentum' if cylindrical), positive towards +x, so for a conserved quantity
        total(t) - total(0) = inner - outer. In cylindrical geometry the momentum entry is the
        flux part only (radial momentum has sources) and is returned as 'momentum_flux'.
        """
        self._require_state()
        names = ("mass", "momentum_flux" if self.cyl else "momentum", "energy", "angular_momentum")
        names = names[: self.nvar]
        return {name: (self._bsum[0, k], self._bsum[1, k]) for k, name in enumerate(names)}
