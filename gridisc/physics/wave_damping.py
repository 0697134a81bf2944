"""wave_damping: relaxation toward the initial state in inner and outer zones
(de Val-Borro et al. 2006, MNRAS 370, 529).

Continuous: dx/dt = -(x - x0) R(r) / tau(r) for x in (Sigma, e, vr, vphi), with the
parabolic ramp R = ((r_in - r)/(r_in - r_min))^2 for r < r_in = inner_ratio r_min,
R = ((r - r_out)/(r_max - r_out))^2 for r > r_out = outer_ratio r_max, 0 between, and
tau(r) = timescale x the local Keplerian orbital period 2 pi sqrt(r^3 / GM) (GM of the
point mass; the scene must declare point_mass).
Discrete: the exact solution over the step, x <- x0 + (x - x0) exp(-R dt / tau), at each
field's own radius (cell centres, or r_f for vr on the interior faces; the boundary faces
belong to the boundary conditions). Runs after the transport step, before the last boundary
pass. No time-step limit (the update is unconditionally stable).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from gridisc.errors import ConfigError
from gridisc.config.params import param
from gridisc.physics.base import Operator


@dataclasses.dataclass(frozen=True)
class Params:
    """Wave-damping zones at the radial edges."""
    inner_ratio: float = param(1.25, "the inner zone is r_min < r < inner_ratio r_min",
                               lo=1.0)
    outer_ratio: float = param(0.84, "the outer zone is outer_ratio r_max < r < r_max",
                               lo=0.0, hi=1.0)
    timescale: float = param(0.3, "damping time in units of the local orbital period",
                             unit="orbits", lo=0.0, lo_open=True)


class WaveDamping(Operator):
    name = "wave_damping"
    slot = "wave_damping"
    Params = Params
    fields = ("sigma", "e", "vr")
    reads = ("sigma", "e", "vr", "vphi")
    writes = ("sigma", "e", "vr", "vphi")

    requires = ("point_mass",)

    def __init__(self, ctx):
        super().__init__(ctx)
        grid, params = self.grid, self.params
        if grid.geometry != "cylindrical":
            raise ConfigError("wave_damping needs grid.geometry=cylindrical")
        if self.ctx.gm is None:
            raise ConfigError("wave_damping needs point_mass (its time scale is the local orbit)")
        r_in = params.inner_ratio * grid.rmin
        r_out = params.outer_ratio * grid.rmax
        if r_in >= r_out:
            raise ConfigError(f"wave_damping zones overlap: inner edge {r_in:g} >= outer edge "
                              f"{r_out:g}; lower wave_damping.inner_ratio or raise outer_ratio")
        self.r_in, self.r_out = r_in, r_out
        self.targets = {k: ctx.initial[k].copy() for k in ("sigma", "e", "vr", "vphi")
                        if k in ctx.initial}
        self.rate_c = self._rate(grid.r_c)
        self.rate_f = self._rate(grid.r_f[:-1])
        a = grid.active
        self.rows_c = np.nonzero(self.rate_c[a] > 0)[0] + grid.i0
        self.rows_f = np.nonzero(self.rate_f[grid.i0 + 1:grid.i1] > 0)[0] + grid.i0 + 1

    def _rate(self, r):
        g, p = self.grid, self.params
        ramp = np.zeros_like(r)
        inner = r < self.r_in
        outer = r > self.r_out
        ramp[inner] = ((self.r_in - r[inner]) / (self.r_in - g.rmin)) ** 2
        ramp[outer] = ((r[outer] - self.r_out) / (g.rmax - self.r_out)) ** 2
        return ramp / (p.timescale * 2.0 * math.pi * np.sqrt(r ** 3 / self.ctx.gm))

    def apply(self, state, dt):
        # only the rows in the zones (22 % of the rows with the disc defaults)
        fc = np.exp(-self.rate_c[self.rows_c] * dt)[:, None]
        ff = np.exp(-self.rate_f[self.rows_f] * dt)[:, None]
        for name, x0 in self.targets.items():
            rows, f = (self.rows_f, ff) if name == "vr" else (self.rows_c, fc)
            x = state[name]
            x[rows] = x0[rows] + (x[rows] - x0[rows]) * f
