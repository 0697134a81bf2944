"""Hill's equations of the local sheet: the Coriolis and tidal kicks on the staggered grid.

Kernel functions only (not an operator): the leading underscore keeps the operator registry's
scan of :mod:`gridisc.physics` from importing it, and so numba, in ``describe`` and ``list``.

Continuous (frame rotating at Omega, x radial, y azimuthal, background flow vy0 = -S x with
S = q_shear Omega, deviation vy' = vy + S x):

    dvx/dt  =  2 Omega vy'                  (Coriolis + tidal: 2 Omega vy + 2 q Omega^2 x)
    dvy'/dt = -(2 - q_shear) Omega vx       (Coriolis, and the advection of vy0 by vx)

A linear pair with the epicyclic invariant I = (2 - q) vx^2 + 2 vy'^2 and frequency
kappa = sqrt(2 (2 - q)) Omega. Over a step dt, the exact solution and the Crank-Nicolson
(trapezoidal) update are both the map

    [vx, vy'] <- [[c, sx], [-sy, c]] [vx, vy'],   sx = 2 Omega s,  sy = (2 - q) Omega s,
    exact:           c = cos(kappa dt),           s = sin(kappa dt) / kappa,
    Crank-Nicolson:  c = (1 - z^2) / (1 + z^2),   s = dt / (1 + z^2),   z = kappa dt / 2,

both with det = c^2 + sx sy = 1, so that I is invariant

(:func:`hill_coefficients`; for q > 2, kappa^2 < 0, the exact map uses cosh and sinh, and
for q = 2 the limit s = dt). Either matrix is written as three shears,

    [[c, sx], [-sy, c]] = K(alpha) L(beta) K(alpha),   alpha = sx / (1 + c),  beta = sy,
    K(alpha): vx += alpha vy',   L(beta): vy' -= beta vx

(exact: alpha = (2 Omega / kappa) tan(kappa dt / 2); Crank-Nicolson: alpha = Omega dt), and
on the staggered grid each shear reads its partner averaged to its own faces:

    vx  on x faces (x_f[i], y_c[j]):
        (M vy')_ij  = (vy'_{i-1,j} + vy'_{i-1,j+1} + vy'_{i,j} + vy'_{i,j+1}) / 4
    vy' on y faces (x_c[i], y_f[j]):
        (M^T vx)_ij = (vx_{i,j-1} + vx_{i,j} + vx_{i+1,j-1} + vx_{i+1,j}) / 4

(j periodic; the two averages are transposes of each other). :func:`rotate_hill` applies
vx += alpha M vy', vy' -= beta M^T vx, vx += alpha M vy' in turn.

What is conserved exactly (to round-off; periodic grid, or ghosts that are exact images):

- a uniform epicycle (M = identity) is the exact 2x2 map: the exact coefficients give
  frequency kappa and the invariant I to round-off; Crank-Nicolson gives I to round-off and
  the frequency (2/dt) arctan(kappa dt / 2) = kappa (1 - (kappa dt)^2/12 + ...);
- for any field (q < 2), the sums over the faces (equal areas on the uniform grid)

      E_h = (2 - q) sum vx^2 + 2 sum vy'^2 + (2 (1 - c)/(1 + c)) (sum vy'^2 - sum (M vy')^2)

  (the last term is >= 0, vanishes for a uniform field and is O((kappa dt)^2) times the
  grid-scale part of vy'), so E_h (1 + c) / 2 <= (2 - q) sum vx^2 + 2 sum vy'^2 <= E_h: every
  Fourier mode turns on an ellipse, with no growth or decay.
  The map with -dt is the inverse of the map with dt (time-reversible).

For a uniform field this is the exact rotation; it differs from a simultaneous update with
averaged partners, which damps each mode with |mu| < 1 (mu the symbol of M) by
sqrt(c^2 + (1 - c^2) |mu|^2) per step.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from numba import prange

from gridisc.errors import ConfigError
from gridisc.kernels._compile import jit, serial_and_parallel

METHODS = ("exact", "crank_nicolson")


class HillCoefficients(NamedTuple):
    """The step map [[c, sx], [-sy, c]] and its three shears (alpha, beta)."""
    c: float
    sx: float
    sy: float
    alpha: float
    beta: float


def hill_coefficients(omega: float, q_shear: float, dt: float,
                      method: str = "exact") -> HillCoefficients:
    """The coefficients of one step dt (module docstring); kappa^2 = 2 (2 - q) Omega^2."""
    if method not in METHODS:
        raise ConfigError(f"hill method={method!r} is not one of {', '.join(METHODS)}")
    k2 = 2.0 * (2.0 - q_shear) * omega * omega
    if method == "exact":
        if k2 > 0.0:
            kap = math.sqrt(k2)
            if kap * abs(dt) >= math.pi:
                raise ConfigError(f"hill: kappa dt = {kap * abs(dt):.3g} >= pi: the step "
                                  f"(dt = {abs(dt):.3g}) is longer than half an epicycle "
                                  f"(pi / kappa = {math.pi / kap:.3g}); the Courant limit "
                                  f"of cells this wide allows it: make the cells smaller "
                                  f"(on the sheet raise n or lower L) or lower run.cfl")
            c, s = math.cos(kap * dt), math.sin(kap * dt) / kap
        elif k2 < 0.0:          # q > 2: Rayleigh-unstable, the map grows as cosh
            kap = math.sqrt(-k2)
            c, s = math.cosh(kap * dt), math.sinh(kap * dt) / kap
        else:
            c, s = 1.0, dt
    else:
        z2 = 0.25 * k2 * dt * dt
        if z2 <= -1.0:
            raise ConfigError(f"hill: crank_nicolson with (kappa dt / 2)^2 = {z2:.3g} <= -1 "
                              f"(q > 2) is singular at dt = {abs(dt):.3g}: make the cells "
                              f"smaller (on the sheet raise n or lower L) or lower run.cfl")
        c, s = (1.0 - z2) / (1.0 + z2), dt / (1.0 + z2)
    sx, sy = 2.0 * omega * s, (2.0 - q_shear) * omega * s
    return HillCoefficients(c, sx, sy, sx / (1.0 + c), sy)


@jit
def _kick_vx_row(vy, a, i, vx):
    """vx row i += a (vy_{i-1,j} + vy_{i-1,j+1} + vy_ij + vy_{i,j+1}), j periodic (the seam's
    wrapped index apart, so that the loop vectorises).

    The partners at j + 1 are carried to the next j in variables (a first-order recurrence,
    which LLVM vectorises with one permute per vector) instead of loaded again at an offset of
    one element: that load straddles two cache lines, and the loop was bound by its loads
    (rotate_hill at 512^2, hot: 0.44 -> 0.37 ns a cell in L1, 114 -> 98 us; the same sums in
    the same order, bit for bit for numbers: a NaN's sign bit may differ, as LLVM orders the
    operands of the vector sums)."""
    ny = vx.shape[1]
    u, w, v = vy[i - 1], vy[i], vx[i]
    pu, pw = u[0], w[0]
    for j in range(ny - 1):
        nu, nw = u[j + 1], w[j + 1]
        v[j] += a * (pu + nu + pw + nw)
        pu, pw = nu, nw
    j = ny - 1
    v[j] += a * (u[j] + u[0] + w[j] + w[0])


@jit
def _kick_vy_row(vx, b, i, vy):
    """vy row i -= b (vx_{i,j-1} + vx_ij + vx_{i+1,j-1} + vx_{i+1,j}), j periodic (the
    partners at j - 1 carried over from the previous j, as in :func:`_kick_vx_row`)."""
    ny = vy.shape[1]
    u, w, v = vx[i], vx[i + 1], vy[i]
    v[0] -= b * (u[ny - 1] + u[0] + w[ny - 1] + w[0])
    pu, pw = u[0], w[0]
    for j in range(1, ny):
        nu, nw = u[j], w[j]
        v[j] -= b * (pu + nu + pw + nw)
        pu, pw = nu, nw


@jit
def kick_vx(vy, alpha, i0, i1, vx):
    """vx_ij += alpha (vy_{i-1,j} + vy_{i-1,j+1} + vy_ij + vy_{i,j+1}) / 4 for i0 <= i < i1
    (x faces; reads vy rows i0 - 1 .. i1 - 1; j periodic)."""
    for i in range(i0, i1):
        _kick_vx_row(vy, 0.25 * alpha, i, vx)


@jit
def kick_vy(vx, beta, i0, i1, vy):
    """vy_ij -= beta (vx_{i,j-1} + vx_ij + vx_{i+1,j-1} + vx_{i+1,j}) / 4 for i0 <= i < i1
    (y faces; reads vx rows i0 .. i1; j periodic)."""
    for i in range(i0, i1):
        _kick_vy_row(vx, 0.25 * beta, i, vy)


def _rotate_hill(alpha, beta, i0, i1, vx, vy):
    """One Hill step on the active rows i0 <= i < i1: the three shears of the module
    docstring, vx += alpha M vy', vy' -= beta M^T vx, vx += alpha M vy'.

    ``vx`` (x faces, row i at x_f[i]) and ``vy`` (the deviation vy' on y faces, row i at
    x_c[i]): ghost-inclusive arrays whose ghost rows hold the images on entry; needs at least
    two ghost rows (i0 >= 2, and a row i1 in both). The first two shears are also done on the
    ghost rows next to the active ones (vx rows i0 - 1 .. i1, vy rows i0 - 1 .. i1 - 1), so no
    ghost refresh is needed between them; the ghost rows are left part-updated, and the caller
    fills them afterwards. A ghost row kicked here equals the image of the kicked active row
    exactly when the ghost fill is linear along y (periodic, or a whole-cell shift); with the
    limited fractional remap of :mod:`gridisc.mesh.shearing` it differs by the limiter's
    nonlinearity, at the boundary rows only. Rows of one shear are independent (prange)."""
    a = 0.25 * alpha
    b = 0.25 * beta
    for i in prange(i0 - 1, i1 + 1):
        _kick_vx_row(vy, a, i, vx)
    for i in prange(i0 - 1, i1):
        _kick_vy_row(vx, b, i, vy)
    for i in prange(i0, i1):
        _kick_vx_row(vy, a, i, vx)


rotate_hill_rows, rotate_hill_p = serial_and_parallel(_rotate_hill)


@jit
def rotate_hill(alpha, beta, i0, i1, vx, vy):
    """:func:`_rotate_hill` in one pass over the rows (one thread), bit for bit the same: the
    three shears pipelined, so that each row is read from memory once (the three passes of
    the row-parallel form read vx and vy three times: 172 -> 75 us at 512^2 on this machine).
    At row r (from i0 - 1 to i1): the first shear of vx row r (it reads vy rows r - 1 and r,
    which the second shear has not reached yet), the second of vy row r - 1 (it reads vx rows
    r - 1 and r, both after the first) and the third of vx row r - 1 (it reads vy rows r - 2
    and r - 1, both after the second; no later second shear reads vx row r - 1). Every
    element sees the same operations in the same order as in the three passes."""
    a = 0.25 * alpha
    b = 0.25 * beta
    for r in range(i0 - 1, i1 + 1):
        _kick_vx_row(vy, a, r, vx)
        if r - 1 >= i0 - 1:
            _kick_vy_row(vx, b, r - 1, vy)
        if r - 1 >= i0:
            _kick_vx_row(vy, a, r - 1, vx)
