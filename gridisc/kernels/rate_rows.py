"""The radial time-step rate per ring, squared: for a time step decomposed over ranks.

:func:`gridisc.kernels.radial.compute_rate_radial` keeps one running maximum over all cells;
split over ranks, the rings' maxima are gathered and the first largest taken. This kernel gives
those maxima *before* the square root (two squared rates that differ can have one square
root), so the first ring with the largest one is the cell the serial kernel picks.
"""
from __future__ import annotations

from gridisc.kernels._compile import jit
from gridisc.kernels.radial import ring_rate


@jit
def compute_rate_radial_sq_rows(sigma, e, vr, dr_c, gamma, q2, use_adv, use_av, i0, i1,
                                tot_row, which_row, bad_row):
    """Per ring i0 <= i < i1: ``tot_row[i]`` = max over j of 1/dt^2 of cell (i, j)
    (:func:`gridisc.kernels.radial.cell_rate`, before the square root; 0 if no cell is
    positive), ``which_row[i]`` its dominant term at the first such cell, ``bad_row[i]`` the
    first unphysical j, else -1."""
    for i in range(i0, i1):
        tot, wh, bad = ring_rate(sigma, e, vr, None, 0.0, i, 1.0 / dr_c[i], 0.0, gamma, q2,
                                 use_adv, use_av, 0.0, 0)
        tot_row[i] = tot
        which_row[i] = wh
        bad_row[i] = bad
