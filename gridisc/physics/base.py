"""The operator contract: what an operator declares, and the one build context it receives.

An operator is one physical effect in one file of ``gridisc/physics/``. Defining a subclass of
:class:`Operator` with a ``name`` registers it (there is no hand-kept list). It declares:

- ``name`` (registry name, config section and docs page) and ``slot`` (where the integrator
  runs it, :data:`gridisc.engine.slots.SLOTS`; an unknown slot is a one-line error when the
  class is defined); ``Params``, its config schema (or None);
- ``fields``: the fields it needs, by name (a core field of :data:`gridisc.mesh.fields.FIELDS`) or as
  a :class:`FieldSpec` for a field it creates (centring, parity, boundaries, saved or not);
- ``requires``: operators that must be active with it (:meth:`Operator.check_physics` may add
  conditions, e.g. ``forces`` needs a gravity operator in cylindrical geometry);
- ``gravity``: True if it adds face accelerations to the accumulators ``gr``/``gphi``, which
  the integrator resets every step to their static part (see :meth:`Operator.static_gravity`);
- time-step terms: ``row_dt_term`` (it fills a per-ring inverse-dt^2 row through
  :meth:`Operator.inv_dt2_rows`) and/or ``scalar_dt_term`` (:meth:`Operator.max_dt`); the
  limiter is then recorded under the operator's name;
- :meth:`Operator.history`: its history quantities, and :meth:`Operator.snapshot_attrs`:
  attributes written into every snapshot.

It receives one :class:`BuildContext` and captures nothing of the state at construction: the
initial fields it may need (a damping target) come from ``ctx.initial``.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Mapping

import numpy as np

from gridisc.engine.comm import SerialComm
from gridisc.engine.slots import SLOTS, unknown_slot
from gridisc.errors import ConfigError
from gridisc.gravity.lazy import LazyFFT
from gridisc.mesh.fields import FieldSpec, field_specs  # noqa: F401 (its home is mesh)

class Clock:
    """The solver's time, for what depends on it beyond dt (the sheet's shearing boundaries
    and its self-gravity): ``t`` at the start of the step being taken, and ``t_shift``, the
    time the azimuthal positions of the state stand at: t, until the step's azimuthal sweep
    (the orbital advection of the sheet's shear) has moved them to t + dt. The shearing
    boundaries and the matched edge fluxes use ``t_shift``."""

    def __init__(self, t: float = 0.0):
        self.t = float(t)
        self.t_shift = float(t)

    def set(self, t: float) -> None:
        self.t = self.t_shift = float(t)


@dataclasses.dataclass(frozen=True)
class BuildContext:
    """Everything an operator (or a scene's initial state) may know about the run.

    ``grid``, ``eos``; ``params``: the operator's own parameters (None if it has none);
    ``sections``: the resolved core config sections (run, grid, boundary, eos, io);
    ``gm``: G M of the central star if ``point_mass`` is active, else None; ``smoothing``: its
    gravitational smoothing length; ``rng``: the run's seeded generator (``run.seed``);
    ``comm``: the communicator; ``azimuthal``: an azimuthal transport is active (the scene is
    2D; without one it is axisymmetric by declaration); ``cfl``; ``threads``; ``physics``: the
    active operator names; ``initial``: the initial fields (ghosts included, read-only);
    ``clock``: the solver's :class:`Clock` (the time at the start of the step).
    The FFT provider is :attr:`fft`, built on first use and shared by the run.
    """
    grid: Any
    eos: Any
    sections: Mapping[str, Any]
    physics: tuple[str, ...] = ()
    gm: float | None = None
    smoothing: float = 0.0
    rng: np.random.Generator | None = None
    comm: SerialComm = dataclasses.field(default_factory=SerialComm)
    azimuthal: bool = False
    cfl: float = 0.5
    threads: int = 1
    initial: Mapping[str, np.ndarray] = dataclasses.field(default_factory=dict)
    clock: Clock = dataclasses.field(default_factory=Clock)
    params: Any = None
    _fft: LazyFFT | None = None

    @property
    def fft(self):
        if self._fft is None:
            raise ConfigError("this run has no FFT provider")
        return self._fft.get()

    def for_operator(self, params) -> "BuildContext":
        return dataclasses.replace(self, params=params)


REGISTRY: dict[str, type["Operator"]] = {}


class Operator:
    """One physical effect, adapting the State to kernel calls (see the module docstring).

    ``per_step`` is False for operators whose whole work is static (the point mass, which
    only contributes :meth:`static_gravity`). ``needs_2d``: built only in a 2D scene.
    ``rate_terms`` names the hydro terms of the fused rate kernel it switches on
    (``advection_r``, ``advection_phi``, ``artificial_viscosity``).
    """
    name = ""
    slot = ""
    second_slot: str | None = None      # a second place in the step (apply_second runs there)
    Params = None
    fields: tuple[str | FieldSpec, ...] = ()
    requires: tuple[str, ...] = ()
    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    writes_on_outputs: tuple[str, ...] = ()     # of ``writes``, those written only on the
    # steps an output follows (:meth:`outputs_due`); the bench counts their bytes there only
    writes_in_history: tuple[str, ...] = ()     # of ``writes``, those written only by
    # :meth:`before_history`, in a history row (not in a step: the bench leaves them out)
    gravity = False
    per_step = True
    needs_2d = False
    rate_terms: tuple[str, ...] = ()
    row_dt_term = False
    scalar_dt_term = False

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        if cls.name:
            for slot in (cls.slot, cls.second_slot or cls.slot):
                if slot not in SLOTS:
                    raise ConfigError(unknown_slot(f"operator {cls.name}", slot))
            if cls.name in REGISTRY and REGISTRY[cls.name] is not cls:
                raise TypeError(f"two operators are named {cls.name!r}")
            REGISTRY[cls.name] = cls

    def __init__(self, ctx: BuildContext):
        self.ctx = ctx
        self.grid, self.eos, self.params = ctx.grid, ctx.eos, ctx.params

    # -- declarations checked before anything is built ------------------------------------
    @classmethod
    def check_physics(cls, physics: tuple[str, ...], sections: Mapping[str, Any],
                      scene: str) -> None:
        """Raise a ConfigError if the scene's other physics cannot carry this operator."""
        for req in cls.requires:
            if req not in physics:
                raise ConfigError(f"problem {scene}: {cls.name} requires {req}, which the scene "
                                  f"does not declare")

    @classmethod
    def fields_for(cls, params) -> tuple[str | FieldSpec, ...]:
        """The fields it needs with these parameters (default: all of ``fields``); an optional
        diagnostic field is declared only when its switch is on."""
        return cls.fields

    # -- the step --------------------------------------------------------------------------
    def static_gravity(self, gr: np.ndarray, gphi: np.ndarray | None) -> None:
        """Add this operator's time-independent face accelerations (called once)."""

    def take_gravity_reset(self, static: Mapping[str, np.ndarray]) -> tuple[str, ...]:
        """Offered to the first per-step gravity operator of the step: it may take over the
        reset of the accumulators, writing ``static[k] + its own share`` into accumulator k
        on every face (ghosts too) in its ``apply`` instead of adding, which saves the
        integrator's copy pass. Returns the keys it takes ("gr", "gphi"); the default, none,
        leaves the reset to the integrator. ``static`` stays owned by the integrator."""
        return ()

    def link(self, operators) -> None:
        """Called once every operator of the scene is built (``operators``, in step order):
        an operator that works with another keeps what it needs of it here (the sheet's
        forces take its self-gravity's potential). The default links nothing."""

    def apply(self, state, dt: float) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def apply_second(self, state, dt: float) -> None:  # pragma: no cover - interface
        """(``second_slot``) The operator's second part of the step, in its second slot; dt
        is the whole step's (each part takes its share)."""
        raise NotImplementedError

    def line_args(self) -> dict[str, Any] | None:
        """The 1D fast path (:mod:`gridisc.engine.line_step`): what this operator's stage of
        :func:`gridisc.kernels.line.step_line` needs (its parameters and accumulators), or
        None (the default) if it has no stage there, and then a 1D scene with it runs the
        generic step. Asked once, when the integrator is built."""
        return None

    def inv_dt2_rows(self, state, out: np.ndarray) -> None:
        """(``row_dt_term``) ADD this operator's (1/dt)^2 per ring, before the Courant number,
        to ``out`` (length grid.n; the active rows are read)."""

    def max_dt(self, state) -> float:
        """(``scalar_dt_term``) the largest time step this operator allows."""
        return float("inf")

    # -- outputs ----------------------------------------------------------------------------
    def outputs_due(self, due: bool) -> None:
        """Told before each step of a run whether a history row follows it (a snapshot
        calls :meth:`refresh_outputs` instead). An operator may then skip writing fields that
        only outputs read (such a field is declared ``save`` and read by no operator) on steps
        without one. The default
        does nothing; a bare solver (tests, scripts) is never told, so such fields keep
        being written every step unless the caller says otherwise (``bench`` tells it as a
        run with ``io.history_every=10`` would)."""

    def before_history(self, state) -> None:
        """Before every history row, on the state the row describes: bring the fields that
        only history quantities read up to date with it (self-gravity's cell-centred field,
        so the row's gravitational stress is that of the state's own Sigma, as a snapshot's).
        The default does nothing."""

    def refresh_outputs(self, state, stepped: bool) -> None:
        """Bring the output-only fields up to date with ``state``, before an output: before
        every snapshot (also a checkpoint's or a stop's), and before a history row that
        follows a step told ``outputs_due(False)``. ``stepped=True``: a step has run since the
        fields were last set; ``stepped=False``: none has (the initial snapshot, a restart,
        after the warm-up's undone steps). Either way the fields should then be those of
        ``state`` itself (self-gravity recomputes its field from the state's Sigma)."""

    def history(self) -> dict[str, Callable[[Any], float]]:
        """History quantities: name -> f(grid, state, eos, params) -> float, called on the
        full ghost-inclusive state with this operator's params (global: reduce with
        ctx.comm); a tuple of names -> f returning one value per name, in order."""
        return {}

    #: units and long names of the history quantities, name -> (units, long name), for the
    #: history's sidecar ``history.columns.json`` (code units: G = M_star = r0 = 1)
    history_units: dict[str, tuple[str, str]] = {}

    def snapshot_attrs(self) -> dict[str, Any]:
        """Attributes written into every snapshot (e.g. the softening actually used)."""
        return {}

    def run_state(self) -> dict[str, float]:
        """Scalars the operator accumulates over the run (e.g. boundary fluxes): saved in every
        snapshot, restored on a restart and when a step is retried, so they continue exactly."""
        return {}

    def load_run_state(self, values: Mapping[str, float]) -> None:
        """Restore what :meth:`run_state` returned."""


def field_names(cls: type[Operator], params=None) -> list[str]:
    return [f.name if isinstance(f, FieldSpec) else f for f in cls.fields_for(params)]


def standalone_context(grid, eos, params=None, *, physics: tuple[str, ...] = (),
                       initial: Mapping[str, np.ndarray] | None = None,
                       azimuthal: bool | None = None, gm: float | None = None,
                       cfl: float = 0.5, seed: int = 0) -> BuildContext:
    """A BuildContext for one operator outside a run (kernel tests, notebooks): ``physics``
    are the other active operators it should assume, ``initial`` the initial fields."""
    return BuildContext(grid=grid, eos=eos, sections={}, physics=tuple(physics), gm=gm,
                        rng=np.random.default_rng(seed), azimuthal=(not grid.is_1d)
                        if azimuthal is None else azimuthal, cfl=cfl,
                        initial=dict(initial or {}), params=params, _fft=LazyFFT(1))
