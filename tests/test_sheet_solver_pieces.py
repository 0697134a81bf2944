"""The ZEUS operators on the shearing sheet (issue 25): the face at x = -Lx/2 evolved by the
radial kernels (f0 = i0), the orbital advection of the background shear flow, and the box's
mass conserved to round-off through the shearing boundary by transport_r.

Grids: ``Grid(geometry="sheet")``. Where the geometry must be exact (x = integers or half
integers, dx = dy = 1, so a row moved by k cells meets the same numbers), the boxes are chosen
so; transport_r's momentum flux at face i0 reads three ghost rows, so its tests use a sheet
grid with ng = 3 (as the shipped sheet Grid has; transport_r refuses a grid with fewer).
"""
import numpy as np
import pytest

from gridisc.errors import ConfigError
from gridisc.kernels import azimuthal as A
from gridisc.kernels import radial as K
from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.mesh.shearing import boundary_shift, fill_shearing_ghosts
from gridisc.physics.artificial_viscosity import ArtificialViscosity
from gridisc.physics.azimuthal_transport import OrbitalAdvection, TransportPhi
from gridisc.physics.base import standalone_context
from gridisc.physics.forces import Forces
from gridisc.physics.transport_r import TransportR

EPS = np.finfo(float).eps


class _Grid3(Grid):
    ng = 3


def sheet(nx, ny, lx, ly, *, ng=2, q_shear=1.5, omega=1.0):
    cls = _Grid3 if ng == 3 else Grid
    return cls(nx, -0.5 * lx, 0.5 * lx, nphi=ny, geometry="sheet", ly=ly, omega_sheet=omega,
               q_shear=q_shear)


def fill(g, state, t):
    """The shearing-periodic ghost rows of every field at time t (vphi holds vy', dv = 0)."""
    s = boundary_shift(g.shear, g.lx, g.ly, t) / g.dphi
    for a in state.values():
        fill_shearing_ghosts(s, 0.0, g.i0, g.i1, g.ng, a, np.empty(g.nphi + 1))


def random_state(g, seed, t=0.0, v=0.3):
    rng = np.random.default_rng(seed)
    sh = (g.n, g.nphi)
    st = {"sigma": rng.uniform(0.5, 2.0, sh), "e": rng.uniform(0.5, 2.0, sh),
          "vr": rng.uniform(-v, v, sh), "vphi": rng.uniform(-v, v, sh)}
    fill(g, st, t)
    return st


def roll_x(g, state, k):
    """The active rows rolled by k along x, ghosts refilled periodically (t = 0, D = 0)."""
    out = {}
    for name, a in state.items():
        b = a.copy()
        b[g.i0:g.i1] = np.roll(a[g.i0:g.i1], k, axis=0)
        out[name] = b
    fill(g, out, 0.0)
    return out


# -- 1. the face loops start at f0 ----------------------------------------------------------
def test_forces_evolve_the_face_at_minus_lx_half_only_with_f0_i0():
    """A pressure jump across x = -Lx/2 (the last row hot, so its image, the ghost row
    i0 - 1, is hot too) pushes vx at face i0 outward by dt (gamma - 1) de / (Sigma dx), with
    f0 = i0; with f0 = i0 + 1 (the polar default) face i0 is left alone. The other faces are
    the same numbers either way, and the operator passes grid.face0 (= i0 on the sheet)."""
    g = sheet(8, 6, 4.0, 3.0)
    sh = (g.n, g.nphi)
    st = {"sigma": np.ones(sh), "e": np.ones(sh), "vr": np.zeros(sh), "vphi": np.zeros(sh)}
    st["e"][g.i1 - 1] = 2.0
    fill(g, st, 0.37)
    gm1, dt = 1.4 - 1.0, 0.01         # as Forces forms it from the gas
    args = (st["sigma"], st["e"], st["vphi"], np.zeros(sh), g.r_c, np.zeros(g.n), np.zeros(g.n),
            1 / g.dr_f, gm1, 0.0, False, False, dt, g.i0, g.i1)
    out = {}
    for kernel in (K.apply_forces_radial, K.apply_forces_radial_p):
        for f0 in (g.i0, None):
            vr = st["vr"].copy()
            kernel(*args, vr, f0) if f0 is not None else kernel(*args, vr)
            out[kernel is K.apply_forces_radial_p, f0] = vr
    for par in (False, True):
        a, b = out[par, g.i0], out[par, None]
        push = dt * gm1 * (2.0 - 1.0) / g.dr_f[g.i0]        # Sigma_f = 1
        np.testing.assert_allclose(a[g.i0], push, rtol=1e-15)   # one rounding per operation
        assert np.all(b[g.i0] == 0.0)
        assert np.array_equal(a[g.i0 + 1:], b[g.i0 + 1:])
        assert np.all(a[g.i1 - 1] < 0)      # the hot row's inner face: pushed inward
    op = Forces(standalone_context(g, IdealGas(1.4), physics=("forces",)))
    state = {k: v.copy() for k, v in st.items()}
    op.apply(state, dt)
    assert g.face0 == g.i0 and np.array_equal(state["vr"], out[True, g.i0])


@pytest.mark.parametrize("chunks", [1, 2, 3, 13])
def test_viscosity_at_face_i0_uses_the_ghost_cells_q(chunks):
    """With f0 = i0 the face i0 feels Q of the ghost cell i0 - 1 (from the ghost face i0 - 1
    and face i0), the ghost cell is not heated, and the streamed 2D kernel gives the plain
    kernel's numbers bit for bit (13 chunks > 8 rows: empty chunks)."""
    g = sheet(8, 16, 4.0, 8.0)
    st = random_state(g, 4, t=0.2)
    q2, dt = 1.41 ** 2, 0.05
    args = (st["sigma"], q2, g.dr_c, 1 / g.dr_f, dt, g.i0, g.i1)
    vr, e, acc = st["vr"].copy(), st["e"].copy(), np.zeros_like(st["e"])
    K.apply_vnr_radial(*args, vr, e, np.zeros_like(e), True, acc, g.i0)
    vr2, e2, acc2 = st["vr"].copy(), st["e"].copy(), np.zeros_like(st["e"])
    scratch = K.vnr_rows_scratch(g.nphi, chunks)
    scratch[...] = np.nan
    K.apply_vnr_radial_rows(*args, vr2, e2, scratch, True, acc2, g.i0)
    assert np.array_equal(vr, vr2) and np.array_equal(e, e2) and np.array_equal(acc, acc2)
    # the reference: Q of cells i0 - 1 and i0 from the old velocities
    v0, s0 = st["vr"], st["sigma"]
    q = [np.where(d < 0, q2 * s0[i] * d * d, 0.0)
         for i, d in ((g.i0 - 1, v0[g.i0] - v0[g.i0 - 1]), (g.i0, v0[g.i0 + 1] - v0[g.i0]))]
    assert np.any(q[0] > 0)                 # the ghost cell compresses somewhere
    sf = 0.5 * (s0[g.i0 - 1] + s0[g.i0])
    want = v0[g.i0] - dt * (q[1] - q[0]) / g.dr_f[g.i0] / sf
    np.testing.assert_allclose(vr[g.i0], want, rtol=1e-14, atol=1e-16)   # reordered ops
    ghost = slice(0, g.i0)
    assert np.array_equal(e[ghost], st["e"][ghost]) and np.all(acc[ghost] == 0.0)
    # the polar default leaves face i0 alone
    vr3 = st["vr"].copy()
    K.apply_vnr_radial(*args, vr3, st["e"].copy(), np.zeros_like(e), False, np.zeros((0, 0)))
    assert np.array_equal(vr3[g.i0], v0[g.i0]) and np.array_equal(vr3[g.i0 + 1:], vr[g.i0 + 1:])
    # and the operator passes the sheet's face0
    st4 = {k: v.copy() for k, v in st.items()}
    op = ArtificialViscosity(standalone_context(g, IdealGas(1.4),
                                                ArtificialViscosity.Params(q=1.41)))
    op.apply(st4, dt)
    assert not np.array_equal(st4["vr"][g.i0], v0[g.i0])


def test_azimuthal_vr_row_at_face_i0_is_transported_like_an_interior_row():
    """Plain transport along y (no shift) in an x-periodic box with exact geometry: rolling
    the rows by k before the step gives the rolled result, bit for bit, on every cell and
    every face i0 ... i1 - 1, only when f0 = i0 (the face row i0 is then an ordinary row); with
    f0 = i0 + 1 the row i0 is not moved, and the rolled results differ there."""
    g = sheet(8, 12, 8.0, 12.0)
    st = random_state(g, 5, v=0.8)
    s = np.full(g.n, 0.3)
    zero, none = np.zeros(g.n), np.zeros(g.n, dtype=np.int64)

    def step(state, f0):
        out = {k: v.copy() for k, v in state.items()}
        A.transport_azimuthal(s, zero, s, zero, none, none, g.i0, g.i1, out["sigma"], out["e"],
                              out["vr"], out["vphi"], A.azimuthal_scratch(g.nphi, 2), f0)
        return out

    for f0, same in ((g.i0, True), (g.i0 + 1, False)):
        for k in (1, 3):
            a = roll_x(g, step(st, f0), k)
            b = step(roll_x(g, st, k), f0)
            act = slice(g.i0, g.i1)
            agree = all(np.array_equal(a[n][act], b[n][act]) for n in a)
            assert agree == same, (f0, k)
    moved = step(st, g.i0)["vr"][g.i0]
    assert not np.array_equal(moved, st["vr"][g.i0])


def _transport(g, state, f0, chunks=None, t=0.0):
    out = {k: v.copy() for k, v in state.items()}
    args = (g.r_c, g.r_f, 1 / g.dr_c, 1 / g.dr_f, g.area_f, g.vol_c, g.vol_f, True, 0.0, 0.1,
            g.i0, g.i1, out["sigma"], out["e"], out["vphi"], out["vr"])
    if chunks is None:
        scr = [np.full((g.n, g.nphi), np.nan) for _ in range(7)]
        K.transport_radial(*args, *scr, f0, g.h_c)
        edges = (scr[1][g.i0], scr[1][g.i1])
    else:
        window = K.radial_window(g.nphi, chunks)
        window[...] = np.nan
        edges = np.full((4, g.nphi), np.nan)
        K.transport_radial_rows(*args, window, edges, f0, g.h_c)
    return out, edges


def test_radial_transport_of_face_i0_is_that_of_an_interior_face():
    """transport_r's kernels with f0 = i0 on an x-periodic sheet (ng = 3, exact geometry):
    translation invariance along x bit for bit (face i0's vx is transported as any other
    face's), the streamed kernel equals the plain one for any chunks, and the ghost rows are
    not written. With f0 = i0 + 1 face i0 keeps its old vx, and the invariance fails."""
    g = sheet(8, 6, 8.0, 6.0, ng=3)
    st = random_state(g, 6, v=0.4)
    plain, _ = _transport(g, st, g.i0)
    for chunks in (1, 2, 3, 13):
        rows, _ = _transport(g, st, g.i0, chunks)
        for k in st:
            assert np.array_equal(rows[k], plain[k]), (chunks, k)
    for k in st:        # ghost rows untouched (the ghost cell's new Sigma lives in scratch)
        for gh in (slice(0, g.i0), slice(g.i1, g.n)):
            assert np.array_equal(plain[k][gh], st[k][gh]), k
    act = slice(g.i0, g.i1)
    for f0, same in ((g.i0, True), (g.i0 + 1, False)):
        for k in (1, 5):
            a = roll_x(g, _transport(g, st, f0, 2)[0], k)
            b = _transport(g, roll_x(g, st, k), f0, 2)[0]
            agree = all(np.array_equal(a[n][act], b[n][act]) for n in a)
            assert agree == same, (f0, k)
    assert not np.array_equal(plain["vr"][g.i0], st["vr"][g.i0])


def test_the_sheet_grid_has_the_ghost_rows_face_i0_needs():
    """The momentum flux of face i0 reads three ghost rows below it: a sheet grid has them,
    and transport_r evolves face i0 (a grid with two would be refused)."""
    g = sheet(8, 4, 4.0, 2.0)
    assert g.ng == 3 and g.face0 == g.i0
    st = random_state(g, 1, t=0.3)
    op = TransportR(standalone_context(g, IdealGas(1.4), initial=st))
    out = {k: v.copy() for k, v in st.items()}
    op.apply(out, 0.1)
    assert not np.array_equal(out["vr"][g.i0], st["vr"][g.i0])


# -- 2. orbital advection of the shear flow -------------------------------------------------
def test_vy0_at_the_faces_is_the_mean_of_the_rings():
    g = sheet(10, 4, 3.0, 2.0)
    # the rings' mean against -S x_f: x_f and the x_c average agree to round-off of Lx
    np.testing.assert_allclose(0.5 * (g.vy0_c[1:] + g.vy0_c[:-1]), g.vy0_f[1:-1], rtol=0,
                               atol=4 * EPS * g.shear * g.lx)


def test_orbital_advection_shifts_each_row_by_the_background_flow():
    """vy' = 0 and S dt/dy an even integer on a box with integer x_c and half-integer x_f:
    every ring moves by exactly N = -S x_c dt/dy cells, every vr row (face i0 at -Lx/2
    included) by -S x_f dt/dy, with no residual transport: Sigma and e are the rolled rows
    bit for bit, vr to an ulp (its row is rebuilt as (rho vr)/rho). x < 0 moves to +y."""
    g = sheet(7, 16, 7.0, 16.0, q_shear=2.0)        # S = 2, x_c = -3 ... 3
    st = random_state(g, 2)
    st["vphi"][...] = 0.0
    op = OrbitalAdvection(standalone_context(g, IdealGas(1.4)))
    out = {k: v.copy() for k, v in st.items()}
    dt = 1.0
    op.apply(out, dt)
    for i in range(g.i0, g.i1):
        n = int(round(-g.shear * g.r_c[i] * dt / g.dphi))
        for k in ("sigma", "e"):
            assert np.array_equal(out[k][i], np.roll(st[k][i], n)), (k, i)
    for i in range(g.face0, g.i1):
        n = int(round(-g.shear * g.r_f[i] * dt / g.dphi))
        assert n % 2 == 1                              # a real shift of the face rows
        np.testing.assert_allclose(out["vr"][i], np.roll(st["vr"][i], n), rtol=4 * EPS)
    assert np.all(out["vphi"][g.active] == 0.0)
    assert int(round(-g.shear * g.r_c[g.i0] * dt)) > 0      # the row at x < 0 moved to +y


def test_orbital_advection_transports_the_total_velocity():
    """Where every shift rounds to N = 0, orbital advection is plain transport of
    vy' + vy0: the same numbers as transport_phi on the sheet, bit for bit, both different
    from a transport that ignores the background."""
    g = sheet(8, 16, 4.0, 8.0)                  # S = 1.5, |vy0| <= 3, dy = 0.5
    st = random_state(g, 3, t=0.7, v=0.1)
    ctx = standalone_context(g, IdealGas(1.4))
    dt = 0.05                                   # |total| dt/dy <= 0.32 < 1/2: N = 0
    a = {k: v.copy() for k, v in st.items()}
    OrbitalAdvection(ctx).apply(a, dt)
    b = {k: v.copy() for k, v in st.items()}
    TransportPhi(ctx).apply(b, dt)
    for k in st:
        assert np.array_equal(a[k], b[k]), k
    c = {k: v.copy() for k, v in st.items()}
    s = np.full(g.n, dt / g.dphi)
    zero, none = np.zeros(g.n), np.zeros(g.n, dtype=np.int64)
    A.transport_azimuthal(s, zero, s, zero, none, none, g.i0, g.i1, c["sigma"], c["e"],
                          c["vr"], c["vphi"], A.azimuthal_scratch(g.nphi, 1), g.face0)
    # the background moves Sigma by up to 0.3 cells against the deviation's 0.01
    assert np.max(abs(a["sigma"] - c["sigma"])) > 0.05


def test_time_step_of_orbital_advection_ignores_the_background():
    """The time step's residual is vy' - <vy'> (the background cancels): the 2D rate of the
    same deviation field is the same numbers whatever the shear; transport_phi's is that of
    the total velocity |vy' + vy0|."""
    rates = []
    for q in (1.5, 0.5):
        g = sheet(8, 16, 4.0, 8.0, q_shear=q)
        st = random_state(g, 7, v=0.2)
        op = OrbitalAdvection(standalone_context(g, IdealGas(1.4)))
        vbar = op.shift_velocity(st)
        np.testing.assert_allclose(vbar[g.i0:g.i1], st["vphi"][g.i0:g.i1].mean(axis=1),
                                   rtol=0, atol=1e-15)     # ring_means: fixed point, ~1e-16
        row, wh, bad = np.zeros(g.n), np.zeros(g.n, dtype=np.int64), np.zeros(g.n, np.int64)
        A.compute_rate_2d(st["sigma"], st["e"], st["vr"], st["vphi"], vbar, g.dr_c, g.h_c,
                          g.dphi, 1.4, 2.0, True, True, g.i0, g.i1, row, wh, bad)
        rates.append(row.copy())
        tp = TransportPhi(standalone_context(g, IdealGas(1.4)))
        assert np.array_equal(tp.shift_velocity(st), -g.vy0_c)
    assert np.array_equal(rates[0], rates[1])


def test_both_azimuthal_transports_accept_the_sheet_and_refuse_planar():
    g = sheet(8, 4, 4.0, 2.0)
    for cls in (TransportPhi, OrbitalAdvection):
        cls(standalone_context(g, IdealGas(1.4)))
        with pytest.raises(ConfigError, match="cylindrical or sheet"):
            cls(standalone_context(Grid(8, 0.0, 1.0, geometry="planar"), IdealGas(1.4),
                                   azimuthal=True))


# -- 3. the box's mass through the shearing boundary ----------------------------------------
def _mass(g, st):
    a = g.active
    return float(np.sum(st["sigma"][a] * g.vol_c[a, None])) * g.dphi


def test_transport_r_conserves_the_box_mass_through_the_shearing_boundary():
    """Random Sigma with shearing ghosts at t = 0.37 (D/dy = 6.66 cells: a fractional remap),
    random velocities: one transport_r step keeps sum(Sigma vol) dy over the box to round-off,
    reports as much mass out through x = +Lx/2 as came in at -Lx/2, and keeps e/Sigma in the
    corrected row. Without the correction (the kernel's own flux through face i1, upwinded
    from the remapped ghosts) the mass changes by the remap's error, far above round-off.

    Tolerance: each cell's new Sigma is a few roundings of numbers no larger than Sigma V and
    the fluxes (kernel, then the correction's three operations on the last row), and
    shift_row keeps the flux row's sum to round-off; the two np.sum add about log2(N) ulps
    each. So |dM| <= c eps (M + sum |F|), with c ~ 10 whatever N: 30 eps M."""
    t = 0.37
    g = sheet(12, 16, 3.0, 4.0, ng=3)
    st = random_state(g, 8, t=t, v=1.0)
    assert (boundary_shift(g.shear, g.lx, g.ly, t) / g.dphi) % 1 > 0.1
    dt = 0.05                                     # Courant number <= 0.2
    m0 = _mass(g, st)
    tol = 30 * EPS * m0

    def run(correct):
        ctx = standalone_context(g, IdealGas(1.4), initial=st)
        ctx.clock.set(t)
        op = TransportR(ctx)
        if not correct:
            op.sheet = False
        out = {k: v.copy() for k, v in st.items()}
        op.apply(out, dt)
        return op, out

    op, out = run(True)
    assert abs(_mass(g, out) - m0) < tol
    assert abs(op.out["mass_out_inner"] + op.out["mass_out_outer"]) < tol
    assert abs(op.out["mass_out_inner"]) > 1e3 * tol      # mass did cross the boundary
    op_raw, raw = run(False)
    assert abs(_mass(g, raw) - m0) > 1e3 * tol
    # only the last row differs, and there e/Sigma is kept (two roundings)
    i = g.i1 - 1
    for k in st:
        assert np.array_equal(out[k][:i], raw[k][:i]) and np.array_equal(out[k][i + 1:],
                                                                          raw[k][i + 1:])
    assert not np.array_equal(out["sigma"][i], raw["sigma"][i])
    np.testing.assert_allclose(out["e"][i] / out["sigma"][i], raw["e"][i] / raw["sigma"][i],
                               rtol=8 * EPS)    # e row / sig, then the two quotients


def test_the_corrected_flux_is_the_kernels_own_when_the_ghosts_are_exact_images():
    """At a whole-cell shift (D/dy = 9) on exact geometry the ghost rows are the exact images
    of the box's rows, so the kernel's own flux through x = +Lx/2 already is F(i0)(y + D):
    the remapped flux replaces it bit for bit (a remap in the wrong direction would not)."""
    t = 0.5
    g = sheet(12, 16, 3.0, 4.0, ng=3)                     # dx = dy = 1/4, S Lx t = 2.25
    assert boundary_shift(g.shear, g.lx, g.ly, t) / g.dphi == 9.0
    st = random_state(g, 9, t=t, v=1.0)
    fluxes = []
    for correct in (True, False):
        ctx = standalone_context(g, IdealGas(1.4), initial=st)
        ctx.clock.set(t)
        op = TransportR(ctx)
        op.sheet = correct
        op.apply({k: v.copy() for k, v in st.items()}, 0.05)
        fluxes.append(op.edge_fluxes()[1].copy())
    assert np.array_equal(fluxes[0], fluxes[1])
    assert not np.array_equal(fluxes[1], np.roll(fluxes[1], 1))     # not a uniform row
