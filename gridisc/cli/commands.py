"""The commands of ``python -m gridisc`` and the ones beyond a single run: ``study``,
``bench``, ``sweep``, ``plot``.

``COMMANDS`` is the one list: ``--help`` prints it, and ``python -m gridisc <command> --help``
prints that command's own page (its module docstring).
"""
from __future__ import annotations

from gridisc.errors import ConfigError

# name -> (the words it takes, what it does, the module whose docstring is its --help page)
COMMANDS = {
    "run": ("key=value ...", "run a scene (the default command): problem=shock q=1.41 ...",
            "gridisc.config.layers"),
    "describe": ("key=value ... | --markdown | --errors | --step-order", "every valid key of "
                 "a scene, its value and where it came from; --markdown: all parameter "
                 "tables; --errors: the table of bad inputs (docs/errors.md); --step-order: "
                 "the step order, slot by slot, with the operators that can fill each (as "
                 "documented in docs/zeus_scheme.md)",
                 "gridisc.config.layers"),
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
