"""The ZEUS/FARGO solver: builds a scene's grid, State and operators (in slot order) and
advances them with the integrator; the interface every solver offers is described in
:mod:`gridisc.engine.solvers`."""
from __future__ import annotations


import numpy as np

from gridisc.errors import ConfigError, GridiscError
from gridisc.config.schema import CORE_SECTIONS
from gridisc.engine.comm import SerialComm
from gridisc.engine.initial import SceneContext, check_fields, initial_fields
from gridisc.engine.integrator import Integrator, Timestep
from gridisc.engine.contract import sort_by_slot
from gridisc.engine.solution import Solution
from gridisc.gravity.lazy import LazyFFT
from gridisc.mesh.boundaries import RadialBoundaries
from gridisc.mesh.eos import IdealGas
from gridisc.mesh.fields import FIELDS, field_registry
from gridisc.mesh.grid import Grid
from gridisc.mesh.state import State
from gridisc.physics import REGISTRY
from gridisc.physics.base import BuildContext, Clock, field_names


def _set_threads(n: int) -> None:
    from gridisc.engine.threads import check_threads
    check_threads(n)                 # the one message, shared with the sweep's validation
    import numba
    numba.set_num_threads(n)


CFL_SHOCKS = 0.5     # the cfl up to which the shock heating is the scheme's (run.cfl's default)


class ZeusSolver:
    """The staggered ZEUS/FARGO finite-difference solver."""
    name = "zeus"

    def __init__(self, cfg, problem):
        self.cfg = cfg
        self.grid = grid = Grid.from_config(cfg.grid)
        self.eos = eos = IdealGas(cfg.eos.gamma)
        params = cfg.get(problem.name)
        self.comm = self._communicator(cfg)
        self.clock = Clock()
        fft = self._fft_provider(cfg)
        scene_ctx = SceneContext(cfg, fft=fft)
        init = initial_fields(problem, grid, params, eos, cfg, scene_ctx)
        # the grid the state and the operators live on: the whole grid on one process, a
        # rank's rings (gridisc.engine.decomposed) on many; the initial fields cut to it
        self.lgrid = lgrid = self._local_grid(grid)
        init = self._local_fields(init)
        _set_threads(cfg.run.threads)
        # built in step order; azimuthal operators are not built at all on a 1D grid
        classes = [REGISTRY[n] for n in sort_by_slot(cfg.physics)]
        classes = [c for c in classes if not (c.needs_2d and lgrid.is_1d)]
        op_params = {c.name: cfg.get(c.name) if c.Params else None for c in classes}
        specs = field_registry(classes, op_params)
        azimuthal = any(c.slot == "azimuthal_transport" for c in classes)
        wanted = set(init).union(*(field_names(c, op_params[c.name]) for c in classes))
        names = [k for k in specs if k in wanted          # core fields first, in their order
                 and (azimuthal or not specs[k].needs_2d)]
        self.state = state = State(lgrid, names, specs)
        for k, a in init.items():
            state[k][...] = a
        initial = {}
        for k, a in init.items():
            a = a.copy()
            a.setflags(write=False)
            initial[k] = a
        self.gm = scene_ctx.gm
        ctx = BuildContext(grid=lgrid, eos=eos, sections={k: cfg.get(k) for k in CORE_SECTIONS},
                           physics=tuple(c.name for c in classes), gm=scene_ctx.gm,
                           smoothing=scene_ctx.smoothing, rng=scene_ctx.rng, comm=self.comm,
                           azimuthal=azimuthal, cfl=cfg.run.cfl, threads=cfg.run.threads,
                           initial=initial, clock=self.clock, _fft=fft)
        self.ctx = ctx
        self.operators = [cls(ctx.for_operator(cfg.get(cls.name) if cls.Params else None))
                          for cls in classes]
        for op in self.operators:
            op.link(self.operators)
        ev = state.evolved
        self.boundaries = self._exchange(RadialBoundaries(
            lgrid, cfg.boundary.inner, cfg.boundary.outer,
            {k: specs[k].radial_centring for k in ev}, {k: specs[k].parity for k in ev},
            clock=self.clock))
        self.boundaries.hold(ev)
        self.boundaries.apply(ev)
        self.integrator = Integrator(self.operators, self.boundaries, state, self.comm)
        self._evolved = ev          # the same arrays for the whole run (as the integrator's)
        self.timestep = self._timestep_class(lgrid, eos, cfg.run.cfl, self.operators,
                                             self.comm)
        self.physics = tuple(op.name for op in self.operators)
        self.history_quantities = self._history_quantities(problem, params)
        self.history_columns = self._history_columns(problem)
        self._rows = np.zeros((4, lgrid.n))
        from gridisc.kernels.diagnostics import row_integrals   # loaded with the solver
        self._row_integrals = row_integrals
        self.initial = self.solution(0.0)
        if cfg.run.cfl > CFL_SHOCKS and "artificial_viscosity" in self.physics:
            # stable up to 1, but the viscous heating of a shock depends on the time step
            # above it (the shock test's entropy integral +22 % at cfl = 1 against 0.5, nr =
            # 1000; +11 % at nr = 3000): said (once the solver is built, so not before an
            # operator's refusal), since a run there is not the scheme's answer
            import logging
            logging.getLogger("gridisc").warning(
                "run.cfl=%g: above %g the artificial viscosity's shock heating changes with "
                "the time step (the shock test's entropy integral +22 %% at cfl = 1, nr = "
                "1000); use cfl <= %g for shock heating", cfg.run.cfl, CFL_SHOCKS, CFL_SHOCKS)

    # -- what a decomposed run replaces (gridisc.engine.decomposed) ---------------------------
    _timestep_class = Timestep

    def _communicator(self, cfg):
        return SerialComm()

    def _local_grid(self, grid):
        return grid

    def _fft_provider(self, cfg):
        return LazyFFT(cfg.run.threads)

    def _local_fields(self, init: dict) -> dict:
        return init

    def _exchange(self, boundaries):
        return boundaries

    def _history_quantities(self, problem, params) -> dict:
        """key -> f() of the operators' and the scene's declared history quantities. A key is
        a column name (f returns a float) or a tuple of names computed together (f returns
        one value per name, in order)."""
        out = {}
        # the columns every history has (diagnostics) and the run's own (Simulation)
        seen = {"step", "t", "dt", "limiter", "mass", "e_int", "e_kin", "angular_momentum"}
        g, s, eos = self.lgrid, self.state, self.eos

        def claim(names, who):
            for name in names:
                if name in seen:
                    raise ConfigError(f"{who}: history quantity {name} is declared twice (a "
                                      f"core column, or by two operators or the scene)")
                seen.add(name)
        for op in self.operators:
            for name, fn in op.history().items():
                claim((name,), f"operator {op.name}")
                out[name] = (lambda fn=fn, p=op.params: fn(g, s, eos, p))
        for key, fn in problem.history.items():
            claim(key if isinstance(key, tuple) else (key,), f"problem {problem.name}")
            out[key] = (lambda fn=fn: fn(g, s, eos, params))
        return out

    def _history_columns(self, problem) -> dict:
        """name -> {"units", "long_name"} of the declared history quantities that have them
        (``Operator.history_units``, the scene's ``HISTORY_UNITS``): the history's sidecar. A
        scene whose units are not the disc's (the shearing sheet) may restate there the units of
        the operators' columns and of the core ones (mass, energies, momentum, time)."""
        from gridisc.io.history import COLUMNS
        units = {}
        for op in self.operators:
            units.update(op.history_units)
        units.update(problem.history_units)        # the scene knows its own units best
        names = {n for key in self.history_quantities
                 for n in (key if isinstance(key, tuple) else (key,))}
        core = {n for n in COLUMNS if n in problem.history_units}
        return {n: {"units": u, "long_name": ln} for n, (u, ln) in units.items()
                if n in names or n in core}

    def _generic_path(self) -> None:
        """Run the generic step and time step even on a 1D grid (the fast path's reference in
        the tests; the results are the same bit for bit, only slower)."""
        self.integrator.line = None
        self.timestep.line = False

    @property
    def fast_path(self) -> bool:
        """Whether the step runs the 1D fast path (:mod:`gridisc.engine.line_step`)."""
        return self.integrator.line is not None

    @property
    def n_cells(self) -> int:
        return self.grid.nr * self.grid.nphi

    def max_dt(self, t: float, step: int) -> tuple[float, str]:
        return self.timestep(self.state, t, step)

    def check(self, t: float, step: int) -> None:
        self.timestep(self.state, t, step)

    def check_initial(self) -> None:
        """Every evolved field finite, sigma > 0 and e >= 0 on the active cells, before the
        first output; the error names the field, the cell and its value."""
        check_fields(self.state, self.lgrid)
        self.check(0.0, 0)

    def copy_state(self, into: dict | None = None) -> dict:
        """The evolved fields, copied into ``into`` (reused, so no allocation per step), and the
        operators' run-state scalars."""
        ev = self._evolved
        if into is None:
            into = {k: v.copy() for k, v in ev.items()}
        else:
            for k, v in ev.items():
                np.copyto(into[k], v)
        into["_ops"] = {op.name: op.run_state() for op in self.operators}
        return into

    def restore_state(self, saved: dict) -> None:
        self.state.restore({k: v for k, v in saved.items() if k != "_ops"})
        for op in self.operators:
            op.load_run_state(saved["_ops"].get(op.name, {}))

    def solver_state(self) -> dict:
        """What a snapshot must carry beyond the fields: the operators' run-state scalars."""
        return {f"{op.name}.{k}": np.float64(v) for op in self.operators
                for k, v in op.run_state().items()}

    def load_solver_state(self, values: dict) -> None:
        for op in self.operators:
            prefix = op.name + "."
            op.load_run_state({k[len(prefix):]: float(v) for k, v in values.items()
                               if k.startswith(prefix)})

    def set_time(self, t: float) -> None:
        """The time of the state (before each step, and after a restart): on the shearing
        sheet the ghost rows depend on it, and are rebuilt for it."""
        if t != self.clock.t or t != self.clock.t_shift:
            self.clock.set(t)
            if self.boundaries.time_dependent:
                self.boundaries.apply(self._evolved)

    def advance(self, dt: float, step: int) -> None:
        self.integrator.advance(dt, step)
        self.end_step_clock(dt)

    def end_step_clock(self, dt: float) -> None:
        """After the integrator's step of ``dt``: the clock at the step's end (the shearing
        sheet's ghosts stand there); nothing on a grid whose boundaries do not depend on
        time. Also what ``bench`` runs after each timed step, so that its sheet steps at
        the times a run does (before 2026-12-25 its clock stayed at t = 0)."""
        if self.boundaries.time_dependent:
            # the ghosts a step leaves stand at its end, as a restart at that time rebuilds
            # them: the azimuthal sweep already moved the rows (and the passes after it) there;
            # without one (a sheet one cell wide) the last pass is redone at the end time
            end = self.clock.t + dt
            again = self.clock.t_shift != end
            self.clock.set(end)
            if again:
                self.boundaries.apply(self._evolved)

    def outputs_due(self, due: bool) -> None:
        """Whether an output follows the next step (:meth:`Operator.outputs_due`)."""
        for op in self.operators:
            op.outputs_due(due)

    def refresh_outputs(self, stepped: bool) -> None:
        """Output-only fields up to date with the state (:meth:`Operator.refresh_outputs`)."""
        for op in self.operators:
            op.refresh_outputs(self.state, stepped)

    def fields(self) -> dict[str, tuple[np.ndarray, str]]:
        """The fields snapshots save (declared ``save``), with their centring."""
        specs = self.state.specs
        out = {}
        for k in self.state.saved:
            attrs = {"doc": specs[k].doc, "units": specs[k].units}
            if k not in FIELDS:
                attrs["long_name"] = specs[k].doc       # the core fields have short names
            out[k] = (self.state.active(k), specs[k].centring, attrs)
        return out

    def snapshot_attrs(self) -> dict:
        out = {}
        for op in self.operators:
            out.update(op.snapshot_attrs())
        return out

    def load_fields(self, fields: dict[str, np.ndarray]) -> None:
        """Load the evolved fields of a snapshot (derived saved fields are recomputed)."""
        ev = self.state.evolved
        for k, a in fields.items():
            if k in ev:
                self.state[k][self.lgrid.active] = a
        self.boundaries.apply(ev)

    def solution(self, t: float) -> Solution:
        return self._solution_of(t, self.lgrid, self.state)

    def _solution_of(self, t: float, g, s) -> Solution:
        """The Solution of the state ``s`` on the grid ``g`` (a decomposed run: the whole
        state, gathered)."""
        a = g.active
        vr = s["vr"]
        vr_c = 0.5 * (vr[g.i0:g.i1] + vr[g.i0 + 1:g.i1 + 1])
        vphi_c = None
        if "vphi" in s:
            v = s.active("vphi")
            vphi_c = 0.5 * (v + np.roll(v, -1, axis=1))
        return Solution(t=t, r=g.r_c[a], r_f=g.r_f[g.i0:g.i1 + 1], sigma=s["sigma"][a].copy(),
                        p=self.eos.pressure(s["e"][a]), vr=vr_c, vphi=vphi_c,
                        gamma=self.eos.gamma, geometry=g.geometry,
                        vr_faces=vr[g.i0:g.i1].copy(), initial=getattr(self, "initial", None),
                        gm=self.gm, config=self.cfg, attrs=self.snapshot_attrs(),
                        cell_fields=self._cell_fields(g, s))

    def _cell_fields(self, g, s) -> dict[str, np.ndarray]:
        """The operators' saved cell-centred fields on the active cells, read-only views."""
        a, out = g.active, {}
        for k in s.saved:
            if k not in FIELDS and s.specs[k].centring == "cell":
                v = s[k][a]
                v.setflags(write=False)
                out[k] = v
        return out

    def diagnostics(self) -> dict[str, float]:
        g, s = self.lgrid, self.state
        for op in self.operators:
            op.before_history(s)
        has_vphi = "vphi" in s
        vphi = s["vphi"] if has_vphi else s["sigma"]
        self._row_integrals(s["sigma"], s["e"], s["vr"], vphi, has_vphi, g.vol_c, g.dphi,
                            g.h_c, g.omega_frame, g.i0, g.i1, self._rows)
        # per-ring partials in ring order (on many ranks gathered first), summed as one
        tot = [float(x) for x in self.comm.gather_rows(self._rows[:, g.i0:g.i1], 1).sum(axis=1)]
        out = {"mass": tot[0], "e_int": tot[1], "e_kin": tot[2]}
        if has_vphi:
            out["angular_momentum"] = tot[3]
        for key, fn in self.history_quantities.items():
            if isinstance(key, tuple):
                values = fn()
                if not isinstance(values, (tuple, list)) or len(values) != len(key):
                    raise GridiscError(f"history quantities {', '.join(key)}: the function "
                                       f"returned {values!r:.60}, not one value per name")
                out.update((name, float(v)) for name, v in zip(key, values))
            else:
                out[key] = float(fn())
        return out

    def warmup(self) -> None:
        """Compile (or load from numba's cache) every kernel on a throw-away step."""
        saved = self.copy_state()              # fields and the operators' run state
        t = self.clock.t
        dt, _ = self.max_dt(0.0, 0)
        self.advance(dt, 0)
        self.advance(dt, 1)
        self.restore_state(saved)
        self.clock.set(t)

    def extra_results(self) -> dict:
        return {}
