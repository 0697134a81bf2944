"""The State's memory layout: every field on a cache line, consecutive fields at distinct
page offsets (gridisc/mesh/state.py), and the same numbers as with fields off a line."""
import math

import numpy as np

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.mesh import state as S


def test_field_array_is_zeroed_contiguous_and_on_its_staggered_line():
    for k in range(70):
        a = S.field_array((5, 7), k)
        assert a.shape == (5, 7) and a.dtype == np.float64 and a.flags.c_contiguous
        assert a.flags.writeable and not a.any()
        assert a.ctypes.data % 64 == 0
        assert a.ctypes.data % S.PAGE == (k * S.FIELD_STAGGER) % S.PAGE
    # the 64 lines of a page are all taken before an offset repeats
    assert len({(k * S.FIELD_STAGGER) % S.PAGE for k in range(64)}) == 64


def test_a_scene_state_is_aligned_and_steps_as_with_fields_off_a_line(tmp_path, monkeypatch):
    from gridisc.engine.simulation import Simulation

    def run(tag):
        cfg = resolve(parse_argv(["problem=sheet", "n=32", "L=8", "noise=0.05", "seed=2",
                                  "sg=true", f"orbits={0.5 / (2 * math.pi)!r}", f"outdir={tmp_path / tag}"]))
        sim = Simulation(cfg)
        summary = sim.run()
        assert summary["steps"] > 3
        return sim.solver.state

    aligned = run("aligned")
    offsets = {a.ctypes.data % S.PAGE for a in aligned.values()}
    assert all(a.ctypes.data % 64 == 0 for a in aligned.values())
    assert len(offsets) == len(aligned)              # no two fields at one page offset

    def off_a_line(shape, k=0):          # 8 bytes past a line: every row straddles two
        n = int(np.prod(shape))
        buf = np.zeros(n + 16)
        start = ((-buf.ctypes.data) % 64) // 8 + 1
        return buf[start:start + n].reshape(shape)

    monkeypatch.setattr(S, "field_array", off_a_line)
    plain = run("plain")
    assert all(a.ctypes.data % 64 == 8 for a in plain.values())
    assert sorted(plain) == sorted(aligned)
    for k in aligned:                                 # alignment is a layout, not a number
        np.testing.assert_array_equal(aligned[k], plain[k])
