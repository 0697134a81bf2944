"""The commands of ``python -m gridisc`` and the ones beyond a single run: ``study``,
``bench``, ``sweep``, ``plot``.

``COMMANDS`` is the one list: ``--help`` prints it, and ``python -m gridisc <command> --help``
prints that command's own page (its module docstring, or its text in ``PAGES``).
"""
from __future__ import annotations

from gridisc.errors import ConfigError

# name -> (the words it takes, what it does, the module whose docstring is its --help page,
# or None for a page of its own in PAGES)
COMMANDS = {
    "run": ("key=value ...", "run a scene (the default command): problem=shock q=1.41 ...",
            None),
    "describe": ("key=value ... | --markdown | --errors | --step-order", "every valid key of "
                 "a scene, its value and where it came from; --markdown: all parameter "
                 "tables; --errors: the table of bad inputs (docs/errors.md); --step-order: "
                 "the step order, slot by slot, with the operators that can fill each (as "
                 "documented in docs/zeus_scheme.md)",
                 None),
    "list": ("[--markdown]", "the problems and their one-line docs; --markdown: the problem "
             "catalogue (docs/problems.md)", "gridisc.scene.loader"),
    "study": ("entropy|sheet key=value ...", ("entropy: the Rice et al. (2014) Sect. 4 "
              "entropy study; sheet: beta_crit of the shearing sheet against resolution "
              "(bracketed over beta, two seeds, local pool or dask)"),
              "gridisc.campaign.entropy_study"),
    "bench": ("key=value ...", "step speed: 2D against memory bandwidth, 1D (sizes=1d:N)",
              "gridisc.cli.bench"),
    "sweep": ("key=a,b,c ... [key=bracket(lo,hi) tol=T] outdir=DIR",
              "many runs over a product of values, locally or on dask; a boundary by "
              "bracketing", "gridisc.campaign.sweep"),
    "plot": ("RUN_DIR [movie=true] [out=DIR]", "the pictures of a run as PNGs: Sigma maps, "
             "profiles, history; movie=true: a GIF (and MP4 with ffmpeg)",
             "gridisc.analysis.run_plots"),
}


#: the --help pages of the commands whose module docstring is written for developers
PAGES = {
    "run": """Run one scene: python -m gridisc problem=NAME key=value ...

Keys are section.key=value, or a bare key=value when exactly one of the scene's active
sections has it; `python -m gridisc describe problem=NAME` lists every key with its value,
where it came from and what it allows (docs/parameters.md has them all). A key may be given
once; config=file.toml adds a file layer (a run's own config.toml re-runs it).

Outputs go to outdir= (default runs/<problem>-<date>-<time>/): snapshots/snap_NNNNN.h5 (open
them with gridisc.load), history.csv, config.toml and config.json (the resolved
configuration with the code version) and summary.json (status, results, warnings).

restart=SNAPSHOT continues a run bit for bit (tmax=, threads=, io.* and a few more may
change); restart=SNAPSHOT regrid=k outdir=NEW continues it on a grid k times finer.
SIGINT or SIGTERM stops a run after its step with a checkpoint
(checkpoints/checkpoint.h5, which restart= continues), exit status 130.

Exit status: 0 ok, 2 bad input, 3 a run that became unphysical or reached run.max_steps,
4 a failed write, 130 stopped by a signal, 141 output into a closed pipe.
Docs: docs/running.md (this page at length), docs/problems.md (the scenes).""",
    "describe": """Every key of a scene, with its value, unit, where the value came from and
what it allows: python -m gridisc describe problem=NAME [key=value ...] (the keys given change
the values shown, as they would change the run's). It also prints the scene's physics, the
boolean results a sweep's bracket can take as predicate=, and the defaults that depart from
the published set-up the scene reproduces.

--markdown prints every parameter table (docs/parameters.md), --errors the table of bad
inputs and their messages (docs/errors.md), --step-order the step's slots and the operators
that can fill each (docs/zeus_scheme.md).""",
}


# study name -> its module (a main(argv) and a docstring: `study <name> --help`)
STUDIES = {"entropy": "gridisc.campaign.entropy_study",
           "sheet": "gridisc.campaign.sheet_study"}


def usage() -> str:
    lines = ["usage: python -m gridisc [command] key=value ...", "", "commands:"]
    for name, (args, what, _) in COMMANDS.items():
        lines.append(f"  {name:<9} {args}")
        lines.append(f"  {'':<9}   {what}")
    lines += ["", "keys are section.key=value, or a bare key=value when unique; "
              "config=file.toml adds a file layer; a key may be given once.",
              "python -m gridisc <command> --help: that command's page. "
              "docs: docs/running.md, docs/sweeps.md"]
    return "\n".join(lines)


def command_help(cmd: str) -> str:
    import importlib
    head = f"python -m gridisc {cmd} {COMMANDS[cmd][0]}"
    if cmd == "study":           # every study's own page
        return "\n\n".join([head] + [
            f"## study {name}\n\n{(importlib.import_module(m).__doc__ or '').strip()}"
            for name, m in STUDIES.items()])
    if cmd in PAGES:
        return f"{head}\n\n{PAGES[cmd]}"
    mod = importlib.import_module(COMMANDS[cmd][2])
    return f"{head}\n\n{(mod.__doc__ or '').strip()}"


def dispatch(cmd: str, argv: list[str]) -> int:
    if cmd == "bench":
        from gridisc.cli.bench import main as bench_main
        return bench_main(argv)
    if cmd == "sweep":
        from gridisc.campaign.sweep import main as sweep_main
        return sweep_main(argv)
    if cmd == "plot":
        from gridisc.analysis.run_plots import main as plot_main
        return plot_main(argv)
    if cmd == "study":
        if not argv or "=" in argv[0]:
            raise ConfigError("usage: python -m gridisc study <name> key=value ...; "
                              f"studies: {', '.join(STUDIES)}")
        name, rest = argv[0], argv[1:]
        if name in STUDIES:
            import importlib
            return importlib.import_module(STUDIES[name]).main(rest)
        raise ConfigError(f"unknown study {name!r}; studies: {', '.join(STUDIES)}")
    raise ConfigError(f"unknown command {cmd!r}")
