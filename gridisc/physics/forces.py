"""forces: the momentum sources of the ZEUS source step.

Continuous: d vr/dt = -(1/Sigma) dP/dr + (vphi + Omega_f r)^2 / r + g_r,
            d vphi/dt = -(1/(Sigma r)) dP/dphi + g_phi   (2D only).
Discrete radial part (on the faces ``grid.face0`` ... i1 - 1: the interior faces, and on the
shearing sheet also the face at x = -Lx/2; :func:`gridisc.kernels.radial.apply_forces_radial`):
pressure difference of the two neighbouring cells over r_c,i - r_c,i-1 divided by the mean
density; the curvature term l^2/r^3 from the inertial specific angular momentum squared,
interpolated linearly in r (exact for Keplerian rotation, so a Keplerian disc is an
equilibrium to round-off; vphi is first averaged over the two azimuthal faces of each cell);
and the gravity accumulated in ``gr`` by the potential operators. Azimuthal part
(:func:`gridisc.kernels.azimuthal.apply_forces_azimuthal`): pressure difference across the
face over r dphi, plus ``gphi``. In a frame rotating at ``grid.omega_frame`` the Coriolis
force comes from transporting the inertial angular momentum (``transport_r``). In planar
geometry there is no curvature term. Time-step limit: none of its own.

On the shearing sheet the kicks are :func:`gridisc.kernels.sheet_forces.sheet_forces` (the
same pressure terms with the unit metric, both directions in one pass over the rows), and the
self-gravity comes as the potential of ``sheet_gravity`` (its :meth:`potential`, linked once
the scene's operators are built, :meth:`Forces.link`): the face accelerations are its centred
differences, formed in the kick instead of being written into ``gr``, ``gphi`` and read back
(0.3-0.5 ms of a 512^2 step), the same numbers bit for bit.
"""
from __future__ import annotations

import numpy as np

from gridisc.errors import ConfigError
from gridisc.kernels import LazyKernel
from gridisc.physics.base import Operator


def curvature_coefficients(grid) -> tuple[np.ndarray, np.ndarray]:
    """(c_m, c_p) with curvature_i = c_m,i l_i-1^2/r_c,i-1^2 + c_p,i l_i^2/r_c,i^2 at face i:
    c_m = w r_c,i-1^2 / r_f^3, c_p = (1 - w) r_c,i^2 / r_f^3, w = (r_c,i - r_f,i) / dr_f,i."""
    r_c, r_f, dr_f = grid.r_c, grid.r_f[:-1], grid.dr_f
    c_m = np.zeros(grid.n)
    c_p = np.zeros(grid.n)
    if grid.geometry == "cylindrical":
        w = (r_c[1:] - r_f[1:]) / dr_f[1:]
        c_m[1:] = w * r_c[:-1] ** 2 / r_f[1:] ** 3
        c_p[1:] = (1.0 - w) * r_c[1:] ** 2 / r_f[1:] ** 3
    return c_m, c_p


class Forces(Operator):
    name = "forces"
    slot = "forces"
    fields = ("sigma", "e", "vr")
    reads = ("sigma", "e", "vr", "vphi", "gr", "gphi")
    writes = ("vr", "vphi")

    @classmethod
    def check_physics(cls, physics, sections, scene):
        super().check_physics(physics, sections, scene)
        from gridisc.physics import REGISTRY
        if sections["grid"].geometry == "cylindrical" and \
                not any(REGISTRY[n].gravity for n in physics if n in REGISTRY):
            raise ConfigError(f"problem {scene}: forces in cylindrical geometry needs a gravity "
                              f"operator (point_mass): without one the curvature term has "
                              f"nothing to balance it")
        if sections["grid"].geometry == "sheet":
            # the sheet's kick takes its gravity as sheet_gravity's potential (link), and
            # only in the 2D step (with an azimuthal transport)
            ops = [REGISTRY[n] for n in physics if n in REGISTRY]
            other = [c.name for c in ops if c.gravity and c.name != "sheet_gravity"]
            if other:
                raise ConfigError(f"problem {scene}: on the sheet the only gravity forces "
                                  f"takes is sheet_gravity's potential, not "
                                  f"{', '.join(other)}")
            if "sheet_gravity" in physics and \
                    not any(c.slot == "azimuthal_transport" for c in ops):
                raise ConfigError(f"problem {scene}: sheet_gravity on the sheet needs an "
                                  f"azimuthal transport (orbital_advection or transport_phi): "
                                  f"without one the step has no y kick")

    def __init__(self, ctx):
        super().__init__(ctx)
        grid = self.grid
        from gridisc.physics import REGISTRY
        from gridisc.physics.base import field_names
        gravity_ops = [REGISTRY[n] for n in ctx.physics if REGISTRY[n].gravity]
        # static switches, chosen once: curvature in cylindrical geometry; the accumulated
        # gravity gr if any gravity operator is active, gphi if one of them declares it
        self.curvature = grid.geometry == "cylindrical"
        self.use_gravity = bool(gravity_ops)
        self.use_gravity_phi = ctx.azimuthal and any("gphi" in field_names(c) for c in gravity_ops)
        self.c_m, self.c_p = curvature_coefficients(grid)
        self.inv_dr_f = 1.0 / grid.dr_f
        self._dummy = np.zeros((1, 1))
        self.two_d = self.ctx.azimuthal
        # the 2D sheet's own kernel (a sheet one cell wide, without an azimuthal transport,
        # has no y kick and no self-gravity: the radial kernel below)
        self.sheet = grid.geometry == "sheet" and self.two_d
        self._potential = None          # the sheet's: its self-gravity's (link)
        if self.sheet:
            from gridisc.kernels.sheet_forces import sheet_forces, sheet_forces_p
            self._sheet = sheet_forces_p if ctx.threads > 1 else sheet_forces
            return
        # the kernels of this scene (imported here, or on the first step in 1D, where the
        # fast path usually replaces them)
        if self.two_d:
            from gridisc.kernels.azimuthal import apply_forces_azimuthal
            from gridisc.kernels.radial import apply_forces_radial_p
            self._radial, self._azimuthal = apply_forces_radial_p, apply_forces_azimuthal
        else:
            self._radial = LazyKernel("radial", "apply_forces_radial")

    def link(self, operators):
        """On the 2D sheet, its gravity's potential (:meth:`gridisc.physics.sheet_gravity.
        SheetSelfGravity.potential`): the only gravity the sheet has."""
        if not self.sheet:
            return
        # (check_physics has refused any other gravity; this guards a build outside a run,
        # and one slot holds one self-gravity, so there is at most one)
        gravity = [op for op in operators if type(op).gravity]
        for op in gravity:
            if getattr(op, "potential", None) is None:
                raise ConfigError(f"forces on the sheet: the gravity of {op.name} is not a "
                                  f"potential the sheet's kick can difference (only "
                                  f"sheet_gravity is)")
        self._potential = gravity[0].potential if gravity else None

    def line_args(self):
        """The forces stage of the 1D fast path (not in a 2D scene, nor on a grid whose face
        i0 is evolved: the fused kernel does not)."""
        if self.two_d or self.grid.face0 != self.grid.i0 + 1:
            return None
        return {"c_m": self.c_m, "c_p": self.c_p, "curvature": self.curvature,
                "gravity": self.use_gravity, "gm1": self.eos.gamma - 1.0}

    def apply(self, state, dt):
        g = self.grid
        if self.sheet:
            pot, ghost, inv_dx, inv_dy = (self._potential() if self._potential is not None
                                          else (self._dummy, self._dummy[0], 0.0, 0.0))
            self._sheet(state["sigma"], state["e"], pot, ghost, self._potential is not None,
                        self.inv_dr_f, g.h_c, inv_dx, g.dphi, inv_dy, self.eos.gamma - 1.0, dt,
                        g.i0, g.i1, state["vr"], state["vphi"])
            return
        vphi = state["vphi"] if self.curvature else self._dummy
        gr = state["gr"] if self.use_gravity else self._dummy
        gm1 = self.eos.gamma - 1.0
        self._radial(state["sigma"], state["e"], vphi, gr, g.h_c, self.c_m, self.c_p,
                     self.inv_dr_f, gm1, g.omega_frame, self.curvature, self.use_gravity, dt,
                     g.i0, g.i1, state["vr"], g.face0)
        if self.two_d:
            gphi = state["gphi"] if self.use_gravity_phi else self._dummy
            self._azimuthal(state["sigma"], state["e"], gphi, g.h_c, g.dphi, gm1,
                            self.use_gravity_phi, dt, g.i0, g.i1, state["vphi"])
