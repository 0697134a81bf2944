"""A passive density blob carried around a Keplerian disc: orbital advection vs standard transport.

Uniform pressure P = cs0^2/gamma, Keplerian vphi = sqrt(GM/r) (smoothed with
point_mass.smoothing), vr = 0, and
Sigma = 1 + amp exp(-d^2 / width^2) with d the distance to (r0, phi0). The pressure is uniform
and the rotation Keplerian, so no force acts: the blob is an entropy perturbation carried by
the sheared flow, and the exact solution is Sigma(r, phi - Omega(r) t, 0) with Omega the ring's
angular velocity vphi / r_c. ``transport`` picks orbital_advection (default) or transport_phi.

``isentropic=true`` makes the blob overpressured, so it launches waves (for conservation and
symmetry tests; the exact solution then no longer applies). Results: ``l1_sigma_error`` (volume-weighted mean |Sigma - Sigma_exact| over the blob's
amplitude), ``max_sigma``, ``mass_change`` (relative).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gridisc.errors import ConfigError
from gridisc.scene import param
from gridisc.physics.point_mass import circular_velocity


@dataclasses.dataclass(frozen=True)
class Params:
    """The passive blob."""
    amp: float = param(0.5, "blob amplitude over the uniform Sigma = 1", lo=0.0)
    r0: float = param(1.0, "blob centre radius", unit="r0")
    phi0: float = param(np.pi, "blob centre azimuth", unit="rad")
    width: float = param(0.03, "blob width", unit="r0", lo=0.0, lo_open=True)
    cs0: float = param(0.05, "sound speed", unit="r0 Omega0", lo=0.0, lo_open=True)
    transport: str = param("orbital_advection", "azimuthal transport",
                           choices=("orbital_advection", "transport_phi"))
    isentropic: bool = param(False, "make the blob isentropic (P ~ Sigma^gamma) instead of "
                             "isobaric: it then launches waves (no exact solution)")


PHYSICS = ("point_mass", "forces", "artificial_viscosity", "compression_work", "transport_r")
OPTIONAL = {"transport_phi": "transport=transport_phi",
            "orbital_advection": "transport=orbital_advection"}
VERDICTS = ()      # no boolean result: a bracket has no predicate here (docs/sweeps.md)
SOLVERS = ("zeus",)     # a blob in azimuth: 2D, which the HLLC reference does not run


DEFAULTS = {"grid.nr": 33, "grid.nphi": 1024, "grid.rmin": 0.9, "grid.rmax": 1.1,
            "grid.spacing": "log", "run.tmax": 1.0, "eos.gamma": 1.4,
            "boundary.inner": "reflecting", "boundary.outer": "reflecting"}


def validate(config):
    if config.grid.nphi < 2:
        # an axisymmetric grid holds a ring, which does not move: the exact solution, a blob
        # carried round, does not apply (nphi=1 read l1_sigma_error 0.27 on an unchanged
        # Sigma, status ok, before 2026-12-25)
        raise ConfigError(f"problem blob needs grid.nphi >= 2 (got {config.grid.nphi}): the "
                          f"blob is a bump in azimuth, carried round by the flow")


def _blob(r, phi, params):
    x, y = r * np.cos(phi), r * np.sin(phi)
    x0, y0 = params.r0 * np.cos(params.phi0), params.r0 * np.sin(params.phi0)
    return 1.0 + params.amp * np.exp(-((x - x0) ** 2 + (y - y0) ** 2) / params.width ** 2)


def initial_state(grid, params, eos, ctx):
    r = grid.r_c[:, None]
    sigma = _blob(r, grid.phi_c[None, :], params)
    p = params.cs0 ** 2 / eos.gamma * (sigma ** eos.gamma if params.isentropic
                                       else np.ones_like(sigma))
    # Keplerian, measured in the frame rotating at grid.omega_frame
    vphi = np.repeat(circular_velocity(r, ctx.gm, ctx.smoothing) - grid.omega_frame * r,
                     grid.nphi, axis=1)
    return {"sigma": sigma, "p": p, "vr": np.zeros_like(sigma), "vphi": vphi}


def analyse(sol, params, memo):
    r = sol.r[:, None]
    nphi = sol.sigma.shape[1]
    phi_c = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    omega = sol.initial.vphi / r                     # each ring's angular velocity (in the frame)
    exact = _blob(r, phi_c[None, :] - omega * sol.t, params)
    vol = (0.5 * (sol.r_f[1:] ** 2 - sol.r_f[:-1] ** 2))[:, None] * np.ones((1, nphi))
    err = np.sum(np.abs(sol.sigma - exact) * vol) / np.sum(vol) / max(params.amp, 1e-300)
    m0 = np.sum(sol.initial.sigma * vol)
    return {"l1_sigma_error": float(err), "max_sigma": float(np.max(sol.sigma)),
            "mass_change": float(np.sum(sol.sigma * vol) / m0 - 1.0)}
