"""numba's cache directory, stamped by the kernels' sources (gridisc.kernels._compile).

numba keys a cached function by its own file only, so a kernel that calls a jitted helper
from another file would keep the helper's old code after that file changed. The cache lives
in a directory named by a hash of every module that imports numba instead."""
import os
import time

import numpy as np
import pytest

from gridisc.kernels import _compile as C


def _tree(root):
    (root / "kernels").mkdir(parents=True)
    (root / "kernels" / "a.py").write_text("from numba import njit\n@njit\ndef f(x):\n"
                                           "    return x + 1\n")
    (root / "kernels" / "b.py").write_text("from gridisc.kernels._compile import jit\n"
                                           "@jit\ndef g(y):\n    return y\n")
    (root / "cli.py").write_text('"""Mentions numba and jit in a docstring only."""\n'
                                 "def main():\n    return 0\n")
    return root


def test_the_stamp_follows_the_numba_sources_only(tmp_path):
    root = _tree(tmp_path / "pkg")
    s0 = C.kernel_source_stamp(root)
    assert len(s0) == 16 and s0 == C.kernel_source_stamp(root)     # deterministic
    (root / "cli.py").write_text('"""numba, jit."""\ndef main():\n    return 1\n')
    assert C.kernel_source_stamp(root) == s0                         # no numba code
    (root / "kernels" / "a.py").write_text("from numba import njit\n@njit\ndef f(x):\n"
                                           "    return x + 2\n")     # a helper's change
    s1 = C.kernel_source_stamp(root)
    assert s1 != s0
    (root / "kernels" / "b.py").write_text("from gridisc.kernels._compile import jit\n"
                                           "@jit\ndef g(y):\n    return -y\n")
    s2 = C.kernel_source_stamp(root)                                  # via _compile's jit
    assert s2 != s1
    (root / "kernels" / "a.py").rename(root / "kernels" / "c.py")     # the same text moved
    assert C.kernel_source_stamp(root) != s2


def _stamp(k):
    return f"{k:016x}"


def test_the_cache_directory_is_made_and_old_ones_pruned(tmp_path):
    base = tmp_path / "cache"
    base.mkdir()
    now = time.time()
    for k in range(6):                      # six older stamps, the newest last
        d = base / f"gridisc-{_stamp(k)}"
        d.mkdir()
        os.utime(d, (now - 100 + k, now - 100 + k))
    # not ours, though their names start alike: numba's folder for a user's scripts in a
    # directory called gridisc-scripts, and a name that is not 16 hex digits
    for name in ("gridisc-scripts_701f0a", "gridisc-old1", "other"):
        (base / name).mkdir()
        os.utime(base / name, (now - 1000, now - 1000))
    path = C.stamped_cache_dir(base, "feedfacecafebeef", keep=4)
    assert path == str(base / "gridisc-feedfacecafebeef") and os.path.isdir(path)
    left = sorted(p.name for p in base.iterdir())
    # this one and the three most recently used of the other stamps; the rest untouched
    assert left == sorted(["gridisc-feedfacecafebeef", f"gridisc-{_stamp(3)}",
                           f"gridisc-{_stamp(4)}", f"gridisc-{_stamp(5)}",
                           "gridisc-scripts_701f0a", "gridisc-old1", "other"])
    # again with the same stamp: nothing new, nothing more removed
    assert C.stamped_cache_dir(base, "feedfacecafebeef", keep=4) == path
    assert len(list(base.iterdir())) == 7
    assert not [p for p in base.glob("gridisc-feedfacecafebeef/*")]   # no probe left


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through a read-only mode")
def test_an_unwritable_base_gives_none(tmp_path):
    base = tmp_path / "ro"
    base.mkdir()
    base.chmod(0o500)
    try:
        assert C.stamped_cache_dir(base, "0123456789abcdef") is None
    finally:
        base.chmod(0o700)


def test_a_base_that_is_a_file_gives_none(tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    assert C.stamped_cache_dir(f, "0123456789abcdef") is None


def test_the_default_base(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert C._default_base() == str(tmp_path / "mine")
    # a child of a gridisc process inherits the stamped directory: its parent is the base
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine" / "gridisc-0123456789abcdef"))
    assert C._default_base() == str(tmp_path / "mine")
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert C._default_base() == str(tmp_path / "xdg" / "gridisc" / "numba")
    # no absolute home (HOME unset, no passwd entry: expanduser leaves "~"): no base, so
    # numba's own default stays, rather than a directory named "~" wherever the run is
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setattr(os.path, "expanduser", lambda p: p)
    assert C._default_base() is None
    assert C.stamped_cache_dir(None, "0123456789abcdef") is None


def test_the_kernels_compile_into_the_stamped_directory():
    import numba
    from gridisc.kernels.azimuthal import ring_means
    if C._CACHE_DIR is None:
        pytest.skip("no writable cache base here: numba's default is in use")
    assert numba.config.CACHE_DIR == C._CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]
    assert os.path.basename(C._CACHE_DIR) == f"gridisc-{C.kernel_source_stamp()}"
    out = np.zeros(3)
    ring_means(np.ones((3, 4)), 0, 3, out)          # compiled or loaded from there
    assert ring_means._cache._cache_path.startswith(C._CACHE_DIR)


def test_a_second_copy_of_the_sources_loads_the_kernels_the_first_compiled(tmp_path):
    """Two copies of the package at different paths (a fresh clone, CI's checkout), one
    cache base: a kernel compiled from the first is loaded by the second (a cache hit, no
    miss), from <stamped dir>/gridisc/kernels. numba's own locator names the cache by the
    source's absolute directory, so the second copy compiled every kernel again. The second
    copy's files get new mtimes, as a clone's do (copytree keeps them)."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path
    if C.PackageCacheLocator is None:
        pytest.skip("numba < 0.68 stamps a source by its mtime: numba's own locator is used")
    src = Path(C.__file__).resolve().parents[1]
    code = ("import numpy as np, gridisc\n"
            "from gridisc.kernels.azimuthal import ring_means\n"
            "ring_means(np.ones((3, 4)), 0, 3, np.zeros(3))\n"
            "s = ring_means.stats\n"
            "print(gridisc.__file__, sum(s.cache_hits.values()), sum(s.cache_misses.values()),"
            " ring_means._cache._cache_path)\n")
    seen = []
    for name in ("a", "b"):
        shutil.copytree(src, tmp_path / name / "gridisc",
                        ignore=shutil.ignore_patterns("__pycache__"))
        later = time.time() + 1000.0 * len(seen)
        for f in (tmp_path / name / "gridisc").rglob("*.py"):
            os.utime(f, (later, later))
        env = {**os.environ, "PYTHONPATH": str(tmp_path / name),
               "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
        p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                           capture_output=True, text=True, timeout=300, check=True)
        where, hits, misses, path = p.stdout.split()
        assert Path(where).parent == tmp_path / name / "gridisc"       # that copy ran
        seen.append((int(hits), int(misses), path))
    stamp = f"gridisc-{C.kernel_source_stamp()}"
    assert seen[0][:2] == (0, 1) and seen[1][:2] == (1, 0), seen
    assert seen[0][2] == seen[1][2] == str(tmp_path / "cache" / stamp / "gridisc" / "kernels")
