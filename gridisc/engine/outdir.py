"""A run's directory, made ready before anything is written: chosen (``outdir=``, a restart's
own run directory, or a new one under ``runs/``), checked free of another run (a restart into
the snapshot's own run: free of later snapshots) and writable, and cleared of the outputs a
rerun replaces. A directory whose run failed before its first snapshot blocks no rerun.

The run holds the directory's lock (:class:`gridisc.io.lock.DirLock`) from here to its written
summary, so no two processes ever write one run directory: a second run into it is refused
with the holder's pid (a lock left by a dead process is taken over)."""
from __future__ import annotations

import json
from pathlib import Path

from gridisc.config.layers import default_outdir
from gridisc.config.schema import Config
from gridisc.engine.restart import drop_later_snapshots, own_run_dir, source_run_dir
from gridisc.errors import ConfigError
from gridisc.io.files import clean_stale_temporaries
from gridisc.io.lock import RUN_LOCK, DirLock
from gridisc.io.snapshot import Snapshot


def prepare_outdir(cfg: Config, restart: Snapshot | None,
                   out_index: int) -> tuple[Path, DirLock]:
    """The run directory and its held lock: chosen, locked, checked free (on a restart into
    the snapshot's own run: free of the snapshots after ``out_index``) and writable, and
    cleared of what a rerun replaces. The caller releases the lock when the run has ended."""
    source = source_run_dir(restart) if restart is not None else None
    out = choose_outdir(cfg, restart)
    continuing = source is not None and out.resolve() == source.resolve()
    if continuing and cfg.run.regrid > 1:
        raise ConfigError(f"run.regrid={cfg.run.regrid}: {out} is the snapshot's own run, on "
                          f"the coarse grid; give a new outdir= for the refined run")
    if out.exists() and not out.is_dir():
        raise ConfigError(f"outdir {out} exists and is not a directory")
    try:
        # announced below, once the directory is taken: a refused command leaves an existing
        # run's lock file as it was (its holder line kept)
        lock = DirLock(out, announce=False).__enter__()
    except OSError as exc:
        raise ConfigError(f"outdir {out} cannot be written: {exc.strerror or exc}") from None
    try:
        held = any(p.name != RUN_LOCK for p in out.iterdir())     # looked at under the lock
        if continuing:
            drop_later_snapshots(out, out_index, cfg.run.overwrite)
        elif held and not cfg.run.overwrite and not failed_before_start(out):
            raise ConfigError(f"outdir {out} already holds a run; choose another outdir or "
                              f"set overwrite=true")
        check_writable(out)
        if (cfg.run.overwrite and not continuing) or failed_before_start(out):
            clear_outputs(out, keep=restart.path if restart is not None else None)
        lock.announce()
    except BaseException:
        lock.release()
        raise
    return out, lock


def choose_outdir(cfg: Config, restart: Snapshot | None) -> Path:
    """outdir= if given; else a restart's own run directory; else a new runs/ directory."""
    if cfg.run.outdir:
        return Path(cfg.run.outdir)
    if restart is not None:
        return own_run_dir(restart)
    try:
        return default_outdir(cfg)
    except OSError as exc:
        raise ConfigError(f"cannot create a run directory under runs/: "
                          f"{exc.strerror or exc}") from None


def failed_before_start(out: Path) -> bool:
    """A run directory whose run failed before its first snapshot: it blocks no rerun."""
    if any((out / "snapshots").glob("snap_*.h5")) if (out / "snapshots").exists() else False:
        return False
    try:
        s = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return s.get("status") == "failed" and not s.get("snapshots")


def check_writable(out: Path) -> None:
    """The run directory and its snapshots/ exist and take a file; stale temporaries of an
    earlier process go."""
    try:
        (out / "snapshots").mkdir(parents=True, exist_ok=True)
        probe = out / ".gridisc-write-test"
        probe.write_text("ok")
        probe.unlink()
        clean_stale_temporaries(out)
    except OSError as exc:
        raise ConfigError(f"outdir {out} cannot be written: {exc.strerror or exc}") from None


def clear_outputs(out: Path, keep: Path | None = None) -> None:
    """The outputs of the run this one replaces: snapshots, checkpoint, summary and history
    (a checkpoint left behind was continued later as if it were this run's, mixing the two
    runs' snapshots and histories: before 2026-12-25). Only ``checkpoints/checkpoint.h5``
    of that directory goes (other files there are the user's), and never ``keep``, the
    snapshot this run restarts from."""
    keep = Path(keep).resolve() if keep is not None else None
    for f in (out / "snapshots").glob("snap_*.h5"):
        if f.resolve() != keep:
            f.unlink()
    ck = out / "checkpoints" / "checkpoint.h5"
    if ck.exists() and ck.resolve() != keep:
        ck.unlink()
    for name in ("summary.json", "history.csv", "history.columns.json"):
        if (out / name).exists():
            (out / name).unlink()
