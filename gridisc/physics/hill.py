"""hill: the Coriolis and tidal terms of the shearing sheet (Hill's equations), as a rotation.

Continuous, in the frame rotating at Omega = ``grid.omega_sheet`` with the background flow
vy0 = -S x (S = q Omega, q = ``grid.shear_q``) removed, for vx (``vr``, on the x faces) and the
deviation vy' = vy + S x (``vphi`` on the sheet, on the y faces):

    dvx/dt = 2 Omega vy',    dvy'/dt = -(2 - q) Omega vx,

the Coriolis force, the tidal force 2 q Omega^2 x and the advection of vy0 by vx together (the
radial transport then advects vy', not vy). Discrete: the exact rotation of the pair (or its
Crank-Nicolson form, ``hill.method``), written as three shears whose partner velocity is
averaged to the shearing field's own faces (:func:`gridisc.physics._hill_kernels.rotate_hill`):
a uniform epicycle turns at kappa = sqrt(2 (2 - q)) Omega with its invariant
(2 - q) vx^2 + 2 vy'^2 kept to round-off, and no Fourier mode grows or decays.

In the step it is split in two (Strang): the rotation over dt/2 first among the sources (slot
``hill``, on the ghost rows the boundary pass has just filled), the velocity kicks (gravity,
pressure, viscosity), the rotation over dt/2 again (slot ``hill_close``), and then the
compression work and the transport, which move Sigma and e with the final velocities. With
the whole rotation first (H K D, as before 2026-12-24), the linear axisymmetric sheet's
balanced (geostrophic) mode and its waves exchanged amplitude at a rate of first order in dt:
the balanced mode grew, and the wave decayed, where self-gravity beats pressure (0.047 and
0.023 per Omega^-1 at dt = 0.125 for k H = 0.78 at Q = 1.5), the other way round elsewhere;
H/2 K H/2 D keeps both neutral to round-off in the linear model (the half-rotations on either
side of the kick make the velocity update time-symmetric). docs/sheet.md ("Hill's terms in
the step") gives the model and the measured density waves.

It sets no time step (the map is stable for any dt; a half step with kappa dt / 2 >= pi is refused). Each half
leaves the ghost rows as they were (the boundary pass after it refills them). Sheet geometry
only.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridisc.errors import ConfigError
from gridisc.physics.base import Operator
from gridisc.config.params import param


@dataclasses.dataclass(frozen=True)
class Params:
    """Hill's equations of the sheet (its Omega and q are the keys grid.omega_sheet, grid.shear_q)."""
    method: str = param("exact", "the step's map: exact (the exact rotation over dt) or "
                        "crank_nicolson (second order in dt, the same invariant)",
                        choices=("exact", "crank_nicolson"))


class Hill(Operator):
    name = "hill"
    slot = "hill"
    second_slot = "hill_close"
    Params = Params
    fields = ("vr", "vphi")
    reads = ("vr", "vphi")
    writes = ("vr", "vphi")

    def __init__(self, ctx):
        super().__init__(ctx)
        g = self.grid
        if g.geometry != "sheet":
            raise ConfigError("hill needs grid.geometry=sheet")
        from gridisc.physics import _hill_kernels as k
        self._k = k
        self._rotate = k.rotate_hill_p if ctx.threads > 1 else k.rotate_hill
        self._dt, self._ab = None, (0.0, 0.0)
        self._lo = [(np.zeros((g.i0, g.nphi)), np.zeros((g.n - g.i1, g.nphi)))
                    for _ in range(2)]

    def apply(self, state, dt):
        """The first half, the rotation over dt / 2 (before the velocity kicks)."""
        self._half(state, dt)

    def apply_second(self, state, dt):
        """The second half, the rotation over dt / 2 (after the velocity kicks, before the
        compression work and the transport, which move Sigma and e with the final v)."""
        self._half(state, dt)

    def _half(self, state, dt):
        g = self.grid
        if dt != self._dt:              # the coefficients of this dt (most steps repeat it)
            c = self._k.hill_coefficients(g.omega_sheet, g.q_shear, 0.5 * dt,
                                          self.params.method)
            self._dt, self._ab = dt, (c.alpha, c.beta)
        vx, vy = state["vr"], state["vphi"]
        # the rotation's first two shears also kick the ghost rows next to the active ones
        # (so that the third reads kicked partners); the ghosts stay the boundaries' own, so
        # they are put back, and the boundary pass after this operator refills them
        lo = self._lo
        for a, (keep_lo, keep_hi) in zip((vx, vy), lo):
            np.copyto(keep_lo, a[:g.i0])
            np.copyto(keep_hi, a[g.i1:])
        self._rotate(self._ab[0], self._ab[1], g.i0, g.i1, vx, vy)
        for a, (keep_lo, keep_hi) in zip((vx, vy), lo):
            a[:g.i0] = keep_lo
            a[g.i1:] = keep_hi
