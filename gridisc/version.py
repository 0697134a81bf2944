"""The code version: the package version plus the git commit of the source tree.

Every output carries :func:`code_version` (snapshots, summaries, run stamps, and the PNGs'
text chunks through :func:`png_metadata`).
"""
from __future__ import annotations

import functools

__version__ = "0.1.0"


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The package version plus the git commit of the source tree (and '+dirty'), if known."""
    import subprocess
    from pathlib import Path
    here = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
                             capture_output=True, text=True, timeout=5)
        if sha.returncode != 0:
            return __version__
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--",
                                "gridisc", "problems"], capture_output=True, text=True,
                               timeout=5).stdout.strip()
        version = f"{__version__}+g{sha.stdout.strip()}"
        if dirty:
            # which uncommitted change: a hash of the diff and of the untracked files
            import hashlib
            h = hashlib.sha1(subprocess.run(
                ["git", "-C", str(here), "diff", "HEAD", "--", "gridisc", "problems"],
                capture_output=True, timeout=5).stdout)
            untracked = subprocess.run(
                ["git", "-C", str(here), "ls-files", "--others", "--exclude-standard", "--",
                 "gridisc", "problems"], capture_output=True, text=True, timeout=5).stdout
            for name in sorted(untracked.split()):
                h.update(name.encode())
                h.update((here / name).read_bytes())
            version += f".dirty.{h.hexdigest()[:8]}"
        return version
    except (OSError, subprocess.SubprocessError):
        return __version__


def png_metadata(source, description: str = "") -> dict[str, str]:
    """The text chunks a figure's PNG carries (matplotlib ``savefig(metadata=...)``): the
    code that drew it (``Software``), what it was drawn from (``Source``: a run, sweep or
    study directory) and, where given, the configuration or command that made that
    (``Description``). Before 2026-12-25 a figure carried matplotlib's name only."""
    out = {"Software": f"gridisc {code_version()}", "Source": str(source)}
    if description:
        out["Description"] = description
    return out
