"""``python -m gridisc bench``: the speed of the 2D step, per operator, against memory bandwidth.

Runs the ``disc`` scene (adiabatic, artificial viscosity, orbital advection) at each size for a
fixed number of steps after a warm-up (numba compilation, or loading it from the cache, stays
out of the timings), and reports cell updates per second for the whole step (from the mean
step; the median step beside it), each operator's share, and the bytes the step moves per
second against a STREAM-like triad measured in the same run. Several scenes at one size and
thread count are stepped in turn, a few steps each per round (:func:`bench_group`), so that
load from other jobs on a shared machine falls on all of them alike and their ratio (what
self-gravity adds) is fair. Bytes are estimated from what each operator declares it reads and writes (8 bytes
per cell per field read, and again per field written): a lower bound, since scratch arrays and
neighbour re-reads that miss the cache are not counted. The history row that a run records
every ``io.history_every`` steps (``solver.diagnostics()``) is timed apart, after the steps
it follows, and shown as ``hist ms`` (per row; bench.json ``history_row_seconds``): it is not
in the step times.

    python -m gridisc bench                                   # 256x512, 512x1024, 1024x2048
    python -m gridisc bench sizes=512x1024 threads=1,2 steps=30 outdir=runs/bench
    python -m gridisc bench scenes=disc,disc-sg sizes=512x1024   # the price of self-gravity
    python -m gridisc bench sizes=1d:10000,512x1024 threads=1     # 1D runs beside the 2D step
    mpiexec -n 2 python -m gridisc bench mpi                      # MPI message costs (mpi_bench)

A size ``1d:NR`` times whole 1D runs of ``problem=shock`` instead (:mod:`gridisc.cli.line_bench`:
cell updates/s and the fixed per-step cost, for each solver of ``solvers1d=``, default
``zeus``; ``steps1d=`` steps a run, default 2000; ``repeat1d=`` runs, default 3, median);
``threads=`` and ``scenes=`` apply to the 2D sizes only.

``scenes=`` lists what to time (default ``disc``): ``disc-sg`` is the same disc with ``sg=true``
(FFT self-gravity, full 2D mode, the FFT plans made before the warm-up, so planning and the
numba cache loads stay out of the timings); ``disc-sg-patient`` plans them with FFTW_PATIENT
(``self_gravity.planning=patient``: about 40 s cold at 512x1024, then from the saved wisdom);
``disc-sg-single`` computes the convolution in float32 (``self_gravity.precision=single``:
the direct sum to ~3e-7 of the field instead of ~1e-14);
``fragmentation`` is the full step of that scene (self-gravity, beta cooling, artificial
viscosity with its energy budget, compression work, orbital advection), and
``fragmentation-single`` the same with ``self_gravity.precision=single``. ``sheet`` is the
shearing sheet's step (``problem=sheet noise=0.01``; the size's NRxNPHI is nx x ny),
``sheet-sg`` with its self-gravity and ``sheet-turb`` the gravito-turbulent step (``sg=true
cooling=true``: beta cooling and the heating budget too). With ``disc`` in the same run, a
self-gravitating sheet's line compares its step with issue 25's mark, the disc's step plus
the sheet's five transform stages as they took inside its steps (bench.json
``sheet_transform_seconds``, ``sheet_mark_ratio``; the target is a ratio of at most 1):

    python -m gridisc bench scenes=disc,sheet,sheet-sg,sheet-turb sizes=512x512 threads=1

``sheet-fft`` is the method's floor in a sheet step: the ``sheet`` step plus the five
transforms of its Sigma, where sheet_gravity would solve, with no field (the steps are the
sheet's bit for bit; one process only). With ``sheet-sg`` beside it, a line gives sheet-sg
against it (``over_transform_floor``), and with ``sheet`` beside it, the rest of its step
against the sheet's (``rest_slowed_seconds``: the other kernels' time lost to the
transforms' cache traffic):

    python -m gridisc bench scenes=disc,sheet,sheet-fft,sheet-sg sizes=512x512 threads=1

What a self-gravity adds to its step is also priced against plain FFTs timed in the same run
(:class:`_FFTFloor`, between the scenes' steps in each round): with ``disc`` beside
``disc-sg``, one r2c and two c2r of the field's zero-padded (2 nr, nphi) grid, the yardstick
the self-gravity issue's speed is judged by; with ``sheet`` beside ``sheet-sg``, one r2c and
one c2r of the sheet's (nx, ny) grid (bench.json ``fft_floor``, ``sg_added_seconds``,
``sg_over_fft_floor``):

    python -m gridisc bench scenes=disc,disc-sg sizes=512x1024 threads=1 steps=40
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from gridisc.errors import ConfigError

SCENES = {"disc": ["problem=disc"], "disc-sg": ["problem=disc", "sg=true"],
          "disc-sg-patient": ["problem=disc", "sg=true", "self_gravity.planning=patient"],
          "disc-sg-single": ["problem=disc", "sg=true", "self_gravity.precision=single"],
          # the full fragmentation step: self-gravity, beta cooling, AV (with its budget),
          # compression work, orbital advection
          "fragmentation": ["problem=fragmentation"],
          "fragmentation-single": ["problem=fragmentation", "self_gravity.precision=single"],
          # the shearing sheet's step (Hill's terms, forces, AV, compression work, radial
          # transport, orbital advection of the shear, shearing boundaries) on a noisy box of
          # L = 16 H0 (at 512^2, 32 cells per H0), with its self-gravity, and the full
          # gravito-turbulent step (self-gravity, beta cooling, the heating budget)
          "sheet": ["problem=sheet", "noise=0.01"],
          "sheet-sg": ["problem=sheet", "noise=0.01", "sg=true"],
          "sheet-turb": ["problem=sheet", "noise=0.01", "sg=true", "cooling=true"],
          # the sheet's step without self-gravity, plus the five transforms of its field
          # alone (no field: the method's floor inside a sheet step, _SceneTimer)
          "sheet-fft": ["problem=sheet", "noise=0.01"]}


def stream_triad(threads: int, n: int = 1 << 24, repeat: int = 5) -> float:
    """Best-of-``repeat`` triad bandwidth in bytes/s (24 bytes per element, STREAM's count)."""
    import numba
    from gridisc.kernels.triad import triad
    numba.set_num_threads(threads)
    a, b, c = np.zeros(n), np.ones(n), np.full(n, 2.0)
    triad(a, b, c, 3.0)
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        triad(a, b, c, 3.0)
        best = min(best, time.perf_counter() - t)
    return 24.0 * n / best


def _int(key: str, text: str, lo: int = 1) -> int:
    """A bench key's integer value, >= lo; a one-line error naming the key otherwise (before
    2026-12-25 a bad one gave the usage line, or one line for five keys)."""
    try:
        v = int(text)
    except ValueError:
        v = None
    if v is None or v < lo:
        raise ConfigError(f"bench: {key}={text!r} must be an integer >= {lo}")
    return v


def _size(word: str) -> tuple[int, ...]:
    """One ``sizes=`` item: NRxNPHI (a 2D grid) as (nr, nphi), or 1d:NR as (nr,); each >= 4."""
    w = word.strip().lower()
    one_d = w.startswith("1d:")
    parts = [w[3:]] if one_d else w.split("x")
    if len(parts) != (1 if one_d else 2) or not all(p.isdigit() for p in parts) or \
            min(int(p) for p in parts) < 4:
        raise ConfigError(f"bench: sizes item {word!r} is not NRxNPHI or 1d:NR (integers >= 4)")
    return tuple(int(p) for p in parts)


def _parse(argv: list[str]) -> dict:
    from gridisc.config.words import first_repeat, parse_words, split_list
    opts = parse_words(argv, {"sizes": "256x512,512x1024,1024x2048", "threads": "1",
                              "scenes": "disc", "solvers1d": "zeus", "steps1d": "2000",
                              "repeat1d": "3", "steps": "20", "warmup": "3", "outdir": "",
                              "overwrite": "false"},
                       where="bench")
    sizes, line = [], []
    for w in split_list(opts["sizes"], "sizes", where="bench"):
        size = _size(w)
        if len(size) == 1:
            line.append(size[0])
        else:
            sizes.append(size)
    steps1d, repeat1d = _int("steps1d", opts["steps1d"]), _int("repeat1d", opts["repeat1d"])
    solvers1d = split_list(opts["solvers1d"], "solvers1d", where="bench")
    threads = [_int("threads", t) for t in split_list(opts["threads"], "threads",
                                                      where="bench")]
    steps, warmup = _int("steps", opts["steps"]), _int("warmup", opts["warmup"])
    scenes = split_list(opts["scenes"], "scenes", where="bench")
    # an item twice times the same thing twice, as a second row (study entropy refuses its
    # lists' repeats the same way; before 2026-12-25 bench took them)
    for key, items in (("sizes", [*map(tuple, sizes), *line]), ("threads", threads),
                       ("scenes", scenes), ("solvers1d", solvers1d)):
        twice = first_repeat(items)
        if twice is not None:
            shown = "x".join(map(str, twice)) if isinstance(twice, tuple) else twice
            raise ConfigError(f"bench: {key}={opts[key]} lists {shown} twice")
    if opts["overwrite"] not in ("true", "false"):
        raise ConfigError(f"bench: overwrite={opts['overwrite']} is not true or false")
    bad = [s for s in solvers1d if s not in ("zeus", "hllc")]
    if bad:
        raise ConfigError(f"bench: solvers1d={bad[0]} is not one of zeus, hllc")
    bad = [s for s in scenes if s not in SCENES]
    if bad:
        raise ConfigError(f"bench: scenes={bad[0]} is not one of {', '.join(SCENES)}")
    import numba
    if max(threads) > numba.config.NUMBA_NUM_THREADS:
        raise ConfigError(f"bench: threads={max(threads)} exceeds the "
                          f"{numba.config.NUMBA_NUM_THREADS} threads numba can use here")
    return {"sizes": sizes, "threads": threads, "steps": steps, "warmup": warmup,
            "outdir": opts["outdir"], "scenes": scenes, "line": line, "solvers1d": solvers1d,
            "steps1d": steps1d, "repeat1d": repeat1d, "overwrite": opts["overwrite"] == "true"}


def _default_outdir() -> Path:
    """``runs/bench-<date>-<time>``, with ``-2``, ``-3``, ... where a bench of the same
    second has it (two benches started at once must not share one bench.json)."""
    base = Path(f"runs/bench-{time.strftime('%Y%m%d-%H%M%S')}")
    out, k = base, 1
    while (out / "bench.json").exists():
        k += 1
        out = base.with_name(f"{base.name}-{k}")
    return out


def _check_outdir(out: Path, overwrite: bool) -> None:
    """A bench's outdir: not a run's directory, and not one holding an earlier bench.json
    unless ``overwrite`` (before 2026-12-25 a second bench replaced the first's measurements
    without a word, and wrote into a run's directory)."""
    if (out / "summary.json").exists() or (out / "snapshots").is_dir():
        raise ConfigError(f"bench: outdir {out} is a run's directory; give a directory of its "
                          f"own")
    old = out / "bench.json"
    if old.exists() and not overwrite:
        try:
            when = json.loads(old.read_text()).get("written", "?")
        except (OSError, ValueError, AttributeError):
            when = "?"
        raise ConfigError(f"bench: outdir {out} already holds a bench.json (written {when}); "
                          f"choose another outdir or set overwrite=true")


def _size_words(words: list[str], nr: int, nphi: int) -> list[str]:
    """The words that size a scene's grid nr x nphi: grid.nr and grid.nphi, or the scene keys
    a scene derives them from (the sheet's nx and ny: gridisc.config.derived refuses grid.nr
    given to it)."""
    from gridisc.scene import loader as problems
    name = next(w.split("=", 1)[1] for w in words if w.startswith("problem="))
    derived = problems.get(name).derived
    out = []
    for key, n in (("grid.nr", nr), ("grid.nphi", nphi)):
        own = derived.get(key)
        out.append(f"{name}.{own[-1]}={n}" if own else f"{key}={n}")
    return out


class _SceneTimer:
    """One scene's solver at one size and thread count, stepped one step at a time with every
    operator timed (so that several scenes can be interleaved step by step)."""

    def __init__(self, nr: int, nphi: int, threads: int, scene: str):
        from gridisc.scene import loader as problems
        from gridisc.config.convert import parse_argv
        from gridisc.config.layers import resolve
        from gridisc.engine.comm import world
        from gridisc.engine.zeus import ZeusSolver
        # the run's words this scene times (kept in bench.json: "words")
        self.words = [*SCENES[scene], *_size_words(SCENES[scene], nr, nphi),
                      f"threads={threads}"]
        cfg = resolve(parse_argv([*self.words, "outdir=unused"]))
        problem = problems.get(cfg.problem)
        self.comm = world()
        if self.comm.size > 1 and scene == "sheet-fft":
            raise ConfigError("bench: scenes=sheet-fft runs on one process (on MPI ranks the "
                              "sheet's field is gathered and solved on rank 0, a floor this "
                              "scene does not model): launch it without mpiexec")
        if self.comm.size > 1:     # under mpiexec -n N: the decomposed step (docs/parallel.md)
            from gridisc.engine.decomposed import DecomposedZeusSolver, check_decomposable
            check_decomposable(cfg, problem, self.comm.size)
            self.solver = DecomposedZeusSolver(cfg, problem)
        else:
            self.solver = ZeusSolver(cfg, problem)
        self.history_every = cfg.io.history_every
        self.nr, self.nphi, self.threads, self.scene = nr, nphi, threads, scene
        self.timers: dict[str, float] = {}
        self.byte_count: dict[str, float] = {}
        self.step_times: list[float] = []
        self.history_times: list[float] = []
        self.k = 0
        state = self.solver.state
        fields = 8.0 * nr * nphi
        # bytes each operator moves at least: the fields it reads that exist, and those it writes
        # (on every step; what it writes only on output steps, on those)
        ops = self.solver.operators
        # the declared fields this run has (a budget field exists only with its switch on)
        def have(names):
            return len(set(names) & set(state))
        self.traffic = {op.name: fields * (have(op.reads) + have(op.writes)
                                           - have(op.writes_on_outputs)
                                           - have(op.writes_in_history)) for op in ops}
        self.output_traffic = {op.name: fields * have(op.writes_on_outputs) for op in ops}
        self.traffic["timestep"] = 4 * fields
        self.traffic["sheet_transforms"] = fields      # sheet-fft: Sigma read, as sheet_gravity
        self._due = False
        # on MPI ranks: this scene's own communication (the communicator is the process's,
        # shared by the scenes of a group), in its steps and apart in its history rows, and
        # its timed calls, in order (the same on every rank: MPIComm.spent)
        self.comm_seconds: dict[str, float] = {}
        self.history_comm_seconds: dict[str, float] = {}
        self.calls: list = []
        self._recording = False
        # the shearing sheet's self-gravity: the time its transforms take inside the steps
        # (issue 25's mark is the disc's step plus these; the history rows' solves are not
        # counted)
        self.transform_seconds = 0.0
        self._in_step = False
        self.transforms_timed = self._time_sheet_transforms()
        self._floor = self._floor_transforms() if scene == "sheet-fft" else None
        self._floor_due = False

    def _comm_mark(self):
        seconds = getattr(self.comm, "seconds", None)
        if seconds is None:
            return None
        calls = self.comm.calls
        return dict(seconds), (len(calls) if calls is not None else 0)

    def _comm_since(self, mark, into: dict, keep_calls: bool) -> None:
        """The communication since ``mark`` into ``into``, by kind: the recorded calls' own
        times summed (so a kind's share and its messages' part add the same numbers), or,
        before the recording starts, the difference of the communicator's totals."""
        if mark is None:
            return
        before, n = mark
        calls = self.comm.calls
        if calls is None:
            for k, v in self.comm.seconds.items():
                into[k] = into.get(k, 0.0) + v - before.get(k, 0.0)
            return
        for kind, dt in calls[n:]:
            into[kind] = into.get(kind, 0.0) + dt
        if keep_calls and self._recording:
            self.calls.extend(calls[n:])
        calls.clear()           # nothing else reads them: none left over between steps

    def _time_sheet_transforms(self) -> bool:
        """Wrap the sheet's five transform stages (r2c along y, c2c along x both ways, c2r
        along y, and the image row's c2r) so that their time inside the steps adds up in
        ``transform_seconds``; False without a sheet_gravity."""
        op = next((o for o in self.solver.operators if o.name == "sheet_gravity"), None)
        if op is None or op.field.plan is None:      # (on MPI ranks, rank 0 transforms)
            return False
        plan = op.field.plan

        def wrap(obj, name):
            fn = getattr(obj, name)

            def timed(*args):
                if not self._in_step:
                    fn(*args)
                    return
                t = time.perf_counter()
                fn(*args)
                self.transform_seconds += time.perf_counter() - t
            setattr(obj, name, timed)
        for name in ("forward_y_from", "forward_x", "inverse_x", "inverse_y"):
            wrap(plan, name)
        wrap(plan.row, "inverse")
        return True

    def _floor_transforms(self):
        """``sheet-fft``: the sheet's own transforms of the step's Sigma, without the field
        (no shear phases, Green's function or kick), as one call: r2c along y (reading the
        state's Sigma in place, as the solve does), c2c along x forward and back, the image
        row's c2r and the c2r along y (the result is discarded). Made with the run's FFT
        provider as sheet_gravity's SheetFFT is (the same plans, from the same wisdom). Its
        time is the method's floor in a sheet step: with sheet-sg in the same run, what the
        field adds beyond it is the phases, the Green's function, the image row's phase and
        the kick's two differences of Phi."""
        from gridisc.gravity.sheet import SheetFFT
        g = self.solver.grid
        plan = SheetFFT(self.solver.ctx.fft, g.nr, g.nphi)
        sigma = self.solver.state["sigma"]
        active = g.active

        def transforms():
            plan.forward_y_from(sigma[active])
            plan.forward_x()
            plan.inverse_x()
            plan.row.inverse()
            plan.inverse_y()
        return transforms

    def _timed(self, name, fn):
        t = time.perf_counter()
        fn()
        self.timers[name] = self.timers.get(name, 0.0) + time.perf_counter() - t
        self.byte_count[name] = self.byte_count.get(name, 0.0) + self.traffic.get(name, 0.0) \
            + (self.output_traffic.get(name, 0.0) if self._due else 0.0)
        if name == "hill" and self._floor_due:
            # sheet-fft: the transforms after the first half of Hill's rotation (before its
            # boundary pass, which sheet_gravity follows: Sigma is the same either way)
            self._floor_due = False
            self._timed("sheet_transforms", self._floor)

    def step(self) -> None:
        import numba
        numba.set_num_threads(self.threads)
        box = []
        # as in a run: output-only fields are written on the steps a history row follows
        self._due = (self.k + 1) % self.history_every == 0
        self.solver.outputs_due(self._due)
        mark = self._comm_mark()
        t = time.perf_counter()
        self._floor_due = self._floor is not None
        clock = getattr(self.solver, "clock", None)
        t_now = clock.t if clock is not None else 0.0
        self._timed("timestep", lambda: box.append(self.solver.max_dt(t_now, self.k)[0]))
        self._in_step = True
        try:
            self.solver.integrator.advance(box[0], self.k, timed=self._timed)
            # the clock at the step's end, as a run's step leaves it (the sheet's shearing
            # ghosts and its field's strain move with it; before 2026-12-25 they stood at
            # t = 0 in every bench step)
            if getattr(getattr(self.solver, "boundaries", None), "time_dependent", False):
                self._timed("boundaries", lambda: self.solver.end_step_clock(box[0]))
        finally:
            self._in_step = False
        self.step_times.append(time.perf_counter() - t)
        self._comm_since(mark, self.comm_seconds, keep_calls=True)
        if self._due:          # the history row a run records after this step, timed apart
            mark = self._comm_mark()
            t = time.perf_counter()
            self.solver.diagnostics()
            self.history_times.append(time.perf_counter() - t)
            self._comm_since(mark, self.history_comm_seconds, keep_calls=False)
        self.k += 1

    def warm_up(self) -> None:
        """The operators' ``warm_up(state)`` hooks (what a step runs only now and then, such
        as self_gravity's measured h every adapt_every steps: its kernel's cache load is not
        a step's cost), after the warm-up steps; they change nothing."""
        for op in self.solver.operators:
            hook = getattr(op, "warm_up", None)
            if hook is not None:
                hook(self.solver.state)

    def reset_timers(self) -> None:
        """Zero the timers after the warm-up; on MPI ranks, start recording the calls."""
        self.comm_seconds.clear()
        self.history_comm_seconds.clear()
        self.calls.clear()
        if getattr(self.comm, "size", 1) > 1:
            if self.comm.calls is None:
                self.comm.calls = []
            self._recording = True
        self.timers.clear()
        self.byte_count.clear()
        self.step_times.clear()
        self.history_times.clear()
        self.transform_seconds = 0.0

    def _messages(self) -> dict[str, float] | None:
        """Per kind, the sum over this scene's timed calls of the least time a rank spent in
        each (the last rank to arrive does not wait: its time is the messages' own cost, a
        lower bound on it with more than two ranks); None if the ranks' call lists do not
        line up, and on every rank but the root (which reports). Collective: every rank
        calls it."""
        if getattr(self.comm, "size", 1) < 2:
            return None
        lists = self.comm.comm.gather(self.calls, root=0)
        if lists is None:
            return None
        if len({len(c) for c in lists}) != 1 or \
                any([k for k, _ in c] != [k for k, _ in lists[0]] for c in lists):
            return None
        out: dict[str, float] = {}
        for i, (kind, _) in enumerate(lists[0]):
            out[kind] = out.get(kind, 0.0) + min(c[i][1] for c in lists)
        return out

    def entry(self) -> dict:
        total = sum(self.step_times)
        steps = len(self.step_times)
        cells = self.nr * self.nphi
        messages = self._messages()
        return {"nr": self.nr, "nphi": self.nphi, "threads": self.threads, "steps": steps,
                "seconds_per_step": total / steps,
                "median_seconds_per_step": float(np.median(self.step_times)),
                # the spread the mean and median hide (chunks' first steps run colder)
                "step_seconds_quantiles": {
                    q: float(np.quantile(self.step_times, f)) for q, f in
                    (("min", 0.0), ("p25", 0.25), ("p75", 0.75), ("max", 1.0))},
                "cell_updates_per_s": cells * steps / total,
                "bytes_per_s": sum(self.byte_count.values()) / total,
                "shares": {k: v / total for k, v in
                           sorted(self.timers.items(), key=lambda kv: -kv[1])},
                "scene": self.scene, "words": list(self.words),
                "physics": list(self.solver.physics),
                # a history row (solver.diagnostics, every io.history_every steps in a run),
                # not in the step times above: its median, and its share of a run's time
                "history_every": self.history_every,
                "history_row_seconds": float(np.median(self.history_times))
                if self.history_times else None,
                # MPI ranks (rank 0's clock: the ranks meet at every time step), and the
                # share of the step in the ghost exchange, the gathers and reductions and the
                # self-gravity transpose, waits for the other ranks included (this scene's
                # steps only: not its history rows, nor the other scenes of the group), and
                # of it what the messages themselves cost (the rest is waiting)
                "ranks": self.comm.size,
                "comm_shares": {k: v / total for k, v in self.comm_seconds.items()},
                "comm_message_shares": None if messages is None else
                {k: v / total for k, v in messages.items()},
                "history_comm_seconds": {k: v / max(len(self.history_times), 1) for k, v in
                                         self.history_comm_seconds.items()},
                # the sheet's self-gravity transforms inside the steps, per step (sheet-fft:
                # its timed call of them; None without either)
                "sheet_transform_seconds": self.transform_seconds / steps
                if self.transforms_timed else
                self.timers.get("sheet_transforms", 0.0) / steps
                if self._floor is not None else None}


class _FFTFloor:
    """The plain 2D transforms a self-gravity's cost is judged against (docs/bench.md, "What
    self-gravity adds, against its transforms"), timed in the bench's rounds beside the
    scenes, so that the machine's load of the minute falls on both alike:

    - ``padded`` (beside ``disc-sg``): one r2c and two c2r of the global field's zero-padded
      grid, (2 nr, nphi) real (nr the field's rings), with 2D plans of the whole padded array
      from the scene's own FFT provider (its backend, threads, effort and wisdom: FFTW's
      plans with pyfftw, scipy.fft's calls otherwise, which allocate per call as the field's
      do): the density forward and the two accelerations back, what the method needs at
      least, transformed without its own savings (the padding rows skipped, the blocks);
    - ``sheet`` (beside ``sheet-sg``): one r2c and one c2r of the sheet's (nx, ny) grid (the
      density forward, the potential back), on one thread as the sheet's field is.

    One evaluation is those transforms once. The data are random numbers in [0, 1) above the
    zero padding; before each c2r the forward spectrum is put back outside the clock (a c2r
    destroys its input), so every c2r transforms the same numbers and writes the data times
    the size, which the next r2c reads (an FFT's time does not depend on the values). The
    floor is the transforms at their own speed, with their arrays warm: in each round of
    :func:`bench_group` one evaluation first, untimed, after the scenes' steps have passed
    through the caches (the first of a round measured up to 30 % slower at 512 x 1024), and
    the restore leaves each c2r's input in the caches. So it is the least those transforms
    cost, and a self-gravity that moves its data between them (cold, inside a step) is not
    flattered by it. ``clock`` is the timer (a test's fake)."""

    def __init__(self, kind: str, provider, nr: int, nphi: int, clock=time.perf_counter):
        self.kind = kind
        rows, inverses, threads = (2 * nr, 2, None) if kind == "padded" else (nr, 1, 1)
        self.inverses = inverses
        self.threads = provider.threads if threads is None else threads
        self.backend = provider.backend
        self.plan = provider.real_fft((rows, nphi), threads=threads)
        self.shape = self.plan.shape
        self._clock = clock
        real = self.plan.real
        real[...] = 0.0
        real[:nr] = np.random.default_rng(0).random((nr, nphi))
        self.plan.forward()
        self._spec = self.plan.spec.copy()
        self.times: list[float] = []

    def step(self, timed: bool = True) -> None:
        p, clock = self.plan, self._clock
        t = clock()
        p.forward()
        total = clock() - t
        for _ in range(self.inverses):
            np.copyto(p.spec, self._spec)
            t = clock()
            p.inverse()
            total += clock() - t
        if timed:
            self.times.append(total)

    def seconds(self) -> float:
        """The mean evaluation (as the scenes' steps are priced by their mean)."""
        return sum(self.times) / len(self.times)

    def record(self) -> dict:
        """What bench.json keeps of it (``fft_floor``)."""
        return {"kind": self.kind, "shape": list(self.shape), "inverses": self.inverses,
                "threads": self.threads, "backend": self.backend,
                "evaluations": len(self.times), "seconds": self.seconds()}


def _floors(timers: list) -> dict:
    """The transform floors the group's lines need, by the scene whose line reads each:
    ``padded`` for disc-sg (double, full 2D) with a disc beside it, ``sheet`` for sheet-sg
    with a sheet; none on MPI ranks (there the fields transform over the ranks, which a
    one-process plan does not model)."""
    names = {st.scene: st for st in timers}
    out = {}
    if not timers or getattr(timers[0].comm, "size", 1) > 1:
        return out
    if "disc-sg" in names and "disc" in names:
        op = next(o for o in names["disc-sg"].solver.operators if o.name == "self_gravity")
        f = op.field
        if f.full:          # (the scene's mode; an axisymmetric field has 1D transforms)
            out["disc-sg"] = _FFTFloor("padded", f.fft, f.nr, f.grid.nphi)
    if "sheet-sg" in names and "sheet" in names:
        st = names["sheet-sg"]
        g = st.solver.grid
        out["sheet-sg"] = _FFTFloor("sheet", st.solver.ctx.fft, g.nr, g.nphi)
    return out


CHUNK = 5      # steps of one scene in a row, before the next scene's turn


def _beside(entries: list[dict], scene: str, e: dict) -> dict | None:
    """The entry of ``scene`` at ``e``'s size and thread count, or None."""
    key = (e["nr"], e["nphi"], e["threads"])
    return next((b for b in entries if b["scene"] == scene and
                 (b["nr"], b["nphi"], b["threads"]) == key), None)


def bench_group(nr: int, nphi: int, threads: int, steps: int, warmup: int,
                scenes: list[str], chunk: int = CHUNK) -> list[dict]:
    """Time the scenes at one size and thread count, interleaved: ``chunk`` steps of each scene
    in turn, round after round, so that a burst of load on a shared machine lands on every
    scene alike and their time ratios stay comparable. (Chunks, not single steps: a scene
    stepped right after another finds its fields evicted from the cache, which measured about
    10 % slower for every scene; within a chunk it runs as in a real run.) Warm-up steps
    (numba compilation or its cache load, first touches) are not timed. All the scenes'
    solvers exist at once: the memory is their sum (python -m gridisc bench scenes=X for one),
    and with a transform floor (:class:`_FFTFloor`) its three arrays more: 25 MB at
    512 x 1024 beside disc-sg."""
    import numba
    timers = [_SceneTimer(nr, nphi, threads, sc) for sc in scenes]
    floors = _floors(timers)
    for st in timers:
        for _ in range(warmup):
            st.step()
        st.solver.diagnostics()     # its kernels' cache loads and its lazy kernel transform
        st.warm_up()
        st.reset_timers()
    for fl in floors.values():
        for _ in range(warmup):
            fl.step()
        fl.times.clear()
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        for st in timers:
            for _ in range(n):
                st.step()
        for fl in floors.values():      # warm first (_FFTFloor), then timed
            fl.step(timed=False)
            for _ in range(n):
                fl.step()
        done += n
    numba.set_num_threads(1)
    entries = [st.entry() for st in timers]
    for e in entries:       # each floor on the entry whose line reads it
        fl = floors.get(e["scene"])
        if fl is not None:
            e["fft_floor"] = fl.record()
    return entries


def bench_one(nr: int, nphi: int, threads: int, steps: int, warmup: int,
              scene: str = "disc") -> dict:
    """One scene alone (see :func:`bench_group`)."""
    return bench_group(nr, nphi, threads, steps, warmup, [scene])[0]


def main(argv: list[str]) -> int:
    if argv[:1] == ["startup"]:           # start-up times: gridisc/cli/startup_bench.py
        from gridisc.cli.startup_bench import main as startup_main
        return startup_main(argv[1:])
    if argv[:1] == ["mpi"]:               # MPI message costs: gridisc/cli/mpi_bench.py
        from gridisc.cli.mpi_bench import main as mpi_main
        return mpi_main(argv[1:])
    opts = _parse(argv)
    from gridisc.engine.comm import world
    comm = world()
    if comm.size > 1:
        if opts["line"]:
            raise ConfigError("bench: the 1D sizes (1d:NR) run on one process: launch them "
                              "without mpiexec")
        if not comm.root:                     # rank 0 reports
            import sys
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- for the process's life
        opts["outdir"] = comm.bcast(opts["outdir"] or
                                    (str(_default_outdir()) if comm.root else None))
    out = Path(opts["outdir"] or _default_outdir())
    _check_outdir(out, opts["overwrite"])
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"bench: outdir {out} cannot be written: {exc.strerror}") from None
    import numba
    from gridisc.version import code_version
    line = []
    if opts["line"]:
        from gridisc.cli.line_bench import bench_line, print_line
        line = bench_line(opts["line"], opts["solvers1d"], opts["steps1d"], opts["repeat1d"],
                          str(out))
    # on K ranks every rank runs its triad at once: their sum is the job's bandwidth, which
    # the job's traffic (every rank's bytes) is set against (before 2026-12-25 rank 0's own,
    # which overstated "of triad" about K times)
    stream = {t: comm.sum(stream_triad(t)) for t in sorted(set(opts["threads"]))} \
        if opts["sizes"] else {}
    numba.set_num_threads(1)
    entries = []
    for nr, nphi in opts["sizes"]:
        for t in opts["threads"]:
            group = bench_group(nr, nphi, t, opts["steps"], opts["warmup"], opts["scenes"])
            for e in group:
                e["stream_triad_bytes_per_s"] = stream[t]
                e["bandwidth_fraction"] = e["bytes_per_s"] / stream[t]
                entries.append(e)
                print(f"  {e['scene']} {nr}x{nphi} threads={t}: "
                      f"{e['cell_updates_per_s'] / 1e6:.1f} M cell updates/s", flush=True)
    if entries:
        print()
        print(f"{'scene':>20} {'size':>10} {'thr':>3} {'Mcell/s':>8} {'ms/step':>8} "
              f"{'median':>7} {'GB/s':>6} {'of triad':>8} {'sg':>4} {'hist ms':>8}  shares")
    for e in entries:
        shares = ", ".join(f"{k} {v:.0%}" for k, v in e["shares"].items() if v >= 0.01)
        sg = e["shares"].get("self_gravity")
        sg = f"{sg:4.0%}" if sg is not None else f"{'-':>4}"
        hist = e["history_row_seconds"]
        hist = f"{hist * 1e3:8.1f}" if hist is not None else f"{'-':>8}"
        print(f"{e['scene']:>20} {e['nr']:>4}x{e['nphi']:<5} {e['threads']:>3} "
              f"{e['cell_updates_per_s'] / 1e6:8.1f} {e['seconds_per_step'] * 1e3:8.2f} "
              f"{e['median_seconds_per_step'] * 1e3:7.2f} "
              f"{e['bytes_per_s'] / 1e9:6.1f} {e['bandwidth_fraction']:8.0%} {sg} {hist}  "
              f"{shares}")
        if e["ranks"] > 1:
            msg = e["comm_message_shares"] or {}
            print(f"{'':>20} on {e['ranks']} MPI ranks; communication: " + ", ".join(
                f"{k} {v:.1%}" + (f" ({msg[k]:.1%} messages)" if k in msg else "")
                for k, v in e["comm_shares"].items() if v > 0) +
                " of the step (the rest of each: waiting for the other ranks)")
    for e in entries:          # what self-gravity adds to the same disc (or sheet), size
        # and threads, and with a transform floor timed beside them, that time against it
        fl = e.get("fft_floor")
        if e["scene"].startswith("disc-sg"):
            base = _beside(entries, "disc", e)
        else:
            base = _beside(entries, "sheet", e) if fl else None
        if not base:
            continue
        where = f"the {base['scene']} step at {e['nr']}x{e['nphi']}, {e['threads']} thread(s)"
        if base["scene"] == "disc":
            e["sg_added_fraction"] = e["seconds_per_step"] / base["seconds_per_step"] - 1
            head = f"self-gravity ({e['scene']}) adds {e['sg_added_fraction']:.0%} to {where}"
        else:
            head = f"{e['scene']}'s field adds to {where}"
        if fl:
            added = e["seconds_per_step"] - base["seconds_per_step"]
            e["sg_added_seconds"] = added
            e["sg_over_fft_floor"] = added / fl["seconds"]
            what = ("one r2c and two c2r of the padded" if fl["kind"] == "padded" else
                    "one r2c and one c2r of its")
            head += (f": {added * 1e3:.3g} ms, {e['sg_over_fft_floor']:.2f} x {what} "
                     f"{fl['shape'][0]}x{fl['shape'][1]} grid ({fl['seconds'] * 1e3:.3g} ms, "
                     f"2D plans timed in the same run)")
        print(head)
    for e in entries:          # issue 25's mark: the disc's step plus the sheet's transforms
        if e.get("sheet_transform_seconds") is not None and e["scene"] != "sheet-fft":
            base = _beside(entries, "disc", e)
            if base:
                d, tr = base["seconds_per_step"], e["sheet_transform_seconds"]
                e["sheet_mark_ratio"] = e["seconds_per_step"] / (d + tr)
                print(f"{e['scene']} at {e['nr']}x{e['nphi']}, {e['threads']} thread(s): "
                      f"{e['seconds_per_step'] * 1e3:.2f} ms a step against the disc's "
                      f"{d * 1e3:.2f} + its transforms {tr * 1e3:.2f} (in its steps) = "
                      f"{(d + tr) * 1e3:.2f} ms: {e['sheet_mark_ratio']:.2f} x (the target "
                      f"is at most 1)")
    for e in entries:          # sheet-sg against its transforms' floor (sheet-fft)
        floor = _beside(entries, "sheet-fft", e) if e["scene"] == "sheet-sg" else None
        if floor:
            e["over_transform_floor"] = e["seconds_per_step"] / floor["seconds_per_step"]
            print(f"{e['scene']} at {e['nr']}x{e['nphi']}, {e['threads']} thread(s): "
                  f"{e['seconds_per_step'] * 1e3:.2f} ms a step against the sheet step with its "
                  f"transforms alone (sheet-fft) {floor['seconds_per_step'] * 1e3:.2f} ms: "
                  f"{e['over_transform_floor']:.2f} x (the field beyond its transforms: "
                  f"phases, Green's function, the kick's differences)")
    for e in entries:          # the floor's other kernels against the sheet's own step
        sheet = _beside(entries, "sheet", e) if e["scene"] == "sheet-fft" else None
        if sheet:
            own = e["sheet_transform_seconds"]
            e["rest_slowed_seconds"] = e["seconds_per_step"] - own - sheet["seconds_per_step"]
            print(f"sheet-fft at {e['nr']}x{e['nphi']}, {e['threads']} thread(s): the transforms "
                  f"{own * 1e3:.2f} ms, and the rest of the step "
                  f"{e['rest_slowed_seconds'] * 1e3:+.2f} ms against the sheet's "
                  f"{sheet['seconds_per_step'] * 1e3:.2f} (what the transforms' cache traffic "
                  f"costs the other kernels)")
    for t, bw in stream.items():
        print(f"STREAM-like triad, {t} thread(s)"
              f"{f', summed over {comm.size} ranks' if comm.size > 1 else ''}: "
              f"{bw / 1e9:.1f} GB/s")
        # the step's cost in triad elements (24 bytes each) per cell update: a rate that
        # the machine's speed of the minute cancels out of
        mine = [e for e in entries if e["threads"] == t]
        for e in mine:
            e["triad_elements_per_cell_update"] = bw / 24.0 / e["cell_updates_per_s"]
        if mine:
            print(f"  triad elements per cell update ({t} thread(s)): " + ", ".join(
                f"{e['scene']} {e['nr']}x{e['nphi']} "
                f"{e['triad_elements_per_cell_update']:.1f}" for e in mine))
    if line:
        print()
        print_line(line)
        for e in line:
            two_d = [b for b in entries if b["threads"] == 1 and b["scene"] == "disc"]
            if two_d and e["solver"] == "zeus":
                b = max(two_d, key=lambda b: b["nr"] * b["nphi"])
                e["ratio_to_disc_1thread"] = e["cell_updates_per_s"] / b["cell_updates_per_s"]
                print(f"zeus 1D at nr={e['nr']}: {e['ratio_to_disc_1thread']:.2f} x the disc "
                      f"step's rate at {b['nr']}x{b['nphi']} on one thread")
    import platform

    import numba
    result = {"gridisc_version": code_version(), "machine": {"cpus": os.cpu_count()},
              # what was run, and with what (before 2026-12-25 neither was kept)
              "argv": list(argv), "written": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
              # every setting, defaults too (before 2026-12-25 only argv: a default run's
              # warmup and steps1d were nowhere)
              "settings": {k: opts[k] for k in ("sizes", "threads", "scenes", "steps",
                                                "warmup", "solvers1d", "steps1d",
                                                "repeat1d", "line")},
              "environment": {"python": platform.python_version(),
                              "numpy": np.__version__, "numba": numba.__version__,
                              "OMP_WAIT_POLICY": os.environ.get("OMP_WAIT_POLICY", "")},
              "stream_triad_bytes_per_s": {str(k): v for k, v in stream.items()},
              "entries": entries, "line_entries": line}
    target = out / "bench.json"
    if comm.root:
        if target.exists() and not opts["overwrite"]:
            # another bench wrote it while this one ran: both records kept
            target = out / f"bench-{time.strftime('%H%M%S')}-{os.getpid()}.json"
            print(f"bench: {out / 'bench.json'} was written by another bench meanwhile; this "
                  f"one's record goes beside it")
        target.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {target}")
    return 0
