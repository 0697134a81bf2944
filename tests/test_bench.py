"""The bench command runs and writes comparable records (no timing is asserted here)."""
import json

import numpy as np
import pytest

from gridisc.cli.main import main


def test_bench_writes_json(tmp_path, capsys):
    assert main(["bench", "sizes=16x32", "threads=1", "steps=2", "warmup=1",
                 f"outdir={tmp_path}"]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    (e,) = data["entries"]
    assert (e["nr"], e["nphi"], e["threads"]) == (16, 32, 1)
    assert e["cell_updates_per_s"] > 0 and 0 < sum(e["shares"].values()) <= 1.0 + 1e-9
    assert {"orbital_advection", "transport_r", "artificial_viscosity"} <= set(e["shares"])
    assert data["stream_triad_bytes_per_s"]["1"] > 0
    # the step priced in triad elements (24 bytes) per cell update, from the same run's rates
    assert e["triad_elements_per_cell_update"] == pytest.approx(
        data["stream_triad_bytes_per_s"]["1"] / 24 / e["cell_updates_per_s"], rel=1e-12)
    # what was run and with what, and the spread of the step times the mean hides
    assert data["argv"][:2] == ["sizes=16x32", "threads=1"] and data["environment"]["numba"]
    qs = e["step_seconds_quantiles"]
    assert qs["min"] <= e["median_seconds_per_step"] <= qs["max"]
    assert qs["min"] <= qs["p25"] <= qs["p75"] <= qs["max"]
    out = capsys.readouterr().out
    assert "Mcell/s" in out and "triad elements per cell update" in out
    # every setting is kept, the defaults too
    assert data["settings"]["warmup"] == 1 and data["settings"]["steps1d"] == 2000
    # a second bench into the same outdir keeps the first's record unless told
    first = (tmp_path / "bench.json").read_text()
    assert main(["bench", "sizes=16x32", "steps=2", "warmup=1", f"outdir={tmp_path}"]) == 2
    assert "already holds a bench.json" in capsys.readouterr().err
    assert (tmp_path / "bench.json").read_text() == first
    assert main(["bench", "sizes=16x32", "steps=2", "warmup=1", "overwrite=true",
                 f"outdir={tmp_path}"]) == 0
    assert (tmp_path / "bench.json").read_text() != first


def test_bench_refuses_a_run_directory_and_repeats(tmp_path, capsys):
    (tmp_path / "run" / "snapshots").mkdir(parents=True)
    assert main(["bench", "sizes=16x32", "steps=2", f"outdir={tmp_path / 'run'}"]) == 2
    assert "is a run's directory" in capsys.readouterr().err
    for words, said in ((["sizes=16x32,16x32"], "lists 16x32 twice"),
                        (["sizes=1d:64,1d:64"], "lists 64 twice"),
                        (["threads=1,1"], "lists 1 twice"),
                        (["scenes=disc,disc"], "lists disc twice")):
        assert main(["bench", *words, f"outdir={tmp_path / 'b'}"]) == 2, words
        assert said in capsys.readouterr().err, words
    assert not (tmp_path / "b").exists()               # refused before anything is written


def test_bench_bad_input(capsys):
    """One line naming the key or the size item that is wrong (before 2026-12-25: the usage
    line, or one message for five keys)."""
    for words, msg in ((["sizes=abc"], "sizes item 'abc' is not NRxNPHI or 1d:NR"),
                       (["sizes=512x1024x2"], "sizes item '512x1024x2'"),
                       (["sizes=2x64"], "sizes item '2x64'"),
                       (["threads=0"], "threads='0' must be an integer >= 1"),
                       (["steps=x"], "steps='x' must be an integer >= 1"),
                       (["warmup=0"], "warmup='0' must be an integer >= 1")):
        assert main(["bench", *words]) == 2, words
        err = capsys.readouterr().err.strip()
        assert msg in err and len(err.splitlines()) == 1, (words, err)


def test_bench_scenes_self_gravity(tmp_path, capsys):
    assert main(["bench", "scenes=disc,disc-sg", "sizes=16x32", "threads=1", "steps=2",
                 "warmup=1", f"outdir={tmp_path}"]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    plain, sg = data["entries"]
    assert plain["scene"] == "disc" and sg["scene"] == "disc-sg"
    # the words the entry's scene was built from, which resolve to its grid as a run
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    cfg = resolve(parse_argv([*sg["words"], f"outdir={tmp_path / 'x'}"]))
    assert (cfg.problem, cfg.grid.nr, cfg.grid.nphi) == ("disc", 16, 32)
    assert "sg=true" in sg["words"] and "sg=true" not in plain["words"]
    assert "self_gravity" in sg["physics"] and "self_gravity" not in plain["physics"]
    assert 0 < sg["shares"]["self_gravity"] < 1 and "self_gravity" not in plain["shares"]
    assert "sg_added_fraction" in sg
    # what it adds, against one r2c and two c2r of the (2 nr, nphi) padded grid timed beside it
    fl = sg["fft_floor"]
    assert (fl["kind"], fl["shape"], fl["inverses"], fl["threads"], fl["evaluations"]) == \
        ("padded", [32, 32], 2, 1, 2)
    assert fl["seconds"] > 0 and "fft_floor" not in plain
    # (exact: the same floats, through JSON, which keeps them bit for bit)
    assert sg["sg_added_seconds"] == sg["seconds_per_step"] - plain["seconds_per_step"]
    assert sg["sg_over_fft_floor"] == sg["sg_added_seconds"] / fl["seconds"]
    out = capsys.readouterr().out
    assert "self-gravity (disc-sg) adds" in out
    assert "x one r2c and two c2r of the padded 32x32 grid" in out


class _StubPlan:
    """A plan whose transforms only advance a fake clock (forward 1, inverse 10) and check
    that each inverse reads the forward spectrum (a real c2r destroys it: here, poisoned)."""

    def __init__(self, clock, shape):
        self.clock, self.shape = clock, shape
        self.real = np.zeros(shape)
        self.spec = np.zeros((shape[0], shape[1] // 2 + 1), complex)
        self.inverses_read = []

    def forward(self):
        self.clock[0] += 1.0
        self.spec[...] = 1.0 + 2.0j

    def inverse(self):
        self.clock[0] += 10.0
        self.inverses_read.append(bool((self.spec == 1.0 + 2.0j).all()))
        self.spec[...] = np.nan


class _StubProvider:
    backend, threads = "stub", 3

    def __init__(self, clock):
        self.clock, self.plans = clock, []

    def real_fft(self, shape, threads=None):
        self.plans.append((shape, threads))
        return _StubPlan(self.clock, shape)


def test_fft_floor_times_its_transforms_only_and_averages_them(monkeypatch):
    """On a fake clock: an evaluation is one r2c and two c2r (padded) or one of each (sheet)
    and nothing else (the spectrum's restore, made to cost 100 here, is outside the clock);
    each c2r reads the restored spectrum; the floor is the mean of the timed evaluations;
    the padded floor takes the provider's threads, the sheet's one."""
    from gridisc.cli.bench import _FFTFloor
    clock = [0.0]
    real_copyto = np.copyto

    def slow_copyto(dst, src, **kw):
        clock[0] += 100.0
        real_copyto(dst, src, **kw)
    prov = _StubProvider(clock)
    fl = _FFTFloor("padded", prov, 4, 6, clock=lambda: clock[0])
    monkeypatch.setattr(np, "copyto", slow_copyto)
    for timed in (False, True, True):
        fl.step(timed)
    assert fl.times == [21.0, 21.0] and fl.seconds() == 21.0
    assert fl.plan.inverses_read == [True] * 6
    sheet = _FFTFloor("sheet", prov, 4, 6, clock=lambda: clock[0])
    sheet.step()
    assert sheet.times == [11.0] and sheet.plan.inverses_read == [True]
    assert prov.plans == [((8, 6), None), ((4, 6), 1)]
    assert (fl.threads, sheet.threads) == (3, 1)
    assert fl.record() == {"kind": "padded", "shape": [8, 6], "inverses": 2, "threads": 3,
                           "backend": "stub", "evaluations": 2, "seconds": 21.0}


def test_fft_floor_transforms_the_padded_grid_and_restores_its_input():
    """With real plans: the plain 2D transforms of the zero-padded grid, each c2r getting the
    forward spectrum back, so that after any evaluation the result is that spectrum's
    inverse; the padded floor on the provider's threads."""
    from gridisc.cli.bench import _FFTFloor
    from gridisc.gravity.fft import FFTProvider
    fl = _FFTFloor("padded", FFTProvider(threads=1), 8, 12)
    data = fl.plan.real.copy()
    assert fl.shape == (16, 12) and not data[8:].any() and data[:8].all()
    # tolerance: FFTW against numpy's pocketfft, round-off of a 16 x 12 transform of numbers
    # below 1 (spectrum values up to 96, round-off ~1e-14)
    np.testing.assert_allclose(fl._spec, np.fft.rfft2(data), rtol=0, atol=1e-12)
    for timed in (False, True, True):
        fl.step(timed)
        # the second c2r read the restored spectrum: unnormalised, size times the data;
        # tolerance: values up to 192, two transforms' round-off ~1e-13
        np.testing.assert_allclose(fl.plan.real, data * data.size, rtol=0, atol=1e-10)
    assert len(fl.times) == 2 and fl.inverses == 2 and fl.seconds() > 0
    sheet = _FFTFloor("sheet", FFTProvider(threads=1), 8, 12)
    assert sheet.shape == (8, 12) and sheet.inverses == 1 and sheet.plan.real.all()
    two = _FFTFloor("padded", FFTProvider(threads=2), 8, 12)
    assert two.threads == 2 and two.plan._workers == 2


def test_fft_floor_steps_after_the_scenes_warm_first_in_each_round(monkeypatch):
    """The schedule of bench_group with a floor: the warm-up evaluations (not kept), then in
    each round the scenes' chunks, one untimed evaluation and the round's timed ones."""
    import gridisc.cli.bench as bench
    log = []
    scene_step, floor_step = bench._SceneTimer.step, bench._FFTFloor.step

    def logged_scene(self):
        log.append(self.scene)
        scene_step(self)

    def logged_floor(self, timed=True):
        log.append("timed" if timed else "warm")
        floor_step(self, timed)
    monkeypatch.setattr(bench._SceneTimer, "step", logged_scene)
    monkeypatch.setattr(bench._FFTFloor, "step", logged_floor)
    disc, sg = bench.bench_group(16, 32, 1, 7, 2, ["disc", "disc-sg"], chunk=5)
    assert log == (["disc"] * 2 + ["disc-sg"] * 2 + ["timed"] * 2 +
                   ["disc"] * 5 + ["disc-sg"] * 5 + ["warm"] + ["timed"] * 5 +
                   ["disc"] * 2 + ["disc-sg"] * 2 + ["warm"] + ["timed"] * 2)
    assert sg["fft_floor"]["evaluations"] == 7 and "fft_floor" not in disc


def test_fft_floors_need_their_base_scene_and_one_process():
    """A floor is timed only where its line can be printed (disc-sg with disc, sheet-sg with
    sheet), for the disc-sg scene only (here: not -single), and never on MPI ranks."""
    import types
    from gridisc.cli.bench import _floors, bench_group
    ranks = types.SimpleNamespace(size=2)
    assert _floors([types.SimpleNamespace(scene="disc-sg", comm=ranks),
                    types.SimpleNamespace(scene="disc", comm=ranks)]) == {}
    assert _floors([]) == {}
    (sg,) = bench_group(16, 32, 1, 2, 1, ["disc-sg"])
    assert "fft_floor" not in sg
    single, plain = bench_group(16, 32, 1, 2, 1, ["disc-sg-single", "disc"])
    assert "fft_floor" not in single


def test_bench_scenes_sheet(tmp_path, capsys):
    """The shearing sheet's step, with its self-gravity and the gravito-turbulent step: the
    size is nx x ny; the sheet's gravity has no accumulators (no gravity_reset pass); with
    the disc beside them, issue 25's mark: the step against the disc's plus the sheet's
    transforms, timed inside its steps (not in the history rows)."""
    assert main(["bench", "scenes=disc,sheet,sheet-sg,sheet-turb", "sizes=16x16",
                 "threads=1", "steps=2", "warmup=1", f"outdir={tmp_path}"]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    disc, plain, sg, turb = data["entries"]
    assert [e["scene"] for e in data["entries"]] == ["disc", "sheet", "sheet-sg", "sheet-turb"]
    assert all((e["nr"], e["nphi"]) == (16, 16) for e in data["entries"])
    assert "hill" in plain["physics"] and "sheet_gravity" not in plain["physics"]
    assert 0 < sg["shares"]["sheet_gravity"] < 1 and "gravity_reset" not in sg["shares"]
    assert {"sheet_gravity", "beta_cooling"} <= set(turb["physics"])
    assert plain["sheet_transform_seconds"] is None and "sheet_mark_ratio" not in plain
    for e in (sg, turb):
        # the transforms are part of the sheet_gravity operator's time in the steps
        tr = e["sheet_transform_seconds"]
        assert 0 < tr < e["shares"]["sheet_gravity"] * e["seconds_per_step"]
        assert e["sheet_mark_ratio"] == pytest.approx(
            e["seconds_per_step"] / (disc["seconds_per_step"] + tr))
    # what its field adds to the sheet's step, against one r2c and one c2r of its grid
    fl = sg["fft_floor"]
    assert (fl["kind"], fl["shape"], fl["inverses"]) == ("sheet", [16, 16], 1)
    # (exact: the same floats, through JSON, which keeps them bit for bit)
    assert sg["sg_over_fft_floor"] == \
        (sg["seconds_per_step"] - plain["seconds_per_step"]) / fl["seconds"]
    assert "fft_floor" not in turb and "sg_added_fraction" not in sg
    out = capsys.readouterr().out
    assert "sheet-sg at 16x16, 1 thread(s):" in out and "(the target is at most 1)" in out
    assert "sheet-sg's field adds to the sheet step at 16x16" in out


def test_bench_sheet_transform_floor(tmp_path, capsys):
    """sheet-fft: the sheet's step plus its field's five transforms alone, placed where
    sheet_gravity solves (after the first half of Hill's rotation). They touch no state, so
    its steps are the sheet's bit for bit; with sheet and sheet-sg beside it, the bench
    prices sheet-sg against it and the rest of its step against the sheet's."""
    from gridisc.cli.bench import _SceneTimer
    floor, plain = _SceneTimer(16, 16, 1, "sheet-fft"), _SceneTimer(16, 16, 1, "sheet")
    calls = []
    real = floor._floor
    floor._floor = lambda: (calls.append(list(floor.timers)), real())
    for st in (floor, plain):
        for _ in range(3):
            st.step()
    assert len(calls) == 3 and calls[0][-1] == "hill"       # once a step, after Hill's half
    for k in ("sigma", "e", "vr", "vphi"):
        np.testing.assert_array_equal(floor.solver.state[k], plain.solver.state[k], err_msg=k)
    assert main(["bench", "scenes=sheet,sheet-fft,sheet-sg", "sizes=16x16", "threads=1",
                 "steps=2", "warmup=1", f"outdir={tmp_path}"]) == 0
    plain, floor, sg = json.loads((tmp_path / "bench.json").read_text())["entries"]
    own = floor["shares"]["sheet_transforms"] * floor["seconds_per_step"]
    # the floor's transforms are its timed call of them, per step (tolerance: the share is
    # that time over the total, multiplied back here: two roundings, ~1e-16 relative)
    assert floor["sheet_transform_seconds"] == pytest.approx(own, rel=1e-12)
    assert 0 < own < floor["seconds_per_step"]
    assert "sheet_gravity" not in floor["physics"] and "sheet_mark_ratio" not in floor
    assert sg["over_transform_floor"] == pytest.approx(
        sg["seconds_per_step"] / floor["seconds_per_step"])
    assert floor["rest_slowed_seconds"] == pytest.approx(
        floor["seconds_per_step"] - own - plain["seconds_per_step"])
    out = capsys.readouterr().out
    assert "(sheet-fft)" in out and "sheet-fft at 16x16, 1 thread(s): the transforms" in out


def test_bench_sheet_transform_floor_refuses_ranks(monkeypatch):
    """On MPI ranks the sheet's field is gathered and solved on rank 0, which the floor does
    not model: sheet-fft refuses them in one line (the other scenes do not)."""
    import types
    import gridisc.engine.comm
    from gridisc.cli.bench import _SceneTimer
    from gridisc.errors import ConfigError
    monkeypatch.setattr(gridisc.engine.comm, "world", lambda: types.SimpleNamespace(size=2))
    with pytest.raises(ConfigError, match="sheet-fft runs on one process"):
        _SceneTimer(16, 16, 1, "sheet-fft")


def test_bench_unknown_scene(capsys):
    assert main(["bench", "scenes=disc,blob"]) == 2
    assert "scenes=blob is not one of disc, disc-sg, disc-sg-patient" in capsys.readouterr().err


def test_bench_counts_output_only_writes_on_output_steps():
    """Self-gravity writes g_sg_r, g_sg_phi only on the steps an output follows: the bench's
    byte count has them on those steps only (reads Sigma, writes gr, gphi every step)."""
    from gridisc.cli.bench import _SceneTimer
    t = _SceneTimer(16, 32, 1, "disc-sg")
    op = next(o for o in t.solver.operators if o.name == "self_gravity")
    assert set(op.writes_on_outputs) == {"g_sg_r", "g_sg_phi"}
    fields = 8.0 * 16 * 32
    steps = 2 * t.history_every + 3
    for _ in range(steps):
        t.step()
    due = sum((k + 1) % t.history_every == 0 for k in range(steps))
    assert due == 2
    assert t.byte_count["self_gravity"] == fields * (3 * steps + 2 * due)
    # the history rows of those steps are timed apart from the steps
    assert len(t.history_times) == due == 2 and len(t.step_times) == steps
    e = t.entry()
    assert e["history_every"] == t.history_every
    assert e["history_row_seconds"] == float(np.median(t.history_times)) > 0


def test_bench_1d_rows(tmp_path, capsys):
    """sizes=1d:NR times whole shock runs (zeus on the fast path, hllc beside it) and reports
    cell updates/s and the fixed per-step cost, read from the step times at nr = 100 and NR."""
    assert main(["bench", "sizes=1d:400", "solvers1d=zeus,hllc", "steps1d=50", "repeat1d=1",
                 f"outdir={tmp_path}"]) == 0
    data = json.loads((tmp_path / "bench.json").read_text())
    assert data["entries"] == []                  # no 2D size asked for
    zeus, hllc = data["line_entries"]
    assert (zeus["solver"], hllc["solver"]) == ("zeus", "hllc")
    for e in (zeus, hllc):
        assert e["nr"] == 400 and e["nphi"] == 1 and e["steps"] >= 50
        assert e["cell_updates_per_s"] == pytest.approx(400 / e["seconds_per_step"])
        assert e["fixed_from_nr"] == [100, 400]
        assert abs(e["fixed_step_seconds"]) < 1e-2     # a per-step cost, not a run's
    assert zeus["fast_path"] is True and hllc["fast_path"] is None
    out = capsys.readouterr().out
    assert "fixed us/step" in out and "1D runs (problem=shock" in out


def test_bench_1d_fixed_cost_is_the_intercept():
    """The fixed cost is the intercept of the line through the step times at nr = 100 and
    the largest size (the measured runs replaced by known times)."""
    from gridisc.cli import line_bench
    calls = []

    def fake(nr, solver, steps, outdir):
        calls.append(nr)
        return {"nr": nr, "solver": solver, "steps": steps, "step_time_s": 0.0,
                "seconds_per_step": 5e-6 + 2e-9 * nr, "fast_path": True}
    orig = line_bench.time_run
    line_bench.time_run = fake
    try:
        (e,) = line_bench.bench_line([10000], ["zeus"], 10, 3)
    finally:
        line_bench.time_run = orig
    assert sorted(set(calls)) == [100, 10000] and len(calls) == 6
    assert e["fixed_step_seconds"] == pytest.approx(5e-6, rel=1e-9)
    assert e["cell_updates_per_s"] == pytest.approx(10000 / (5e-6 + 2e-5))
    # a size below nr = 100: the line runs from it (it ran from nr = 100 before 2026-12-25,
    # so the fixed cost was t(100), above the row's own step)
    line_bench.time_run = fake
    try:
        (small,) = line_bench.bench_line([5], ["zeus"], 10, 1)
    finally:
        line_bench.time_run = orig
    assert small["fixed_from_nr"] == [5, 100]
    assert small["fixed_step_seconds"] == pytest.approx(5e-6, rel=1e-9)
    assert small["fixed_step_seconds"] < small["seconds_per_step"]


def test_bench_1d_bad_input(capsys):
    for words in (["sizes=1d:2"], ["sizes=1d:x"], ["sizes=1d:100", "solvers1d=exact"],
                  ["sizes=1d:100", "repeat1d=0"]):
        assert main(["bench", *words]) == 2, words
        assert "bench:" in capsys.readouterr().err


def test_a_sheet_bench_step_is_a_runs_step():
    """The bench's sheet steps advance the clock as a run's do (the shearing ghosts and the
    field's strain move with it): five bench steps leave the state and the clock of five
    ZeusSolver.advance steps, bit for bit. Before 2026-12-25 the clock stayed at t = 0."""
    import numpy as np

    from gridisc.cli.bench import _SceneTimer
    a, b = _SceneTimer(32, 32, 1, "sheet-sg"), _SceneTimer(32, 32, 1, "sheet-sg")
    for k in range(5):
        a.step()
        s = b.solver
        s.advance(s.max_dt(s.clock.t, k)[0], k)
    assert a.solver.clock.t == b.solver.clock.t > 0
    for name in a.solver.state.evolved:
        assert np.array_equal(a.solver.state[name], b.solver.state[name]), name
