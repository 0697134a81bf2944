"""Shearing-periodic radial ghost zones of the local sheet, with a conservative azimuthal remap.

Frame and signs (docs/sheet.md, "Conventions"): x radial, y azimuthal, arrays ``[i_x, j_y]``
with y contiguous; the background shear flow is ``vy0 = -S x`` with ``S = q_shear Omega`` and x
measured from the box centre. The image of the box at x + Lx moves by -S Lx in y per unit time
relative to the box, so a shearing-periodic field obeys

    f(x + Lx, y, t) = f(x, y + D, t),   D = S Lx t (mod Ly),

and the velocity ``vy = vy' - S x`` (vy' shearing-periodic) obeys
``vy(x + Lx, y) = vy(x, y + D) - S Lx``.

Ghost rows. With ``ng`` ghost rows on each x side (active rows ``i0 <= i < i1``,
``nx = i1 - i0``), a ghost row takes the remapped values of the row one box length away:

    left  (i0 - ng <= i < i0):  a[i](y) = a[i + nx](y - D) + dv     (shift s = +D/dy cells)
    right (i1 <= i < i1 + ng):  a[i](y) = a[i - nx](y + D) - dv     (shift s = -D/dy cells)

``dv = S Lx`` for the total vy, and ``dv = 0`` for every other field (Sigma, e, vx and the
deviation vy'). The row map is the same for cell-centred and x-face fields: an x face row i sits
at x_f[i] and row i + nx at x_f[i] + Lx, so for vx the face i1 (x = +Lx/2) is a ghost, the
image of face i0. The azimuth is periodic with no ghost cells (as in
:mod:`gridisc.mesh.grid`), so a y-face field (vy) shifts exactly like a cell-centred one.

The remap (:func:`shift_row_into`): the shift s (cells) splits into an integer part n = floor(s)
and a fraction f = s - n in [0, 1); the fraction is the van Leer upwind transport of the
azimuthal (FARGO) kernels, :mod:`gridisc.kernels.azimuthal`, at Courant number f on a periodic
row, and the integer part a cyclic store:

    F_j   = f (a_{j-1} + sl_{j-1} (1 - f) / 2)          (mass through face j, cells j-1 -> j)
    b_c   = a_c - (F_{c+1} - F_c)
    out[(c + n) mod ny] = b_c + add

with sl the van Leer slope of :func:`gridisc.kernels.radial.vanleer`. It is the exact cell
average of the piecewise-linear reconstruction over the displaced cell, so a row's sum is
conserved to round-off, a shift by a whole number of cells is exact (f = 0), the result is
bounded by the row's extrema (TVD), and a smooth row is shifted with a second-order error.
"""
from __future__ import annotations

import math

import numpy as np

from gridisc.errors import ConfigError
from gridisc.kernels._compile import jit
from gridisc.kernels.line import vanleer_select as _slope    # van Leer, branch-free


def boundary_shift(shear: float, lx: float, ly: float, t: float) -> float:
    """D = S Lx t reduced to [0, Ly): the y offset of the image box at x + Lx (length units).
    ``shear`` is S = q_shear Omega (the background flow is vy0 = -S x)."""
    if not (lx > 0 and ly > 0):
        raise ConfigError(f"shearing boundaries need Lx > 0 and Ly > 0 (got {lx}, {ly})")
    d = math.fmod(shear * lx * t, ly)
    return d + ly if d < 0.0 else d


@jit
def shift_row(src, s, add, dst):
    """:func:`shift_row_into` with a scratch row of its own (one allocation a call: for the
    callers outside a step's loop)."""
    shift_row_into(src, s, add, dst, np.empty(src.shape[0] + 1))


@jit
def shift_row_into(src, s, add, dst, flux):
    """dst(y) = src(y - s dy) + add on a periodic row (see the module docstring for the
    formula): the content moves by s cells towards +y. ``src`` and ``dst`` are distinct rows of
    ny values; s may be any real number (negative, or larger than ny). ``flux``: a scratch
    row of at least ny + 1 values (the step's callers keep one, so nothing is allocated).

    Two loops: the face fluxes F_0 .. F_ny into a scratch row (F_ny = F_0, the periodic
    face), a loop without a branch that vectorises, then the cyclic store in two runs over
    views (5.1 -> 4.0 us for the six rows of a noisy 512-wide field with the runs indexed
    dst[c + n], the same numbers as the one loop before 2026-12-24; with views, later that
    day on a slower machine, 9.7 -> 7.6 us, the same numbers again)."""
    ny = src.shape[0]
    fl = math.floor(s)
    f = s - fl
    if f >= 1.0:             # s a hair below an integer: f rounds up to 1
        fl += 1.0
        f = 0.0
    n = int(fl % ny)
    if ny == 1:
        dst[0] = src[0] + add
        return
    w = 0.5 * (1.0 - f)
    # flux through face c + 1, from cell c; face 0 (and its periodic copy, face ny) from
    # cell ny - 1
    last = src[ny - 1]
    flux[0] = f * (last + _slope(last - src[ny - 2], src[0] - last) * w)
    for c in range(ny - 1):
        a = src[c]
        am = src[c - 1] if c > 0 else last
        flux[c + 1] = f * (a + _slope(a - am, src[c + 1] - a) * w)
    flux[ny] = flux[0]
    # the cyclic store, cell c to dst[(c + n) mod ny], as two runs over views: with the
    # offset inside an index (dst[c + n]) numba checks every element for a negative index
    # and the loop does not vectorise (as in gridisc.kernels.azimuthal._store_shifted)
    m = ny - n
    d, a, f0, f1 = dst[n:], src[:m], flux[:m], flux[1:m + 1]
    for c in range(m):
        d[c] = (a[c] - f1[c]) + f0[c] + add
    d, a, f0, f1 = dst[:n], src[m:], flux[m:ny], flux[m + 1:]
    for c in range(n):
        d[c] = (a[c] - f1[c]) + f0[c] + add


@jit
def fill_shearing_ghosts(s, dv, i0, i1, ng, a, flux):
    """The shearing-periodic x ghosts of one field ``a`` (rows i0 - ng .. i1 + ng - 1 at least):

        a[i0 - ng + k] = shift_row(a[i1 - ng + k], +s) + dv
        a[i1 + k]      = shift_row(a[i0 + k],      -s) - dv        (0 <= k < ng)

    s = D / dy (cells, :func:`boundary_shift`), dv = S Lx for the total vy and 0 otherwise.
    Needs nx = i1 - i0 >= ng (the source rows are active rows). ``flux``: the scratch row of
    :func:`shift_row_into` (ny + 1 values)."""
    for k in range(ng):
        shift_row_into(a[i1 - ng + k], s, dv, a[i0 - ng + k], flux)
        shift_row_into(a[i0 + k], -s, -dv, a[i1 + k], flux)


def check_ghost_layout(n_rows: int, i0: int, i1: int, ng: int) -> None:
    """One-line ConfigError unless ``ng`` ghost rows fit on both sides of [i0, i1)."""
    if ng < 1 or i0 < ng or i1 + ng > n_rows or i1 - i0 < ng:
        raise ConfigError(f"shearing boundaries need ng >= 1 ghost rows on each side and at "
                          f"least ng active rows (rows {n_rows}, active {i0}..{i1}, ng {ng})")
