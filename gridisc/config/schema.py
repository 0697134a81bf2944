"""The core configuration sections (run, grid, boundary, eos, io) and the resolved
:class:`Config`: frozen dataclasses are the schema, the docs and ``describe``."""
from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

from gridisc.config.params import default_of, param

from gridisc.engine.solvers import SOLVERS as SOLVER_TABLE, solver_doc
from gridisc.mesh.boundaries import KINDS as BOUNDARIES

SOLVERS = tuple(SOLVER_TABLE)


@dataclasses.dataclass(frozen=True)
class Run:
    """What to run and for how long."""
    problem: str = param("shock", "scene to run: a module problems/<name>.py")
    solver: str = param("zeus", f"solver: {solver_doc()}", choices=SOLVERS)
    tmax: float = param(1.0, "end time of the run", unit="code time (2pi = one orbit at r0)",
                        lo=0.0, lo_open=True)
    cfl: float = param(0.5, "Courant number C in dt = C / sqrt(sum_k 1/dt_k^2)",
                       lo=0.0, hi=1.0, lo_open=True)
    max_steps: int = param(10_000_000, "stop with an error after this many steps", lo=1)
    outdir: str = param("", "output directory; empty: a new directory under runs/")
    overwrite: bool = param(False, "allow writing into an existing run directory")
    restart: str = param("", "snapshot file to continue from (continues exactly)")
    threads: int = param(1, "numba threads for the 2D kernels (rows in parallel; the result "
                         "does not depend on it)", lo=1)
    retries: int = param(3, "times a step that produced an unphysical state is retried with "
                         "half the time step before the run fails (counted in the summary)",
                         lo=0, hi=20)
    checkpoint_every: float = param(0.0, "write a checkpoint (checkpoints/checkpoint.h5, "
                                    "outside the outputs) every this many minutes of "
                                    "wall-clock time (0: none)",
                                    unit="min", lo=0.0)
    dt_floor: float = param(0.0, "stop cleanly (a final snapshot, the scene's verdict) when the "
                            "time step falls below this fraction of its initial value, as in a "
                            "collapse; 0: never", lo=0.0, hi=1.0, hi_open=True)
    regrid: int = param(1, "on a restart: continue on a grid refined by this integer factor "
                        "in r and phi (x and y on a sheet; a conservative prolongation of the "
                        "snapshot's state; needs restart= and a new outdir=); 1: the "
                        "snapshot's grid", lo=1)
    seed: int = param(0, "seed of the run's random generator (initial noise; recorded in "
                      "every output, so a run is reproducible)", lo=0)


@dataclasses.dataclass(frozen=True)
class GridSection:
    """The mesh: a polar (r, phi) grid, or a planar line for shock tubes."""
    geometry: str = param("cylindrical", "cylindrical (r, phi), planar (x), or sheet (a "
                          "Cartesian shearing sheet: x radial, y azimuthal)",
                          choices=("cylindrical", "planar", "sheet"))
    nr: int = param(1000, "number of radial (or x) cells", lo=4)
    nphi: int = param(1, "number of azimuthal cells; 1 = axisymmetric 1D", lo=1)
    rmin: float = param(0.5, "inner edge of the grid", unit="r0")
    rmax: float = param(1.5, "outer edge of the grid", unit="r0")
    spacing: str = param("uniform", "radial spacing", choices=("uniform", "log"))
    omega_frame: float = param(0.0, "angular velocity of the rotating frame (vphi is measured "
                               "in it; angular momentum is transported in the inertial frame)",
                               unit="Omega0")
    ly: float = param(0.0, "sheet geometry: the box's length in y (x runs from rmin to "
                      "rmax); 0 on other grids", lo=0.0)
    omega_sheet: float = param(1.0, "sheet geometry: the angular velocity Omega of the frame "
                               "the sheet rotates with", lo=0.0, lo_open=True)
    shear_q: float = param(1.5, "sheet geometry: the shear parameter q = -dln Omega/dln r "
                           "(3/2 Keplerian); the background flow is vy = -q Omega x",
                           lo=0.0, hi=2.0, hi_open=True)


@dataclasses.dataclass(frozen=True)
class Boundary:
    """Radial boundary conditions (the azimuth is periodic)."""
    inner: str = param("reflecting", "inner radial boundary", choices=BOUNDARIES)
    outer: str = param("reflecting", "outer radial boundary", choices=BOUNDARIES)


@dataclasses.dataclass(frozen=True)
class Eos:
    """Ideal-gas equation of state, P = (gamma - 1) e."""
    gamma: float = param(1.4, "adiabatic index", lo=1.0, lo_open=True)


@dataclasses.dataclass(frozen=True)
class Io:
    """Outputs."""
    dt_out: float = param(0.0, "time between snapshots; 0 = only the initial and final ones",
                          unit="code time", lo=0.0)
    history_every: int = param(10, "record a history row every this many steps", lo=1)
    progress_s: float = param(10.0, "seconds between progress lines when not on a terminal",
                              unit="s", lo=0.0, lo_open=True)
    max_output_gb: float = param(5.0, "refuse a run whose snapshots would exceed this many GB "
                                 "(or the free disk) before it starts; 0: no check",
                                 unit="GB", lo=0.0)
    dense_outputs: bool = param(False, "allow io.dt_out more than 10 times below the run's "
                                "first time step (the output times then set the step)")


# what a restart may change and still continue the same run (plus every io.* key)
RESTART_MAY_CHANGE = ("run.tmax", "run.max_steps", "run.outdir", "run.overwrite",
                      "run.restart", "run.threads", "run.retries", "run.checkpoint_every",
                      "run.dt_floor", "run.regrid")

CORE_SECTIONS: dict[str, type] = {"run": Run, "grid": GridSection, "boundary": Boundary,
                                  "eos": Eos, "io": Io}


@dataclasses.dataclass(frozen=True)
class Config:
    """A resolved configuration: one frozen dataclass per active section."""
    sections: dict[str, Any]
    sources: dict[str, str]          # "section.key" -> where the value came from
    physics: tuple[str, ...]         # the scene's declared physics (ZEUS operators)
    # "section.key" -> note: the keys to_toml writes as comments, derived by the scene from
    # its own keys (gridisc.config.derived), so a file re-run with another scene key derives
    # them anew
    derived: dict[str, str] = dataclasses.field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["sections"][name]
        except KeyError:
            raise AttributeError(name) from None

    def get(self, section: str) -> Any:
        return self.sections.get(section)

    @property
    def problem(self) -> str:
        return self.sections["run"].problem

    def set_away(self, key: str) -> str | None:
        """Where ``key`` ("section.key") was set away from its default for this run (its
        source), or None: a code default, the scene's DEFAULTS and a restart's snapshot (it
        keeps what its run was given, checked when that run began) do not count, nor a value
        equal to the field's default (a run's own config.toml, re-run, writes every key). For
        the checks that refuse a key which would do nothing."""
        src = self.sources.get(key, "default")
        if src == "default" or src.startswith(("problem ", "restart ")):
            return None
        sec, _, name = key.partition(".")
        section = self.sections.get(sec)
        if section is None:
            return None
        field = next(f for f in dataclasses.fields(section) if f.name == name)
        return None if getattr(section, name) == default_of(field) else src

    def as_dict(self) -> dict[str, dict[str, Any]]:
        return {s: dataclasses.asdict(v) for s, v in self.sections.items()}

    def with_sources(self) -> dict[str, dict[str, dict[str, Any]]]:
        return {s: {k: {"value": v, "source": self.sources[f"{s}.{k}"]}
                    for k, v in d.items()} for s, d in self.as_dict().items()}

    def to_json(self, **head) -> str:
        """The configuration with each value's source; ``head``: keys put before it (a run's
        config.json: its gridisc_version)."""
        return json.dumps({**head, "physics": list(self.physics),
                           "config": self.with_sources()}, indent=1)

    def to_toml(self) -> str:
        """A TOML file that reproduces this configuration with ``config=<file>``. The keys the
        scene derives from its own (:attr:`derived`) are written as comments with their
        value, so that the file with another scene key (``config=run/config.toml Q=2``)
        derives them anew rather than being refused."""
        out = []
        for s, d in self.as_dict().items():
            out.append(f"[{s}]")
            for k, v in d.items():
                # (restart= and regrid= continue a snapshot: the file starts a run)
                if v is None or (s, k) in (("run", "restart"), ("run", "regrid")):
                    continue
                note = self.derived.get(f"{s}.{k}")
                line = f"{k} = {_toml_value(v)}"
                out.append(f"# {line}    # {note}" if note else line)
            out.append("")
        return "\n".join(out)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int,)):
        return str(v)
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return json.dumps(str(v))
