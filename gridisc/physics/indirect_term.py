"""indirect_term: the star is accelerated by the disc; in the star-centred frame every cell
feels the opposite acceleration.

Continuous: a_star = G sum_cells m_ij (cos phi_j, sin phi_j) / r_i^2 (the cell's mass at its
centre), and each cell gets -a_star. Discrete: recomputed every step from the current Sigma
(m = Sigma V dphi) before the forces; added to the face accumulators ``gr`` (at r_f, phi_c)
and ``gphi`` (at r_c, phi_f), which the integrator has reset to their static part (the point
mass). 2D only; no time-step limit. The sum is per ring (in parallel), then over the rings in
a fixed order and through the run's communicator, so the result is the same with any number
of threads (but not bit-for-bit rotation invariant).
"""
from __future__ import annotations

import numpy as np

from gridisc.errors import ConfigError
from gridisc.physics.base import Operator


class IndirectTerm(Operator):
    name = "indirect_term"
    slot = "indirect_term"
    fields = ("gr", "gphi")
    reads = ("sigma", "gr", "gphi")
    writes = ("gr", "gphi")
    gravity = True
    needs_2d = True

    def __init__(self, ctx):
        super().__init__(ctx)
        from gridisc.kernels.azimuthal import indirect_sums   # loaded when a run builds it
        self._sums = indirect_sums
        grid = self.grid
        if grid.geometry != "cylindrical":
            raise ConfigError("indirect_term needs grid.geometry=cylindrical")
        a = grid.active
        w = (grid.vol_c[a] * grid.dphi / grid.r_c[a] ** 2)[:, None]
        self.wx = w * np.cos(grid.phi_c)[None, :]
        self.wy = w * np.sin(grid.phi_c)[None, :]
        self.cos_c, self.sin_c = np.cos(grid.phi_c), np.sin(grid.phi_c)
        self.cos_f, self.sin_f = np.cos(grid.phi_f[:-1]), np.sin(grid.phi_f[:-1])
        self.last = (0.0, 0.0)
        self.rows_x, self.rows_y = np.zeros(grid.n), np.zeros(grid.n)
        self.row_r, self.row_phi = np.zeros((1, grid.nphi)), np.zeros((1, grid.nphi))

    def apply(self, state, dt):
        g = self.grid
        self._sums(state["sigma"], self.wx, self.wy, g.i0, g.i1, self.rows_x, self.rows_y)
        rx, ry = self.rows_x[g.i0:g.i1], self.rows_y[g.i0:g.i1]
        comm = self.ctx.comm
        if comm.size > 1:       # the rings' partials of every rank, summed in ring order
            both = comm.gather_rows(np.stack((rx, ry)), axis=1)
            rx, ry = both[0], both[1]
        ax = float(np.sum(rx))
        ay = float(np.sum(ry))
        self.last = (ax, ay)
        r, p = self.row_r[0], self.row_phi[0]
        np.multiply(self.cos_c, ax, out=r)
        r += ay * self.sin_c
        np.multiply(self.sin_f, -ax, out=p)
        p += ay * self.cos_f
        state["gr"] -= self.row_r
        state["gphi"] -= self.row_phi
