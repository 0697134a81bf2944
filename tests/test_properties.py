"""Property-based tests (hypothesis): configuration parsing never fails with anything but a
ConfigError, and the transport kernels conserve mass, energy and angular momentum on random
states up to the boundary fluxes (none through closed walls, none on the periodic azimuth)."""
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gridisc.config.schema import Config
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.mesh.eos import IdealGas
from gridisc.errors import ConfigError
from gridisc.mesh.grid import Grid
from gridisc.kernels import azimuthal as A
from gridisc.physics.base import standalone_context
from gridisc.physics.transport_r import TransportR

# -- config parsing --------------------------------------------------------------------------
KEYS = ["problem", "nr", "grid.nr", "nphi", "q", "artificial_viscosity.q", "cfl", "tmax",
        "dt_out", "spacing", "geometry", "case", "solver", "overwrite", "gm", "limiter",
        "omega_frame", "rmin", "rmax", "h0", "retries", "max_steps", "threads", "nrr",
        "grid.nosuch", "run.cfl", "shock.probe_radii", "config", "seed", "", "=", "a.b.c"]
VALUES = ["shock", "disc", "riemann", "linear", "blob", "nosuch", "toro3", "toro9", "zeus",
          "hllc", "exact", "log", "uniform", "planar", "cylindrical", "true", "maybe", "0",
          "1", "-1", "4", "64", "1e300", "nan", "inf", "-inf", "0.5", "1.41", "abc", "",
          "/nonexistent.toml", "1,2", "[1]", "\x00", "é", "1e-320"]
word = st.one_of(
    st.tuples(st.sampled_from(KEYS), st.sampled_from(VALUES)).map(lambda kv: "=".join(kv)),
    st.text(max_size=12))                                       # anything at all


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(word, max_size=5))
def test_config_parsing_gives_a_config_or_a_config_error(words):
    try:
        cfg = resolve(parse_argv(words))
    except ConfigError as exc:
        assert str(exc) and "\n" not in str(exc).strip()        # one line
        return
    assert isinstance(cfg, Config)


# -- conservation of the transport kernels -------------------------------------------------
def _random_state(grid, seed, vamp, vphi0):
    rng = np.random.default_rng(seed)
    n, m = grid.n, grid.nphi
    return {"sigma": rng.uniform(0.1, 10.0, (n, m)), "e": rng.uniform(0.01, 5.0, (n, m)),
            "vr": rng.uniform(-vamp, vamp, (n, m)),
            "vphi": vphi0 + rng.uniform(-vamp, vamp, (n, m))}


# round-off of sums of ~100 terms of order 10: 1e-12 relative
TOL = 1e-12


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), vamp=st.floats(0.0, 0.4), log=st.booleans(),
       nphi=st.sampled_from([1, 3, 8]))
def test_radial_transport_conserves_with_closed_walls(seed, vamp, log, nphi):
    g = Grid(12, 0.5, 2.0, nphi=nphi, spacing="log" if log else "uniform")
    s = _random_state(g, seed, vamp, 1.0)
    s["vr"][g.i0] = 0.0                  # closed walls: no flux through the outer faces
    s["vr"][g.i1] = 0.0
    dt = 0.4 * np.min(np.diff(g.r_f)) / max(vamp, 1e-3)          # Courant number <= 0.4
    a = slice(g.i0, g.i1)
    vol = g.vol_c[a, None]

    def totals(x):
        mphi = 0.5 * (x["sigma"][a] + np.roll(x["sigma"][a], 1, axis=1)) * vol
        return (np.sum(x["sigma"][a] * vol), np.sum(x["e"][a] * vol),
                np.sum(mphi * g.r_c[a, None] * x["vphi"][a]))
    before = totals(s)
    state = {k: v.copy() for k, v in s.items()}
    TransportR(standalone_context(g, IdealGas(1.4), initial=state)).apply(state, dt)
    after = totals(state)
    for b, c, name in zip(before, after, ("mass", "energy", "angular momentum")):
        assert abs(c - b) <= TOL * abs(b), (name, b, c)
    assert all(np.isfinite(v).all() for v in state.values())
    assert (state["sigma"][a] > 0).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), vamp=st.floats(0.0, 0.4), shift=st.integers(-5, 5),
       nphi=st.sampled_from([4, 7, 16]))
def test_azimuthal_transport_conserves_on_the_periodic_ring(seed, vamp, shift, nphi):
    """Plain transport (shift 0) and orbital advection's shifted form: each ring's mass,
    energy and angular momentum (face mass x vphi) are unchanged. (The vr rows carry their own
    density, updated inside the kernel and not returned, so their momentum is not checked.)"""
    g = Grid(8, 0.5, 2.0, nphi=nphi, spacing="log")
    s = _random_state(g, seed, vamp, 0.0)
    dt = 0.3 * g.dphi * g.r_f[0] / max(vamp, 1e-3)            # residual Courant number <= 0.3
    s_c = dt / (g.r_c * g.dphi)
    s_v = dt / (g.r_f[:-1] * g.dphi)
    # each ring moves `shift` cells per step plus the residual, as under orbital advection
    s["vphi"] += shift / s_c[:, None]
    o = np.full(g.n, -float(shift))
    n_shift = np.full(g.n, shift, dtype=np.int64)
    st_ = {k: v.copy() for k, v in s.items()}
    A.transport_azimuthal(s_c, o, s_v, o, n_shift, n_shift, g.i0, g.i1, st_["sigma"],
                          st_["e"], st_["vr"], st_["vphi"], A.azimuthal_scratch(g.nphi, 1))
    a = slice(g.i0, g.i1)

    def rings(x):
        sig = x["sigma"]
        face = 0.5 * (sig + np.roll(sig, 1, axis=1))
        return sig[a].sum(1), x["e"][a].sum(1), (face * x["vphi"])[a].sum(1)
    for b, c, name in zip(rings(s), rings(st_), ("mass", "energy", "ang. momentum")):
        np.testing.assert_allclose(c, b, rtol=TOL, atol=TOL * np.max(abs(b)), err_msg=name)
    assert (st_["sigma"][a] > 0).all() and all(np.isfinite(x).all() for x in st_.values())
