"""The shearing sheet's velocity kicks: pressure, and self-gravity from its potential.

Arrays ``[i_x, j_y]`` with y contiguous and periodic (no y ghosts), rows ``i0 <= i < i1``
active; vx (``vr``) on the x faces x_f[i], vy' (``vphi``) on the y faces y_f[j]; every face of
the active rows is evolved (on the sheet ``grid.face0 = i0``: the face at x = -Lx/2 too).

Discrete (the polar forces of :func:`gridisc.kernels.radial.apply_forces_radial` and
:func:`gridisc.kernels.azimuthal.apply_forces_azimuthal` with the sheet's unit metric, and
the face accelerations of :func:`gridisc.gravity.sheet.sheet_face_accelerations`, the same
operations in the same order):

    vx_ij += dt [ -(gamma - 1) (e_ij - e_i-1,j) / dr_f,i / Sigma_x + g_x,ij ],
             Sigma_x = (Sigma_i-1,j + Sigma_ij) / 2,   g_x,ij = -(Phi_ij - Phi_i-1,j) / dx,
    vy_ij += dt [ -((gamma - 1) / (h_c,i dy)) (e_ij - e_i,j-1) / Sigma_y + g_y,ij ],
             Sigma_y = (Sigma_i,j-1 + Sigma_ij) / 2,   g_y,ij = -(Phi_ij - Phi_i,j-1) / dy,

(dr_f,i = x_c,i - x_c,i-1, h_c = 1 on the sheet; the gravity terms only with a potential).
Phi is the sheet's self-gravity at the cell centres of the active rows (``pot``, row i0 of the
state is ``pot[0]``), and ``ghost`` its shearing image below row 0 (the x face at -Lx/2 reads
it): forming the differences here saves writing two face-acceleration fields and reading
them back (docs/sheet.md, "Speed").

Tried and not kept (2026-12-24): the first half of Hill's rotation in the same row loop (its
three shears pipelined as in :func:`gridisc.physics._hill_kernels.rotate_hill`, each row
kicked once no later shear reads it; bit for bit the two passes). It read vx and vy once
instead of twice, but no faster: alone 0.78-0.87 ms against 0.26 + 0.45 ms for the rotation
and the kicks, and in the step 1.06 ms against 0.37 + 0.68. Re-timed on 2026-12-24 evening
(hot, 512^2, fields on cache lines): fused 393-397 us against 385-396 for the two apart.
It is not the divisions (the kicks without them took 213 against 223 us): each loop is
bound by its own loads, the partner and neighbour values it reads from L1, so sharing the
pass over memory saves nothing.
"""
from __future__ import annotations

from numba import prange

from gridisc.kernels._compile import jit, serial_and_parallel


@jit
def _force_vx_row(sigma, e, pot, ghost, gravity, inv_dr_f, inv_dx, gm1, dt, i, i0, vx):
    """The x kick of vx row i (module docstring)."""
    ny = sigma.shape[1]
    idr = inv_dr_f[i]
    if gravity:
        p0 = pot[i - i0]
        pm = pot[i - i0 - 1] if i > i0 else ghost
        for j in range(ny):
            sf = 0.5 * (sigma[i - 1, j] + sigma[i, j])
            a = -gm1 * (e[i, j] - e[i - 1, j]) * idr / sf
            a += -(p0[j] - pm[j]) * inv_dx
            vx[i, j] += dt * a
    else:
        for j in range(ny):
            sf = 0.5 * (sigma[i - 1, j] + sigma[i, j])
            a = -gm1 * (e[i, j] - e[i - 1, j]) * idr / sf
            vx[i, j] += dt * a


@jit
def _force_vy_row(sigma, e, pot, gravity, h_c, dy, inv_dy, gm1, dt, i, i0, vy):
    """The y kick of vy row i (module docstring; j periodic, the seam's term apart)."""
    ny = sigma.shape[1]
    f = gm1 / (h_c[i] * dy)
    s, ee, v = sigma[i], e[i], vy[i]
    if gravity:
        p = pot[i - i0]
        a = -f * (ee[0] - ee[ny - 1]) / (0.5 * (s[ny - 1] + s[0]))
        a += -(p[0] - p[ny - 1]) * inv_dy
        v[0] += dt * a
        for j in range(1, ny):
            a = -f * (ee[j] - ee[j - 1]) / (0.5 * (s[j - 1] + s[j]))
            a += -(p[j] - p[j - 1]) * inv_dy
            v[j] += dt * a
    else:
        a = -f * (ee[0] - ee[ny - 1]) / (0.5 * (s[ny - 1] + s[0]))
        v[0] += dt * a
        for j in range(1, ny):
            a = -f * (ee[j] - ee[j - 1]) / (0.5 * (s[j - 1] + s[j]))
            v[j] += dt * a


def _sheet_forces(sigma, e, pot, ghost, gravity, inv_dr_f, h_c, dx_inv, dy, inv_dy, gm1, dt,
                  i0, i1, vx, vy):
    """The kicks of the module docstring on the active rows, rows independent (prange)."""
    for i in prange(i0, i1):
        _force_vx_row(sigma, e, pot, ghost, gravity, inv_dr_f, dx_inv, gm1, dt, i, i0, vx)
        _force_vy_row(sigma, e, pot, gravity, h_c, dy, inv_dy, gm1, dt, i, i0, vy)


sheet_forces, sheet_forces_p = serial_and_parallel(_sheet_forces)
