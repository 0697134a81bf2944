"""Every scene honours a rotating frame (the same physical answer) or refuses it in one line."""
import math

import numpy as np
import pytest

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.errors import ConfigError
from gridisc.scene.loader import available, get
from gridisc.engine.simulation import Simulation

OMEGA = 1.0     # a frame co-rotating with the gas at r0: vphi in the frame is far from vK


def _words(name):
    p = get(name)
    own = p.derived.get("grid.nr")          # a scene that derives its grid (the sheet's n)
    w = [f"problem={name}", f"{name}.{own[0]}=64" if own else "nr=64"]
    d = p.DEFAULTS if isinstance(p.DEFAULTS, dict) else {}
    # the scene's own azimuthal resolution (the blob needs its 1024 cells to be resolved, or
    # the two frames' different truncation errors dominate the comparison)
    nphi = d.get("grid.nphi", 1)
    # in the frame the azimuth turns by OMEGA t: end when that is a whole number of cells
    tmax = 3 * 2 * math.pi / nphi / OMEGA if nphi > 1 else 0.3
    length = p.derived.get("run.tmax")      # derived from the scene's orbits: set those
    if length:
        cfg = resolve(parse_argv(w))
        unit = cfg.run.tmax / getattr(cfg.get(name), length[0])
        return w + [f"{name}.{length[0]}={tmax / unit!r}"]
    return w + [f"tmax={tmax!r}"]


def _run(tmp_path, words, tag):
    cfg = resolve(parse_argv(words + [f"outdir={tmp_path / tag}"]))
    sim = Simulation(cfg)
    s = sim.run()
    return s, sim


@pytest.mark.parametrize("name", sorted(available()))
def test_rotating_frame_matrix(tmp_path, name):
    words = _words(name)
    try:
        Simulation(resolve(parse_argv(words + [f"omega_frame={OMEGA}",
                                               f"outdir={tmp_path / 'probe'}"])))
    except ConfigError as exc:
        msg = str(exc)
        assert "\n" not in msg and "omega_frame" in msg      # a clean refusal that says why
        return
    inertial, a = _run(tmp_path, words, "inertial")
    rotating, b = _run(tmp_path, words + [f"omega_frame={OMEGA}"], "rotating")
    sa, sb = a.solver.solution(inertial["t"]), b.solver.solution(rotating["t"])
    assert inertial["t"] == rotating["t"]
    if sb.sigma.shape[1] > 1:
        # back to inertial azimuths: the frame has turned by OMEGA t = 3 cells
        for k in ("sigma", "p", "vphi"):
            setattr(sb, k, np.roll(getattr(sb, k), 3, axis=1))
    # the same physical state: the frame changes the arithmetic (angular momentum is
    # transported in the inertial frame, vphi measured in the frame) and the time steps and
    # the truncation error (the gas moves across the grid at another speed: the 64-cell blob
    # diffuses differently), so 2 % of the perturbation's range is allowed; a scene ignoring
    # the frame is wrong at O(1) (vphi off by OMEGA r)
    np.testing.assert_allclose(sb.sigma, sa.sigma, rtol=0, atol=2e-2 * np.ptp(sa.sigma) + 1e-12)
    np.testing.assert_allclose(sb.p, sa.p, rtol=0, atol=2e-2 * np.ptp(sa.p) + 1e-12)
    if sa.vphi is not None:
        r = sa.r[:, None]
        np.testing.assert_allclose(sb.vphi + OMEGA * r, sa.vphi, rtol=1e-3)
    for k, v in inertial["results"].items():
        if isinstance(v, float) and math.isfinite(v) and abs(v) > 1e-8:
            assert rotating["results"][k] == pytest.approx(v, rel=2e-2), k
