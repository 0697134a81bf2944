"""The 1D fast path's kernels (gridisc/kernels/line.py) against the radial kernels at nphi = 1,
bit for bit (the radial kernels are checked against NumPy in test_kernels.py), and its
boundary pass against RadialBoundaries for every kind and centring."""
import numpy as np
import pytest

from gridisc.kernels import line as L
from gridisc.kernels import radial as K
from gridisc.mesh.boundaries import KINDS, RadialBoundaries
from gridisc.mesh.grid import Grid

GRIDS = [Grid(16, 0.5, 1.5), Grid(23, 0.4, 2.0, spacing="log"),
         Grid(16, 0.0, 1.0, geometry="planar"), Grid(4, 1.0, 1.5)]


def state(g, seed=1, nan_at=None):
    """A random (n, 1) state with velocities of both signs (so both upwind sides and both
    branches of the viscosity and the limiters are taken)."""
    rng = np.random.default_rng(seed)
    sh = (g.n, 1)
    s = {"sigma": rng.uniform(0.5, 2.0, sh), "e": rng.uniform(0.5, 2.0, sh),
         "vr": rng.uniform(-0.3, 0.3, sh), "vphi": rng.uniform(0.5, 1.5, sh),
         "gr": rng.uniform(-1.0, 0.0, sh)}
    return s


def same(a, b):
    """Bitwise equality, NaN included (and the sign of zero)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


def col(a):
    return a.reshape(-1)


@pytest.mark.parametrize("g", GRIDS)
def test_forces_line_is_the_radial_kernel(g):
    from gridisc.physics.forces import curvature_coefficients
    c_m, c_p = curvature_coefficients(g)
    for curvature, gravity in ((True, True), (False, True), (True, False), (False, False)):
        s = state(g)
        a, b = s["vr"].copy(), s["vr"].copy()
        args = (g.r_c, c_m, c_p, 1 / g.dr_f, 0.4, 0.3, curvature, gravity, 0.01, g.i0, g.i1)
        K.apply_forces_radial(s["sigma"], s["e"], s["vphi"], s["gr"], *args, a)
        L.apply_forces_line(*(col(s[k]) for k in ("sigma", "e", "vphi", "gr")), *args, col(b))
        assert same(a, b) and not same(a, s["vr"])


@pytest.mark.parametrize("g", GRIDS)
def test_vnr_line_is_the_radial_kernel(g):
    s = state(g)
    args = (s["sigma"], 2.0, g.dr_c, 1 / g.dr_f, 0.01, g.i0, g.i1)
    vr, e = s["vr"].copy(), s["e"].copy()
    K.apply_vnr_radial(*args, vr, e, np.zeros_like(e), False, np.zeros((0, 0)))
    vr2, e2 = s["vr"].copy(), s["e"].copy()
    q = np.full(g.n, np.nan)          # scratch: a read of an unwritten entry would show
    L.apply_vnr_line(col(s["sigma"]), *args[1:], col(vr2), col(e2), q)
    assert same(vr, vr2) and same(e, e2)
    assert not same(vr2, s["vr"]) and not same(e2, s["e"])       # it did something


@pytest.mark.parametrize("g", GRIDS)
def test_compression_work_line_is_the_radial_kernel(g):
    s = state(g)
    e, e2 = s["e"].copy(), s["e"].copy()
    # f = fac div v up to ~0.4, so that a last-bit change of f shows in e (at f ~ 1e-3 the
    # factor (1 - f)/(1 + f) rounds most such changes away)
    K.apply_compression_work_radial(s["vr"], g.area_f, g.vol_c, 0.05, g.i0, g.i1, e)
    L.apply_compression_work_line(col(s["vr"]), g.area_f, g.vol_c, 0.05, g.i0, g.i1, col(e2))
    assert same(e, e2) and not same(e, s["e"])


def line_geo(g):
    from gridisc.engine.line_step import line_geometry
    return line_geometry(g)


@pytest.mark.parametrize("g", GRIDS)
@pytest.mark.parametrize("has_vphi", [True, False])
@pytest.mark.parametrize("omega", [0.0, 0.3])
def test_transport_line_is_the_radial_kernel(g, has_vphi, omega):
    s = state(g, seed=3)
    args = (g.r_c, g.r_f, 1 / g.dr_c, 1 / g.dr_f, g.area_f, g.vol_c, g.vol_f, has_vphi, omega,
            0.02, g.i0, g.i1)
    a = {k: s[k].copy() for k in ("sigma", "e", "vphi", "vr")}
    scr = [np.zeros((g.n, 1)) for _ in range(7)]
    K.transport_radial(*args, a["sigma"], a["e"], a["vphi"], a["vr"], *scr)
    b = {k: s[k].copy() for k in ("sigma", "e", "vphi", "vr")}
    geo = line_geo(g)
    work = np.full((L.WORK_ROWS, g.n + 1), np.nan)
    acc = np.array([0.5, -0.25, 0.125, 2.0])
    L.transport_line(*(geo[r] for r in (L.G_R_C, L.G_R_F, L.G_INV_DR_C, L.G_INV_DR_F,
                                        L.G_AREA_F, L.G_VOL_C, L.G_VOL_F, L.G_XL, L.G_XR,
                                        L.G_YL, L.G_YR, L.G_INV_VOL_C)),
                     has_vphi, omega, g.dphi, 0.02, g.i0, g.i1,
                     *(col(b[k]) for k in ("sigma", "e", "vphi", "vr")), work, acc)
    for k in a:
        assert same(a[k], b[k]), k
    assert not same(a["sigma"], s["sigma"])
    # the boundary fluxes as transport_r accumulates them from the generic kernel's rows
    fm, fl = scr[1][:, 0], scr[3][:, 0]
    want = [0.5 - float(np.sum(fm[g.i0:g.i0 + 1])) * g.dphi,
            -0.25 + float(np.sum(fm[g.i1:g.i1 + 1])) * g.dphi,
            0.125 - (float(np.sum(fl[g.i0:g.i0 + 1])) * g.dphi if has_vphi else 0.0),
            2.0 + (float(np.sum(fl[g.i1:g.i1 + 1])) * g.dphi if has_vphi else 0.0)]
    assert same(acc, want)


@pytest.mark.parametrize("g", GRIDS)
@pytest.mark.parametrize("use_adv, use_av", [(True, True), (False, True), (True, False),
                                             (False, False)])
def test_rate_line_is_the_radial_kernel(g, use_adv, use_av):
    gamma, q2 = 1.4, 1.41 ** 2
    tot = np.zeros(g.n)

    def both(t):
        want = K.compute_rate_radial(t["sigma"], t["e"], t["vr"], g.dr_c, gamma, q2, use_adv,
                                     use_av, g.i0, g.i1)
        got = L.compute_rate_line(t["sigma"], t["e"], t["vr"], 1.0 / g.dr_c, gamma, q2,
                                  use_adv, use_av, g.i0, g.i1, tot)
        assert got[1:] == want[1:] and same(got[0], want[0])
        return got
    s = state(g, seed=5)
    s["vr"][g.i0 + 2] = 0.0            # a cell with dv = 0
    s["vr"][g.i0 + 3] = 0.0
    both(s)
    # make a viscous cell, a uniform fast flow and a hot cell dominate in turn (and a tie of
    # two cells)
    seen = set()
    for key, value, cells in (("vr", -3.0, [1]), ("vr", 9.0, range(2, g.nr + 1)),
                              ("e", 500.0, [3]), ("e", 500.0, [1, 3])):
        t = {f: v.copy() for f, v in s.items()}
        for c in cells:
            t[key][g.i0 + c] = value
        seen.add(both(t)[1])
    if use_adv and use_av:
        assert seen == {0, 1, 2}      # every limiter was the answer once
    # the maximum's other paths: a NaN rate in a cell that passes the check (sigma = e = inf,
    # skipped by both), an infinite rate, and a cold state at rest (no positive rate)
    t = {f: v.copy() for f, v in s.items()}
    t["sigma"][g.i0 + 3] = t["e"][g.i0 + 3] = np.inf
    assert np.isfinite(both(t)[0])
    t["e"][g.i0 + 1] = np.inf
    assert both(t)[0] == np.inf
    t = {f: v.copy() for f, v in s.items()}
    t["e"][g.i0 + 1] = np.inf           # infinite, and no NaN: the bits' maximum
    assert both(t)[0] == np.inf
    t = {f: v.copy() for f, v in s.items()}
    t["e"][...] = 0.0
    t["vr"][...] = 0.0
    assert both(t)[:2] == (0.0, 0)
    # a positive NaN rate (from a NaN dr: the ones arithmetic makes here have the sign bit
    # set, and the bits' maximum would drop them anyway): skipped, by the float loop
    dr = g.dr_c.copy()
    dr[g.i0 + 2] = np.nan
    want = K.compute_rate_radial(s["sigma"], s["e"], s["vr"], dr, gamma, q2, use_adv, use_av,
                                 g.i0, g.i1)
    got = L.compute_rate_line(s["sigma"], s["e"], s["vr"], 1.0 / dr, gamma, q2, use_adv,
                              use_av, g.i0, g.i1, tot)
    assert got[1:] == want[1:] and same(got[0], want[0]) and np.isfinite(got[0])
    # unphysical cells: the first of two is named, as by the generic kernel
    for key, value in (("sigma", -1.0), ("sigma", 0.0), ("e", -1e-300), ("vr", np.nan),
                       ("sigma", np.nan)):
        t = {f: v.copy() for f, v in s.items()}
        t[key][g.i1 - 1] = value
        # (a NaN on face i1 - 1 makes cell i1 - 2, whose outer face it is, the first bad one)
        assert both(t)[2] == g.i1 - (2 if key == "vr" else 1)
        t["e"][g.i0 + 1] = -1.0
        assert both(t)[2] == g.i0 + 1


def test_kind_codes_are_the_boundary_kinds():
    assert (L.REFLECTING, L.OUTFLOW, L.OPEN, L.FIXED) == tuple(KINDS.index(k) for k in
                                                            ("reflecting", "outflow", "open",
                                                             "fixed"))


# the 1D kinds: shearing pairs the two x sides of a 2D sheet, and no line runs it
LINE_KINDS = tuple(k for k in KINDS if k != "shearing")


@pytest.mark.parametrize("inner", LINE_KINDS)
@pytest.mark.parametrize("outer", LINE_KINDS)
def test_boundaries_line_is_radial_boundaries(inner, outer):
    """Every pair of kinds, on cell and face fields, even and odd, with signed zeros and NaN
    next to the edges (numpy's minimum/maximum keep a NaN and turn -0 into +0: so must the
    kernel)."""
    g = Grid(8, 0.5, 1.5)
    rng = np.random.default_rng(7)
    names = ["sigma", "e", "vr", "vphi"]
    centring = {"sigma": "cell", "e": "cell", "vr": "face", "vphi": "cell"}
    parity = {"sigma": 1, "e": 1, "vr": -1, "vphi": 1}
    bc = RadialBoundaries(g, inner, outer, centring, parity)
    f0 = {k: rng.normal(size=(g.n, 1)) for k in names}
    bc.hold(f0)                                      # the fixed sides hold these
    codes, held = bc.line_codes(names)
    for edge in ((-0.0, -0.0), (0.0, 0.0), (np.nan, np.nan), (0.3, -0.3), (-0.3, 0.3)):
        a = {k: rng.normal(size=(g.n, 1)) for k in names}
        a["vr"][g.i0 + 1], a["vr"][g.i1 - 1] = edge
        b = {k: v.copy() for k, v in a.items()}
        bc.apply(a)
        L.apply_boundaries_fields(*(col(b[k]) for k in names), codes, held, g.ng, g.i0, g.i1)
        for k in names:
            assert same(a[k], b[k]), (k, edge)
    # a later hold() refills the held values the line pass uses
    f1 = {k: v + 1.0 for k, v in f0.items()}
    bc.hold(f1)
    a = {k: rng.normal(size=(g.n, 1)) for k in names}
    b = {k: v.copy() for k, v in a.items()}
    bc.apply(a)
    L.apply_boundaries_fields(*(col(b[k]) for k in names), codes, held, g.ng, g.i0, g.i1)
    assert all(same(a[k], b[k]) for k in names)


@pytest.mark.parametrize("n", [1, 31, 32, 33, 64, 100, 512])
def test_first_bits_is_the_first_occurrence(n):
    """first_bits (the vectorised search of the time step's maximum) returns the first index
    of the value, as numpy's argmax of the equality does: at the ends, the middle and next to
    them, with the value tied one and 32 places later, at lengths around a vector's multiple;
    and len(u) when the value does not occur."""
    rng = np.random.default_rng(n)
    for pos in sorted({0, min(1, n - 1), n // 2, n - 1, min(n - 1, 32), max(0, n - 2)}):
        u = rng.integers(-2**40, 2**40, n)
        m = int(u.max()) + 1
        u[pos] = m
        for tie in (pos, pos + 1, pos + 32):
            v = u.copy()
            if tie < n:
                v[tie] = m
            assert L.first_bits(v, np.int64(m)) == int(np.argmax(v == m)) == pos
        assert L.first_bits(u, np.int64(m + 1)) == n
