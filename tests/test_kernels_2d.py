"""The 2D (azimuthal) kernels against plain NumPy versions of the same formulas."""
import numpy as np
import pytest

from gridisc.mesh.grid import Grid
from gridisc.kernels import azimuthal as A
from gridisc.kernels.radial import vnr_rows_scratch

RTOL = 1e-12   # same arithmetic in another order: a few ulps


@pytest.fixture
def grid():
    return Grid(12, 0.5, 2.0, nphi=16, spacing="log")


@pytest.fixture
def state(grid):
    rng = np.random.default_rng(7)
    n, m = grid.n, grid.nphi
    return {"sigma": rng.uniform(0.5, 2.0, (n, m)), "e": rng.uniform(0.5, 2.0, (n, m)),
            "vr": rng.uniform(-0.2, 0.2, (n, m)), "vphi": rng.uniform(-0.3, 0.3, (n, m)),
            "gphi": rng.uniform(-0.1, 0.1, (n, m))}


def vl(dl, dr):
    p = dl * dr
    return np.where(p > 0, 2 * p / np.where(p > 0, dl + dr, 1.0), 0.0)


def test_forces_azimuthal(grid, state):
    g, dt, gm1 = grid, 0.01, 0.4
    v = state["vphi"].copy()
    A.apply_forces_azimuthal(state["sigma"], state["e"], state["gphi"], g.r_c, g.dphi, gm1,
                             True, dt, g.i0, g.i1, v)
    s, e = state["sigma"], state["e"]
    acc = -gm1 * (e - np.roll(e, 1, 1)) / (g.r_c[:, None] * g.dphi) / \
        (0.5 * (s + np.roll(s, 1, 1))) + state["gphi"]
    ref = state["vphi"].copy()
    ref[g.active] += dt * acc[g.active]
    np.testing.assert_allclose(v, ref, rtol=RTOL)


@pytest.mark.parametrize("chunks", [1, 3])
def test_vnr_azimuthal(grid, state, chunks):
    g, dt, q2 = grid, 0.01, 2.0
    v, e = state["vphi"].copy(), state["e"].copy()
    qv = vnr_rows_scratch(g.nphi, chunks)
    A.apply_vnr_azimuthal(state["sigma"], q2, g.r_c, g.dphi, dt, g.i0, g.i1, v, e, qv,
                          False, np.zeros((0, 0)))
    # with the budget: the same update, and acc gains exactly e_new - e_old cell by cell
    v2, e2, acc = state["vphi"].copy(), state["e"].copy(), np.ones_like(e)
    A.apply_vnr_azimuthal(state["sigma"], q2, g.r_c, g.dphi, dt, g.i0, g.i1, v2, e2, qv,
                          True, acc)
    assert np.array_equal(e2, e) and np.array_equal(v2, v)
    assert np.array_equal(acc, 1.0 + (e - state["e"]))
    dw = np.roll(state["vphi"], -1, 1) - state["vphi"]
    Q = np.where(dw < 0, q2 * state["sigma"] * dw ** 2, 0.0)
    ds = (g.r_c * g.dphi)[:, None]
    e_ref, v_ref = state["e"].copy(), state["vphi"].copy()
    a = g.active
    e_ref[a] -= (dt * Q * dw / ds)[a]
    v_ref[a] -= (dt * (Q - np.roll(Q, 1, 1)) / ds /
                 (0.5 * (state["sigma"] + np.roll(state["sigma"], 1, 1))))[a]
    np.testing.assert_allclose(e, e_ref, rtol=RTOL)
    np.testing.assert_allclose(v, v_ref, rtol=RTOL, atol=1e-15)


def test_compression_2d(grid, state):
    g, fac = grid, 0.004
    e = state["e"].copy()
    A.apply_compression_work_2d(state["vr"], state["vphi"], g.area_f, g.vol_c, g.r_c, g.dphi,
                                fac, g.i0, g.i1, e, False, np.zeros((0, 0)))
    e2, acc = state["e"].copy(), np.ones_like(e)       # with the budget: acc += e_new - e_old
    A.apply_compression_work_2d(state["vr"], state["vphi"], g.area_f, g.vol_c, g.r_c, g.dphi,
                                fac, g.i0, g.i1, e2, True, acc)
    assert np.array_equal(e2, e) and np.array_equal(acc, 1.0 + (e - state["e"]))
    a = g.active
    vr = state["vr"]
    div = (g.area_f[g.i0 + 1:g.i1 + 1, None] * vr[g.i0 + 1:g.i1 + 1] -
           g.area_f[a, None] * vr[a]) / g.vol_c[a, None] + \
        ((np.roll(state["vphi"], -1, 1) - state["vphi"]) / (g.r_c * g.dphi)[:, None])[a]
    ref = state["e"].copy()
    ref[a] *= (1 - fac * div) / (1 + fac * div)
    np.testing.assert_allclose(e, ref, rtol=RTOL)


def transport_phi_np(g, st, s_c, o_c, s_v, o_v):
    sig, e, vr, vphi = (st[k].copy() for k in ("sigma", "e", "vr", "vphi"))

    def upwind(a, nu):            # cell-centred (in phi) a at the faces j, Courant number nu
        sl = vl(a - np.roll(a, 1, 1), np.roll(a, -1, 1) - a)
        am, slm = np.roll(a, 1, 1), np.roll(sl, 1, 1)
        return np.where(nu > 0, am + slm * (0.5 - 0.5 * nu), a + sl * (-0.5 - 0.5 * nu))

    out = {k: st[k].copy() for k in ("sigma", "e", "vr", "vphi")}
    rows = slice(g.i0 + 1, g.i1)
    nuv = s_v[:, None] * 0.5 * (np.roll(vphi, 1, 0) + vphi) + o_v[:, None]
    rho = 0.5 * (np.roll(sig, 1, 0) + sig)
    fv = upwind(rho, nuv) * nuv
    fvv = fv * upwind(vr, nuv)
    rn = rho - (np.roll(fv, -1, 1) - fv)
    out["vr"][rows] = ((rho * vr - (np.roll(fvv, -1, 1) - fvv)) / rn)[rows]
    nu = s_c[:, None] * vphi + o_c[:, None]
    fm = upwind(sig, nu) * nu
    fe = fm * upwind(e / sig, nu)
    nb = 0.5 * (nu + np.roll(nu, -1, 1))           # at the cell centres
    # vphi lives on faces: at centre c the upwind face is c (nb > 0) or c + 1
    slv = vl(vphi - np.roll(vphi, 1, 1), np.roll(vphi, -1, 1) - vphi)
    vs = np.where(nb > 0, vphi + slv * (0.5 - 0.5 * nb),
                  np.roll(vphi, -1, 1) + np.roll(slv, -1, 1) * (-0.5 - 0.5 * nb))
    G = 0.5 * (fm + np.roll(fm, -1, 1)) * vs
    sn = sig - (np.roll(fm, -1, 1) - fm)
    en = e - (np.roll(fe, -1, 1) - fe)
    mom = 0.5 * (np.roll(sig, 1, 1) + sig) * vphi - (G - np.roll(G, 1, 1))
    vn = mom / (0.5 * (np.roll(sn, 1, 1) + sn))
    a = g.active
    out["sigma"][a], out["e"][a], out["vphi"][a] = sn[a], en[a], vn[a]
    return out


@pytest.mark.parametrize("shift,chunks", [(0, 1), (3, 1), (3, 3)])
def test_transport_azimuthal(grid, state, shift, chunks):
    """Plain transport (no shift), and orbital advection's form: Courant numbers offset by
    -N and the result shifted by N cells, row by row; with the rings split into one chunk or
    three (each with its own scratch rows)."""
    g, dt = grid, 0.05
    s_c = dt / (g.r_c * g.dphi)
    s_v = dt / (g.r_f[:-1] * g.dphi)
    o = np.full(g.n, -float(shift))
    n_shift = np.full(g.n, shift, dtype=np.int64)
    st = {k: state[k].copy() for k in ("sigma", "e", "vr", "vphi")}
    ref = transport_phi_np(g, st, s_c, o, s_v, o)
    rows = {"sigma": slice(g.i0, g.i1), "e": slice(g.i0, g.i1), "vphi": slice(g.i0, g.i1),
            "vr": slice(g.i0 + 1, g.i1)}
    for k, r in rows.items():
        ref[k][r] = np.roll(ref[k][r], shift, axis=1)
    A.transport_azimuthal(s_c, o, s_v, o, n_shift, n_shift, g.i0, g.i1, st["sigma"], st["e"],
                          st["vr"], st["vphi"], A.azimuthal_scratch(g.nphi, chunks))
    for k in st:
        np.testing.assert_allclose(st[k], ref[k], rtol=RTOL, atol=1e-15, err_msg=k)
    assert np.max(abs(st["sigma"] - state["sigma"])) > 1e-3    # it really moved


@pytest.mark.parametrize("shift", [0, 2])
def test_azimuthal_kernels_do_not_depend_on_the_chunks(grid, state, shift):
    """Rings are independent: the transport and the viscosity along phi give the same bits
    for one chunk of rings, several, and more chunks than rings (empty ones), with scratch
    that starts as NaN (a read of an unwritten scratch value would show)."""
    g, dt = grid, 0.05
    s_c = dt / (g.r_c * g.dphi)
    s_v = dt / (g.r_f[:-1] * g.dphi)
    o = np.full(g.n, -float(shift))
    n_shift = np.full(g.n, shift, dtype=np.int64)
    results = []
    for chunks in (1, 2, 5, 3 * g.n):
        st = {k: state[k].copy() for k in ("sigma", "e", "vr", "vphi")}
        acc = np.zeros_like(st["e"])
        scr = A.azimuthal_scratch(g.nphi, chunks)
        scr[...] = np.nan
        A.transport_azimuthal(s_c, o, s_v, o, n_shift, n_shift, g.i0, g.i1, st["sigma"],
                              st["e"], st["vr"], st["vphi"], scr)
        q = vnr_rows_scratch(g.nphi, chunks)
        q[...] = np.nan
        A.apply_vnr_azimuthal(st["sigma"], 2.0, g.r_c, g.dphi, dt, g.i0, g.i1, st["vphi"],
                              st["e"], q, True, acc)
        results.append((st, acc))
    (ref, ref_acc), rest = results[0], results[1:]
    assert all(np.isfinite(v).all() for v in ref.values())
    for st, acc in rest:
        for k in ref:
            assert np.array_equal(st[k], ref[k]), k
        assert np.array_equal(acc, ref_acc)
    assert np.max(abs(ref["sigma"] - state["sigma"])) > 1e-3 and np.any(ref_acc > 0)


def test_ring_means(grid, state):
    g = grid
    out = np.zeros(g.n)
    A.ring_means(state["vphi"], g.i0, g.i1, out)
    # fixed-point rounding of each term: error ~ 2^-61 nphi max|v|, far below 1e-15
    np.testing.assert_allclose(out[g.active], state["vphi"][g.active].mean(axis=1),
                               rtol=0, atol=1e-15)
    rolled = np.zeros(g.n)
    A.ring_means(np.roll(state["vphi"], 5, axis=1), g.i0, g.i1, rolled)
    np.testing.assert_array_equal(out, rolled)      # order-independent, bit for bit
    # rings of one sign, of tiny and of huge values: as NumPy's mean
    v = state["vphi"].copy()
    v[g.i0 + 1] = -np.abs(v[g.i0 + 1])
    v[g.i0 + 3] = np.abs(v[g.i0 + 3]) * 1e-200
    v[g.i0 + 5] = np.abs(v[g.i0 + 5]) * 1e300
    signed = np.zeros(g.n)
    A.ring_means(v, g.i0, g.i1, signed)
    for k, scale in ((1, 1.0), (3, 1e-200), (5, 1e300)):
        # the fixed-point rounding of each term, as above, relative to the ring's max |v|
        np.testing.assert_allclose(signed[g.i0 + k], v[g.i0 + k].mean(), rtol=0,
                                   atol=1e-15 * scale)
    assert signed[g.i0 + 1] < 0
    # a NaN or an infinity makes its own ring's mean NaN (the time step then refuses the
    # state) and leaves the others' bits; a zero ring's is 0
    v = state["vphi"].copy()
    v[g.i0 + 2, 3] = np.nan
    v[g.i0 + 4] = -0.0
    v[g.i0 + 6, 1] = -np.inf
    marked = np.zeros(g.n)
    A.ring_means(v, g.i0, g.i1, marked)
    assert np.isnan(marked[g.i0 + 2]) and marked[g.i0 + 4] == 0.0
    assert np.isnan(marked[g.i0 + 6])
    keep = np.ones(g.n, bool)
    keep[[g.i0 + 2, g.i0 + 4, g.i0 + 6]] = False
    np.testing.assert_array_equal(marked[keep], out[keep])


def test_bits_value_is_the_double_of_its_bits():
    from numba import njit

    @njit
    def values(a, out):
        u = a.view(np.int64)
        for k in range(a.shape[0]):
            out[k] = A.bits_value(u[k])
    rng = np.random.default_rng(8)
    a = np.concatenate([np.abs(rng.standard_normal(200)) * 10.0 ** rng.integers(-300, 300, 200),
                        [0.0, 5e-324, 3 * 5e-324, 2.2250738585072009e-308, 2.2250738585072014e-308,
                         1.7976931348623157e308, 1.0, np.inf]])
    out = np.zeros_like(a)
    values(a, out)
    np.testing.assert_array_equal(out.view(np.int64), a.view(np.int64))     # exact
    nan = np.array([np.nan])
    values(nan, out[:1])
    assert np.isnan(out[0])


def test_rate_2d(grid, state):
    g, gamma, q2 = grid, 1.4, 2.0
    vbar = np.linspace(-0.1, 0.1, g.n)
    rate, which, bad = (np.zeros(g.n), np.zeros(g.n, np.int64), np.zeros(g.n, np.int64))
    A.compute_rate_2d(state["sigma"], state["e"], state["vr"], state["vphi"], vbar, g.dr_c,
                      g.r_c, g.dphi, gamma, q2, True, True, g.i0, g.i1, rate, which, bad)
    s, e, vr, vp = state["sigma"], state["e"], state["vr"], state["vphi"]
    ir = (1 / g.dr_c)[:, None]
    ip = (1 / (g.r_c * g.dphi))[:, None]
    cs2 = gamma * (gamma - 1) * e / s * (ir ** 2 + ip ** 2)
    v0, v1 = vr, np.roll(vr, -1, 0)
    w0 = vp - vbar[:, None]
    w1 = np.roll(vp, -1, 1) - vbar[:, None]
    adv = (np.maximum(abs(v0), abs(v1)) * ir) ** 2 + (np.maximum(abs(w0), abs(w1)) * ip) ** 2
    dv, dw = v1 - v0, w1 - w0
    av = np.where(dv < 0, (4 * q2 * dv * ir) ** 2, 0) + np.where(dw < 0, (4 * q2 * dw * ip) ** 2, 0)
    tot = (cs2 + adv + av)[g.active]
    np.testing.assert_allclose(rate[g.active], np.sqrt(tot.max(axis=1)), rtol=RTOL)
    assert np.all(bad[g.active] == -1)


def _rate_2d_branchy(sigma, e, vr, vphi, vbar, dr_c, r_c, dphi, gamma, q2, use_adv, use_av,
                     i0, i1, rate, which, bad):
    """compute_rate_2d as it was: the check-and-argmax loop of ring_rate on every ring."""
    from gridisc.kernels.radial import ring_rate
    for i in range(i0, i1):
        tot, wh, b = ring_rate.py_func(sigma, e, vr, vphi, vbar[i], i, 1.0 / dr_c[i],
                                       1.0 / (r_c[i] * dphi), gamma, q2, use_adv, use_av,
                                       0.0, 0)
        rate[i], which[i], bad[i] = np.sqrt(tot), wh, b


def _rate_2d_cases(grid, state):
    """States that take each path of ring_rate_2d: noisy, with unphysical cells (skipped:
    the fallback), with NaN and infinite rates, uniform (every cell ties), with a fast
    ring, and with cold rings at rest (every rate 0 or -0)."""
    g, a = grid, slice(grid.i0, grid.i1)
    yield "noisy", state
    st = {k: state[k].copy() for k in state}
    st["sigma"][g.i0 + 1, 3] = -1.0
    st["e"][g.i0 + 4, g.nphi - 1] = -1e-3
    st["vr"][g.i0 + 5, 0] = np.nan
    st["vphi"][g.i0 + 6, g.nphi - 1] = np.nan        # a NaN w1 of the cell before it
    yield "unphysical", st
    st = {k: state[k].copy() for k in state}
    st["sigma"][g.i0 + 2, 5] = st["e"][g.i0 + 2, 5] = np.inf     # a NaN rate, not refused
    st["e"][g.i0 + 3, 7] = np.inf                                # an infinite rate
    yield "nan-and-inf", st
    st = {k: state[k].copy() for k in state}
    for k in ("vr", "vphi"):
        st[k][...] = 0.0
    st["sigma"][a], st["e"][a] = 1.0, 0.5
    yield "uniform", st
    st = {k: state[k].copy() for k in state}
    st["vphi"][g.i0 + 2] += 30.0         # a ring limited by advection
    yield "fast", st
    st = {k: state[k].copy() for k in state}
    # exact ties of two cells limited by different terms (sound at ja, advection at jb, an
    # expanding face, so no viscosity; every term a power of two, with dr = r dphi = 1 and
    # gamma = 2 below), in both orders (rings 1 and 3), and a ring (5) whose largest rate is
    # the seam's cell: its w1 is vphi[i, 0], so it compresses (viscous) where cell 0 expands
    a = slice(g.i0 + 1, g.i0 + 6)
    for k in ("vr", "vphi"):
        st[k][a] = 0.0
    st["vr"][g.i0 + 6] = 0.0             # the outer faces of ring 5
    st["e"][a], st["sigma"][a] = 0.0, 1.0
    for i, (ja, jb) in ((g.i0 + 1, (1, 5)), (g.i0 + 3, (5, 1))):
        st["e"][i, ja] = 1.0             # c_s^2 (1/dr^2 + 1/(r dphi)^2) = 2 * 1 * 2 = 4
        st["vr"][i, jb] = -2.0           # (2 / dr)^2 = 4, the cell expanding
    st["vphi"][g.i0 + 5, 0] = -3.0
    yield "ties-and-seam", st
    st = {k: state[k].copy() for k in state}
    st["e"][g.i0 + 1] = 0.0              # a cold ring at rest: no positive rate at all
    st["e"][g.i0 + 3] = -0.0
    for k in ("vr", "vphi"):
        st[k][g.i0 + 1:g.i0 + 5] = 0.0
    yield "cold", st


@pytest.mark.parametrize("threads", [1, 2])
def test_rate_2d_vectorised_is_the_branchy_loop(grid, state, threads):
    """The vectorised ring pass (ring_rate_2d) gives ring_rate's rows bit for bit: rate,
    dominant term (of the first cell with the maximum) and first bad cell, for each term
    switched on or off, on one thread and on two."""
    import numba
    if threads > numba.config.NUMBA_NUM_THREADS:
        pytest.skip("one numba thread here")
    g = grid
    vbar = np.linspace(-0.1, 0.1, g.n)
    seen, ties = set(), {}
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        for name, st in _rate_2d_cases(g, state):
            unit = name == "ties-and-seam"       # dr = r dphi = 1, gamma = 2
            dr_c = np.ones(g.n) if unit else g.dr_c.copy()
            r_c = np.full(g.n, 1.0 / g.dphi) if unit else g.r_c
            if name == "noisy":
                dr_c[g.i0 + 7] = np.nan          # a positive NaN: every rate of a ring NaN
            for use_adv in (True, False):
                for use_av in (True, False):
                    out = [(np.zeros(g.n), np.zeros(g.n, np.int64),
                            np.full(g.n, -1, np.int64)) for _ in range(2)]
                    args = (st["sigma"], st["e"], st["vr"], st["vphi"], vbar * (not unit),
                            dr_c, r_c, g.dphi, 2.0 if unit else 1.4, 2.0,
                            use_adv, use_av, g.i0, g.i1)
                    A.compute_rate_2d(*args, *out[0])
                    _rate_2d_branchy(*args, *out[1])
                    for x, y in zip(*out):
                        assert np.array_equal(x.view(np.int64), y.view(np.int64)), name
                    seen.update(out[0][1][g.active].tolist())
                    if name == "unphysical":
                        assert (out[0][2][g.active] >= 0).sum() == 4
                    if unit and use_adv:
                        ties[use_av] = out[0][1][g.i0 + 1:g.i0 + 6:2].tolist()
                    if name == "noisy":
                        assert out[0][0][g.i0 + 7] == 0.0     # all NaN: skipped, as before
    finally:
        numba.set_num_threads(before)
    assert seen == {0, 1, 2}       # every dominant term occurred somewhere
    # the first of the tied cells names the term (sound, then advection); the seam's cell,
    # through its wrapped neighbour, by its viscosity (without it, cell 0 ties it by
    # advection)
    assert ties[True] == [0, 1, 2] and ties[False] == [0, 1, 1]


def test_row_integrals(grid, state):
    """The history's volume integrals against NumPy."""
    from gridisc.kernels.diagnostics import row_integrals
    g = grid
    rows = np.zeros((4, g.n))
    om = 0.3
    row_integrals(state["sigma"], state["e"], state["vr"], state["vphi"], True, g.vol_c, g.dphi,
                  g.r_c, om, g.i0, g.i1, rows)
    a = g.active
    vol = (g.vol_c * g.dphi)[:, None]
    s, v = state["sigma"], state["vphi"]
    vr_c = 0.5 * (state["vr"] + np.roll(state["vr"], -1, axis=0))
    v_c = 0.5 * (v + np.roll(v, -1, axis=1))
    ref = [s * vol, state["e"] * vol, 0.5 * s * (vr_c ** 2 + v_c ** 2) * vol,
           0.5 * (s + np.roll(s, 1, axis=1)) * (v + om * g.r_c[:, None]) * g.r_c[:, None] * vol]
    for k in range(4):
        np.testing.assert_allclose(rows[k, a], ref[k][a].sum(axis=1), rtol=RTOL)


def test_integer_shifts(grid):
    g = grid
    rng = np.random.default_rng(3)
    vbar = rng.uniform(-3.0, 3.0, g.n)
    s_c, s_v = rng.uniform(0.5, 4.0, g.n), rng.uniform(0.5, 4.0, g.n)
    n_c, n_v = np.zeros(g.n, dtype=np.int64), np.zeros(g.n, dtype=np.int64)
    o_c, o_v = np.zeros(g.n), np.zeros(g.n)
    A.integer_shifts(vbar, s_c, s_v, g.i0, g.i1, n_c, o_c, n_v, o_v)
    a, f = slice(g.i0, g.i1), slice(g.i0 + 1, g.i1)
    ref_c = np.floor(vbar * s_c + 0.5).astype(np.int64)
    ref_v = np.floor(0.5 * (vbar[:-1] + vbar[1:]) * s_v[1:] + 0.5).astype(np.int64)
    np.testing.assert_array_equal(n_c[a], ref_c[a])          # integers: exact
    np.testing.assert_array_equal(o_c[a], -ref_c[a])
    np.testing.assert_array_equal(n_v[f], ref_v[g.i0:g.i1 - 1])
    np.testing.assert_array_equal(o_v[f], -ref_v[g.i0:g.i1 - 1])
    assert len(set(n_c[a])) > 3                               # a real spread of shifts
    # the residual shift is at most half a cell
    assert np.all(np.abs(vbar[a] * s_c[a] - n_c[a]) <= 0.5)


def test_indirect_sums(grid, state):
    g = grid
    rng = np.random.default_rng(4)
    nr, m = g.nr, g.nphi
    wx, wy = rng.normal(size=(nr, m)), rng.normal(size=(nr, m))
    ox, oy = np.zeros(g.n), np.zeros(g.n)
    A.indirect_sums(state["sigma"], wx, wy, g.i0, g.i1, ox, oy)
    sig = state["sigma"][g.active]
    # the same products summed in another order: a few ulps of the row sum
    np.testing.assert_allclose(ox[g.active], (sig * wx).sum(axis=1), rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(oy[g.active], (sig * wy).sum(axis=1), rtol=1e-13, atol=1e-14)


def test_rate_rows_matches_global_rate():
    """The per-ring rate kernel (used when an operator adds a row term) gives, per ring, the
    same per-cell formula as the global one: its maximum equals the global rate bit for bit."""
    from gridisc.kernels import radial as R
    g = Grid(20, 0.5, 1.5, nphi=3)
    rng = np.random.default_rng(5)
    n, m = g.n, g.nphi
    sig, e = rng.uniform(0.5, 2, (n, m)), rng.uniform(0.5, 2, (n, m))
    vr = rng.uniform(-1, 1, (n, m))
    rate, which, bad = R.compute_rate_radial(sig, e, vr, g.dr_c, 1.4, 2.0, True, True,
                                             g.i0, g.i1)
    rows, wh, badr = np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    R.compute_rate_radial_rows(sig, e, vr, g.dr_c, 1.4, 2.0, True, True, g.i0, g.i1, rows,
                               wh, badr)
    k = int(np.argmax(rows[g.active])) + g.i0
    assert rows[k] == rate and wh[k] == which and bad == -1 and badr[g.active].max() == -1
    # per ring: the same formula in NumPy
    cs2 = 1.4 * 0.4 * e / sig / g.dr_c[:, None] ** 2
    adv = (np.maximum(abs(vr[:-1]), abs(vr[1:])) / g.dr_c[:-1, None]) ** 2
    dv = vr[1:] - vr[:-1]
    av = np.where(dv < 0, 4 * 2.0 * dv / g.dr_c[:-1, None], 0.0) ** 2
    ref = np.sqrt((cs2[:-1] + adv + av).max(axis=1))
    np.testing.assert_allclose(rows[g.active], ref[g.active], rtol=1e-14)  # ulps
    sig[g.i0 + 4, 1] = -1.0
    R.compute_rate_radial_rows(sig, e, vr, g.dr_c, 1.4, 2.0, True, True, g.i0, g.i1, rows,
                               wh, badr)
    assert badr[g.i0 + 4] == 1
