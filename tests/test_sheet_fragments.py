"""The shearing sheet's bound-clump detector and tracker (gridisc/analysis/sheet_fragments.py).

- a cold, dense razor-thin Gaussian clump placed across the x boundary (at a time when the
  shearing image is half a cell off the grid) and across the y boundary is found once, with
  its whole mass; a warm one of the same contrast is an unbound candidate, and a weaker warm
  one is not reported at all;
- its gravitational energy with the sheet's own FFT kernel against the isolated Gaussian
  disc's analytic self-energy (unsoftened and exponentially softened), and the image
  constant psi0 against the square lattice's Madelung constant;
- the kinetic energy leaves out the clump's bulk motion and the shear across it;
- the tracker follows clumps carried by the shear, one of them through the x boundary.
"""
import math

import numpy as np
import pytest
from scipy.special import erfcx

from gridisc.analysis.fragments import DetectorParams
from gridisc.analysis.sheet_fragments import (
    SheetTracker,
    find_sheet_clumps,
    image_shift,
    local_maxima,
    region_energy,
    self_image_potential,
)
from gridisc.errors import ConfigError
from gridisc.gravity.sheet import SheetGravity

L, N, G, S = 16.0, 64, 1.0, 1.5          # box, cells, G, shear (q = 3/2, Omega = 1)
WHOLE = DetectorParams(contour=0.01)     # regions down to the row median: whole clumps


def _field(softening="none", eps=0.0, n=N):
    return SheetGravity(n, n, L, L, S, g=G, softening=softening, eps=eps)


def _gauss(field, t, x0, y0, s):
    """exp(-r^2 / 2 s^2) at the cell centres, shearing-periodic: the point (x0, y0) and its
    images (x0 + k Lx, y0 - k D), D = S Lx t, nearest in y."""
    d = image_shift(field, t)
    y = (np.arange(field.ny) + 0.5) * field.dy
    out = np.zeros((field.nx, field.ny))
    for k in (-1, 0, 1):
        dx = field.x_c[:, None] - (x0 + k * field.lx)
        dy = np.remainder(y[None, :] - (y0 - k * d) + 0.5 * field.ly, field.ly) - 0.5 * field.ly
        out += np.exp(-(dx ** 2 + dy ** 2) / (2 * s * s))
    return out


# t = 1.2345: D / dy = 54.5 cells, the worst case for the whole-cell image of the detection
T_HALF = 1.2345
X_EDGE, Y_EDGE = 0.5 * L - 0.3, 0.2      # across x = +L/2 and across y = 0


def _clump(field, t, x0, y0, amp, s, cs):
    """Sigma = 1 + amp g, e = Sigma c_s^2 / (gamma (gamma-1)) (gamma = 2), at rest in the
    shear flow (vx = vy' = 0); the Gaussian's mass M = 2 pi s^2 amp."""
    sigma = 1.0 + amp * _gauss(field, t, x0, y0, s)
    return sigma, np.zeros_like(sigma), np.zeros_like(sigma), sigma * cs * cs / 2.0


def test_the_sheared_lattice_is_set_up_right():
    """The test's own field: at T_HALF the image row is a half-cell shift, and the Gaussian's
    samples across the two boundaries add up to its mass (2 pi s^2 amp) at round-off."""
    f = _field()
    assert (image_shift(f, T_HALF) / f.dy) % 1 == pytest.approx(0.5, abs=0.02)
    g = _gauss(f, T_HALF, X_EDGE, Y_EDGE, 0.5)
    assert np.sum(g) * f.dx * f.dy == pytest.approx(2 * math.pi * 0.25, rel=1e-12)


@pytest.mark.parametrize("shift", [7, 0])
def test_local_maxima_see_the_shearing_images(shift):
    """The row below row 0 is the last row read at j - shift, the row beyond the last row 0
    read at j + shift: a 5 next to the image of a 6 across either x boundary is not a
    maximum, the 6 is (with the shift's sign wrong, the 5 is compared with other cells)."""
    nx, ny = 8, 16
    sigma = np.ones((nx, ny))
    sigma[0, 3], sigma[nx - 1, (3 - shift) % ny] = 5.0, 6.0
    sigma[nx - 1, 9], sigma[0, (9 + shift) % ny] = 5.0, 6.0
    # (a plateau is >= its neighbours: only the raised cells are looked at)
    peaks = set(zip(*np.nonzero(local_maxima(sigma, shift) & (sigma > 1)), strict=True))
    assert peaks == {(nx - 1, (3 - shift) % ny), (0, (9 + shift) % ny)}


@pytest.mark.parametrize("x0,y0", [(X_EDGE, Y_EDGE), (-1.1, 7.3)])
def test_a_cold_clump_across_both_boundaries_is_found_once(x0, y0):
    """Contrast 21 over the row median, width s = 0.5 (2 cells), M = 31.4 with G = 1, so its
    Hill radius (G M / 3)^(1/3) = 2.2 = 4.4 s holds it: the region has the whole Gaussian and
    the background under it, one clump, across both boundaries (a detector blind to the
    shearing map would find two to four pieces, each with a part of the mass). The mass less
    the background's n_cells dA is the Gaussian's to 2e-3: the part beyond R_H minus a
    cell, e^{-(R_H - dx)^2 / 2 s^2} = 5e-4. The contour is 0.01 for the total mass (at the
    default 0.5 the region is the core above half the peak). Placed inside the box it gives
    the same."""
    f = _field()
    s, amp = 0.5, 20.0
    sigma, vx, vy, e = _clump(f, T_HALF, x0, y0, amp, s, cs=0.3)
    clumps = find_sheet_clumps(sigma, vx, vy, e, f, T_HALF, 1.0, WHOLE)
    assert len(clumps) == 1
    c = clumps[0]
    m_gauss = 2 * math.pi * s * s * amp
    assert c.bound and c.energy_ratio < 0.05
    assert c.hill_radius == pytest.approx((G * c.mass / 3) ** (1 / 3), rel=1e-12)
    assert abs(c.mass - c.n_cells * f.dx * f.dy - m_gauss) < 2e-3 * m_gauss
    # the centre: back in the box, at the clump's; the background disc (40 % of the mass) is
    # centred on the peak cell, up to half a cell from (x0, y0): off by up to 0.2 cells
    assert -0.5 * L <= c.x < 0.5 * L and 0 <= c.y < L
    assert abs(c.x - x0) < 0.25 * f.dx
    assert abs(math.remainder(c.y - y0, L)) < 0.25 * f.dy


def _point(field, t, x, y, x0, y0, s):
    """_gauss at the point (x, y)."""
    d = image_shift(field, t)
    return sum(math.exp(-((x - x0 - k * field.lx) ** 2 +
                          math.remainder(y - y0 + k * d, field.ly) ** 2) / (2 * s * s))
               for k in (-1, 0, 1))


def test_a_centre_beyond_the_boundary_is_put_back_in_the_box():
    """A narrow peak in the last row with a heavier lobe beyond x = +L/2: the region's centre
    of mass lies beyond the boundary and is reported at its image in the box, (x - L,
    y + D), where the lobe is (Sigma there above half the lobe's peak; with the image's
    sign wrong it would be 2 D off in y)."""
    f = _field()
    narrow, lobe = (0.5 * L - 0.125, 5.0, 0.3), (0.5 * L + 0.5, 5.0, 0.6)
    sigma = 1.0 + 20.0 * _gauss(f, T_HALF, *narrow) + 12.0 * _gauss(f, T_HALF, *lobe)
    zero = np.zeros_like(sigma)
    c = find_sheet_clumps(sigma, zero, zero, 0.045 * sigma, f, T_HALF, 1.0, WHOLE)[0]
    assert c.i_peak == N - 1 and -0.5 * L <= c.x < -0.5 * L + 0.5 and 0 <= c.y < L
    assert _point(f, T_HALF, c.x, c.y, *lobe) > 0.5


def test_the_boundary_does_not_change_the_clump():
    """The clump across both boundaries has the mass, thermal and gravitational energies of
    the same clump inside the box: the regions hold the same Gaussian (2e-3, as above) and
    the energy comes from the same shearing-periodic solve (its images' remainder, 1e-3 of
    E_grav, below)."""
    f = _field()
    found = []
    for x0, y0 in [(X_EDGE, Y_EDGE), (-1.1, 7.3)]:
        sigma, vx, vy, e = _clump(f, T_HALF, x0, y0, 20.0, 0.5, cs=0.3)
        found.append(find_sheet_clumps(sigma, vx, vy, e, f, T_HALF, 1.0, WHOLE)[0])
    a, b = found
    bg = f.dx * f.dy
    assert a.mass - a.n_cells * bg == pytest.approx(b.mass - b.n_cells * bg, rel=2e-3)
    gauss_e_grav = [region_energy(f, 20.0 * _gauss(f, T_HALF, x, y, 0.5), T_HALF,
                                  self_image_potential(f, T_HALF))
                    for x, y in [(X_EDGE, Y_EDGE), (-1.1, 7.3)]]
    assert gauss_e_grav[0] == pytest.approx(gauss_e_grav[1], rel=1e-9)   # the solver's exactness
    assert a.e_grav == pytest.approx(b.e_grav, rel=0.05)   # regions of different cells


@pytest.mark.parametrize("amp,reported", [(20.0, True), (6.0, False)])
def test_a_warm_clump_is_not_bound(amp, reported):
    """The same Gaussian at c_s = 10 (E_th = c_s^2 / 2 of its mass, 2300, against |E_grav|
    1750): an unbound candidate when its peak is above clump_threshold (10) times the row
    median, and not reported at all between clump_bound_threshold (5) and that (contrast 7);
    the cold one of contrast 7 is a bound clump."""
    f = _field()
    warm = _clump(f, T_HALF, X_EDGE, Y_EDGE, amp, 0.5, cs=10.0)
    clumps = find_sheet_clumps(*warm, f, T_HALF, 1.0)
    assert len(clumps) == int(reported)
    if reported:
        assert not clumps[0].bound and clumps[0].energy_ratio > 1
    cold = _clump(f, T_HALF, X_EDGE, Y_EDGE, amp, 0.5, cs=0.3)
    clumps = find_sheet_clumps(*cold, f, T_HALF, 1.0)
    assert len(clumps) == 1 and clumps[0].bound


def test_the_image_constant_is_the_madelung_constant():
    """psi0 of an unsheared square box is the square lattice's Madelung constant,
    3.900265 G / L (Bonsall & Maradudin 1977, for 1/r between the points of a square lattice
    in a neutralising background); the extrapolated Gaussian regularisation is O(s^4):
    measured 1.3e-6, bound 1e-5. It depends on the strain, and not on the grid."""
    psi0 = self_image_potential(_field(), 0.0)
    assert psi0 * L / G == pytest.approx(3.900265, rel=1e-5)
    assert self_image_potential(_field(n=32), 0.0) == pytest.approx(psi0, rel=1e-12)
    assert abs(self_image_potential(_field(), T_HALF) / psi0 - 1) > 5e-4     # 7.6e-4


@pytest.mark.parametrize("softening,eps", [("none", 0.0), ("exponential", 0.3)])
@pytest.mark.parametrize("t,x0,y0", [(0.0, 0.5 * L - 0.1, 0.1), (T_HALF, X_EDGE, Y_EDGE)])
def test_the_gravitational_energy_of_a_gaussian_disc(softening, eps, t, x0, y0):
    """A razor-thin Gaussian disc of mass M, width s, alone in the plane:
    E = -(G M^2 / 2) int_0^inf exp(-k^2 s^2) F(k eps) dk (Parseval), -G M^2 sqrt(pi) / (4 s)
    unsoftened and -(G M^2 / 2) (sqrt(pi) / (2 s)) erfcx(eps / (2 s)) for F = exp(-k eps)
    (the in-plane Plummer kernel). The sheet's solve (the K = 0 mode removed) gives it plus
    psi0 M^2 / 2: the region less a uniform sheet of its mass, with its images (14 % of E
    here); less that term, E_grav is the isolated disc's to the images' tidal remainder,
    about 10 (s / L)^3 = 3e-4 at s = 0.5 (measured 3.1e-4 to 4.2e-4; 2.5e-3 at s = 1, the cube
    of the size); the grid's sampling of a Gaussian of two cells is exact to e^{-2 pi^2 s^2 /
    dx^2}, nothing. Bound 1e-3, across both boundaries at a half-cell image shift."""
    f = _field(softening, eps)
    s = 0.5
    sigma = _gauss(f, t, x0, y0, s) / (2 * math.pi * s * s)
    m = float(np.sum(sigma)) * f.dx * f.dy
    assert m == pytest.approx(1.0, rel=1e-12)
    iso = -0.5 * G * m * m * math.sqrt(math.pi) / (2 * s) * erfcx(eps / (2 * s))
    psi0 = self_image_potential(f, t)
    e = region_energy(f, sigma, t, psi0)
    assert abs(e / iso - 1) < 1e-3
    raw = f.energy(sigma, t)                           # what the K = 0 removal changes
    assert raw / iso - 1 < -0.1
    assert raw == pytest.approx(e + 0.5 * psi0 * m * m, rel=1e-12)


def test_the_kinetic_energy_leaves_out_the_bulk_motion_and_the_shear():
    """vx = U and vy' = V everywhere: the clump moves with the local shear flow and a bulk
    velocity, v = (U, V - S x). Neither counts: E_kin = 0 to round-off (with vy the total
    velocity it would be 1/2 sum m S^2 (x - x_c)^2; without the bulk removed 1/2 M (U^2 +
    V^2)). A spin w about the centre does: 1/2 w^2 sum m r^2 > 0."""
    f = _field()
    sigma, _, _, e = _clump(f, T_HALF, -1.1, 7.3, 20.0, 0.5, cs=0.3)
    vx, vy = np.full_like(sigma, 0.7), np.full_like(sigma, -0.4)
    c = find_sheet_clumps(sigma, vx, vy, e, f, T_HALF, 1.0)[0]
    assert abs(c.e_kin) < 1e-13 * abs(c.e_grav)
    assert c.vx == pytest.approx(0.7, rel=1e-12) and c.vy == pytest.approx(-0.4, rel=1e-12)
    y = (np.arange(N) + 0.5) * f.dy
    w = 0.2
    vx = -w * (y[None, :] - 7.3) * np.ones_like(sigma)
    vy = w * (f.x_c[:, None] + 1.1) * np.ones_like(sigma)
    spin = find_sheet_clumps(sigma, vx, vy, e, f, T_HALF, 1.0, WHOLE)[0]
    # sum m r^2 over the region: the Gaussian's M 2 s^2 and the background disc's pi R^4 / 2
    r = spin.hill_radius
    want = 0.5 * w * w * (2 * math.pi * 0.25 * 20.0 * 2 * 0.25 + math.pi * r ** 4 / 2)
    assert spin.e_kin == pytest.approx(want, rel=0.1)     # a disc of cells for a disc


def test_bad_input_is_refused():
    f = _field()
    with pytest.raises(ValueError, match="not the field's grid"):
        find_sheet_clumps(np.ones((8, 8)), *(np.ones((8, 8)),) * 3, f, 0.0, 1.0)
    with pytest.raises(ConfigError, match="Omega > 0"):
        find_sheet_clumps(*(np.ones((N, N)),) * 4, f, 0.0, 0.0)


def _look(t, pos, rh=0.3):
    return [{"x": x, "y": y, "bound": True, "hill_radius": rh, "size": rh, "mass": 1.0}
            for x, y in pos]


def _paths(t, t0, dt_orbit=None):
    """Three clumps carried by the shear from t0: A at x = +3, B at x = -3 (y = 8), and C
    from x = L/2 - 0.2 drifting out at vx = 0.5 through x = +L/2 into the box's other side,
    y' = -S x along its path. Positions in the box at time t."""
    tau = t - t0
    out = [(3.0, (8.0 - S * 3.0 * tau) % L), (-3.0, (8.0 + S * 3.0 * tau) % L)]
    x0, u = 0.5 * L - 0.2, 0.5
    xu, yu = x0 + u * tau, 4.0 - S * (x0 * tau + 0.5 * u * tau * tau)
    if xu >= 0.5 * L:                    # through the boundary: (X - L, Y + D)
        xu, yu = xu - L, yu + (S * L * t) % L
    out.append((xu, yu % L))
    return out


def test_the_tracker_follows_clumps_carried_by_the_shear():
    """Looks every 0.2 Omega^-1: the shear moves A and B by 0.9 a look, 1.5 times the
    tracker's reach (2 Hill radii of 0.3), and C by 2.4 in y and 0.1 in x, through x = +L/2.
    With the shear prediction all three keep their track and are confirmed after one orbit;
    without it (S = 0) A and B are lost at every look."""
    t0, dt = 0.37, 0.2
    times = t0 + dt * np.arange(40)                   # 8 Omega^-1: 1.27 orbits
    tr = SheetTracker(DetectorParams(), L, L, S, 1.0)
    crossed = False
    for t in times:
        pos = _paths(t, t0)
        crossed |= pos[2][0] < 0
        tr.update(t, _look(t, pos))
    assert crossed
    assert [x["id"] for x in tr.tracks] == [0, 1, 2]
    assert all(x["alive"] and x["n_outputs"] == len(times) for x in tr.tracks)
    conf = tr.confirmed()
    assert len(conf) == 3 and tr.first_fragment_time == pytest.approx(t0)
    assert all(c["t_confirmed"] - t0 >= 2 * math.pi for c in conf)
    # the state goes through the scene's memo (JSON) and on
    again = SheetTracker.from_json(tr.to_json(), DetectorParams(), L, L, S, 1.0)
    t = times[-1] + dt
    again.update(t, _look(t, _paths(t, t0)))
    assert [x["id"] for x in again.tracks] == [0, 1, 2]
    still = SheetTracker(DetectorParams(), L, L, 0.0, 1.0)
    for t in times[:5]:
        still.update(t, _look(t, _paths(t, t0)[:2]))
    assert still.next_id == 10 and not still.confirmed()


def _verdict(memo, t=20.0):
    from types import SimpleNamespace

    from gridisc.analysis.sheet_fragments import verdict
    from gridisc.scene import loader
    params = loader.get("sheet").Params()
    sol = SimpleNamespace(t=t, config=SimpleNamespace(grid=SimpleNamespace(omega_sheet=1.0)))
    return verdict(sol, params, memo, 40.0)


def test_a_collapse_with_a_bound_candidate_is_a_fragment():
    """As the polar verdict: a run stopped by run.dt_floor whose last look saw a bound
    candidate fragmented then, with that candidate as its clump, confirmed or not; one
    without is not."""
    bound = {"x": 1.0, "y": 2.0, "bound": True, "energy_ratio": 0.3}
    memo = {"stop": "the time step fell below run.dt_floor=0.001 ...: a collapse",
            "candidates": [bound, {**bound, "bound": False}]}
    res = _verdict(memo)
    assert res["fragmented"] and res["collapsed"] and res["t_fragment"] == 20.0
    assert res["clumps"] == [bound] and res["n_clumps"] == 1
    assert res["t_fragment_orbits"] == pytest.approx(20.0 / (2 * math.pi))
    memo["candidates"] = [{**bound, "bound": False}]
    assert _verdict(memo)["fragmented"] is False


def test_a_cadence_too_coarse_to_follow_is_said():
    """Bound candidates drifted up to 2.5 times the tracker's reach between looks and none
    was confirmed: tracking_resolved is false, and the note asks for 40 x 2.5 = 100 looks."""
    res = _verdict({"bound_seen": {"looks": 7, "drift_over_reach": 2.5}})
    assert res["tracking_resolved"] is False and res["fragmented"] is False
    assert "detect_per_orbit >= 100" in res["tracking_note"]
    assert _verdict({})["tracking_resolved"] is None
