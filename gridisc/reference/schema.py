"""The configuration section of the HLLC reference solver."""
from __future__ import annotations

import dataclasses

from gridisc.config.params import param
from gridisc.errors import ConfigError


@dataclasses.dataclass(frozen=True)
class HllcSection:
    """The Godunov-HLLC reference solver (solver=hllc)."""
    limiter: str = param("mc", "slope limiter of the piecewise-linear reconstruction",
                         choices=("minmod", "vanleer", "mc"))


def check_solver_keys(cfg) -> None:
    """Keys of sections a reference solver keeps active that it does not use, refused when
    the configuration is resolved (so ``describe`` and a sweep's check before any run say
    it, as for ``q`` under ``solver=hllc``): HLLC's point-mass gravity is unsmoothed and its
    step is its CFL's alone; the exact solution takes no steps. (Before 2026-12-25 the
    last two were recorded and did nothing, and the first was refused only when the run
    began.)"""
    from gridisc.config.schema import Run
    from gridisc.physics.point_mass import Params as PointMass
    solver = cfg.run.solver
    if solver == "hllc" and "point_mass" in cfg.physics:
        pm = cfg.point_mass
        if pm.smoothing != 0.0:
            raise ConfigError("solver=hllc has unsmoothed point-mass gravity only: set "
                              "point_mass.smoothing=0")
        if pm.omega_dt != PointMass.omega_dt:
            raise ConfigError(f"solver=hllc limits its step by its CFL alone (run.cfl): "
                              f"point_mass.omega_dt={pm.omega_dt:g} is ZEUS's orbital "
                              f"limit and would do nothing here; leave it out")
    if solver == "exact" and cfg.run.cfl != Run.cfl:
        raise ConfigError(f"solver=exact samples the exact solution and takes no time "
                          f"steps: run.cfl={cfg.run.cfl:g} would do nothing; leave it out")
