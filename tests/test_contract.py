"""The operator and scene contract: summed gravity, operator time-step terms, declared history
quantities and saved fields, requirements, and every operator and scene built and stepped."""
import csv
import dataclasses
import textwrap
from pathlib import Path

import numpy as np
import pytest

from gridisc import load, load_history
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.errors import ConfigError, GridiscError
from gridisc.physics import REGISTRY
from gridisc.mesh.fields import FieldSpec
from gridisc.physics.base import Operator
from gridisc.physics.point_mass import point_mass_acceleration
from gridisc.scene.loader import available, get
from gridisc.engine.simulation import Simulation

A0 = 0.25          # the scratch gravity operator's constant outward acceleration


@pytest.fixture
def scratch_ops():
    """Scratch operators, registered for one test and removed after it."""
    before = dict(REGISTRY)

    class Push(Operator):
        """Adds a constant radial acceleration every step (a second gravity operator)."""
        name = "test_push"
        slot = "self_gravity"
        fields = ("gr", FieldSpec("test_push_g", "r_face", "its share", save=True))
        gravity = True
        row_dt_term = True
        calls = 0

        def apply(self, state, dt):
            state["test_push_g"][...] = A0
            state["gr"] += state["test_push_g"]

        def inv_dt2_rows(self, state, out):
            out[self.grid.i0 + 3] += 1e12          # dominates ring 3: dt = C / 1e6

        def history(self):
            return {"push_total": lambda grid, state, eos, params:
                    float(np.sum(state["test_push_g"][grid.active]))}

    class Cap(Operator):
        name = "test_cap"
        slot = "beta_cooling"
        scalar_dt_term = True

        def apply(self, state, dt):
            pass

        def max_dt(self, state):
            return 1e-9

    yield Push, Cap
    REGISTRY.clear()
    REGISTRY.update(before)


def scene(tmp_path, monkeypatch, name, body):
    d = tmp_path / "scenes"
    d.mkdir(exist_ok=True)
    (d / f"{name}.py").write_text(textwrap.dedent(body))
    monkeypatch.setenv("GRIDISC_PROBLEMS", str(d))
    return name


RING = '''
    """A cold Keplerian ring with uniform Sigma and P (no pressure gradient)."""
    import numpy as np
    PHYSICS = {physics}
    DEFAULTS = {{"grid.nr": 16, "grid.rmin": 0.5, "grid.rmax": 1.5, "run.tmax": 1e-3}}
    HISTORY = {{"sigma_max": lambda grid, state, eos, params:
                float(state["sigma"][grid.active].max())}}

    def initial_state(grid, params, eos, ctx):
        r = grid.r_c
        return {{"sigma": np.ones_like(r), "p": np.full_like(r, 1e-6),
                "vphi": np.sqrt(ctx.gm / r)}}
'''


def test_two_gravity_operators_add_up(tmp_path, monkeypatch, scratch_ops):
    name = scene(tmp_path, monkeypatch, "ring2",
                 RING.format(physics=("point_mass", "test_push", "forces")))
    cfg = resolve(parse_argv([f"problem={name}", f"outdir={tmp_path / 'o'}"]))
    sim = Simulation(cfg)
    solver = sim.solver
    g, st = solver.grid, solver.state
    pm = point_mass_acceleration(g.r_f[:-1], 1.0, 0.0)[:, None]
    dt = 1e-3
    f = slice(g.i0 + 1, g.i1)
    for k in range(1, 6):
        solver.advance(dt, k)
        # the accumulator holds point mass + push after every step: reset, not growing
        np.testing.assert_array_equal(st["gr"], pm + A0)
        # the sum is applied: Kepler balances the point mass exactly, so vr = k dt A0
        # (to the round-off of the curvature balance, ~1e-16 of GM/r^2 per step)
        np.testing.assert_allclose(st["vr"][f], k * dt * A0, rtol=1e-11)


def test_operator_time_step_terms_and_declared_outputs(tmp_path, monkeypatch, scratch_ops):
    name = scene(tmp_path, monkeypatch, "ring3",
                 RING.format(physics=("point_mass", "test_push", "forces")))
    s, sim = _run(tmp_path, name, "history_every=1", "tmax=4e-6")
    # the row term bounds the step: dt = C / sqrt(1e12 + hydro^2) ~ 0.5e-6; the last step,
    # cut short to land on tmax, is the output time's (named so since 2026-12-25)
    assert s["limiter_counts"] == {"test_push": s["steps"] - 1, "output_time": 1}
    rows = list(csv.DictReader(open(Path(s["outdir"]) / "history.csv")))
    assert [r["limiter"] for r in rows[1:]] == ["test_push"] * (len(rows) - 2) + ["output_time"]
    assert float(rows[2]["dt"]) == pytest.approx(0.5e-6, rel=1e-3)
    # history quantities of the operator and of the scene
    assert float(rows[-1]["push_total"]) == pytest.approx(A0 * 16)
    assert float(rows[0]["sigma_max"]) == 1.0
    # a field the operator declares `save` is in the snapshot, with its centring
    snap = load(s["outdir"])
    assert snap.centring["test_push_g"] == "r_face"
    np.testing.assert_array_equal(snap["test_push_g"], A0)
    assert "gr" not in snap.fields            # accumulators are not saved


def test_history_quantities_computed_together(tmp_path, monkeypatch):
    """A HISTORY key that is a tuple of names: one call gives all of its columns; a name
    declared twice is refused, naming it."""
    grouped = RING.format(physics=("point_mass",)).replace(
        'HISTORY = {"sigma_max"',
        'HISTORY = {("sigma_lo", "sigma_hi"): lambda grid, state, eos, params:\n'
        '                (0.5 * state["sigma"][grid.active].min(),\n'
        '                 2.0 * state["sigma"][grid.active].max()),\n'
        '            "sigma_max"')
    assert "sigma_lo" in grouped
    s, _ = _run(tmp_path, scene(tmp_path, monkeypatch, "ringg", grouped), "tmax=1e-6")
    rows = list(csv.DictReader(open(Path(s["outdir"]) / "history.csv")))
    assert (float(rows[0]["sigma_lo"]), float(rows[0]["sigma_hi"]),
            float(rows[0]["sigma_max"])) == (0.5, 2.0, 1.0)
    twice = grouped.replace('("sigma_lo", "sigma_hi")', '("sigma_lo", "sigma_max")')
    with pytest.raises(ConfigError, match="sigma_max is declared twice"):
        _run(tmp_path, scene(tmp_path, monkeypatch, "ringt", twice), "tmax=1e-6")
    core = grouped.replace('("sigma_lo", "sigma_hi")', '("sigma_lo", "mass")')
    with pytest.raises(ConfigError, match="mass is declared twice"):
        _run(tmp_path, scene(tmp_path, monkeypatch, "ringc", core), "tmax=1e-6")
    short = grouped.replace('("sigma_lo", "sigma_hi")', '("sigma_lo", "sigma_hi", "sigma_3")')
    with pytest.raises(GridiscError, match="not one value per name"):
        _run(tmp_path, scene(tmp_path, monkeypatch, "rings", short), "tmax=1e-6",
             "overwrite=true")


def test_scalar_max_dt(tmp_path, monkeypatch, scratch_ops):
    name = scene(tmp_path, monkeypatch, "ring4",
                 RING.format(physics=("point_mass", "forces", "test_cap")))
    s, _ = _run(tmp_path, name, "tmax=3e-9")
    assert s["limiter_counts"] == {"test_cap": 3}


def _run(tmp_path, name, *words):
    cfg = resolve(parse_argv([f"problem={name}", f"outdir={tmp_path / 'out'}", *words]))
    sim = Simulation(cfg)
    return sim.run(), sim


@pytest.mark.parametrize("physics,body,msg", [
    (("forces", "transport_r"), RING, "forces in cylindrical geometry needs a gravity"),
    (("transport_r", "wave_damping"), RING, "wave_damping requires point_mass"),
    (None, '"""No initial state."""\nPHYSICS = ("forces",)\n', "has no initial_state"),
    (None, '"""Old style."""\nPHYSICS = ()\ndef physics(p):\n    return ()\n'
           'def initial_state(g, p, e, c):\n    return {}\n', "replaced by OPTIONAL"),
    # a misspelled hook would never run: it is refused, with the name it was meant to be
    (None, RING.format(physics=("point_mass", "forces")) +
     "    def analyze(solution, params, memo):\n        return {'x': 1}\n",
     "unknown name 'analyze' (did you mean analyse?)"),
    (None, RING.format(physics=("point_mass", "forces")) + "    HISTROY = {}\n",
     "unknown name 'HISTROY' (did you mean HISTORY?)"),
    # a hook takes the contract's arguments: none is told apart by how many it has
    (None, RING.format(physics=("point_mass", "forces")) +
     "    def analyse(solution, params):\n        return {}\n",
     "analyse takes 2 argument(s); the contract's analyse takes 3"),
    (None, RING.format(physics=("point_mass", "forces")) + "    OPTIONAL = ['wave_damping']\n",
     "OPTIONAL must be a dict"),
    (None, RING.format(physics=("point_mass", "forces")) + "    VERDICTS = 'fragmented'\n",
     "VERDICTS must be a tuple of result names"),
    # an operator with a slot that does not exist fails when its class is defined
    (None, RING.format(physics=("point_mass", "forces")) +
     "    from gridisc.physics.base import Operator\n"
     "    class _Late(Operator):\n        name = 'test_late'\n        slot = 'sources'\n",
     "operator test_late: unknown slot 'sources'"),
])
def test_scene_declarations_are_enforced(tmp_path, monkeypatch, capsys, physics, body, msg):
    from gridisc.cli.main import main
    text = body.format(physics=physics) if physics else body
    name = scene(tmp_path, monkeypatch, f"bad{abs(hash(msg)) % 1000}", text)
    assert main([f"problem={name}", f"outdir={tmp_path / 'o'}"]) == 2
    err = capsys.readouterr().err.strip()
    assert msg in err and len(err.splitlines()) == 1, err
    assert not (tmp_path / "o").exists()


def _tiny(name):
    """Words that shrink a scene to a tiny grid."""
    p = get(name)
    own = p.derived.get("grid.nr")
    if own:           # the scene derives its grid from its own key (sheet: n): set that
        return [f"problem={name}", f"{name}.{own[0]}=16"]
    words = [f"problem={name}", "nr=16"]
    defaults = p.DEFAULTS if isinstance(p.DEFAULTS, dict) else {}
    if defaults.get("grid.nphi", 1) > 1:
        words.append("nphi=16")
    return words


def _variants():
    """Every scene, and every scene with each of its optional switches turned on."""
    out = []
    for name in sorted(available()):
        out.append(_tiny(name))
        for op, setting in get(name).optional.items():
            out.append(_tiny(name) + [setting])
    return out


VARIANTS = _variants()


@pytest.mark.parametrize("words", VARIANTS, ids=[" ".join(w) for w in VARIANTS])
def test_every_scene_builds_and_steps(tmp_path, words):
    cfg = resolve(parse_argv(words + [f"outdir={tmp_path / 'o'}"]))
    sim = Simulation(cfg)
    s = sim.solver
    for k in range(2):
        dt, limiter = s.max_dt(0.0, k)
        assert dt > 0 and np.isfinite(dt) and limiter
        s.advance(dt, k)
    for name, a in s.fields().items():
        assert np.all(np.isfinite(a[0])), name
    s.check(0.0, 2)                          # still physical
    assert set(s.diagnostics()) >= {"mass", "e_int", "e_kin"}


def test_every_operator_is_exercised_by_some_scene():
    """Adding an operator means adding (or extending) a scene that uses it."""
    built = set()
    for words in VARIANTS:
        built |= set(resolve(parse_argv(words)).physics)
    assert set(REGISTRY) <= built, f"operators no scene uses: {set(REGISTRY) - built}"


def test_operators_register_themselves():
    assert {"point_mass", "forces", "artificial_viscosity", "compression_work",
            "transport_r", "transport_phi", "orbital_advection", "indirect_term",
            "wave_damping"} <= set(REGISTRY)
    for name, cls in REGISTRY.items():
        assert cls.name == name
        assert Path(__import__(cls.__module__, fromlist=["x"]).__file__).parent.name == \
            "physics"
        if cls.Params is not None:
            assert dataclasses.is_dataclass(cls.Params)


def test_optional_physics_and_switch_errors():
    p = get("disc")
    assert set(p.declared_physics) >= {"wave_damping", "indirect_term", "transport_phi"}
    cfg = resolve(parse_argv(["problem=disc", "damping=true"]))
    assert "wave_damping" in cfg.physics and "indirect_term" not in cfg.physics
    with pytest.raises(ConfigError, match="set disc.damping=true"):
        resolve(parse_argv(["problem=disc", "wave_damping.timescale=1"]))


MEMO_SCENE = '''
    """A cold Keplerian ring whose output hook counts outputs in its memo and stops at 3."""
    import numpy as np
    PHYSICS = ("point_mass", "forces", "transport_r")
    DEFAULTS = {"grid.nr": 16, "grid.rmin": 0.5, "grid.rmax": 1.5, "run.tmax": 1.0,
                "io.dt_out": 0.01, "io.dense_outputs": True}   # outputs finer than the step

    def initial_state(grid, params, eos, ctx):
        r = grid.r_c
        return {"sigma": np.ones_like(r), "p": np.full_like(r, 1e-4),
                "vphi": np.sqrt(ctx.gm / r)}

    def on_output(solution, params, memo):
        memo["outputs"] = memo.get("outputs", 0) + 1
        if memo["outputs"] == 4:
            memo["stop"] = "four outputs"
        return {"sigma_ring": solution.sigma[:, 0]}

    def analyse(solution, params, memo):
        return {"outputs_seen": memo["outputs"]}
'''


def test_scene_memo_stops_cleanly_and_survives_restart(tmp_path, monkeypatch):
    name = scene(tmp_path, monkeypatch, "memo", MEMO_SCENE)
    s, _ = _run(tmp_path, name)
    assert s["status"] == "ok" and s["stopped_early"] == "four outputs"
    assert s["results"]["outputs_seen"] == 4 and s["t"] == pytest.approx(0.03)
    snaps = sorted((Path(s["outdir"]) / "snapshots").glob("snap_*.h5"))
    assert len(snaps) == 4
    import json
    snap = load(snaps[1])
    assert json.loads(snap.attrs["scene_memo"]) == {"outputs": 2}
    np.testing.assert_array_equal(snap.profiles["sigma_ring"], snap["sigma"][:, 0])
    # a restart from the second output carries the memo on: it stops at the same place
    cfg = resolve(parse_argv([f"restart={snaps[1]}", "overwrite=true"]))
    s2 = Simulation(cfg).run()
    assert s2["stopped_early"] == "four outputs" and s2["t"] == s["t"]


@pytest.mark.parametrize("every", [1, 3])
def test_dt_floor_stops_a_collapse(tmp_path, monkeypatch, scratch_ops, every):
    """A scalar time-step term that shrinks every step (a collapse): with run.dt_floor the run
    stops cleanly with a final snapshot instead of creeping on, and its history ends with one
    row at the final time, whether or not the last step was a history step (every=1 wrote
    that row twice, until 2026-12-24, and a sweep then took the run for incomplete)."""
    Push, Cap = scratch_ops
    Cap.max_dt = lambda self, state, box=[1e-3]: box.__setitem__(0, box[0] * 0.5) or box[0]
    name = scene(tmp_path, monkeypatch, f"ring5_{every}",
                 RING.format(physics=("point_mass", "forces", "test_cap")))
    s, _ = _run(tmp_path, name, "dt_floor=1e-3", "tmax=1", f"io.history_every={every}")
    assert s["status"] == "ok" and "dt_floor" in s["stopped_early"]
    assert s["steps"] == 10            # dt0 = 5e-4 (the first call), 2^-10 < 1e-3 < 2^-9
    assert load(s["outdir"]).step == s["steps"]            # the final snapshot
    t = np.asarray(load_history(s["outdir"], pandas=False)["t"])
    assert np.all(np.diff(t) > 0) and t[-1] == s["t"]


def test_gravity_reset_only_with_per_step_gravity(tmp_path):
    """The point mass alone is static: no per-step reset (and no copy); self-gravity adds one."""
    def integ(*words):
        cfg = resolve(parse_argv(["problem=disc", "nr=16", "nphi=32", *words,
                                  f"outdir={tmp_path / 'o'}"]))
        return Simulation(cfg).solver.integrator
    assert integ().gravity_static == {}
    assert set(integ("sg=true").gravity_static) == {"gr", "gphi"}
    assert set(integ("indirect=true").gravity_static) == {"gr", "gphi"}


def test_a_helper_that_is_private_or_imported_is_not_refused(tmp_path, monkeypatch):
    body = RING.format(physics=("point_mass", "forces")) + \
        "    from math import sqrt\n    _CASES = (1, 2)\n    def _helper(x):\n        return sqrt(x)\n"
    name = scene(tmp_path, monkeypatch, "helpers", body)
    assert get(name).name == name


def test_unknown_slot_names_the_slots():
    from gridisc.engine.slots import SLOTS
    with pytest.raises(ConfigError) as exc:
        class Bad(Operator):
            name = "test_bad_slot"
            slot = "transport_radial"
    msg = str(exc.value)
    assert "did you mean transport_r?" in msg and ", ".join(SLOTS) in msg and "\n" not in msg
    assert "test_bad_slot" not in REGISTRY


def test_the_documented_step_order_is_the_slots():
    """Each documented copy of the step order is the one generated from SLOTS."""
    import gridisc.engine.integrator as integrator
    from gridisc.engine.slots import step_order
    text = step_order(REGISTRY)
    docs = Path(__file__).resolve().parent.parent / "docs"
    for page in ("zeus_scheme.md", "disc_2d.md"):
        assert "```\n" + text + "\n```" in (docs / page).read_text() or \
            text + "\n```" in (docs / page).read_text(), f"docs/{page}: regenerate the step order"
    indented = "\n".join("    " + line for line in text.splitlines())
    assert indented in integrator.__doc__


def test_describe_step_order_prints_the_slots(capsys):
    from gridisc.cli.main import main
    from gridisc.engine.slots import step_order
    assert main(["describe", "--step-order"]) == 0
    assert capsys.readouterr().out.strip() == step_order(REGISTRY)


def test_a_boolean_result_a_shipped_scene_does_not_declare_is_found():
    """The session's guard (conftest.undeclared_verdicts) finds a shipped scene's boolean
    result outside its VERDICTS, and only that: a declared name (the shock's, a function of
    its probe radii), a number, and a scene that is not shipped are all passed. (The files are written outside
    the session's temporary directories, which the guard itself scans.)"""
    import tempfile
    from conftest import undeclared_verdicts
    with tempfile.TemporaryDirectory() as d:
        _fake_summaries(Path(d))
        assert undeclared_verdicts(d) == [("shock", "made_up_flag"),
                                          ("shock", "probe_resolved_at_r1.2")]


def _fake_summaries(root):
    import json
    runs = {"a": ("shock", {"probes_resolved": True, "probe_resolved_at_r1.125": False,
                            "made_up_flag": True, "shock_radius": 1.1}),
            # (a probe the run's radii do not hold: without a config.toml, the defaults')
            "d": ("shock", {"probe_resolved_at_r1.2": False}),
            "b": ("threshold", {"made_up_flag": True}),
            "c": ("sheet", {"fragmented": False, "n_clumps": 0})}
    for d, (problem, results) in runs.items():
        (root / d).mkdir()
        (root / d / "summary.json").write_text(json.dumps({"problem": problem,
                                                           "results": results}))
