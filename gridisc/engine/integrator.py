"""The integrator (one step, in the order of :mod:`gridisc.engine.slots`) and the time step.

ZEUS/FARGO operator splitting, one step (:func:`gridisc.engine.slots.step_order`):

    boundaries: the ghost cells of the evolved fields
    sources:    hill -> self_gravity | sheet_gravity -> point_mass -> indirect_term ->
                forces -> artificial_viscosity -> hill (second half) -> compression_work ->
                beta_cooling (the gravity accumulators gr, gphi reset to their static part
                (point_mass), then each gravity operator ADDS its face accelerations; every
                source acts with the full dt, except hill: half of its rotation first, on
                the ghost rows the boundary pass just filled, and the other half after the
                velocity kicks (Strang))
    boundaries: again
    transport:  transport_r -> orbital_advection | transport_phi (the two sweeps swap order
                every step; boundaries after each)
    after:      wave_damping (then boundaries)

Each slot holds at most one operator.
"""
from __future__ import annotations

import math

import numpy as np

from gridisc.engine.slots import AFTER_SLOTS, SOURCE_SLOTS, TRANSPORT_SLOTS, one_per_slot
from gridisc.errors import PhysicalStateError

LIMITERS = ("sound", "advection", "artificial_viscosity")


class Timestep:
    """dt = C / max over rings of sqrt(hydro_i^2 + sum_ops row_i), capped by every operator's
    scalar max_dt, and the name of the term that bound it.

    The hydro terms come from one fused kernel per cell (which also checks that the state is
    physical): the sound crossing (always), the advection (with ``transport_r``; along phi with
    ``transport_phi``, or with the residual velocity only under ``orbital_advection``) and the
    artificial viscosity (with ``artificial_viscosity``). The azimuthal terms are included only
    when an azimuthal transport is active: a scene without one is axisymmetric by declaration,
    and then runs with nphi > 1 exactly as in 1D.

    Any operator may add its own term without an edit here: a per-ring (1/dt)^2 row
    (``row_dt_term``, :meth:`Operator.inv_dt2_rows`; since it is constant along a ring, adding
    it to the ring's largest hydro term is exact) or a scalar ``max_dt`` (``scalar_dt_term``).
    The global maximum goes through the run's communicator. The limiter is ``sound``,
    ``advection``, ``artificial_viscosity`` or the name of the operator whose term dominated.
    """

    def __init__(self, grid, eos, cfl, operators, comm=None):
        from gridisc.engine.comm import SerialComm
        from gridisc.kernels import LazyKernel
        # the radial rate kernels, imported on first use (a 1D grid uses the line kernel)
        self._rate_radial = LazyKernel("radial", "compute_rate_radial")
        self._rate_radial_rows = LazyKernel("radial", "compute_rate_radial_rows")
        self.grid, self.eos, self.cfl = grid, eos, cfl
        self.comm = comm if comm is not None else SerialComm()
        terms = {t for op in operators for t in op.rate_terms}
        self.use_adv = "advection_r" in terms
        av = [op for op in operators if "artificial_viscosity" in op.rate_terms]
        self.use_av = bool(av)
        self.q2 = av[0].q2 if av else 0.0
        self.azimuthal = [op for op in operators if op.slot == "azimuthal_transport"]
        self.two_d = bool(self.azimuthal)
        if self.two_d:
            from gridisc.kernels.azimuthal import compute_rate_2d
            self._rate_2d = compute_rate_2d
        self.row_ops = [op for op in operators if op.row_dt_term]
        self.scalar_ops = [op for op in operators if op.scalar_dt_term]
        n = grid.n
        if self.two_d or self.row_ops:
            self.rate_row = np.zeros(n)
            self.which_row = np.zeros(n, dtype=np.int64)
            self.bad_row = np.full(n, -1, dtype=np.int64)
        self.op_rows = {op.name: np.zeros(n) for op in self.row_ops}
        self.tot_row = np.zeros(n)
        # a 1D grid: the rate kernel on contiguous vectors (the same numbers;
        # ZeusSolver._generic_path sets ``line`` False, for tests)
        self.line = grid.is_1d and not self.two_d and not self.row_ops
        self._inv_dr_c = 1.0 / grid.dr_c
        if self.line:
            from gridisc.kernels.line import compute_rate_line
            self._rate_line = compute_rate_line

    def _hydro_rows(self, state, t, step) -> None:
        """Each ring's hydro rate into rate_row (its term in which_row), and an unphysical
        cell refused in one line."""
        self._fill_rate_rows(state)
        g = self.grid
        a = slice(g.i0, g.i1)
        if self.bad_row[a].max() >= 0:
            i = int(np.argmax(self.bad_row[a] >= 0)) + g.i0
            raise PhysicalStateError(_bad_message(state, g, i, int(self.bad_row[i]), t, step))

    def _fill_rate_rows(self, state) -> None:
        """The fused rate kernel of the 2D grid or of the radial rings into rate_row,
        which_row and bad_row (the first bad cell of each ring's, or -1)."""
        g = self.grid
        if self.two_d:
            vbar = self.azimuthal[0].shift_velocity(state)
            self._rate_2d(state["sigma"], state["e"], state["vr"], state["vphi"], vbar,
                          g.dr_c, g.h_c, g.dphi, self.eos.gamma, self.q2, True, self.use_av,
                          g.i0, g.i1, self.rate_row, self.which_row, self.bad_row)
        else:
            self._rate_radial_rows(
                state["sigma"], state["e"], state["vr"], g.dr_c, self.eos.gamma, self.q2,
                self.use_adv, self.use_av, g.i0, g.i1, self.rate_row, self.which_row,
                self.bad_row)

    def __call__(self, state, t: float, step: int) -> tuple[float, str]:
        g = self.grid
        a = slice(g.i0, g.i1)
        if self.two_d or self.row_ops:
            self._hydro_rows(state, t, step)
            if not self.row_ops:
                k = int(np.argmax(self.rate_row[a]))
                rate, which = float(self.rate_row[a][k]), LIMITERS[int(self.which_row[a][k])]
            else:
                tot = self.tot_row
                np.multiply(self.rate_row, self.rate_row, out=tot)
                for op in self.row_ops:
                    row = self.op_rows[op.name]
                    row[...] = 0.0
                    op.inv_dt2_rows(state, row)
                    tot += row
                k = int(np.argmax(tot[a])) + g.i0
                rate = math.sqrt(float(tot[k]))
                which, best = LIMITERS[int(self.which_row[k])], self.rate_row[k] ** 2
                for op in self.row_ops:
                    if self.op_rows[op.name][k] > best:
                        which, best = op.name, self.op_rows[op.name][k]
        else:
            if self.line:
                rate, w, bad = self._rate_line(state["sigma"], state["e"], state["vr"],
                                               self._inv_dr_c, self.eos.gamma, self.q2,
                                               self.use_adv, self.use_av, g.i0, g.i1,
                                               self.tot_row)
            else:
                rate, w, bad = self._rate_radial(
                    state["sigma"], state["e"], state["vr"], g.dr_c, self.eos.gamma, self.q2,
                    self.use_adv, self.use_av, g.i0, g.i1)
            if bad >= 0:
                i, j = divmod(bad, g.nphi)
                raise PhysicalStateError(_bad_message(state, g, i, j, t, step))
            which = LIMITERS[w]
        return self._finish(self.comm.max(rate), which, state, t, step)

    def _finish(self, rate: float, which: str, state, t: float, step: int) -> tuple[float, str]:
        """dt = C / rate (the global rate), capped by every scalar max_dt (a global minimum),
        and the name of the term that bound it; a one-line error when nothing limits it."""
        if rate <= 0.0 and not self.scalar_ops:
            raise PhysicalStateError(f"step {step}, t={t:.6g}: zero signal speed everywhere; "
                                     f"cannot set a time step")
        dt = self.cfl / rate if rate > 0.0 else math.inf
        for m, op in enumerate(self.scalar_ops):
            dt_op = self._scalar_dt(m, op, state)
            if dt_op < dt:
                dt, which = dt_op, op.name
        if not math.isfinite(dt):
            raise PhysicalStateError(f"step {step}, t={t:.6g}: no term limits the time step")
        return dt, which

    def _scalar_dt(self, m: int, op, state) -> float:
        """The whole grid's ``op.max_dt`` (scalar op number m): a global minimum."""
        return self.comm.min(float(op.max_dt(state)))


def _bad_message(state, g, i, j, t, step) -> str:
    vals = {k: float(state[k][i, j]) for k in ("sigma", "e", "vr", "vphi") if k in state}
    bad = [k for k, v in vals.items() if v != v] + \
        [k for k in ("sigma",) if k in vals and vals[k] <= 0] + \
        [k for k in ("e",) if k in vals and vals[k] < 0]
    if "vr" in state and state["vr"][i + 1, j] != state["vr"][i + 1, j]:
        bad.append("vr (outer face)")
    what = ", ".join(dict.fromkeys(bad)) or "a field"
    where = f"cell (ir={i - g.i0}, jphi={j}) at r={g.r_c[i]:.6g}"
    shown = ", ".join(f"{k}={v:.4g}" for k, v in vals.items())
    return f"unphysical state after step {step} at t={t:.6g}: {what} bad ({shown}) in {where}"


class _SecondPart:
    """An operator's second part (:attr:`Operator.second_slot`) as a source of the step: its
    ``apply`` is the operator's ``apply_second``; timed under the operator's name."""
    gravity = False
    per_step = True

    def __init__(self, op):
        self.op, self.name, self.slot = op, op.name, op.second_slot
        self.writes = op.writes

    def apply(self, state, dt: float) -> None:
        self.op.apply_second(state, dt)


class Integrator:
    """Runs the operators in slot order."""

    def __init__(self, operators, boundaries, state, comm=None):
        by_slot = one_per_slot(operators, "")       # each slot is known (Operator checks it)
        self.sources = [by_slot[s] if by_slot[s].slot == s else _SecondPart(by_slot[s])
                        for s in SOURCE_SLOTS if s in by_slot and by_slot[s].per_step]
        self.transport = [by_slot[s] for s in TRANSPORT_SLOTS if s in by_slot]
        self.after = [by_slot[s] for s in AFTER_SLOTS if s in by_slot]
        self.boundaries = boundaries
        self.state = state
        self.evolved = state.evolved       # the same arrays for the whole run
        #: per source, the evolved fields it writes (the sheet's pass after each source)
        self._wrote = {op.name: {k: a for k, a in self.evolved.items() if k in op.writes}
                       for op in self.sources}
        # the gravity accumulators: every gravity operator adds its share. The static part
        # (static_gravity, e.g. the point mass) is summed once; if any gravity operator works
        # every step, the accumulators are reset to that static part at the start of each step
        self.gravity_static: dict[str, np.ndarray] = {}
        # (the sheet's gravity is a potential that forces differences, with no accumulators)
        gravity = [op for op in operators if type(op).gravity]     # the declaration
        if gravity and "gr" in state:
            gr = state["gr"]
            gphi = state.get("gphi")
            gr[...] = 0.0
            if gphi is not None:
                gphi[...] = 0.0
            for op in gravity:
                op.static_gravity(gr, gphi)
            if any(type(op).per_step for op in gravity):
                self.gravity_static = {k: state[k].copy() for k in ("gr", "gphi") if k in state}
                # the first per-step gravity source may write static + its share itself
                first = next((op for op in self.sources if type(op).gravity), None)
                taken = set(first.take_gravity_reset(self.gravity_static)) if first else set()
                self._reset_keys = [k for k in self.gravity_static if k not in taken]
        # a 1D scene: the whole step in one kernel call when its operators allow it
        # (gridisc.engine.line_step; ZeusSolver._generic_path sets it None, for tests)
        self.line = None
        if state.grid.is_1d:
            from gridisc.engine.comm import SerialComm
            from gridisc.engine.line_step import LineStep
            self.line = LineStep.build(self, state, comm if comm is not None else SerialComm())

    def advance(self, dt: float, step: int, timed=None) -> None:
        """One step. ``timed(name, fn)`` (used by ``bench``) wraps each operator and each
        boundary pass, to time them; None runs them directly. A 1D scene with the fast
        path (:attr:`line`) runs it unless the step is timed (the timings are per operator)
        or an operator's ``apply`` has been replaced (:meth:`LineStep.current`)."""
        if self.line is not None and timed is None and self.line.current():
            self.line.advance(dt)
            return
        state, bc, ev = self.state, self.boundaries, self.evolved

        def run(name, fn):
            if timed is None:
                fn()
            else:
                timed(name, fn)

        def boundaries():
            bc.apply(ev)

        run("boundaries", boundaries)
        if self.gravity_static and self._reset_keys:
            run("gravity_reset", self._reset_gravity)
        # on the shearing sheet each source is followed by a boundary pass over the evolved
        # fields it wrote (its ``writes``): the face at x = -Lx/2 is evolved and its image at
        # +Lx/2 is a ghost, which the next source reads; the ghosts of the fields it left
        # alone are already those of the pass before (the passes of the sources all stand at
        # the step's start), so every ghost after the sources is as a full pass leaves it
        each = getattr(bc, "time_dependent", False)
        # a run decomposed over MPI ranks (gridisc.engine.mpi): the ghost rings between two
        # sources are a neighbour's active rings, which the next source must see updated
        halo = getattr(bc, "exchange", None)
        for op in self.sources:
            run(op.name, lambda op=op: op.apply(state, dt))
            if each and self._wrote[op.name]:
                run("boundaries", lambda op=op: bc.apply(self._wrote[op.name]))
            elif halo is not None and op is not self.sources[-1] and self._wrote[op.name]:
                # only the evolved fields it wrote: the others' ghosts are still fresh
                run("halo", lambda op=op: halo(self._wrote[op.name]))
        if not each:
            run("boundaries", boundaries)
        sweeps = self.transport if step % 2 == 0 else self.transport[::-1]
        for op in sweeps:
            run(op.name, lambda op=op: op.apply(state, dt))
            run("boundaries", boundaries)
        if self.after:
            for op in self.after:
                run(op.name, lambda op=op: op.apply(state, dt))
            run("boundaries", boundaries)

    def _reset_gravity(self) -> None:
        for k in self._reset_keys:
            np.copyto(self.state[k], self.gravity_static[k])
