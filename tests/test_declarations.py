"""Every operator's ``reads``/``writes``/``writes_on_outputs`` are what it does, checked.

Each operator of every shipped scene, under every optional switch and the parameters that
change what it touches, is stepped through a :class:`Guard`: a stand-in for the State that
hands it only the fields it declares, the ones it does not declare in ``writes`` as read-only
views (a write to one raises: numpy at once, a numba kernel when it is typed). The contract:

- ``reads``: every field whose values it reads, in ``apply`` or in any hook that reads the
  State (``inv_dt2_rows``, ``max_dt``, ``shift_velocity``, its history functions), including
  the fields it updates in place (``e *= f`` reads and writes ``e``);
- ``writes``: every field it changes (``apply``, ``refresh_outputs``, ``static_gravity``),
  including every field it creates (each of its ``FieldSpec``); the hooks that only read
  write nothing;
- ``writes_on_outputs``: of ``writes``, those left untouched on a step told
  ``outputs_due(False)``;
- a field that exists only under some switch or parameter is declared anyway (the union of
  every configuration is declared; ``bench`` counts the fields the State has); an instance may
  narrow the class's declarations to its parameters (``self_gravity``).

Whether a field in ``writes`` is also read is found by a probe: the call is repeated on copies
of the State, once as it is and once with that field's old values changed; if anything else it
produces (or the run state it keeps) differs, it read them. Over every configuration, each
declared field must be seen used (no declaration wider than the code), and the evolved fields
must be written only where the boundaries do not write: the active cells and the interior
radial faces ``i0 < i < i1`` (docs/adding_an_operator.md). The guarded runs give the same
numbers, bit for bit, as unguarded ones.
"""
from __future__ import annotations

import contextlib
import dataclasses
import re
import textwrap

import numba
import numpy as np
import pytest

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.engine.simulation import Simulation
from gridisc.mesh.fields import FIELDS
from gridisc.physics import REGISTRY
from gridisc.physics.base import field_specs
from gridisc.scene.loader import available, get

STEPS = 4
#: hooks that take the State first and may write (apply, refresh_outputs), or only read
WRITING_HOOKS = ("apply", "refresh_outputs", "before_history")
READING_HOOKS = ("inv_dt2_rows", "max_dt", "shift_velocity")


class UndeclaredField(AssertionError):
    """An operator touched a field as it does not declare (not a KeyError: ``get`` must not
    swallow it)."""


# -- the guard ------------------------------------------------------------------------------
class Guard:
    """The State as one operator may see it in one call: ``allowed`` fields only, those not in
    ``writable`` as read-only views; ``used`` collects the names it asked for."""

    def __init__(self, fields, grid, specs, who, allowed, writable):
        self._fields, self.grid, self.specs = fields, grid, specs
        self._who, self._allowed, self._writable = who, frozenset(allowed), frozenset(writable)
        self.used: set[str] = set()

    def __getitem__(self, name):
        if name not in self._allowed:
            raise UndeclaredField(f"{self._who} uses field {name!r}, which it does not declare "
                                  f"(declared: {', '.join(sorted(self._allowed)) or 'none'})")
        a = self._fields[name]          # a KeyError for a field the State has not
        self.used.add(name)
        if name in self._writable:
            return a
        v = a.view()
        v.setflags(write=False)
        return v

    def __setitem__(self, name, value):
        """``state[k] -= x`` updates the array in place, then stores it back: allowed for a
        declared write; replacing a field's array (others hold it) never is."""
        if name not in self._writable:
            raise UndeclaredField(f"{self._who} assigns field {name!r}, which it does not "
                                  f"declare in writes")
        if value is not self._fields[name]:
            raise UndeclaredField(f"{self._who} replaces the array of {name!r}: write into "
                                  f"it in place (state[{name!r}][...] = ...)")

    def get(self, name, default=None):
        return self[name] if name in self._fields else default

    def __contains__(self, name):       # asking whether a field exists reads nothing
        return name in self._fields

    def __iter__(self):
        return iter(self._fields)

    def __len__(self):
        return len(self._fields)

    def keys(self):
        return self._fields.keys()

    def items(self):
        return [(k, self[k]) for k in self._fields]

    def values(self):
        return [self[k] for k in self._fields]

    def active(self, name):
        return self[name][self.grid.active]

    @property
    def evolved(self):
        return {k: self[k] for k in self._fields if self.specs[k].boundaries}

    @property
    def saved(self):
        return {k: self[k] for k in self._fields if self.specs[k].save}


@contextlib.contextmanager
def _readonly_writes_named(who, readonly):
    """A write to a read-only view, from numpy (at once) or a numba kernel (when it is typed),
    as an UndeclaredField naming the operator and, for a kernel, the line that writes."""
    try:
        yield
    except (ValueError, numba.core.errors.TypingError) as exc:
        msg = re.sub(r"\x1b\[[0-9;]*m", "", str(exc))
        if "read-only" not in msg and "readonly" not in msg:
            raise
        lines = [ln.rstrip() for ln in msg.splitlines()]
        where = [ln.split(" at ", 1)[1] for ln in lines if ln.startswith("During: typing of "
                                                                        "setitem at ")]
        code = [lines[k - 1].strip() for k in range(1, len(lines)) if lines[k].strip() == "^"]
        what = (f"a kernel writes it at {where[0]}: {code[0] if code else ''}" if where
                else lines[0])
        raise UndeclaredField(f"{who} writes a field it does not declare in writes (read-only "
                              f"here: {', '.join(sorted(readonly)) or 'all'}); {what}") \
            from exc


def _declared(op):
    """(reads, writes, writes_on_outputs) of this operator as built (an instance may narrow
    its class's)."""
    return set(op.reads), set(op.writes), set(op.writes_on_outputs)


@dataclasses.dataclass
class Seen:
    """What the operators of the guarded runs did, per operator name (over every run)."""
    reads: dict = dataclasses.field(default_factory=dict)
    writes: dict = dataclasses.field(default_factory=dict)

    def read(self, name, fields):
        self.reads.setdefault(name, set()).update(fields)

    def wrote(self, name, fields):
        self.writes.setdefault(name, set()).update(fields)


def _boundary_rows(grid, spec):
    """Rows of a field that belong to the boundary conditions: the ghost rows, and for a field
    on the radial faces also the edge faces below grid.face0 (i0; the sheet evolves its face
    i0) and i1."""
    face = spec.centring == "r_face"
    return np.r_[0:(grid.face0 if face else grid.i0), grid.i1:grid.n]


def _run_state(op):
    return {k: float(v) for k, v in op.run_state().items()}


def _same(a, b):
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


def guard_operator(op, state, seen: Seen):
    """Wrap this operator's hooks (instance attributes over its methods) so that each call
    sees a :class:`Guard` of ``state``, and record what it did in ``seen``."""
    reads, writes, on_outputs = _declared(op)
    grid, specs = state.grid, state.specs
    due = {"due": True}

    def told(original):
        def outputs_due(flag):
            due["due"] = bool(flag)
            return original(flag)
        return outputs_due

    def writing(hook, original):
        who = f"operator {op.name}.{hook}"

        def call(st, *args):
            present = writes & set(st)
            _probe_reads(op, hook, original, st, args, present, reads, writes, seen)
            before = {k: st[k].copy() for k in present}
            g = Guard(st, grid, specs, who, reads | writes, writes)
            with _readonly_writes_named(who, reads - writes):
                out = original(g, *args)
            seen.read(op.name, g.used & reads - writes)
            changed = {k for k in present if not _same(before[k], st[k])}
            seen.wrote(op.name, changed)
            for k in sorted(k for k in changed if specs[k].boundaries):      # evolved
                rows = _boundary_rows(grid, specs[k])
                if not _same(before[k][rows], st[k][rows]):
                    raise UndeclaredField(f"{who} writes {k} in its ghost cells or on a "
                                          f"boundary face (rows {list(rows)}): those are the "
                                          f"boundary conditions'")
            if hook == "apply" and not due["due"] and changed & on_outputs:
                raise UndeclaredField(f"{who} writes {sorted(changed & on_outputs)} on a step "
                                      f"told outputs_due(False): they are declared "
                                      f"writes_on_outputs")
            return out
        return call

    def reading(hook, original):
        who = f"operator {op.name}.{hook}"

        def call(st, *args):
            g = Guard(st, grid, specs, who, reads, ())
            with _readonly_writes_named(who, reads):
                out = original(g, *args)
            seen.read(op.name, g.used)
            return out
        return call

    for hook in WRITING_HOOKS:
        setattr(op, hook, writing(hook, getattr(op, hook)))
    for hook in READING_HOOKS:
        if hasattr(op, hook):
            setattr(op, hook, reading(hook, getattr(op, hook)))
    op.outputs_due = told(op.outputs_due)


def _probe_reads(op, hook, original, st, args, written, reads, writes, seen):
    """For each field it writes: does the call read its old values? The call twice on copies
    of the State (the operator's run state restored after each), the second time with that
    field changed; a difference in anything else it produces means it did. A read of a field
    declared only in ``writes`` is an UndeclaredField."""
    kept = op.run_state()

    def once(fields):
        g = Guard(fields, st.grid, st.specs, f"operator {op.name}.{hook}", reads | writes,
                  writes)
        with _readonly_writes_named(f"operator {op.name}.{hook}", reads - writes):
            original(g, *args)
        out = _run_state(op)
        op.load_run_state(kept)
        return out

    for k in sorted(written):
        a = {n: v.copy() for n, v in st.items()}
        b = {n: v.copy() for n, v in st.items()}
        b[k] = b[k] * (1.0 + 2.0 ** -10) + 2.0 ** -20           # every value changed
        poison = b[k].copy()
        ra, rb = once(a), once(b)
        others = [n for n in a if n != k and not _same(a[n], b[n])]
        others += [f"run state {n}" for n in ra if ra[n] != rb[n]]
        # where the call wrote k, the new values agree; where it did not, each kept its own
        kept_own = (a[k] == st[k]) & (b[k] == poison)
        if others or not np.all((a[k] == b[k]) | kept_own):
            seen.read(op.name, {k})
            if k not in reads:
                raise UndeclaredField(f"operator {op.name}.{hook} reads the old values of "
                                      f"{k}, which it declares in writes but not in reads "
                                      f"(they change {', '.join(others) or k})")


# -- the configurations ---------------------------------------------------------------------
def _tiny(words):
    """The words on a 16-cell radial grid (16 x 16 if the scene is 2D)."""
    cfg = resolve(parse_argv(list(words)))
    own = get(cfg.problem).derived.get("grid.nr")
    if own:           # the scene derives its grid from its own key (sheet: n): set that
        return list(words) + [f"{cfg.problem}.{own[0]}=16"]
    return list(words) + ["nr=16"] + (["nphi=16"] if cfg.grid.nphi > 1 else [])


#: parameters that change which fields an operator touches, beyond the scenes' switches
PARAMETERS = [
    # a blob wider than the 16 x 16 grid's cells: something for the azimuthal transports to move
    ["problem=blob", "transport=transport_phi", "blob.width=0.3"],
    ["problem=blob", "transport=orbital_advection", "blob.width=0.3", "blob.isentropic=true"],
    ["problem=disc", "sg=true", "self_gravity.mode=axisymmetric"],
    ["problem=disc", "sg=true", "indirect=true", "damping=true"],
    ["problem=disc", "artificial_viscosity.budget=true", "compression_work.budget=true"],
    ["problem=fragmentation", "self_gravity.adapt_every=1"],
    ["problem=fragmentation", "beta_cooling.omega=mean", "beta_cooling.floor=0"],
    ["problem=fragmentation", "beta_cooling.omega=local", "beta_cooling.ramp=1"],
    ["problem=fragmentation", "self_gravity.mode=axisymmetric", "indirect=true"],
    # a floor that binds in the first steps (fast cooling, a floor at every radius and an
    # irradiation floor): e_floor is written
    ["problem=fragmentation", "beta=0.001", "beta_cooling.floor=0.9",
     "beta_cooling.floor_rmax=0", "beta_cooling.cs_irr=0.01"],
    # a sheet in motion (an epicycle, and noise that pressure turns into flows), and its
    # self-gravity of a non-uniform Sigma
    ["problem=sheet", "sheet.wave=epicycle", "sheet.amp=0.1"],
    ["problem=sheet", "sheet.noise=0.1", "sg=true"],
]


def _variants():
    out = []
    for name in sorted(available()):
        out.append(_tiny([f"problem={name}"]))
        for setting in get(name).optional.values():
            out.append(_tiny([f"problem={name}", setting]))
    return out + [_tiny(w) for w in PARAMETERS]


VARIANTS = _variants()
IDS = [" ".join(w) for w in VARIANTS]


def _solver(words, tmp):
    return Simulation(resolve(parse_argv(words + [f"outdir={tmp}"]))).solver


def _step(s):
    t = 0.0
    for k in range(STEPS):
        dt, _ = s.max_dt(t, k)
        s.outputs_due(k % 2 == 1)
        s.advance(dt, k)
        t += dt
    s.refresh_outputs(True)
    s.diagnostics()                     # a history row: the operators' before_history first


def guarded_run(words, tmp, seen: Seen, before_guard=None):
    """Build and step the run with every operator guarded; its history functions and static
    gravity are called through guards too. Returns the solver."""
    s = _solver(words, tmp)
    if before_guard:
        before_guard(s)
    st = s.state
    for op in s.operators:
        reads, writes, on_outputs = _declared(op)
        cls = type(op)
        # the instance's declarations are its class's, or narrower
        if not (reads <= set(cls.reads) and writes <= set(cls.writes)):
            raise UndeclaredField(f"operator {op.name}: the instance declares more than its "
                                  f"class")
        if not on_outputs <= writes:
            raise UndeclaredField(f"operator {op.name}: writes_on_outputs not in writes")
        # static_gravity adds to the accumulators it is given (the sheet's gravity, a potential
        # that forces differences, has none)
        if cls.gravity and "gr" in st:
            acc = {k: np.zeros_like(st[k]) for k in ("gr", "gphi") if k in st}
            op.static_gravity(acc["gr"], acc.get("gphi"))
            wrote = {k for k, a in acc.items() if np.any(a != 0.0)}
            if not wrote <= writes:
                raise UndeclaredField(f"operator {op.name}.static_gravity writes "
                                      f"{sorted(wrote - writes)}, which it does not declare")
            seen.wrote(op.name, wrote)
        guard_operator(op, st, seen)
    _step(s)
    for op in s.operators:
        g = Guard(st, st.grid, st.specs, f"operator {op.name}.history", set(op.reads), ())
        for name, fn in op.history().items():
            with _readonly_writes_named(f"operator {op.name}.history {name}", set(op.reads)):
                float(fn(st.grid, g, s.eos, op.params))
        seen.read(op.name, g.used)
    return s


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every configuration, guarded and plain: (seen, {id: error or None}, {id: mismatches})."""
    seen, errors, mismatch = Seen(), {}, {}
    for words, ident in zip(VARIANTS, IDS):
        tmp = tmp_path_factory.mktemp("decl")
        try:
            guarded = guarded_run(words, tmp / "g", seen)
        except UndeclaredField as exc:
            errors[ident] = str(exc)
            continue
        errors[ident] = None
        plain = _solver(words, tmp / "p")
        _step(plain)
        mismatch[ident] = [k for k in plain.state
                           if not _same(plain.state[k], guarded.state[k])] + \
            [f"{o.name} run state" for o, q in zip(plain.operators, guarded.operators)
             if _run_state(o) != _run_state(q)]
    return seen, errors, mismatch


# -- the tests ------------------------------------------------------------------------------
def test_declarations_name_fields():
    """Static: tuples of known field names; what an operator creates, it writes."""
    for name, cls in REGISTRY.items():
        created = {f.name for f in cls.fields if not isinstance(f, str)}
        created |= {f.name for f in field_specs(cls, None)}
        for attr in ("reads", "writes", "writes_on_outputs"):
            value = getattr(cls, attr)
            assert isinstance(value, tuple) and len(set(value)) == len(value), (name, attr)
            unknown = set(value) - set(FIELDS) - created
            assert not unknown, f"{name}.{attr} names fields that do not exist: {unknown}"
        assert created <= set(cls.writes), f"{name} creates {created - set(cls.writes)} " \
                                           f"but does not declare writing them"
        assert set(cls.writes_on_outputs) <= set(cls.writes), name
        assert set(cls.writes_in_history) <= set(cls.writes), name


@pytest.mark.parametrize("ident", IDS)
def test_operators_touch_only_what_they_declare(runs, ident):
    _, errors, _ = runs
    assert errors[ident] is None, errors[ident]


@pytest.mark.parametrize("ident", IDS)
def test_guarded_runs_are_bitwise_the_plain_ones(runs, ident):
    _, errors, mismatch = runs
    if errors[ident] is not None:
        pytest.skip("the guarded run failed (the test above says why)")
    assert mismatch[ident] == [], f"guarded and plain runs differ in {mismatch[ident]}"


def test_no_declaration_is_wider_than_the_code(runs):
    """Over every configuration, each declared field is seen read (or written)."""
    seen, errors, _ = runs
    if any(errors.values()):
        pytest.skip("some guarded run failed")
    wide = []
    for name, cls in REGISTRY.items():
        if name not in seen.reads and name not in seen.writes:
            continue                # an operator no shipped scene builds (a test's)
        extra_r = set(cls.reads) - seen.reads.get(name, set())
        extra_w = set(cls.writes) - seen.writes.get(name, set())
        if extra_r or extra_w:
            wide.append(f"{name}: reads {sorted(extra_r)} / writes {sorted(extra_w)} never seen")
    assert not wide, "; ".join(wide)


def test_every_operator_is_checked(runs):
    seen, _, _ = runs
    assert set(REGISTRY) <= set(seen.reads) | set(seen.writes)


# -- the check can fail -----------------------------------------------------------------------
def _narrowed(op_name, attr, drop=(), add=()):
    """A hook for guarded_run: the built operator's declaration made wrong."""
    def change(s):
        op = next(o for o in s.operators if o.name == op_name)
        setattr(op, attr, tuple(f for f in getattr(op, attr) if f not in drop) + tuple(add))
    return change


@pytest.mark.parametrize("words,op,attr,drop,add,msg", [
    # a read it does not declare: the access itself raises
    (["problem=shock"], "forces", "reads", ("e",), (),
     "operator forces.apply uses field 'e', which it does not declare"),
    # a numpy write to a field declared only in reads
    (["problem=disc", "damping=true"], "wave_damping", "writes", ("vphi",), (),
     "operator wave_damping.apply writes a field it does not declare in writes"),
    # a numba kernel's write to a field declared only in reads
    (["problem=shock"], "compression_work", "writes", ("e",), (),
     "operator compression_work.apply writes a field it does not declare in writes"),
    # an in-place update (gr -= ...) of a field declared only in writes: the probe sees it
    (["problem=disc", "indirect=true"], "indirect_term", "reads", ("gr", "gphi"), (),
     ("operator indirect_term.apply reads the old values of gphi, which it declares in "
      "writes but not in reads")),
    # a field written on every step, declared as written on output steps only
    (["problem=disc", "damping=true"], "wave_damping", "writes_on_outputs", (), ("e",),
     "operator wave_damping.apply writes ['e'] on a step told outputs_due(False)"),
])
def test_a_wrong_declaration_is_caught(tmp_path, words, op, attr, drop, add, msg):
    with pytest.raises(UndeclaredField) as exc:
        guarded_run(_tiny(words), tmp_path / "o", Seen(), _narrowed(op, attr, drop, add))
    assert msg in str(exc.value)


def test_a_wider_declaration_is_caught(tmp_path):
    """A declared field the operator never touches is seen unused."""
    seen = Seen()
    guarded_run(_tiny(["problem=shock"]), tmp_path / "o", seen,
                _narrowed("forces", "reads", (), ("gphi",)))
    assert "gphi" not in seen.reads["forces"] and "e" in seen.reads["forces"]


def test_a_write_to_a_ghost_cell_is_caught(tmp_path):
    def ghost_writer(s):
        op = next(o for o in s.operators if o.name == "compression_work")
        apply = op.apply

        def apply_and_touch(state, dt):
            apply(state, dt)
            state["e"][0] += 1.0
        op.apply = apply_and_touch
    with pytest.raises(UndeclaredField, match="writes e in its ghost cells"):
        guarded_run(_tiny(["problem=shock"]), tmp_path / "o", Seen(), ghost_writer)


RING = '''
    """A cold Keplerian ring, with a scratch operator."""
    import numpy as np
    PHYSICS = ("point_mass", "forces", "test_drag")
    DEFAULTS = {"grid.nr": 16, "grid.rmin": 0.5, "grid.rmax": 1.5}

    def initial_state(grid, params, eos, ctx):
        r = grid.r_c
        return {"sigma": np.ones_like(r), "p": np.full_like(r, 1e-6),
                "vphi": np.sqrt(ctx.gm / r)}
'''


@pytest.fixture
def drag(tmp_path, monkeypatch):
    """A scratch operator (registered for one test) whose time-step term and history read
    the State, in a scene that declares it."""
    from gridisc.physics.base import Operator
    before = dict(REGISTRY)

    class Drag(Operator):
        """Damps vr; its time-step row and its history read e (declared below, or not)."""
        name = "test_drag"
        slot = "beta_cooling"
        fields = ("vr",)
        reads = ("vr", "e")
        writes = ("vr",)
        row_dt_term = True

        def apply(self, state, dt):
            state["vr"][self.grid.i0 + 1:self.grid.i1] *= 1.0 - dt

        def inv_dt2_rows(self, state, out):
            out += 1e-12 * state["e"][:, 0]

        def history(self):
            return {"drag_e": lambda grid, state, eos, params:
                    float(state["e"][grid.active].sum())}

    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "dragring.py").write_text(textwrap.dedent(RING))
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(tmp_path / "scenes"))
    yield Drag
    REGISTRY.clear()
    REGISTRY.update(before)


@pytest.mark.parametrize("reads,msg", [
    (("vr", "e"), None),
    # the time step reads e: first to run, so first to be caught
    (("vr",), "operator test_drag.inv_dt2_rows uses field 'e', which it does not declare"),
])
def test_the_time_step_hooks_and_history_are_checked(tmp_path, drag, reads, msg):
    drag.reads = reads
    seen = Seen()
    if msg is None:
        guarded_run(["problem=dragring"], tmp_path / "o", seen)
        assert seen.reads["test_drag"] == {"vr", "e"} and seen.writes["test_drag"] == {"vr"}
    else:
        with pytest.raises(UndeclaredField, match=re.escape(msg)):
            guarded_run(["problem=dragring"], tmp_path / "o", seen)


def test_a_history_function_is_checked(tmp_path, drag):
    drag.inv_dt2_rows = lambda self, state, out: None
    drag.reads = ("vr",)
    with pytest.raises(UndeclaredField, match=re.escape(
            "operator test_drag.history uses field 'e', which it does not declare")):
        guarded_run(["problem=dragring"], tmp_path / "o", Seen())
