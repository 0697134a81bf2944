"""Tests of the reference MUSCL-Hancock/HLLC solver: kernels vs NumPy, Riemann problems vs the
exact solver, invariances, conservation, cylindrical equilibrium and convergence, robustness."""

import numpy as np
import pytest

from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.reference import exact
from gridisc.reference import hllc_kernels as hk
from gridisc.reference.hllc import HLLCSolver

GAMMA = 1.4
# (left, right, x0, t_end): Sod (t = 0.2) and Toro's tests 1-5 of ch. 4 (Table 4.1, Figs 4.7-4.11).
RIEMANN = {
    "sod": ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.5, 0.2),
    "toro1": ((1.0, 0.0, 1.0), (0.125, 0.0, 0.1), 0.5, 0.25),
    "toro2": ((1.0, -2.0, 0.4), (1.0, 2.0, 0.4), 0.5, 0.15),
    "toro3": ((1.0, 0.0, 1000.0), (1.0, 0.0, 0.01), 0.5, 0.012),
    "toro4": ((1.0, 0.0, 0.01), (1.0, 0.0, 100.0), 0.5, 0.035),
    "toro5": ((5.99924, 19.5975, 460.894), (5.99242, -6.19633, 46.0950), 0.5, 0.035),
}


def _riemann_run(name, nr, limiter="mc", faces=None):
    left, right, x0, t_end = RIEMANN[name]
    faces = np.linspace(0.0, 1.0, nr + 1) if faces is None else faces
    x = 0.5 * (faces[1:] + faces[:-1])
    s = HLLCSolver(faces, gamma=GAMMA, limiter=limiter)
    s.set_state(*(np.where(x < x0, a, b) for a, b in zip(left, right)))
    s.advance(t_end)
    return s


def _keplerian(nr, bc, u=None, gm=1.0, faces=None):
    faces = np.linspace(0.5, 1.5, nr + 1) if faces is None else faces
    r = 0.5 * (faces[1:] + faces[:-1])
    s = HLLCSolver(faces, geometry="cylindrical", gamma=GAMMA, gm=gm, inner=bc, outer=bc)
    p0 = 0.05**2 / GAMMA
    s.set_state(np.ones(nr), np.zeros(nr) if u is None else u(r), np.full(nr, p0), np.sqrt(1.0 / r))
    return s, r, p0


# ---------------------------------------------------------------- NumPy references of the kernels
def np_limit(dm, dp, limiter):
    same = dm * dp > 0.0
    if limiter == "minmod":
        d = np.where(np.abs(dm) < np.abs(dp), dm, dp)
    elif limiter == "vanleer":
        d = 2.0 * dm * dp / np.where(same, dm + dp, 1.0)
    else:
        d = np.minimum(np.minimum(2 * np.abs(dm), 2 * np.abs(dp)), 0.5 * np.abs(dm + dp))
        d = np.sign(dm) * d
    return np.where(same, d, 0.0)


def np_hllc(wl, wr, g):
    """Toro's HLLC in the form F*_K = F_K + S_K (U*_K - U_K) with Einfeldt/Batten speeds."""
    def parts(w):
        r, u, p = w[0], w[1], w[2]
        e = p / (g - 1) + 0.5 * r * u * u
        cons = np.array([r, r * u, e])
        flux = np.array([r * u, r * u * u + p, (e + p) * u])
        return r, u, p, e, np.sqrt(g * p / r), cons, flux

    rl, ul, pl, el, al, UL, FL = parts(wl)
    rr, ur, pr, er, ar, UR, FR = parts(wr)
    ut = (np.sqrt(rl) * ul + np.sqrt(rr) * ur) / (np.sqrt(rl) + np.sqrt(rr))
    ht = (np.sqrt(rl) * (el + pl) / rl + np.sqrt(rr) * (er + pr) / rr) / (np.sqrt(rl) + np.sqrt(rr))
    at = np.sqrt((g - 1) * (ht - 0.5 * ut * ut))
    sl, sr = np.minimum(ul - al, ut - at), np.maximum(ur + ar, ut + at)
    ss = (pr - pl + rl * ul * (sl - ul) - rr * ur * (sr - ur)) / (rl * (sl - ul) - rr * (sr - ur))

    def star(r, u, p, e, s):
        energy = e / r + (ss - u) * (ss + p / (r * (s - u)))
        return r * (s - u) / (s - ss) * np.array([np.ones_like(r), ss, energy])

    fsl = FL + sl * (star(rl, ul, pl, el, sl) - UL)
    fsr = FR + sr * (star(rr, ur, pr, er, sr) - UR)
    f = np.where(sl >= 0, FL, np.where(ss >= 0, fsl, np.where(sr > 0, fsr, FR)))
    passive = f[0] * np.where(ss >= 0, wl[3:], wr[3:])
    return np.concatenate([f, passive]), sl, sr, ss


def test_limit_slope_matches_numpy():
    rng = np.random.default_rng(1)
    dm, dp = rng.normal(size=(2, 500))
    for name, code in (("minmod", hk.MINMOD), ("vanleer", hk.VANLEER), ("mc", hk.MC)):
        got = np.array([hk.limit_slope(a, b, code) for a, b in zip(dm, dp)])
        np.testing.assert_allclose(got, np_limit(dm, dp, name), rtol=1e-15, atol=0)  # same formula


def test_hllc_flux_matches_numpy_toro_form():
    rng = np.random.default_rng(2)
    n = 4000
    wl, wr = (np.array([rng.uniform(0.1, 10, n), rng.uniform(-4, 4, n), rng.uniform(0.1, 10, n),
                        rng.normal(size=n)]) for _ in range(2))
    flux = np.zeros((4, n))
    hk.compute_hllc_fluxes(wl, wr, GAMMA, 0, n, flux)
    ref, sl, sr, ss = np_hllc(wl, wr, GAMMA)
    # every branch of the flux is exercised by these random states
    assert (sl >= 0).any() and (sr <= 0).any()
    assert ((sl < 0) & (ss >= 0)).any() and ((ss < 0) & (sr > 0)).any()
    # the two algebraic forms agree to round-off, relative to the largest flux of each variable
    for k in range(4):
        np.testing.assert_allclose(flux[k], ref[k], rtol=1e-11, atol=1e-12 * np.abs(ref[k]).max())


def test_hllc_flux_is_exact_for_stationary_contact_and_wall():
    wl = np.array([[1.0, 0.3], [0.0, -0.7], [2.0, 1.5], [0.4, 0.2]])
    wr = np.array([[0.1, 0.3], [0.0, 0.7], [2.0, 1.5], [1.0, 0.2]])  # contact; mirror (wall) state
    flux = np.zeros((4, 2))
    hk.compute_hllc_fluxes(wl, wr, GAMMA, 0, 2, flux)
    assert np.all(flux[[0, 2, 3]] == 0.0)  # S* = 0 exactly: no mass, energy or passive flux
    assert flux[1, 0] == 2.0  # contact: the momentum flux is the pressure exactly


def np_reconstruct(w, dx, cm, cp, inv_r, grav, first, g, dt, limiter, i0, i1):
    c = slice(i0, i1)
    dm = (w[:, c] - w[:, i0 - 1:i1 - 1]) * cm[c]
    d = np_limit(dm, (w[:, i0 + 1:i1 + 1] - w[:, c]) * cp[c], limiter)
    rho, u, p, v = w[:, c]
    h = 0.5 * dt / dx[c]
    ir = inv_r[c]
    wh = w[:, c] - h * np.array([u * d[0] + rho * d[1], u * d[1] + d[2] / rho,
                                 u * d[2] + g * p * d[1], u * d[3]])
    wh += 0.5 * dt * np.array([-rho * u * ir, v * v * ir - grav[c], -g * p * u * ir, -u * v * ir])
    ok = (first[c] == 0) & (rho - 0.5 * abs(d[0]) > 0) & (p - 0.5 * abs(d[2]) > 0)
    ok &= (wh[0] - 0.5 * abs(d[0]) > 0) & (wh[2] - 0.5 * abs(d[2]) > 0)
    d = np.where(ok, d, 0.0)
    wh = np.where(ok, wh, w[:, c])
    return wh - 0.5 * d, wh + 0.5 * d, wh, int((~ok).sum())


@pytest.mark.parametrize("cyl", [0, 1])
@pytest.mark.parametrize("limiter", ["minmod", "vanleer", "mc"])
def test_reconstruct_predict_matches_numpy(cyl, limiter):
    rng = np.random.default_rng(3 + cyl)
    n, i0, i1, nv = 40, 2, 38, 4
    w = np.array([rng.uniform(0.05, 1, n), rng.normal(size=n), rng.uniform(0.05, 1, n),
                  rng.normal(size=n) * cyl])
    faces = np.cumsum(rng.uniform(0.5, 1.5, n + 1)) + 1.0
    xc = 0.5 * (faces[1:] + faces[:-1])
    dx = np.diff(faces)
    cm, cp = np.ones(n), np.ones(n)
    cm[1:] = dx[1:] / np.diff(xc)
    cp[:-1] = dx[:-1] / np.diff(xc)
    # planar: no curvature (inv_r = grav = 0)
    inv_r, grav = (1.0 / xc, 0.7 / xc**2) if cyl else (np.zeros(n), np.zeros(n))
    first = np.zeros(n, dtype=np.int8)
    first[[5, 20]] = 1  # forced first order (the a-posteriori fallback)
    w[1, 9:13] = [-3.0, -1.0, 1.0, 3.0]  # a strong expansion: the predicted pressure goes negative
    wl, wr, wh = np.zeros((nv, n + 1)), np.zeros((nv, n + 1)), np.zeros((nv, n))
    dt = 1.0  # large enough for some predicted face states to go non-positive
    code = {"minmod": hk.MINMOD, "vanleer": hk.VANLEER, "mc": hk.MC}[limiter]
    slopes = np.zeros((nv, n))
    n_first = hk.reconstruct_predict(w, dx, cm, cp, inv_r, grav, first, GAMMA, dt, code, i0, i1,
                                     slopes, wl, wr, wh)
    left_face, right_face, centre, n_ref = np_reconstruct(w, dx, cm, cp, inv_r, grav, first, GAMMA,
                                                          dt, limiter, i0, i1)
    assert n_first == n_ref and n_first > first[i0:i1].sum()  # some cells fail the positivity check
    # same formula, evaluated in another order: round-off
    np.testing.assert_allclose(wr[:, i0:i1], left_face, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(wl[:, i0 + 1:i1 + 1], right_face, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(wh[:, i0:i1], centre, rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("cyl", [0, 1])
def test_update_conserved_matches_numpy(cyl):
    rng = np.random.default_rng(5)
    n, i0, i1, nv, dt = 30, 2, 28, 4, 0.001
    u_old = np.array([rng.uniform(0.5, 1, n), rng.uniform(-1, 1, n), rng.uniform(5, 6, n),
                      rng.normal(size=n)])
    flux = rng.normal(size=(nv, n + 1))
    wh = np.array([rng.uniform(0.5, 1, n), rng.normal(size=n), rng.uniform(0.5, 1, n),
                   rng.normal(size=n)])
    r_f = np.linspace(1.0, 2.0, n + 1)
    r_c = 0.5 * (r_f[1:] + r_f[:-1])
    area, area_l = (r_f, r_f**2) if cyl else (np.ones(n + 1), np.zeros(n + 1))
    vol = 0.5 * np.diff(r_f**2) if cyl else np.diff(r_f)
    inv_r, grav = (1.0 / r_c, 0.9 / r_c**2) if cyl else (np.zeros(n), np.zeros(n))
    u_new, w_new, bad = np.zeros((nv, n)), np.zeros((nv, n)), np.ones(n, dtype=np.int8)
    u_old[2, 7] = -1.0  # a cell that must be flagged bad (negative energy -> negative pressure)
    n_bad = hk.update_conserved(u_old, flux, wh, area, area_l, 1.0 / vol, inv_r, grav, GAMMA, dt,
                                cyl, i0, i1, u_new, w_new, bad)
    c = slice(i0, i1)
    div = (area[1:] * flux[:, 1:] - area[:-1] * flux[:, :-1])[:, c]
    ref = u_old[:, c] - dt / vol[c] * div
    ref[3] = u_old[3, c] - dt / vol[c] * (area_l[1:] * flux[3, 1:] - area_l[:-1] * flux[3, :-1])[c]
    if cyl:
        acc = wh[3, c] ** 2 / r_c[c] - grav[c]
        ref[1] += dt * wh[2, c] * np.diff(area)[c] / vol[c] + dt * wh[0, c] * acc
        ref[2] += dt * wh[0, c] * wh[1, c] * acc
    # the two forms differ by round-off
    np.testing.assert_allclose(u_new[:, c], ref, rtol=1e-12, atol=1e-13)
    vel = ref[1] / ref[0]
    pres = (GAMMA - 1) * (ref[2] - 0.5 * ref[1] * vel)
    np.testing.assert_allclose(w_new[:3, c], [ref[0], vel, pres], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(w_new[3, c], ref[3] * inv_r[c] / ref[0], rtol=1e-12)
    assert n_bad == 1 and bad[7] == 1 and bad[c].sum() == 1


@pytest.mark.parametrize("bc_in, bc_out", [("reflecting", "outflow"), ("open", "fixed"),
                                           ("fixed", "open"), ("outflow", "reflecting")])
def test_fill_ghosts_and_boundary_faces_match_numpy(bc_in, bc_out):
    rng = np.random.default_rng(6)
    ng, nr, nv = 2, 6, 4
    n, i0, i1 = nr + 2 * ng, ng, ng + nr
    w = rng.uniform(0.5, 1, (nv, n))
    w[1] = rng.normal(size=n)
    g_in, g_out = rng.uniform(0.5, 1, (nv, ng)), rng.uniform(0.5, 1, (nv, ng))
    codes = {"outflow": hk.OUTFLOW, "reflecting": hk.REFLECTING, "open": hk.OPEN, "fixed": hk.FIXED}
    hk.fill_ghosts(g_in, g_out, codes[bc_in], codes[bc_out], ng, i0, i1, w)
    act = w[:, i0:i1]

    def ghost(bc, fixed, edge_cells, sign_clip):
        if bc == "reflecting":
            g = edge_cells.copy()
            g[1] *= -1
        elif bc == "fixed":
            g = fixed
        else:
            g = np.repeat(edge_cells[:, :1], ng, axis=1)
            if bc == "open":
                g[1] = sign_clip(g[1], 0.0)
        return g

    # ghosts ordered outwards from the boundary
    inner = ghost(bc_in, g_in[:, ::-1], act[:, :ng], np.minimum)
    outer = ghost(bc_out, g_out, act[:, ::-1][:, :ng], np.maximum)
    np.testing.assert_array_equal(w[:, i0 - 1::-1][:, :ng], inner)
    np.testing.assert_array_equal(w[:, i1:], outer)
    wl, wr = rng.normal(size=(2, nv, n + 1))
    interior_in, interior_out = wr[:, i0].copy(), wl[:, i1].copy()  # active side of the faces
    hk.fill_boundary_faces(w, codes[bc_in], codes[bc_out], i0, i1, wl, wr)
    for bc, got, interior, ghost_cell, inflow in (
        (bc_in, wl[:, i0], interior_in, w[:, i0 - 1], interior_in[1] > 0),
        (bc_out, wr[:, i1], interior_out, w[:, i1], interior_out[1] < 0),
    ):
        expect = ghost_cell if bc == "fixed" else interior.copy()
        if bc == "reflecting" or (bc == "open" and inflow):
            expect[1] = -expect[1]
        np.testing.assert_array_equal(got, expect)


def test_min_crossing_time_and_boundary_flux_sums_match_numpy():
    rng = np.random.default_rng(7)
    w = rng.uniform(0.5, 2, (4, 12))
    w[1] = rng.normal(size=12)
    dx = rng.uniform(0.1, 1, 12)
    ref = np.min(dx[2:10] / (np.abs(w[1, 2:10]) + np.sqrt(GAMMA * w[2, 2:10] / w[0, 2:10])))
    # same formula: identical up to the last bit
    assert hk.min_crossing_time(w, dx, GAMMA, 2, 10) == pytest.approx(ref, rel=1e-15)
    flux, area = rng.normal(size=(4, 13)), rng.uniform(1, 2, 13)
    bsum = np.zeros((2, 4))
    hk.add_boundary_fluxes(flux, area, area**2, 0.1, 2, 10, bsum)
    expect = 0.1 * np.array([flux[:, 2] * area[2], flux[:, 10] * area[10]])
    expect[:, 3] *= np.array([area[2], area[10]])  # angular momentum: area_l = area * r_f
    np.testing.assert_allclose(bsum, expect, rtol=1e-15)  # same products


# ---------------------------------------------------------------- Riemann problems vs exact
@pytest.mark.parametrize("name", list(RIEMANN))
def test_l1_density_error_falls_with_resolution(name):
    left, right, x0, t_end = RIEMANN[name]
    errors = []
    for nr in (100, 200, 400, 800):
        s = _riemann_run(name, nr)
        rho_exact, _, _ = exact.cell_averages(s.x_faces, t_end, x0, left, right, GAMMA)
        w = s.primitives()
        assert np.all(w["p"] > 0) and np.all(np.isfinite(w["rho"]))
        errors.append(np.sum(np.abs(w["rho"] - rho_exact) * np.diff(s.x_faces)))
    ratios = np.array(errors[1:]) / np.array(errors[:-1])
    # discontinuities converge at order <= 1 (contacts ~ 1/2-2/3 with limiters; test 2's
    # near-vacuum centre slowest, measured ratio 0.80 at 400->800), so ask for a clear fall only
    assert np.all(ratios < 0.9), (errors, ratios)
    if name == "sod":
        # baseline of this scheme (measured 3.9e-3 at nr = 100); catches a degraded flux/limiter
        assert errors[0] < 4.5e-3


def test_stationary_contact_stays_exactly_sharp():
    nr = 100
    faces = np.linspace(0.0, 1.0, nr + 1)
    x = 0.5 * (faces[1:] + faces[:-1])
    rho0 = np.where(x < 0.5, 1.0, 0.1)
    s = HLLCSolver(faces, gamma=GAMMA)
    s.set_state(rho0, np.zeros(nr), np.ones(nr))
    for _ in range(200):
        s.step(s.max_dt())
    w = s.primitives()
    # bit for bit: S* = 0 makes the mass flux 0 exactly
    np.testing.assert_array_equal(w["rho"], rho0)
    np.testing.assert_array_equal(w["u"], 0.0)
    np.testing.assert_allclose(w["p"], 1.0, rtol=4e-16)  # one E -> p conversion, 1 ulp


def test_mirrored_problem_gives_mirrored_solution():
    nr, t_end = 200, 0.2
    left, right, x0 = (1.0, 0.75, 1.0), (0.125, -0.3, 0.1), 0.3
    faces = np.linspace(0.0, 1.0, nr + 1)
    mirror_faces = 1.0 - faces[::-1]
    runs = []
    setups = ((faces, (left, right), x0, 1.0), (mirror_faces, (right, left), 1.0 - x0, -1.0))
    for f, (a, b), xs, sign in setups:
        x = 0.5 * (f[1:] + f[:-1])
        s = HLLCSolver(f, gamma=GAMMA)
        rho, u, p = (np.where(x < xs, qa, qb) for qa, qb in zip(a, b))
        s.set_state(rho, sign * u, p)
        s.advance(t_end)
        runs.append(s.primitives())
    a, b = runs
    # round-off only: the mirrored grid and flux evaluation order differ in the last bits
    np.testing.assert_allclose(b["rho"][::-1], a["rho"], rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(-b["u"][::-1], a["u"], rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(b["p"][::-1], a["p"], rtol=1e-11, atol=1e-13)


def test_planar_conservation_with_reflecting_walls():
    nr = 100
    faces = np.linspace(0.0, 1.0, nr + 1)
    x = 0.5 * (faces[1:] + faces[:-1])
    s = HLLCSolver(faces, gamma=GAMMA, inner="reflecting", outer="reflecting")
    s.set_state(np.where(x < 0.4, 1.0, 0.125), 0.3 * np.sin(7 * x), np.where(x < 0.4, 1.0, 0.1))
    t0 = s.conserved_totals()
    s.advance(0.8)  # waves reflect off both walls several times
    t1, bf = s.conserved_totals(), s.boundary_fluxes()
    assert bf["mass"] == (0.0, 0.0) and bf["energy"] == (0.0, 0.0)  # wall fluxes are exactly zero
    # mass and energy: round-off of sums over 100 cells and ~300 steps
    assert t1["mass"] == pytest.approx(t0["mass"], rel=1e-13)
    assert t1["energy"] == pytest.approx(t0["energy"], rel=1e-13)
    # momentum changes only by the wall pressure impulse: inner - outer, to round-off of the sums
    impulse = bf["momentum"][0] - bf["momentum"][1]
    change = t1["momentum"] - t0["momentum"]
    assert change == pytest.approx(impulse, abs=1e-13 * abs(bf["momentum"][0]))


def test_cylindrical_mass_and_angular_momentum_with_reflecting_walls():
    s, r, p0 = _keplerian(100, "reflecting", u=lambda r: 0.02 * np.sin(9 * r))
    s.set_state(np.where(r < 1.0, 1.0, 0.3), 0.02 * np.sin(9 * r), np.where(r < 1.0, p0, 0.2 * p0),
                np.sqrt(1.0 / r))
    t0 = s.conserved_totals()
    for _ in range(300):
        s.step(s.max_dt())
    t1 = s.conserved_totals()
    assert s.primitives()["u"].std() > 1e-3  # a real flow, not a rest state
    # round-off of sums over 100 cells and 300 steps
    assert t1["mass"] == pytest.approx(t0["mass"], rel=1e-13)
    assert t1["angular_momentum"] == pytest.approx(t0["angular_momentum"], rel=1e-13)


# ---------------------------------------------------------------- cylindrical disc
@pytest.mark.parametrize("bc, steps, tol", [
    ("reflecting", 3000, 1e-13),  # forcing of 1 ulp of GM/r^2 per step, bounded by the restoring
    ("fixed", 3000, 1e-13),       # epicyclic/pressure response: measured 5e-15 (reflecting)
    ("open", 3000, 1e-13),
    ("outflow", 1000, 1e-11),     # an outflow edge lets round-off mass drain, growing ~linearly
])
def test_keplerian_disc_stays_in_equilibrium(bc, steps, tol):
    s, r, p0 = _keplerian(100, bc)
    for _ in range(steps):
        s.step(s.max_dt())
    w = s.primitives()
    assert s.time > 50.0  # many orbits
    assert np.abs(w["u"]).max() < tol
    assert np.abs(w["rho"] - 1.0).max() < 1e3 * tol  # the density responds to u over ~ t/dx
    np.testing.assert_allclose(w["vphi"], np.sqrt(1.0 / r), rtol=1e3 * tol)


def test_keplerian_disc_on_log_grid_with_walls():
    faces = np.geomspace(0.5, 1.5, 129)
    s, r, p0 = _keplerian(128, "reflecting", faces=faces)
    for _ in range(2000):
        s.step(s.max_dt())
    assert np.abs(s.primitives()["u"]).max() < 1e-13  # same round-off bound as the uniform grid


def test_smooth_pulse_entropy_error_second_order():
    errors = []
    k0 = 0.05**2 / GAMMA
    for nr in (100, 200, 400):
        s, r, p0 = _keplerian(nr, "outflow", u=lambda r: 0.01 * np.exp(-((r - 1.0) ** 2) / 0.001))
        s.advance(2.2)
        w = s.primitives()
        errors.append(np.abs(w["p"] / w["rho"] ** GAMMA - k0).max() / k0)
    order = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # measured orders 2.19, 2.09 (MC limiter); > 1.5 = second order with limiter clipping at extrema
    assert np.all(order > 1.5), (errors, order)


# ---------------------------------------------------------------- robustness and boundaries
@pytest.mark.parametrize("name", ["toro2", "toro3"])
@pytest.mark.parametrize("limiter", ["minmod", "vanleer", "mc"])
def test_hard_riemann_problems_stay_positive(name, limiter):
    s = _riemann_run(name, 200, limiter)
    w = s.primitives()
    assert all(np.all(np.isfinite(q)) for q in w.values())
    assert np.all(w["p"] > 0.0) and np.all(w["rho"] > 0.0)


def test_positivity_fallback_counts_and_recovers():
    nr = 100
    faces = np.linspace(0.0, 1.0, nr + 1)
    x = 0.5 * (faces[1:] + faces[:-1])
    # cold colliding streams (Noh-like, Mach 1e3): the Hancock predictor goes non-positive
    s = HLLCSolver(faces, gamma=GAMMA, cfl=0.5)
    s.set_state(np.ones(nr), np.where(x < 0.5, 1.0, -1.0), np.full(nr, 1e-6))
    s.advance(0.2)
    assert s.n_fallback > 0 and np.all(s.primitives()["p"] > 0)
    # the public step refuses a dt past Courant number 1, leaving the state as it was
    s = HLLCSolver(faces, gamma=GAMMA, cfl=0.5)
    s.set_state(np.ones(nr), np.where(x < 0.5, 1.0, -1.0), np.full(nr, 1e-6))
    before = s.primitives()["p"].copy()
    with pytest.raises(ConfigError, match="stability bound"):
        s.step(2.01 * s.max_dt())
    assert s.nsteps == 0 and np.array_equal(s.primitives()["p"], before)
    s.step(2.0 * s.max_dt())             # Courant number 1 itself is allowed
    # the fallback itself, driven past that bound through the unchecked step: at twice the
    # CFL limit the a-posteriori check redoes cells at first order and recovers...
    s = HLLCSolver(faces, gamma=GAMMA, cfl=1.0)
    s.set_state(np.ones(nr), np.where(x < 0.5, 1.0, -1.0), np.full(nr, 1e-6))
    for _ in range(5):
        s._step(2.0 * s.max_dt())
    assert np.all(s.primitives()["p"] > 0)
    # ...and three times the limit fails loudly instead of returning NaN or negative pressure
    with pytest.raises(PhysicalStateError, match="non-positive"):
        for _ in range(5):
            s._step(3.0 * s.max_dt())


def test_open_boundary_lets_nothing_in_outflow_does():
    nr = 50
    faces = np.linspace(0.0, 1.0, nr + 1)
    for inner in ("open", "outflow"):
        s = HLLCSolver(faces, gamma=GAMMA, inner=inner, outer="open")
        s.set_state(np.ones(nr), np.full(nr, 0.5), np.ones(nr))  # flowing in at x_in, out at x_out
        into = []
        for _ in range(60):
            before = s.boundary_fluxes()["mass"][0]
            s.step(s.max_dt())
            into.append(s.boundary_fluxes()["mass"][0] - before)  # mass entering at x_in this step
        into = np.array(into)
        assert s.boundary_fluxes()["mass"][1] > 0.0  # the open outer boundary lets the flow out
        if inner == "open":
            assert np.all(into <= 0.0) and np.any(into == 0.0)  # wall while it would flow in
        else:
            assert np.all(into > 0.0)  # zero-gradient outflow boundary feeds the inflow


def test_fixed_boundary_feeds_its_ghost_state():
    nr = 100
    faces = np.linspace(0.0, 1.0, nr + 1)
    s = HLLCSolver(faces, gamma=GAMMA, inner="fixed", outer="outflow")
    s.set_state(np.ones(nr), np.full(nr, 2.0), np.ones(nr), inner_ghost=(2.0, 2.0, 1.0))
    s.advance(0.25)  # supersonic inflow (c = 0.84 < 2): a contact at x = 0.5 behind which rho = 2
    rho = s.primitives()["rho"]
    # upwind flux = ghost flux; 1e-12: round-off plus the contact's tail, 20 cells away
    np.testing.assert_allclose(rho[s.x_c < 0.3], 2.0, rtol=1e-12)
    np.testing.assert_allclose(rho[s.x_c > 0.7], 1.0, rtol=1e-12)
    assert s.time == 0.25  # advance lands on t_end exactly


@pytest.mark.parametrize("kwargs, words", [
    (dict(geometry="spherical"), "geometry"),
    (dict(limiter="superbee"), "limiter"),
    (dict(inner="periodic"), "inner boundary"),
    (dict(outer="wall"), "outer boundary"),
    (dict(gamma=1.0), "gamma"),
    (dict(gamma=0.5), "gamma"),
    (dict(cfl=1.5), "cfl"),
    (dict(gm=1.0), "cylindrical"),
    (dict(ng=0), "ng"),
])
def test_bad_construction_raises_config_error(kwargs, words):
    args = dict(gamma=GAMMA) | kwargs
    with pytest.raises(ConfigError, match=words):
        HLLCSolver(np.linspace(0, 1, 11), **args)


def test_bad_faces_and_states_raise_config_error():
    with pytest.raises(ConfigError, match="increasing"):
        HLLCSolver([0.0, 0.2, 0.1, 0.3], gamma=GAMMA)
    with pytest.raises(ConfigError, match=">= 0"):
        HLLCSolver([-0.1, 0.2, 0.3], gamma=GAMMA, geometry="cylindrical")
    s = HLLCSolver(np.linspace(0, 1, 5), gamma=GAMMA)
    with pytest.raises(ConfigError, match="rho must be > 0"):
        s.set_state([1, -1, 1, 1], np.zeros(4), np.ones(4))
    with pytest.raises(ConfigError, match="p must be > 0"):
        s.set_state(np.ones(4), np.zeros(4), [1, 1, -0.1, 1])
    with pytest.raises(ConfigError, match="shape"):
        s.set_state(np.ones(3), np.zeros(3), np.ones(3))
    with pytest.raises(ConfigError, match="only used in cylindrical"):
        s.set_state(np.ones(4), np.zeros(4), np.ones(4), vphi=np.ones(4))
    with pytest.raises(ConfigError, match="fixed"):
        s.set_state(np.ones(4), np.zeros(4), np.ones(4), inner_ghost=(1.0, 0.0, 1.0))
    with pytest.raises(ConfigError, match="set_state"):
        HLLCSolver(np.linspace(0, 1, 5), gamma=GAMMA).step(0.1)
    c = HLLCSolver(np.linspace(0.5, 1, 5), gamma=GAMMA, geometry="cylindrical")
    with pytest.raises(ConfigError, match="needs vphi"):
        c.set_state(np.ones(4), np.zeros(4), np.ones(4))


def test_restart_from_raw_state_continues_bit_for_bit():
    s, r, p0 = _keplerian(64, "fixed", u=lambda r: 0.01 * np.exp(-((r - 1.0) ** 2) / 0.001))
    for _ in range(20):
        s.step(s.max_dt())
    saved = s.raw_state()
    for _ in range(20):
        s.step(s.max_dt())
    t = HLLCSolver(s.x_faces, geometry="cylindrical", gamma=GAMMA, gm=1.0, inner="fixed",
                   outer="fixed")
    t.set_raw_state(saved)
    for _ in range(20):
        t.step(t.max_dt())
    for k, v in s.primitives().items():
        np.testing.assert_array_equal(t.primitives()[k], v)  # bit for bit: same operations
    assert t.time == s.time and t.nsteps == s.nsteps and t.boundary_fluxes() == s.boundary_fluxes()
    with pytest.raises(ConfigError, match="shape"):
        other = HLLCSolver(np.linspace(0.5, 1.5, 33), geometry="cylindrical", gamma=GAMMA)
        other.set_raw_state(saved)
