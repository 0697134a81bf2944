"""The command line: ``python -m gridisc [command] key=value ...``.

Commands (``gridisc.cli.commands.COMMANDS``, listed by ``--help``): ``run`` (the default),
``describe``, ``list``, ``study``, ``bench``, ``sweep``, ``plot``, each run by its function in
``HANDLERS``. Errors a user can cause are printed on one line without a traceback, with a
non-zero exit status (2 for bad input, 3 for a run that became unphysical, 4 for a failed
write, 130 for a stopped run, 141 for a closed pipe; the table is :func:`_failures`).
"""
from __future__ import annotations

import functools
import json
import logging
import os
import sys


class Progress:
    """A one-line progress display on a terminal; plain periodic log lines otherwise."""

    def __init__(self, every_s: float, stream=None):
        stream = sys.stderr if stream is None else stream    # the current one, not import-time's
        self.tty = stream.isatty()
        self.every_s = every_s
        self.stream = stream
        self.last = -1e9

    def __call__(self, p: dict) -> None:
        from gridisc.campaign.runner import fmt_time     # (the campaigns' too: one format)
        if p.get("unit"):
            u = p["unit_length"]
            when = f"{p['t'] / u:.4g}/{p['tmax'] / u:.4g} {p['unit']}"
        else:
            when = f"t={p['t']:.5g}/{p['tmax']:.5g}"
        rate = f"  {p['steps_per_s']:.3g} steps/s" if "steps_per_s" in p else ""
        line = (f"{when}  step {p['step']}  dt={p['dt']:.3g} ({p['limiter']}){rate}  "
                f"elapsed {fmt_time(p['elapsed_s'])}  ETA {fmt_time(p['eta_s'])}")
        if self.tty:
            self.stream.write("\r" + line.ljust(100))
            self.stream.flush()
        elif p["elapsed_s"] - self.last >= self.every_s:
            self.last = p["elapsed_s"]
            self.stream.write(line + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")


def _print_results(summary: dict) -> None:
    print(f"problem {summary['problem']} (solver {summary['solver']}) reached "
          f"t={summary['t']:.6g} in {summary['steps']} steps, "
          f"{summary['step_time_s']:.3g} s ({summary['cell_updates_per_s']:.3g} cell updates/s)")
    if summary.get("stopped_early"):
        print(f"stopped early: {summary['stopped_early']}")
    if summary.get("retries"):
        print(f"retried steps: {summary['retries']} (unphysical states redone with smaller dt)")
    print("results:")
    for k, v in summary.get("results", {}).items():
        if isinstance(v, float):
            print(f"  {k:<36} {v:.6g}")
        elif isinstance(v, (dict, list)):
            s = json.dumps(v)
            print(f"  {k:<36} {s if len(s) < 100 else '(in summary.json)'}")
        else:
            print(f"  {k:<36} {v}")
    print(f"outputs in {summary['outdir']}")


def compile_notice(stream=None, quiet: bool = False):
    """A context in which numba's first real compilation (a cold cache: the first run, or
    the first after a code change) prints one line; loading from the cache prints nothing.

    numba broadcasts ``numba:compile`` only on a cache miss, just before compiling, so the
    line comes before the wait, not after it."""
    from numba.core import event

    class Notice(event.Listener):
        said = False

        def on_start(self, ev):
            if not self.said and not quiet:
                self.said = True
                out = stream or sys.stderr
                out.write("compiling kernels (first run only; later runs load them from "
                          "numba's cache) ...\n")
                out.flush()

        def on_end(self, ev):
            pass

    return event.install_listener("numba:compile", Notice())


def _markdown_parameters() -> str:
    """Every schema as markdown: the source of docs/parameters.md."""
    from gridisc.config.schema import CORE_SECTIONS
    from gridisc.config.describe import describe_markdown
    from gridisc.physics import REGISTRY
    from gridisc.scene.loader import available, get
    from gridisc.reference.schema import HllcSection
    out = ["# Parameters", "",
           "Generated from the schemas by `python -m gridisc describe --markdown`; "
           "`python -m gridisc describe problem=<name>` shows the active keys of one scene "
           "with the values it would use and where each came from.", "",
           "## Core sections", "", describe_markdown(CORE_SECTIONS),
           "## Operators", "",
           describe_markdown({n: c.Params for n, c in REGISTRY.items() if c.Params}),
           "## Solvers", "", describe_markdown({"hllc": HllcSection}), "## Problems", ""]
    for name in available():
        p = get(name)
        if p.Params is not None:
            out.append(describe_markdown({name: p.Params}))
    return "\n".join(out)


def _markdown_problems() -> str:
    """The problem catalogue, docs/problems.md, from the shipped scenes' docstrings and
    declarations (``python -m gridisc list --markdown``)."""
    from gridisc.scene.loader import builtin_dir, get, available
    out = ["# Problems", "",
           "Generated from the scenes' docstrings and declarations by "
           "`python -m gridisc list --markdown > docs/problems.md`. "
           "`python -m gridisc describe problem=<name>` shows a scene's keys with the values "
           "it would use; [parameters.md](parameters.md) has every table; "
           "[adding_a_scene.md](adding_a_scene.md) says how to write one.", ""]
    for name, path in available().items():
        if path.parent.resolve() != builtin_dir().resolve():
            continue
        p = get(name)
        doc = (p.module.__doc__ or "").strip().splitlines()
        out += [f"## `{name}` — {doc[0] if doc else ''}", ""]
        body = "\n".join(doc[1:]).strip()
        if body:
            out += [body, ""]
        always = [n for n in p.declared_physics if n not in p.optional]
        out.append(f"Physics: {', '.join(f'`{n}`' for n in always) or 'none'}.")
        if p.optional:
            out.append("Optional: " + "; ".join(f"`{op}` with `{sw}`"
                                                for op, sw in p.switches.items()) + ".")
        out.append(f"Solvers: {', '.join(p.solvers)}.")
        if p.Params is not None:
            out.append(f"Keys: [`{name}.*`](parameters.md#{name}).")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """The command line; output into a closed pipe (``describe | head -1``) ends quietly."""
    try:
        code = _main(argv)
        sys.stdout.flush()          # a closed pipe shows here, not in the exit-time flush
        return code
    except BrokenPipeError:
        # the reader is gone: send what is left to /dev/null, so the interpreter's own flush
        # at exit has nowhere to fail; 141 = 128 + SIGPIPE, what a C tool's shell reports
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return 141


def _list(argv: list[str]) -> int:
    """``list``: the problems and their one-line docs; ``--markdown``: docs/problems.md."""
    from gridisc.errors import ConfigError
    extra = [w for w in argv if w != "--markdown"]
    if extra:
        raise ConfigError(f"list takes no words but --markdown (got {' '.join(extra)}); "
                          f"for a scene's keys: python -m gridisc describe problem=NAME")
    if "--markdown" in argv:
        print(_markdown_problems())
        return 0
    from gridisc.scene.loader import available, builtin_dir, doc_line
    for name, path in available().items():
        where = "" if path.parent.resolve() == builtin_dir().resolve() else f"  [{path}]"
        print(f"{name:<12} {doc_line(path)}{where}")
    return 0


def _describe(argv: list[str]) -> int:
    """``describe``: a scene's keys with their values and where each came from; the flags
    ``--errors`` (docs/errors.md), ``--markdown`` (docs/parameters.md) and ``--step-order``
    (the documented step order) print one table each instead."""
    if "--errors" in argv:
        from gridisc.cli.error_cases import markdown
        print(markdown())
        return 0
    if "--markdown" in argv:
        print(_markdown_parameters())
        return 0
    if "--step-order" in argv:
        from gridisc.engine.slots import step_order
        from gridisc.physics import REGISTRY
        print(step_order(REGISTRY))
        return 0
    from gridisc.config.convert import parse_argv
    from gridisc.config.describe import describe
    from gridisc.config.layers import resolve
    from gridisc.scene.loader import get
    cfg = resolve(parse_argv(argv))
    print(f"problem {cfg.problem}: physics {', '.join(cfg.physics) or 'none'}")
    verdicts = get(cfg.problem).verdicts_for(cfg.get(cfg.problem))
    if verdicts is not None:
        print(f"boolean results (a sweep bracket's predicate=): {', '.join(verdicts) or 'none'}")
    print()
    departures = get(cfg.problem).departures
    if departures:
        print("defaults that depart from the published setup this scene reproduces:")
        for key, why in departures.items():
            sec, _, name = key.partition(".")
            value = getattr(cfg.get(sec), name, "?") if cfg.get(sec) is not None else "?"
            print(f"  {key} = {value!r}: {why}")
        print()
    print(describe(cfg))
    return 0


def _run(argv: list[str]) -> int:
    """``run`` (the default command): one simulation, with a progress line and a summary."""
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.engine.comm import world
    from gridisc.engine.simulation import Simulation
    comm = world()              # on many MPI ranks: every rank runs this, the root reports
    cfg = comm.agree(lambda: resolve(parse_argv(argv)))
    with compile_notice(quiet=not comm.root):
        sim = Simulation(cfg)
        prog = Progress(cfg.io.progress_s) if comm.root else None
        try:
            summary = sim.run(progress=prog)
        finally:
            if prog is not None:
                prog.close()
    if comm.root:
        _print_results(summary)
    return 0


def _dispatch(cmd: str, argv: list[str]) -> int:
    """The commands beyond one run (study, bench, sweep, plot): each module's own main, through
    :func:`gridisc.cli.commands.dispatch`."""
    from gridisc.cli import commands
    return commands.dispatch(cmd, argv)


#: command -> the function that runs it on the rest of the words (the commands' words and
#: help pages are in gridisc.cli.commands.COMMANDS)
HANDLERS = {"run": _run, "describe": _describe, "list": _list,
            **{cmd: functools.partial(_dispatch, cmd) for cmd in ("study", "bench", "sweep",
                                                                  "plot")}}


def _failures():
    """(exception classes, exit status, its one-line message to stderr), the first match
    wins: how each error a user can cause ends a command."""
    from gridisc.errors import ConfigError, GridiscError, OutputError, PhysicalStateError
    return (
        (PhysicalStateError, 3, lambda exc: f"error: {exc}"),
        (OutputError, 4, lambda exc: f"error: {exc}"),     # a write failed mid-run (disk full)
        ((ConfigError, GridiscError), 2, lambda exc: f"error: {exc}"),
        # an allocation the up-front estimate (gridisc.engine.memory.check_memory) did not
        # foresee
        (MemoryError, 2, lambda exc: "error: out of memory: the run needs more memory than "
                                     "is available; lower grid.nr or grid.nphi"),
        (KeyboardInterrupt, 130,
         lambda exc: f"interrupted{': ' + str(exc) if str(exc) else ''}"),
    )


def _failed(exc: BaseException, say: bool = True) -> int | None:
    """The exit status of an error a user can cause, after printing its one line (if
    ``say``); None for anything else (a bug, which keeps its traceback)."""
    for classes, status, message in _failures():
        if isinstance(exc, classes):
            if say:
                print(message(exc), file=sys.stderr)
            return status
    return None


def _failed_on_ranks(exc: BaseException) -> int:
    """An error on a run launched on many MPI ranks. One every rank raised (marked
    ``all_ranks`` by :meth:`gridisc.engine.mpi.MPIComm.agree` and the run's ending) is said
    once, by the root, and every rank exits with its status; any other (one rank's) is said in
    one line by its rank, which then aborts every rank (no rank waits for it forever)."""
    from gridisc.engine.comm import world
    comm = world()
    status = _failed(exc, say=False)
    everywhere = getattr(exc, "all_ranks", False)
    if everywhere and status is not None:
        _failed(exc, say=comm.root)
        return status
    text = f"{type(exc).__name__}: {exc}" if status is None else f"{exc}"
    text = text.splitlines()[0] if text else type(exc).__name__
    if not everywhere:
        print(f"error: MPI rank {comm.rank} of {comm.size}: {text}; stopping every rank",
              file=sys.stderr, flush=True)
    else:
        if comm.root:
            print(f"error: {text} (on every MPI rank); stopping", file=sys.stderr,
                  flush=True)
        # every rank is here: the root's line is out before any rank's abort ends them all
        # (before 2026-12-25 another rank's abort could kill the root before it printed)
        comm.barrier()
    comm.abort(status or 1)
    return status or 1


#: the commands that run on many MPI processes (mpiexec -n N python -m gridisc ...): one
#: run, and the step bench; any other is refused under a launcher (docs/parallel.md)
MPI_COMMANDS = ("run", "bench")


def _split_command(argv: list[str]) -> tuple[str, list[str]]:
    """(the command, its words): the first word unless it is a key=value (then ``run``)."""
    if argv and "=" not in argv[0]:
        return argv[0], argv[1:]
    return "run", argv


def _help(argv: list[str]) -> str | None:
    """The help page the words ask for (``--help``: the commands; ``<command> --help``: that
    command's page), else None."""
    from gridisc.cli.commands import COMMANDS, command_help, usage
    if argv and argv[0] in ("-h", "--help", "help"):
        return usage()
    cmd, words = _split_command(argv)
    if cmd in COMMANDS and any(a in ("-h", "--help") for a in words):
        return command_help(cmd)
    return None


def _main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
    argv = list(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    page = _help(argv)
    if page is not None:
        print(page)
        return 0
    if not argv:                        # no words: the usage, not a default run
        from gridisc.cli.commands import usage
        print(usage(), file=sys.stderr)
        return 2
    cmd, argv = _split_command(argv)
    if cmd not in HANDLERS:
        from gridisc.cli.commands import COMMANDS
        print(f"error: unknown command {cmd!r}; commands: {', '.join(COMMANDS)} "
              f"(python -m gridisc --help)", file=sys.stderr)
        return 2
    from gridisc.engine.comm import launched_rank, launched_size
    if launched_size() > 1 and cmd not in MPI_COMMANDS:
        # a command of one process started by mpiexec: every process would run it (a sweep
        # under mpiexec -n 2 hung at 100 % CPU before 2026-12-25: one process lost the
        # campaign lock and left, the other's in-process run waited in MPI_Init for it).
        # Refused before any MPI call, said once
        if launched_rank() == 0:
            hint = (" (ranks=K runs each of its runs on K ranks: docs/sweeps.md)"
                    if cmd in ("sweep", "study") else "")
            print(f"error: {cmd} runs on one process, not under an MPI launcher "
                  f"({launched_size()} processes were started): run it without mpiexec"
                  f"{hint}", file=sys.stderr, flush=True)
        return 2
    if launched_size() > 1 and cmd == "run":
        from gridisc.engine.comm import world
        if not world().root:        # one voice: the root's
            logging.getLogger().setLevel(logging.ERROR)
        try:
            return HANDLERS[cmd](argv)
        except BaseException as exc:        # noqa: BLE001 -- every error ends all ranks
            return _failed_on_ranks(exc)
    try:
        return HANDLERS[cmd](argv)
    except BaseException as exc:        # a user's error ends in one line; a bug re-raises
        # (said by the first process only: the MPI step bench's ranks all meet it)
        status = _failed(exc, say=launched_rank() == 0)
        if status is None:
            raise
        return status
