"""The State: named float64 arrays ``[i_r, j_phi]`` with radial ghost cells.

Only the fields the active operators and the scene need are allocated. :data:`FIELDS` holds the
core fields as :class:`~gridisc.mesh.fields.FieldSpec` (centring, parity under a radial
reflection, doc, unit (code units: G = M_star = r0 = 1, t0 = 1/Omega(r0)), whether the
boundaries apply and whether snapshots save them); an
operator that creates a field declares its own spec, and :func:`field_registry` joins them.

Each field's data start on a cache line (64 bytes, the width of an AVX-512 vector), the k-th
field of a State (k :data:`FIELD_STAGGER`) mod 4096 bytes past a page boundary
(:func:`field_array`); so does every row when nphi is a multiple of 8. numpy's own
allocations began 16 bytes apart modulo the 4 kB page (offsets 3120, 3136, 3152, 3168 for
Sigma, e, vr, vphi at 512^2), so that every vector load of the kernels' rows straddled two
cache lines. Aligned, with the same bits, the 2D step at 512^2 is 3-7 % shorter: 5-7 % in
one process alternating the two (disc 2.76-3.02 -> 2.57-2.81 ms, sheet-sg 4.82-4.88 ->
4.55-4.57 ms), 2-3 % for the disc and 4-7 % for sheet-sg in the bench (docs/bench.md). The
stagger keeps the fields that a kernel sweeps together at the same index from starting in
the same cache sets; it timed 1 % faster than page-aligned fields, within the noise.
"""
from __future__ import annotations

import numpy as np

from gridisc.mesh.fields import FIELDS, FieldSpec


#: bytes between the page offsets of consecutive fields (9 cache lines: coprime with the 64
#: lines of a page, so the first 64 fields of a State start at distinct page offsets)
FIELD_STAGGER = 9 * 64
PAGE = 4096


def field_array(shape, k: int = 0) -> np.ndarray:
    """A zeroed float64 C-contiguous array of ``shape`` whose data (if not empty) start
    (k FIELD_STAGGER) mod PAGE bytes past a page boundary (a view into a buffer two pages
    longer than the data)."""
    n = int(np.prod(shape))
    pad = (PAGE + PAGE) // 8
    buf = np.zeros(n + pad)
    start = ((-buf.ctypes.data) % PAGE + (k * FIELD_STAGGER) % PAGE) // 8
    return buf[start:start + n].reshape(shape)


class State(dict):
    """A dict of field name -> array of shape (grid.n, grid.nphi)."""

    def __init__(self, grid, names, specs: dict[str, FieldSpec] | None = None):
        super().__init__()
        self.grid = grid
        self.specs = specs if specs is not None else FIELDS
        for name in names:
            if name not in self.specs:
                raise KeyError(f"unknown field {name!r}")
            self[name] = field_array((grid.n, grid.nphi), len(self))

    @property
    def evolved(self) -> dict[str, np.ndarray]:
        """The fields the boundary conditions apply to (the evolved ones), in a fixed order."""
        return {k: v for k, v in self.items() if self.specs[k].boundaries}

    @property
    def saved(self) -> dict[str, np.ndarray]:
        return {k: v for k, v in self.items() if self.specs[k].save}

    def active(self, name: str) -> np.ndarray:
        return self[name][self.grid.active]

    def copy_evolved(self) -> dict[str, np.ndarray]:
        return {k: v.copy() for k, v in self.evolved.items()}

    def restore(self, saved: dict[str, np.ndarray]) -> None:
        for k, v in saved.items():
            self[k][...] = v
