"""Run a gridisc scene with a reference solver (``solver=hllc`` or ``solver=exact``).

The adapters give the reference solvers the same interface as the ZEUS solver (see
:mod:`gridisc.engine.solvers`), so a scene, its outputs, its analysis and restarts are unchanged. The
reference solvers keep every variable at cell centres, so the snapshots of these runs store
``vr`` with centring ``cell``. Imported only when a reference solver is chosen.
"""
from __future__ import annotations

import math

import numpy as np

from gridisc.mesh.eos import IdealGas
from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.mesh.grid import Grid
from gridisc.io.history import U_ENERGY
from gridisc.engine.solution import Solution
from gridisc.engine.initial import initial_fields
from gridisc.reference import exact
from gridisc.reference.hllc import HLLCSolver


class _CentredGrid:
    """The ZEUS grid, but vr lives at the cell centres (what a Godunov code stores)."""

    def __init__(self, grid: Grid):
        self._g = grid

    def __getattr__(self, name):
        return getattr(self._g, name)

    @property
    def r_vr(self) -> np.ndarray:
        return self._g.r_c


def _setup(cfg, problem, name):
    grid = Grid.from_config(cfg.grid)
    if grid.nphi != 1:
        raise ConfigError(f"solver={name} runs 1D scenes only: set grid.nphi=1")
    if grid.omega_frame != 0.0:
        raise ConfigError(f"solver={name} has no rotating frame: set grid.omega_frame=0")
    eos = IdealGas(cfg.eos.gamma)
    init = initial_fields(problem, _CentredGrid(grid), cfg.get(problem.name), eos, cfg)
    prim = {"rho": init["sigma"][:, 0], "u": init["vr"][:, 0],
            "p": eos.pressure(init["e"][:, 0])}
    if "vphi" in init and grid.geometry == "cylindrical":
        prim["vphi"] = init["vphi"][:, 0]
    return grid, eos, prim


# units of the reference solvers' history columns (code units; planar runs: per unit
# cross-section, cylindrical: over the full 2 pi)
HISTORY_COLUMNS = {
    "momentum": {"units": "M_star r0 t0^-1", "long_name": "total momentum (planar)"},
    "energy": {"units": U_ENERGY,
               "long_name": "total energy (cylindrical: without the azimuthal kinetic part)"},
    "energy_phi": {"units": U_ENERGY,
                   "long_name": "azimuthal kinetic energy (cylindrical)"},
}


class HllcAdapter:
    """The Godunov-HLLC reference (:class:`gridisc.reference.hllc.HLLCSolver`)."""
    history_columns = HISTORY_COLUMNS
    name = "hllc"

    def __init__(self, cfg, problem):
        self.cfg = cfg            # the run's configuration, for the scene's analysis
        self.grid, self.eos, prim = g, eos, prim = _setup(cfg, problem, "hllc")
        gm = None
        if "point_mass" in cfg.physics:
            pm = cfg.point_mass
            gm = pm.gm
        self.solver = HLLCSolver(g.r_f[g.i0:g.i1 + 1], geometry=g.geometry, gamma=eos.gamma,
                                 limiter=cfg.hllc.limiter, cfl=cfg.run.cfl, gm=gm,
                                 inner=cfg.boundary.inner, outer=cfg.boundary.outer, ng=g.ng)
        names = [k for k in ("rho", "u", "p", "vphi") if k in prim]
        a = g.active
        ghosts = {}
        if cfg.boundary.inner == "fixed":
            ghosts["inner_ghost"] = tuple(prim[k][:g.i0] for k in names)
        if cfg.boundary.outer == "fixed":
            ghosts["outer_ghost"] = tuple(prim[k][g.i1:] for k in names)
        self.solver.set_state(*(prim[k][a] for k in names), **ghosts)
        self.physics = ("hllc",) + (("point_mass",) if gm is not None else ())
        self.initial = self.solution(0.0)

    @property
    def n_cells(self) -> int:
        return self.grid.nr

    def max_dt(self, t, step):
        return self.solver.max_dt(), "hllc_cfl"

    def check(self, t, step):
        p = self.solver.primitives()
        for k in ("rho", "p"):
            bad = np.nonzero(~(p[k] > 0))[0]
            if bad.size:
                i = int(bad[0])
                raise PhysicalStateError(f"unphysical state after step {step} at t={t:.6g}: "
                                         f"{k}={p[k][i]:.4g} in cell ir={i} at "
                                         f"r={self.grid.r_c_active[i]:.6g}")

    def advance(self, dt, step):
        self.solver.step(dt)

    def fields(self):
        p = self.solver.primitives()
        out = {"sigma": (p["rho"][:, None], "cell"),
               "e": (self.eos.energy(p["p"])[:, None], "cell"),
               "vr": (p["u"][:, None], "cell")}
        if "vphi" in p:
            out["vphi"] = (p["vphi"][:, None], "cell")
        return out

    def solver_state(self):
        return self.solver.raw_state()

    def load_fields(self, fields):
        pass                                    # the exact state comes from solver_state

    def load_solver_state(self, state):
        self.solver.set_raw_state(state)

    def solution(self, t):
        p = self.solver.primitives()
        g = self.grid
        return Solution(t=t, r=g.r_c_active, r_f=g.r_f[g.i0:g.i1 + 1], sigma=p["rho"][:, None],
                        p=p["p"][:, None], vr=p["u"][:, None],
                        vphi=p["vphi"][:, None] if "vphi" in p else None,
                        gamma=self.eos.gamma, geometry=g.geometry,
                        vr_faces=p["u"][:, None], initial=getattr(self, "initial", None),
                        gm=self.solver.gm, config=self.cfg)   # (before 2026-12-25 none: the
        # shock's analysis then took the inner boundary as reflecting whatever it was)

    def diagnostics(self):
        tot = self.solver.conserved_totals()
        scale = 2.0 * math.pi if self.grid.geometry == "cylindrical" else 1.0
        return {k: float(v) * scale for k, v in tot.items()}

    def warmup(self):
        saved = self.solver.raw_state()
        self.solver.step(self.solver.max_dt())
        self.solver.set_raw_state(saved)

    def extra_results(self):
        return {"hllc_first_order_fallbacks": int(self.solver.n_fallback)}


class ExactAdapter:
    """The exact Riemann solution of a ``riemann`` scene, sampled at the cell centres."""
    history_columns = HISTORY_COLUMNS
    name = "exact"

    def __init__(self, cfg, problem):
        self.cfg = cfg
        if cfg.grid.geometry != "planar":
            raise ConfigError("solver=exact needs a planar Riemann problem")
        self.grid, self.eos, prim = _setup(cfg, problem, "exact")
        self.left, self.right, self.x0 = problem.module.states(cfg.get(problem.name))
        self.t = 0.0
        self.physics = ("exact_riemann",)
        self.initial = self.solution(0.0)

    @property
    def n_cells(self) -> int:
        return self.grid.nr

    def _sample(self, t):
        x = self.grid.r_c_active
        if t <= 0.0:
            rho = np.where(x < self.x0, self.left[0], self.right[0])
            u = np.where(x < self.x0, self.left[1], self.right[1])
            p = np.where(x < self.x0, self.left[2], self.right[2])
            return rho, u, p
        return exact.profile(x, t, self.x0, self.left, self.right, self.eos.gamma)

    def max_dt(self, t, step):
        return math.inf, "exact"

    def check(self, t, step):
        pass

    def advance(self, dt, step):
        self.t += dt

    def fields(self):
        rho, u, p = self._sample(self.t)
        return {"sigma": (rho[:, None], "cell"), "e": (self.eos.energy(p)[:, None], "cell"),
                "vr": (u[:, None], "cell")}

    def solver_state(self):
        return {"t": np.array(self.t)}

    def load_fields(self, fields):
        pass

    def load_solver_state(self, state):
        self.t = float(state["t"])

    def solution(self, t):
        rho, u, p = self._sample(t)
        g = self.grid
        return Solution(t=t, r=g.r_c_active, r_f=g.r_f[g.i0:g.i1 + 1], sigma=rho[:, None],
                        p=p[:, None], vr=u[:, None], vphi=None, gamma=self.eos.gamma,
                        geometry=g.geometry, vr_faces=u[:, None],
                        initial=getattr(self, "initial", None), config=self.cfg)

    def diagnostics(self):
        rho, u, p = self._sample(self.t)
        dx = self.grid.dr_c[self.grid.active]
        return {"mass": float(np.sum(rho * dx)), "momentum": float(np.sum(rho * u * dx)),
                "energy": float(np.sum((self.eos.energy(p) + 0.5 * rho * u * u) * dx))}

    def warmup(self):
        pass

    def extra_results(self):
        return {}
