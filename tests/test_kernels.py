"""Each radial kernel against a plain NumPy version of the same formula on a random state."""
import numpy as np

from gridisc.physics.base import standalone_context
import pytest

from gridisc.mesh.grid import Grid
from gridisc.kernels import radial as K

# Kernels and references evaluate the same arithmetic in a different order: agreement to a few
# ulps of the largest term, so 1e-12 relative.
RTOL = 1e-12


def random_state(grid, seed=1):
    rng = np.random.default_rng(seed)
    n, m = grid.n, grid.nphi
    return {"sigma": rng.uniform(0.5, 2.0, (n, m)), "e": rng.uniform(0.5, 2.0, (n, m)),
            "vr": rng.uniform(-0.3, 0.3, (n, m)), "vphi": rng.uniform(0.5, 1.5, (n, m)),
            "gr": rng.uniform(-1.0, 0.0, (n, m))}


GRIDS = [Grid(16, 0.5, 1.5, nphi=1), Grid(16, 0.4, 2.0, nphi=3, spacing="log"),
         Grid(16, 0.0, 1.0, geometry="planar")]


def vanleer_np(dl, dr):
    p = dl * dr
    return np.where(p > 0, 2 * p / np.where(p > 0, dl + dr, 1.0), 0.0)


@pytest.mark.parametrize("grid", GRIDS)
def test_rate(grid):
    s = random_state(grid)
    g, q2, gamma = grid, 1.41 ** 2, 1.4
    a = slice(g.i0, g.i1)
    inv = 1 / g.dr_c[a, None]
    cs2 = gamma * (gamma - 1) * s["e"][a] / s["sigma"][a] * inv ** 2
    v0, v1 = s["vr"][g.i0:g.i1], s["vr"][g.i0 + 1:g.i1 + 1]
    adv = (np.maximum(abs(v0), abs(v1)) * inv) ** 2
    dv = v1 - v0
    av = np.where(dv < 0, (4 * q2 * -dv * inv) ** 2, 0.0)
    rate, which, bad = K.compute_rate_radial(s["sigma"], s["e"], s["vr"], g.dr_c, gamma, q2,
                                             True, True, g.i0, g.i1)
    tot = cs2 + adv + av
    assert bad == -1
    assert rate == pytest.approx(np.sqrt(tot.max()), rel=RTOL)
    k = np.unravel_index(np.argmax(tot), tot.shape)
    parts = [cs2[k], adv[k], av[k]]
    assert which == int(np.argmax(parts))
    s["e"][g.i0 + 3, 0] = -1.0
    rate, which, bad = K.compute_rate_radial(s["sigma"], s["e"], s["vr"], g.dr_c, gamma, q2,
                                             True, True, g.i0, g.i1)
    assert rate < 0 and bad == (g.i0 + 3) * g.nphi


@pytest.mark.parametrize("grid", GRIDS)
def test_forces(grid):
    from gridisc.physics.forces import Forces
    from gridisc.mesh.eos import IdealGas
    g, s, dt, gamma = grid, random_state(grid), 0.01, 1.4
    cyl = g.geometry == "cylindrical"
    vr = s["vr"].copy()
    state = {k: v.copy() for k, v in s.items()} if cyl else \
        {k: s[k].copy() for k in ("sigma", "e", "vr")}
    physics = ("point_mass", "forces") if cyl else ("forces",)
    Forces(standalone_context(g, IdealGas(gamma), physics=physics)).apply(state, dt)
    # reference: pressure gradient, curvature l^2/r^3 from l^2 interpolated linearly in r
    i = np.arange(g.i0 + 1, g.i1)
    sig, e = s["sigma"], s["e"]
    rc, rf = g.r_c, g.r_f
    acc = -(gamma - 1) * (e[i] - e[i - 1]) / (rc[i] - rc[i - 1])[:, None] / \
        (0.5 * (sig[i] + sig[i - 1]))
    if cyl:
        vc = 0.5 * (s["vphi"] + np.roll(s["vphi"], -1, axis=1))
        l2 = (rc[:, None] * vc) ** 2
        w = ((rc[i] - rf[i]) / (rc[i] - rc[i - 1]))[:, None]
        l2f = w * l2[i - 1] + (1 - w) * l2[i]
        acc = acc + l2f / rf[i, None] ** 3 + s["gr"][i]
    expect = vr.copy()
    expect[i] += dt * acc
    np.testing.assert_allclose(state["vr"], expect, rtol=RTOL, atol=1e-15)


@pytest.mark.parametrize("grid", GRIDS)
def test_vnr(grid):
    g, s, dt, q2 = grid, random_state(grid), 0.01, 1.41 ** 2
    vr, e = s["vr"].copy(), s["e"].copy()
    qv = np.zeros_like(vr)
    K.apply_vnr_radial(s["sigma"], q2, g.dr_c, 1 / g.dr_f, dt, g.i0, g.i1, vr, e, qv,
                       False, np.zeros((0, 0)))
    vr2, e2, acc = s["vr"].copy(), s["e"].copy(), np.ones_like(e)   # with the budget
    K.apply_vnr_radial(s["sigma"], q2, g.dr_c, 1 / g.dr_f, dt, g.i0, g.i1, vr2, e2, qv,
                       True, acc)
    assert np.array_equal(e2, e) and np.array_equal(vr2, vr)
    assert np.array_equal(acc, 1.0 + (e - s["e"]))      # exactly e_new - e_old per cell
    a = slice(g.i0, g.i1)
    dv = s["vr"][g.i0 + 1:g.i1 + 1] - s["vr"][a]
    Q = np.zeros_like(vr)
    Q[a] = np.where(dv < 0, q2 * s["sigma"][a] * dv ** 2, 0.0)
    e_ref = s["e"].copy()
    e_ref[a] -= dt * Q[a] * dv / g.dr_c[a, None]
    i = np.arange(g.i0 + 1, g.i1)
    vr_ref = s["vr"].copy()
    vr_ref[i] -= dt * (Q[i] - Q[i - 1]) / g.dr_f[i, None] / (0.5 * (s["sigma"][i] +
                                                                    s["sigma"][i - 1]))
    np.testing.assert_allclose(e, e_ref, rtol=RTOL)
    np.testing.assert_allclose(vr, vr_ref, rtol=RTOL, atol=1e-15)
    assert np.all(e[a] >= s["e"][a])          # viscosity only heats


@pytest.mark.parametrize("grid", GRIDS)
def test_compression_work(grid):
    g, s, dt, gamma = grid, random_state(grid), 0.01, 1.4
    e = s["e"].copy()
    K.apply_compression_work_radial(s["vr"], g.area_f, g.vol_c, 0.5 * dt * (gamma - 1), g.i0,
                                    g.i1, e)
    a = slice(g.i0, g.i1)
    div = (g.area_f[g.i0 + 1:g.i1 + 1, None] * s["vr"][g.i0 + 1:g.i1 + 1] -
           g.area_f[a, None] * s["vr"][a]) / g.vol_c[a, None]
    f = 0.5 * dt * (gamma - 1) * div
    ref = s["e"].copy()
    ref[a] *= (1 - f) / (1 + f)
    np.testing.assert_allclose(e, ref, rtol=RTOL)


def transport_np(g, s, dt, has_vphi):
    """NumPy version of the consistent van Leer radial transport."""
    sig, e, vr = s["sigma"], s["e"], s["vr"]
    rc, rf = g.r_c, g.r_f
    n = g.n
    faces = np.arange(g.i0, g.i1 + 1)

    def slopes(a, x):          # van Leer slopes of a (defined at positions x) at 1..len-2
        d = np.diff(a, axis=0) / np.diff(x)[:, None]
        out = np.zeros_like(a)
        out[1:-1] = vanleer_np(d[:-1], d[1:])
        return out

    def upwind(a, v):          # cell field a at the faces, upwinded by v (faces x nphi)
        sl = slopes(a, rc)
        c = np.where(v > 0, faces[:, None] - 1, faces[:, None])
        jj = np.arange(a.shape[1])[None, :]
        return a[c, jj] + sl[c, jj] * (rf[faces][:, None] - rc[c] - 0.5 * v * dt)

    v = vr[faces]
    fm = np.zeros((n, g.nphi)); fe = np.zeros_like(fm); fl = np.zeros_like(fm)
    fm[faces] = upwind(sig, v) * v * g.area_f[faces][:, None] * dt
    fe[faces] = fm[faces] * upwind(e / sig, v)
    if has_vphi:
        ell = rc[:, None] * s["vphi"]
        vphi_face = 0.5 * (v + np.roll(v, 1, axis=1))
        fl[faces] = 0.5 * (fm[faces] + np.roll(fm[faces], 1, axis=1)) * upwind(ell, vphi_face)
    # momentum at the cell centres
    cells = np.arange(g.i0, g.i1)
    vb = 0.5 * (vr[cells] + vr[cells + 1])
    slv = slopes(vr, rf[:-1])
    k = np.where(vb > 0, cells[:, None], cells[:, None] + 1)
    jj = np.arange(g.nphi)[None, :]
    vs = vr[k, jj] + slv[k, jj] * (rc[cells][:, None] - rf[k] - 0.5 * vb * dt)
    G = np.zeros_like(fm)
    G[cells] = 0.5 * (fm[cells] + fm[cells + 1]) * vs
    out = {key: val.copy() for key, val in s.items()}
    vol = g.vol_c[cells][:, None]
    out["sigma"][cells] = sig[cells] - (fm[cells + 1] - fm[cells]) / vol
    out["e"][cells] = e[cells] - (fe[cells + 1] - fe[cells]) / vol
    if has_vphi:
        mphi = 0.5 * (sig[cells] + np.roll(sig[cells], 1, axis=1)) * vol
        J = mphi * rc[cells][:, None] * s["vphi"][cells] - (fl[cells + 1] - fl[cells])
        sn = out["sigma"][cells]
        out["vphi"][cells] = J / (0.5 * (sn + np.roll(sn, 1, axis=1)) * vol *
                                  rc[cells][:, None])
    i = np.arange(g.i0 + 1, g.i1)
    vf = g.vol_f[i][:, None]
    S = 0.5 * (sig[i - 1] + sig[i]) * vr[i] * vf - (G[i] - G[i - 1])
    out["vr"][i] = S / (0.5 * (out["sigma"][i - 1] + out["sigma"][i]) * vf)
    return out


@pytest.mark.parametrize("grid", GRIDS)
def test_transport(grid):
    from gridisc.physics.transport_r import TransportR
    from gridisc.mesh.eos import IdealGas
    g, dt = grid, 0.02
    s = random_state(grid)
    cyl = g.geometry == "cylindrical"
    state = {k: s[k].copy() for k in (("sigma", "e", "vr", "vphi") if cyl else
                                      ("sigma", "e", "vr"))}
    TransportR(standalone_context(g, IdealGas(1.4), initial=state)).apply(state, dt)
    ref = transport_np(g, s, dt, cyl)
    for k in state:
        np.testing.assert_allclose(state[k], ref[k], rtol=RTOL, atol=1e-15, err_msg=k)
    # the update really moved something (the check can fail)
    assert np.max(abs(state["sigma"] - s["sigma"])) > 1e-3


@pytest.mark.parametrize("chunks", [1, 2, 3, 7, 13])
@pytest.mark.parametrize("has_vphi", [True, False])
def test_transport_radial_rows_is_the_plain_kernel_bit_for_bit(chunks, has_vphi):
    """The streamed 2D transport (a window of rows per chunk, halo rows copied first) gives
    the plain ten-pass kernel's numbers exactly, for any split into chunks, down to one row
    per chunk (nr = 7, 7 chunks) and empty chunks (13 > 7), and the same boundary fluxes.
    The window starts as NaN, so a read of a slot that was never written shows."""
    for nr, nphi in ((7, 5), (40, 16), (33, 64)):
        g = Grid(nr, 0.5, 3.0, nphi=nphi, spacing="log")
        rng = np.random.default_rng(nr)
        sh = (g.n, nphi)
        st = {"sigma": rng.uniform(0.5, 1.5, sh), "e": rng.uniform(0.5, 1.5, sh),
              "vphi": rng.normal(0, 0.5, sh), "vr": rng.normal(0, 0.3, sh)}
        args = (g.r_c, g.r_f, 1 / g.dr_c, 1 / g.dr_f, g.area_f, g.vol_c, g.vol_f, has_vphi,
                0.3, 0.01, g.i0, g.i1)
        a = {k: v.copy() for k, v in st.items()}
        scr = [np.zeros(sh) for _ in range(7)]
        K.transport_radial(*args, a["sigma"], a["e"], a["vphi"], a["vr"], *scr)
        b = {k: v.copy() for k, v in st.items()}
        edges = np.full((4, nphi), np.nan)
        window = K.radial_window(nphi, chunks)
        window[...] = np.nan
        K.transport_radial_rows(*args, b["sigma"], b["e"], b["vphi"], b["vr"], window, edges)
        for k in st:
            assert np.array_equal(a[k], b[k]), (nr, nphi, k)
        fl_in, fl_out = (scr[3][g.i0], scr[3][g.i1]) if has_vphi else (0.0, 0.0)
        for got, want in zip(edges, (scr[1][g.i0], scr[1][g.i1], fl_in, fl_out)):
            assert np.array_equal(got, np.broadcast_to(want, got.shape))
        assert np.max(abs(b["sigma"] - st["sigma"])) > 1e-3      # it really moved


@pytest.mark.parametrize("chunks", [1, 2, 3, 7, 13])
@pytest.mark.parametrize("budget", [True, False])
def test_vnr_radial_rows_is_the_plain_kernel_bit_for_bit(chunks, budget):
    """The streamed radial viscosity (Q in two rows per chunk, each chunk's halo Q computed
    first) gives the plain two-loop kernel's numbers exactly, down to one row per chunk and
    with empty chunks (13 > 7 rows); its scratch starts as NaN."""
    for nr, nphi in ((7, 5), (40, 16)):
        g = Grid(nr, 0.5, 3.0, nphi=nphi, spacing="log")
        s = random_state(g)
        args = (s["sigma"], 2.0, g.dr_c, 1 / g.dr_f, 0.01, g.i0, g.i1)
        vr, e, acc = s["vr"].copy(), s["e"].copy(), np.zeros_like(s["e"])
        K.apply_vnr_radial(*args, vr, e, np.zeros_like(e), budget, acc)
        vr2, e2, acc2 = s["vr"].copy(), s["e"].copy(), np.zeros_like(s["e"])
        scratch = K.vnr_rows_scratch(nphi, chunks)
        scratch[...] = np.nan
        K.apply_vnr_radial_rows(*args, vr2, e2, scratch, budget, acc2)
        assert np.array_equal(vr, vr2) and np.array_equal(e, e2) and np.array_equal(acc, acc2)
        assert not np.array_equal(vr2, s["vr"]) and not np.array_equal(e2, s["e"])   # moved


def test_parallel_kernels_have_their_own_cache_entries():
    """numba keys its disk cache by qualified name and line, not by options: a serial and a
    parallel dispatcher of one function would share (and overwrite) entries, and a later
    process could run the serial code when threads were asked for."""
    pairs = [(K.apply_forces_radial, K.apply_forces_radial_p)]
    for ser, par in pairs:
        assert ser.py_func.__qualname__ != par.py_func.__qualname__
        assert par.targetoptions.get("parallel") and not ser.targetoptions.get("parallel")
