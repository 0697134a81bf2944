"""beta_cooling: the kernel against NumPy, the exact decay for each Omega, the ramp, the
energy bookkeeping, and one-line errors."""
import math

import numpy as np
import pytest

from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.mesh.eos import IdealGas
from gridisc.errors import ConfigError
from gridisc.mesh.grid import Grid
from gridisc.kernels import cooling as K
from gridisc.physics.base import standalone_context
from gridisc.physics.beta_cooling import BetaCooling, Params, ramp_factor

OMEGAS = ("keplerian", "mean", "local")


def _state(g, rng, uniform=True):
    shape = (g.n, g.nphi)
    if uniform:
        e = np.full(shape, 2.0)
        vphi = np.repeat(np.sqrt(1.0 / g.r_c)[:, None], g.nphi, axis=1)     # Keplerian, GM=1
    else:
        e = rng.uniform(0.5, 2.0, shape)
        vphi = np.sqrt(1.0 / g.r_c)[:, None] * rng.uniform(0.7, 1.3, shape)
    return {"sigma": np.ones(shape), "e": e, "vphi": vphi, "e_cooled": np.zeros(shape)}


def _op(g, **kw):
    ctx = standalone_context(g, IdealGas(5 / 3), Params(**kw), gm=1.0,
                             initial={"vphi": np.zeros((g.n, g.nphi))})
    return BetaCooling(ctx)


def _numpy_omega(g, vphi, mode, omega_frame=0.0):
    r = g.r_c[:, None]
    if mode == "keplerian":
        return np.sqrt(1.0 / r ** 3) * np.ones_like(vphi)
    if mode == "mean":
        return np.abs(vphi.mean(axis=1, keepdims=True) + omega_frame * r) / r * np.ones_like(vphi)
    return np.abs(0.5 * (vphi + np.roll(vphi, -1, axis=1)) + omega_frame * r) / r


@pytest.mark.parametrize("mode", OMEGAS)
@pytest.mark.parametrize("parallel", [False, True])
def test_kernel_matches_numpy(mode, parallel):
    g = Grid(12, 0.5, 2.0, nphi=16, spacing="log", omega_frame=0.3)
    rng = np.random.default_rng(1)
    s = _state(g, rng, uniform=False)
    e0 = s["e"].copy()
    inv_beta = 1.0 / rng.uniform(2.0, 20.0, g.n)
    dt, f = 0.37, 0.6
    kern = K.beta_cool_p if parallel else K.beta_cool
    total = kern(s["vphi"], s["sigma"], g.r_c, np.sqrt(1.0 / g.r_c ** 3), inv_beta,
                 np.zeros(g.n), g.vol_c, g.dphi, g.omega_frame,
                 {"keplerian": 0, "mean": 1, "local": 2}[mode], f, dt, g.i0, g.i1, s["e"],
                 s["e_cooled"], np.zeros((1, 1)))
    om = _numpy_omega(g, s["vphi"], mode, g.omega_frame)
    want = e0 * np.exp(-dt * f * om * inv_beta[:, None])
    a = g.active
    # the same formula in a different operation order (expm1 vs exp): a few ulps
    np.testing.assert_allclose(s["e"][a], want[a], rtol=1e-13)
    assert np.array_equal(s["e"][:g.i0], e0[:g.i0])          # ghosts untouched
    np.testing.assert_allclose(s["e_cooled"][a], (e0 - want)[a], rtol=1e-12)
    removed = np.sum((e0 - want)[a] * g.vol_c[a, None] * g.dphi)
    assert total == pytest.approx(removed, rel=1e-12)          # summation order only


@pytest.mark.parametrize("mode", OMEGAS)
def test_static_uniform_gas_decays_exactly(mode):
    """e(t) = e0 exp(-t Omega / beta) to round-off for any sequence of steps."""
    g = Grid(8, 0.5, 2.0, nphi=16, spacing="log")
    s = _state(g, None)
    op = _op(g, beta=3.0, omega=mode)
    dts = np.random.default_rng(3).uniform(0.01, 0.5, 40)
    for dt in dts:
        op.apply(s, dt)
    t = dts.sum()
    om = np.sqrt(1.0 / g.r_c ** 3)[:, None]            # the uniform Keplerian gas: all agree
    want = 2.0 * np.exp(-t * om / 3.0)
    a = g.active
    # 40 products of exactly rounded factors: ~40 ulps
    np.testing.assert_allclose(s["e"][a], np.broadcast_to(want, s["e"].shape)[a], rtol=1e-13)
    hist = op.history()["e_cooled"](g, s, None, None)
    assert hist == pytest.approx(np.sum((2.0 - s["e"][a]) * g.vol_c[a, None] * g.dphi),
                                 rel=1e-12)


def test_beta_slope_and_ramp():
    g = Grid(8, 0.5, 2.0, nphi=4, spacing="log")
    s = _state(g, None)
    op = _op(g, beta=4.0, beta_slope=1.0, ramp=0.5)
    t_r = 2 * math.pi * 0.5
    n = 400
    for _ in range(n + 20):                # past the ramp: f = 1 for the last 20 steps
        op.apply(s, t_r / n)
    t = t_r * (n + 20) / n
    beta_r = 4.0 * g.r_c ** -1.0
    # int f dt = t_r / 2 over the ramp (mean of sin^2), then full rate
    eff = t - 0.5 * t_r
    want = 2.0 * np.exp(-eff * np.sqrt(1.0 / g.r_c ** 3) / beta_r)[:, None]
    # midpoint rule for the ramp's integral: error ~ (dt/t_r)^2 of the exponent
    np.testing.assert_allclose(s["e"][g.active], np.broadcast_to(want, s["e"].shape)[g.active],
                               rtol=1e-5)
    assert ramp_factor(0.0, 1.0) == 0.0 and ramp_factor(1.0, 1.0) == 1.0
    assert ramp_factor(0.5, 1.0) == pytest.approx(0.5)
    assert ramp_factor(0.3, 0.0) == 1.0


def _resolve(*words):
    return resolve(parse_argv(["problem=fragmentation", "res=16", *words]))


@pytest.mark.parametrize("words, needle", [
    (("beta=0",), "beta"),
    (("beta=-1",), "beta"),
    (("beta_cooling.omega=spin",), "omega"),
])
def test_bad_input_is_one_line(words, needle):
    with pytest.raises(ConfigError) as exc:
        _resolve(*words)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg


def test_keplerian_needs_the_star():
    g = Grid(8, 0.5, 2.0, nphi=4, spacing="log")
    ctx = standalone_context(g, IdealGas(5 / 3), Params(), gm=None)
    with pytest.raises(ConfigError, match="point_mass"):
        BetaCooling(ctx)


def test_floor_stops_cooling_and_never_heats():
    """With a floor the decay stops at floor x (e/Sigma)_0 Sigma; a cell already below the
    floor keeps its energy (cooling never heats)."""
    g = Grid(12, 0.5, 2.0, nphi=16, spacing="log")
    rng = np.random.default_rng(3)
    s = _state(g, rng, uniform=False)
    s["sigma"] = rng.uniform(0.5, 2.0, s["e"].shape)
    spec = rng.uniform(0.2, 0.8, g.n)
    s["e"][g.i0 + 2, 3] = 0.1 * spec[g.i0 + 2] * s["sigma"][g.i0 + 2, 3]    # below the floor
    e0 = s["e"].copy()
    e_floor = np.zeros_like(e0)
    K.beta_cool(s["vphi"], s["sigma"], g.r_c, np.sqrt(1.0 / g.r_c ** 3), np.full(g.n, 10.0),
                spec, g.vol_c, g.dphi, 0.0, 0, 1.0, 50.0, g.i0, g.i1, s["e"], s["e_cooled"],
                e_floor)
    a = g.active
    want = np.maximum(e0 * 0.0, np.minimum(e0, spec[:, None] * s["sigma"]))     # 500 e-folds
    np.testing.assert_allclose(s["e"][a], np.maximum(want[a], 0.0), rtol=1e-14)
    assert s["e"][g.i0 + 2, 3] == e0[g.i0 + 2, 3]
    # what the floor held back is the nominal cooling less the cooling done: e_cooled +
    # e_floor is e0 (1 - exp(-dt Omega / beta)), cell by cell, to round-off (the kernel takes
    # 1/beta = 10 here, dt = 50)
    nominal = -e0 * np.expm1(-50.0 * 10.0 * np.sqrt(1.0 / g.r_c ** 3)[:, None])
    np.testing.assert_allclose((s["e_cooled"] + e_floor)[a], nominal[a], rtol=1e-12,
                               atol=1e-15 * np.abs(e0).max())
    assert np.all(e_floor[a] >= 0) and e_floor[a].max() > 0
    np.testing.assert_allclose(s["e_cooled"][a], (e0 - s["e"])[a], rtol=1e-12, atol=1e-300)


def test_floor_profiles():
    """The floor of e/Sigma per ring: the fraction floor of the initial ring mean, inside
    floor_rmax only when that is set; the irradiation floor cs_irr^2 (r/r0)^-irr_slope /
    (gamma - 1); the larger of the two where both act."""
    from gridisc.physics.beta_cooling import Params, floor_specific_energy
    r = np.geomspace(0.5, 8.0, 9)
    e0 = np.outer(r ** -0.5, np.ones(4)) * 2.0          # e/Sigma = 2 r^-1/2 with Sigma = 1
    s0 = np.ones_like(e0)
    gamma = 5 / 3
    frac = floor_specific_energy(Params(floor=0.1), r, e0, s0, gamma)
    np.testing.assert_allclose(frac, 0.2 * r ** -0.5, rtol=1e-14)
    inner = floor_specific_energy(Params(floor=0.1, floor_rmax=2.0), r, e0, s0, gamma)
    np.testing.assert_allclose(inner, np.where(r <= 2.0, 0.2 * r ** -0.5, 0.0), rtol=1e-14)
    irr = floor_specific_energy(Params(cs_irr=0.05, irr_slope=0.5), r, e0, s0, gamma)
    np.testing.assert_allclose(irr, 0.05 ** 2 * r ** -0.5 / (gamma - 1), rtol=1e-14)
    both = floor_specific_energy(Params(floor=0.1, floor_rmax=2.0, cs_irr=0.05), r, e0, s0,
                                 gamma)
    np.testing.assert_allclose(both, np.maximum(inner, irr), rtol=1e-14)
    assert not floor_specific_energy(Params(), r, e0, s0, gamma).any()


def test_ramp_integral_is_the_integral_of_the_ramp_factor():
    """The closed form against a midpoint sum of ramp_factor (1e5 points: its error, of order
    (t/N)^2 f'' ~ 1e-10 t, is well inside the 1e-8 tolerance), inside the ramp and past it."""
    import numpy as np
    from gridisc.physics.beta_cooling import ramp_factor, ramp_integral
    t_ramp = 3.0
    for t in (0.0, 0.7, 3.0, 5.5):
        n = 100_000
        mids = (np.arange(n) + 0.5) * t / n
        direct = sum(ramp_factor(x, t_ramp) for x in mids) * t / n
        assert abs(ramp_integral(t, t_ramp) - direct) < 1e-8 * max(t, 1.0), t


def test_a_relaxed_start_as_long_as_the_run_is_refused_when_it_resolves():
    """beta would never act: refused before anything is built or run (so a sweep's runs do
    not each fail on it), for the fragmentation scene and for any scene with beta_cooling;
    a relaxed start shorter than the run resolves."""
    import pytest
    from gridisc.config.convert import parse_argv
    from gridisc.config.layers import resolve
    from gridisc.errors import ConfigError
    with pytest.raises(ConfigError, match="lasts the whole run"):
        resolve(parse_argv(["problem=fragmentation", "beta_cooling.relax=1000", "orbits=1"]))
    cfg = resolve(parse_argv(["problem=fragmentation", "beta_cooling.relax=2", "orbits=1"]))
    assert 2 * 3.141592653589793 * cfg.beta_cooling.relax < cfg.run.tmax
