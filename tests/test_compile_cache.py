"""numba's cache directory, stamped by the kernels' sources (gridisc.kernels._compile).

numba keys a cached function by its own file only, so a kernel that calls a jitted helper
from another file would keep the helper's old code after that file changed. The cache lives
in a directory named by a hash of every module with numba code instead."""
import os
import time

import numpy as np
import pytest

from gridisc.kernels import _compile as C


def _tree(root):
    (root / "kernels").mkdir(parents=True)
    (root / "kernels" / "a.py").write_text("from numba import njit\n@njit\ndef f(x):\n"
                                           "    return x + 1\n")
    (root / "kernels" / "b.py").write_text("from x import f\n@jit\ndef g(y):\n"
                                           "    return f(y)\n")
    (root / "cli.py").write_text("def main():\n    return 0\n")
    return root


def test_the_stamp_follows_the_numba_sources_only(tmp_path):
    root = _tree(tmp_path / "pkg")
    s0 = C.kernel_source_stamp(root)
    assert len(s0) == 16 and s0 == C.kernel_source_stamp(root)     # deterministic
    (root / "cli.py").write_text("def main():\n    return 1\n")       # no numba code
    assert C.kernel_source_stamp(root) == s0
    (root / "kernels" / "a.py").write_text("from numba import njit\n@njit\ndef f(x):\n"
                                           "    return x + 2\n")     # a helper's change
    s1 = C.kernel_source_stamp(root)
    assert s1 != s0
    (root / "kernels" / "a.py").rename(root / "kernels" / "c.py")     # the same text moved
    assert C.kernel_source_stamp(root) != s1


def test_the_cache_directory_is_made_and_old_ones_pruned(tmp_path):
    base = tmp_path / "cache"
    base.mkdir()
    now = time.time()
    for k in range(6):                      # six older stamps, the newest last
        d = base / f"gridisc-old{k}"
        d.mkdir()
        os.utime(d, (now - 100 + k, now - 100 + k))
    (base / "other").mkdir()                # not ours: left alone
    path = C.stamped_cache_dir(base, "feedfacecafebeef", keep=4)
    assert path == str(base / "gridisc-feedfacecafebeef") and os.path.isdir(path)
    left = sorted(p.name for p in base.iterdir())
    # this one and the three most recently used of the others
    assert left == ["gridisc-feedfacecafebeef", "gridisc-old3", "gridisc-old4", "gridisc-old5",
                    "other"]
    # again with the same stamp: nothing new, nothing more removed
    assert C.stamped_cache_dir(base, "feedfacecafebeef", keep=4) == path
    assert len(list(base.iterdir())) == 5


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


def test_the_kernels_compile_into_the_stamped_directory():
    import numba
    from gridisc.kernels.azimuthal import ring_means
    if C._CACHE_DIR is None:
        pytest.skip("no writable cache base here: numba's default is in use")
    assert numba.config.CACHE_DIR == C._CACHE_DIR
    assert os.path.basename(C._CACHE_DIR) == f"gridisc-{C.kernel_source_stamp()}"
    out = np.zeros(3)
    ring_means(np.ones((3, 4)), 0, 3, out)          # compiled or loaded from there
    assert ring_means._cache._cache_path.startswith(C._CACHE_DIR)
