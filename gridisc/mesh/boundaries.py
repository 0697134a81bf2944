"""Radial boundary conditions; the azimuth is periodic (no ghost cells in phi).

Each field carries its radial centring: ``cell`` (sigma, e, vphi) or ``face`` (vr on the inner
face of its cell), and its parity under reflection (vr is odd, everything else even). With
ghost cells ``0 <= g < i0`` and ``i1 <= g < n``:

- ``reflecting``: a wall. Cells mirror, ghost(i0-1-k) = active(i0+k); the boundary face has
  vr = 0 and face ghosts mirror with a sign change, vr(i0-1-k) = -vr(i0+1+k).
- ``outflow``: zero gradient in every field, vr included (transmissive; inflow allowed), as
  used for shock tubes.
- ``open``: zero gradient, but the boundary-face velocity is clipped so nothing flows in
  (vr <= 0 at the inner edge, vr >= 0 at the outer edge): the disc boundary.
- ``fixed``: ghost cells and the boundary face hold their initial values forever.
- ``shearing``: the sheet's shearing-periodic x boundaries (both sides; sheet geometry only):
  a ghost row is the row one box length away, shifted in y by D = S Lx t
  (:mod:`gridisc.mesh.shearing`); the face at x = +Lx/2 is the image of the one at -Lx/2.
  The time is the solver's ``clock.t_shift`` (the time the state's y positions stand at).
"""
from __future__ import annotations

import numpy as np

from gridisc.errors import ConfigError

KINDS = ("reflecting", "outflow", "open", "fixed", "shearing")


class RadialBoundaries:
    """Applies the inner and outer radial conditions to a set of fields."""

    def __init__(self, grid, inner: str, outer: str, centring: dict[str, str],
                 parity: dict[str, int], clock=None):
        for side, kind in (("inner", inner), ("outer", outer)):
            if kind not in KINDS:
                raise ConfigError(f"boundary.{side}={kind!r} is not one of {', '.join(KINDS)}")
        shearing = (inner == "shearing", outer == "shearing")
        if any(shearing) and not all(shearing):
            raise ConfigError(f"boundary.inner={inner} and boundary.outer={outer}: shearing "
                              f"boundaries pair the two sides; set both to shearing")
        if all(shearing) and grid.geometry != "sheet":
            raise ConfigError("shearing boundaries need grid.geometry=sheet")
        if grid.geometry == "sheet" and not all(shearing):
            raise ConfigError("a sheet grid has shearing boundaries: set boundary.inner and "
                              "boundary.outer to shearing")
        #: the ghost rows depend on the time (the solver rebuilds them when it changes)
        self.time_dependent = all(shearing)
        # the shearing remap's scratch row (gridisc.mesh.shearing.shift_row_into)
        self._flux = np.empty(grid.nphi + 1) if self.time_dependent else None
        if self.time_dependent:
            from gridisc.mesh.shearing import check_ghost_layout
            check_ghost_layout(grid.n, grid.i0, grid.i1, grid.ng)
            if clock is None:
                raise ValueError("shearing boundaries need the solver's clock")
        self.clock = clock
        self.grid, self.inner, self.outer = grid, inner, outer
        self.centring, self.parity = centring, parity
        self._held: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._line: tuple[list[str], np.ndarray] | None = None

    def hold(self, fields: dict[str, np.ndarray]) -> None:
        """Remember the current ghost (and boundary-face) values for ``fixed`` sides."""
        ng, i1 = self.grid.ng, self.grid.i1
        for name, a in fields.items():
            lo = a[: ng + (1 if self.centring[name] == "face" else 0)].copy()
            hi = a[i1:].copy()
            self._held[name] = (lo, hi)
        if self._line is not None:
            self._fill_line()

    def line_codes(self, names: list[str]) -> tuple[np.ndarray, np.ndarray]:
        """For the 1D fast path (:func:`gridisc.kernels.line.apply_boundaries_fields`), the
        fields ``names`` in order: codes (k, 4) int64 = (face, odd, inner kind, outer kind),
        a kind being its index in :data:`KINDS`, and held (k, 2, ng + 1): each field's held
        ``fixed`` values, lo then hi (zeros on a side that is not fixed). Later calls of
        :meth:`hold` refill the held array in place."""
        ng = self.grid.ng
        codes = np.zeros((len(names), 4), dtype=np.int64)
        held = np.zeros((len(names), 2, ng + 1))
        for k, name in enumerate(names):
            codes[k] = (self.centring[name] == "face", self.parity[name] < 0,
                        KINDS.index(self.inner), KINDS.index(self.outer))
        self._line = (list(names), held)
        self._fill_line()
        return codes, held

    def _fill_line(self) -> None:
        names, held = self._line
        for k, name in enumerate(names):
            if name in self._held:
                lo, hi = self._held[name]
                held[k, 0, :lo.shape[0]] = lo[:, 0]
                held[k, 1, :hi.shape[0]] = hi[:, 0]
            elif "fixed" in (self.inner, self.outer):
                raise ValueError(f"boundaries: {name} has no held values for a fixed side")

    def apply(self, fields: dict[str, np.ndarray]) -> None:
        if self.time_dependent:
            self._shearing(fields)
            return
        for name, a in fields.items():
            self._side(name, a, "inner", self.inner)
            self._side(name, a, "outer", self.outer)

    def _shearing(self, fields: dict[str, np.ndarray]) -> None:
        """Both x sides of the sheet at the clock's time: each ghost row the row one box length
        away, shifted by D = S Lx t (:func:`gridisc.mesh.shearing.fill_shearing_ghosts`; no
        velocity offset: the sheet stores the deviation vy' in vphi)."""
        from gridisc.mesh.shearing import boundary_shift, fill_shearing_ghosts
        g = self.grid
        s = boundary_shift(g.shear, g.lx, g.ly, self.clock.t_shift) / g.dphi
        for a in fields.values():
            fill_shearing_ghosts(s, 0.0, g.i0, g.i1, g.ng, a, self._flux)

    def _side(self, name: str, a: np.ndarray, side: str, kind: str) -> None:
        ng, i0, i1 = self.grid.ng, self.grid.i0, self.grid.i1
        face = self.centring[name] == "face"
        odd = self.parity[name] < 0
        if kind == "fixed":
            lo, hi = self._held[name]
            if side == "inner":
                a[: lo.shape[0]] = lo
            else:
                a[i1:] = hi
            return
        if side == "inner":
            if face:
                if kind == "reflecting":
                    a[i0] = 0.0
                    for k in range(ng):
                        a[i0 - 1 - k] = -a[i0 + 1 + k]
                else:
                    a[i0] = a[i0 + 1] if kind == "outflow" else np.minimum(a[i0 + 1], 0.0)
                    a[:i0] = a[i0]
            else:
                if kind == "reflecting":
                    for k in range(ng):
                        a[i0 - 1 - k] = -a[i0 + k] if odd else a[i0 + k]
                else:
                    a[:i0] = a[i0]
        else:
            n = a.shape[0]
            if face:
                if kind == "reflecting":
                    a[i1] = 0.0
                    for k in range(n - i1 - 1):
                        a[i1 + 1 + k] = -a[i1 - 1 - k]
                else:
                    a[i1] = a[i1 - 1] if kind == "outflow" else np.maximum(a[i1 - 1], 0.0)
                    a[i1 + 1:] = a[i1]
            else:
                if kind == "reflecting":
                    for k in range(n - i1):
                        a[i1 + k] = -a[i1 - 1 - k] if odd else a[i1 - 1 - k]
                else:
                    a[i1:] = a[i1 - 1]
