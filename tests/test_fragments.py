"""The fragment detector on synthetic Sigma fields (gridisc.analysis.fragments).

A log polar grid (gridisc.mesh.grid.Grid), a power-law disc Sigma = 1e-3 / r in Keplerian rotation,
and on top of it Gaussian clumps (cold, dense, moving with the Keplerian velocity of their
centre) or a warm logarithmic spiral ridge in sheared Keplerian rotation.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from gridisc.analysis.fragments import (Clump, DetectorParams, FragmentTracker, find_clumps,
                                        _pair_energy)
from gridisc.mesh.grid import Grid

GAMMA = 1.4
EPS_HAT = 0.3 * 0.05          # the solver's default eps_h h
SIGMA_BG = 1e-3


def disc(nr=256, nphi=768, h=0.05):
    g = Grid(nr, 0.4, 2.5, nphi=nphi, spacing="log")
    r_c, r_f, phi_c = g.r_c_active, g.r_f[g.i0:g.i1 + 1], g.phi_c
    R, P = np.meshgrid(r_c, phi_c, indexing="ij")
    sigma = SIGMA_BG / R
    cs2 = (h * h) / R                                       # c_s = h v_K
    f = dict(r_c=r_c, phi_c=phi_c, r_f=r_f, R=R, P=P, sigma=sigma,
             vr=np.zeros_like(R), vphi=np.sqrt(1.0 / R), e=sigma * cs2 / (GAMMA * (GAMMA - 1)))
    return f


def add_clump(f, r0, phi0, mass, width, cs=0.02):
    """A Gaussian of the given mass and width (Cartesian distance), moving with the Keplerian
    velocity of its centre (a rigid translation), at sound speed cs (cold)."""
    R, P = f["R"], f["P"]
    x, y = R * np.cos(P), R * np.sin(P)
    x0, y0 = r0 * math.cos(phi0), r0 * math.sin(phi0)
    s_cl = mass / (2 * math.pi * width ** 2) * np.exp(-((x - x0) ** 2 + (y - y0) ** 2)
                                                      / (2 * width ** 2))
    v0 = math.sqrt(1.0 / r0)
    vx0, vy0 = -v0 * math.sin(phi0), v0 * math.cos(phi0)
    # the clump's velocity in the local (r, phi) basis, blended by mass with the disc's
    vr_cl = vx0 * np.cos(P) + vy0 * np.sin(P)
    vp_cl = -vx0 * np.sin(P) + vy0 * np.cos(P)
    tot = f["sigma"] + s_cl
    f["vr"] = (f["sigma"] * f["vr"] + s_cl * vr_cl) / tot
    f["vphi"] = (f["sigma"] * f["vphi"] + s_cl * vp_cl) / tot
    f["e"] = f["e"] + s_cl * cs * cs / (GAMMA * (GAMMA - 1))
    f["sigma"] = tot
    return f


def detect(f, **kw):
    return find_clumps(f["r_c"], f["phi_c"], f["r_f"], f["sigma"], f["vr"], f["vphi"], f["e"],
                       GAMMA, 1.0, EPS_HAT, DetectorParams(**kw))


# contour=0.01: the region reaches the Gaussian's tail (the default 0.5 keeps only the core,
# which holds half of a Gaussian's mass), so the found mass can be compared with the whole clump
FULL = dict(contour=0.01)


def test_bound_gaussian_clump_found_with_its_mass():
    m, w = 2e-3, 0.025                   # Hill radius 1.2 (m/3)^(1/3) = 0.105 = 4.2 w
    f = add_clump(disc(), 1.2, 1.0, m, w)
    clumps = detect(f, **FULL)
    bound = [c for c in clumps if c.bound]
    assert len(bound) == 1
    c = bound[0]
    # 5 %: the contour (the ring median, ~1 % of the peak, there) leaves out ~1-2 % of the
    # Gaussian's tail and the region adds the disc under it (~1 %); the rest is quadrature
    assert c.mass == pytest.approx(m, rel=0.05)
    # the centre within a cell (0.009 at r = 1.2): the mass-weighted centre of a symmetric blob
    assert math.hypot(c.r * math.cos(c.phi) - 1.2 * math.cos(1.0),
                      c.r * math.sin(c.phi) - 1.2 * math.sin(1.0)) < 0.009
    # cold (c_s = 0.02) and co-moving: thermal and kinetic energy a small part of the binding
    assert c.energy_ratio < 0.3
    assert c.e_grav < 0 and c.e_th > 0 and c.e_kin >= 0
    assert c.hill_radius == pytest.approx(c.r * (c.mass / 3) ** (1 / 3), rel=1e-12)


def test_same_clump_hot_is_unbound():
    """The same clump at a sound speed whose thermal energy exceeds its binding: unbound."""
    f = add_clump(disc(), 1.2, 1.0, 2e-3, 0.025, cs=0.3)
    clumps = detect(f, **FULL)
    assert clumps and not any(c.bound for c in clumps)
    assert clumps[0].energy_ratio > 1


def test_gaussian_binding_energy_against_the_analytic_value():
    """Unsoftened, a 2D Gaussian sheet has E_grav = -G m^2 sqrt(pi) / (4 w)."""
    m, w = 2e-3, 0.025
    f = add_clump(disc(), 1.2, 1.0, m, w)
    s_cl = f["sigma"] - SIGMA_BG / f["R"]
    sel = s_cl > 1e-4 * s_cl.max()          # the Gaussian out to 4.3 w: 1e-4 of its mass left
    x = (f["R"] * np.cos(f["P"]))[sel]
    y = (f["R"] * np.sin(f["P"]))[sel]
    area = 0.5 * (f["r_f"][1:] ** 2 - f["r_f"][:-1] ** 2)[:, None] * (2 * math.pi / 768)
    mm = (s_cl * area)[sel]
    e = _pair_energy(x, y, mm, np.zeros_like(x))
    # the pair sum leaves out each cell's own energy, -1/2 G m_c^2 <1/d>_cell, with
    # <1/d> = (4 ln(1 + sqrt 2) - 4 (sqrt 2 - 1) / 3) / a for a square of side a (the cells
    # here are within 15 % of square): that is O(cell / w) of the total, ~10 % at w = 2.8 cells
    a = np.sqrt(np.broadcast_to(area, f["R"].shape)[sel])
    self_e = -0.5 * np.sum(mm ** 2 * (4 * math.log(1 + math.sqrt(2))
                                      - 4 * (math.sqrt(2) - 1) / 3) / a)
    # 5 %: the neighbouring cells' pairs as point masses underestimate their <1/d> (1/d is
    # convex), an O((cell / w)^2) ~ 3 % error at w = 2.8 cells, plus the square-cell estimate
    # of the self term for cells of aspect 1.15
    assert e + self_e == pytest.approx(-m * m * math.sqrt(math.pi) / (4 * w), rel=0.05)


def spiral(f, amp=20.0, width=0.03, pitch_deg=15.0, h=0.1):
    """A logarithmic spiral ridge phi = phi_s + ln(r)/tan(pitch), Gaussian across it (width in
    units of r along phi), warm (c_s = h v_K), with the disc's sheared Keplerian velocity."""
    R, P = f["R"], f["P"]
    psi = (P - 0.5 - np.log(R) / math.tan(math.radians(pitch_deg)) + math.pi) % (2 * math.pi) \
        - math.pi
    ridge = amp * np.exp(-(psi / width) ** 2 / 2)
    f["sigma"] = f["sigma"] * (1 + ridge)
    f["e"] = f["sigma"] * (h * h / R) / (GAMMA * (GAMMA - 1))
    return f


def test_warm_spiral_arm_is_not_a_fragment():
    f = spiral(disc())
    clumps = detect(f)
    # the arm is overdense: candidates exist (peak 21 x the disc, ~17 x the ring mean) ...
    assert clumps
    # ... but none is bound: Q ~ 1.5 in the arm with c_s = 0.1 v_K, and its Hill-truncated
    # pieces hold far more thermal energy than binding
    assert not any(c.bound for c in clumps)
    assert min(c.energy_ratio for c in clumps) > 1
    # also with the low contour (the arm's regions then run along the ridge to the Hill radius)
    assert not any(c.bound for c in detect(f, **FULL))


def ring_of_clumps(n, mass=3e-3, width=0.05, r0=1.2, cs=0.02, h=0.05):
    """n equal Gaussian clumps spaced evenly on one ring (a ring breaking up)."""
    f = disc(h=h)
    for k in range(n):
        f = add_clump(f, r0, 0.3 + 2 * math.pi * k / n, mass, width, cs=cs)
    return f


@pytest.mark.parametrize("n", [1, 4, 6, 8])
def test_a_ring_that_breaks_up_is_seen(n):
    """n bound clumps of 3e-3 M_star on one ring are all found. The ring mean they raise
    would hide them: at width 0.05 the peaks stand 48, 14, 9.6 and 7.3 times above their
    ring's mean for n = 1, 4, 6, 8 (below the threshold 10 from n = 6 on), but 230 times
    above its median."""
    f = ring_of_clumps(n)
    i = int(np.argmax(f["sigma"].max(axis=1)))
    if n >= 6:                                  # the case the mean-based threshold missed
        assert f["sigma"][i].max() < 10 * f["sigma"][i].mean()
    bound = [c for c in detect(f) if c.bound]
    assert len(bound) == n
    # each where it was put: the centres within a clump width of the injected ones
    want = sorted((0.3 + 2 * math.pi * k / n) % (2 * math.pi) for k in range(n))
    got = sorted(c.phi for c in bound)
    assert np.allclose(got, want, atol=0.05 / 1.2)
    assert all(c.energy_ratio < 0.2 for c in bound)     # cold, co-moving: 0.06 each


def test_a_ring_of_warm_overdensities_is_not_bound():
    """The same ring of eight overdensities, hot (c_s = 0.3 v_K-ish): seen, none bound."""
    clumps = detect(ring_of_clumps(8, cs=0.3))
    assert len(clumps) == 8 and not any(c.bound for c in clumps)


def test_an_extended_cold_clump_of_low_contrast_is_found():
    """A broad cold clump standing only 7 times above its ring's median (6 times its mean)
    in a cold disc (h = 0.01): below the candidate threshold 10, but a local maximum above
    bound_threshold = 5 whose region is bound is a fragment."""
    r0, w = 1.5, 0.08
    f = add_clump(disc(h=0.01), r0, 1.0, 6 * (SIGMA_BG / r0) * 2 * math.pi * w * w, w,
                  cs=0.003)
    i = int(np.argmax(f["sigma"].max(axis=1)))
    assert f["sigma"][i].max() < 10 * np.median(f["sigma"][i])
    assert not detect(f, bound_threshold=10.0)             # the threshold alone misses it
    bound = [c for c in detect(f) if c.bound]
    assert len(bound) == 1
    assert abs(bound[0].r - r0) < w and abs(bound[0].phi - 1.0) < w / r0


def test_weak_unbound_maxima_are_not_reported():
    """Local maxima between bound_threshold and threshold are kept only when bound: the same
    low-contrast clump in a warm disc (h = 0.05) is not in the list at all."""
    r0, w = 1.5, 0.08
    f = add_clump(disc(h=0.05), r0, 1.0, 6 * (SIGMA_BG / r0) * 2 * math.pi * w * w, w,
                  cs=0.003)
    assert detect(f) == []


def test_two_separated_clumps_count_as_two():
    f = add_clump(disc(), 1.0, 1.0, 2e-3, 0.02)
    f = add_clump(f, 1.7, 4.0, 3e-3, 0.03)
    bound = [c for c in detect(f, **FULL) if c.bound]
    assert len(bound) == 2
    # heaviest peak first is not guaranteed: compare by position; masses within 5 % as above
    by_r = sorted(bound, key=lambda c: c.r)
    assert by_r[0].mass == pytest.approx(2e-3, rel=0.05)
    assert by_r[1].mass == pytest.approx(3e-3, rel=0.05)


def test_clump_across_the_phi_seam_is_one_clump():
    m = 2e-3
    f = add_clump(disc(), 1.2, 0.003, m, 0.025)       # centred next to phi = 0
    bound = [c for c in detect(f, **FULL) if c.bound]
    assert len(bound) == 1
    assert bound[0].mass == pytest.approx(m, rel=0.05)      # 5 %: as for the clump above
    # the centre near phi = 0 (either side): within a cell of 0.003 rad
    assert min(bound[0].phi, 2 * math.pi - bound[0].phi) < 0.003 + 0.009 / 1.2


def test_tracker_confirms_after_bound_orbits_and_follows_the_orbit():
    r0, m, w = 1.2, 2e-3, 0.025
    omega = r0 ** -1.5
    period = 2 * math.pi / omega
    params = DetectorParams(bound_orbits=1.0, **FULL)
    tr = FragmentTracker(params)
    seen = []
    # outputs every 0.3 orbit; the clump starts just before the seam and crosses it
    for k in range(6):
        t = 0.3 * period * k
        phi = (2 * math.pi - 0.4 + omega * t) % (2 * math.pi)
        f = add_clump(disc(nr=128, nphi=384), r0, phi, m, w)
        clumps = [c for c in find_clumps(f["r_c"], f["phi_c"], f["r_f"], f["sigma"], f["vr"],
                                         f["vphi"], f["e"], GAMMA, 1.0, EPS_HAT, params)]
        tr = FragmentTracker.from_json(tr.to_json(), params)      # through its JSON state
        tr.update(t, clumps, 1.0)
        seen.append((t, [d["id"] for d in tr.confirmed()]))
    # bound from t = 0, so confirmed at the first output with t >= 1 orbit: 0.3 k >= 1, k = 4
    assert [bool(ids) for _, ids in seen] == [False] * 4 + [True] * 2
    conf = tr.confirmed()
    assert len(conf) == 1 and conf[0]["alive"]
    assert conf[0]["t_first_bound"] == 0.0
    assert conf[0]["t_confirmed"] == pytest.approx(1.2 * period)
    assert tr.first_fragment_time == 0.0
    live = [t_ for t_ in tr.tracks if t_["alive"]]
    assert len(live) == 1 and live[0]["n_outputs"] == 6     # matched at every output


def test_tracker_resets_when_a_clump_becomes_unbound():
    tr = FragmentTracker(DetectorParams(bound_orbits=1.0))
    period = 2 * math.pi

    def clump(bound):
        return Clump(r=1.0, phi=0.0, mass=1e-3, peak_sigma=1.0, energy_ratio=0.5 if bound
                     else 2.0, bound=bound, n_cells=20, hill_radius=0.07, size=0.02)
    # a clump that stays at phi = 0 would not follow its orbit: move it with Omega = 1
    for k, b in enumerate([True, True, False, True, True, True, True]):
        t = 0.4 * period * k
        c = clump(b)
        c.phi = t % (2 * math.pi)
        tr.update(t, [c], 1.0)
    # bound again from k = 3 (t = 1.2 P), confirmed at k = 6 (t = 2.4 P >= 1.2 P + P)
    conf = tr.confirmed()
    assert len(conf) == 1
    assert conf[0]["t_first_bound"] == pytest.approx(1.2 * period)
    assert conf[0]["t_confirmed"] == pytest.approx(2.4 * period)


def test_bad_thresholds_are_config_errors():
    from gridisc.errors import ConfigError
    for kw in ({"threshold": 0.5}, {"contour": 1.5}, {"min_cells": 0}):
        with pytest.raises(ConfigError):
            DetectorParams(**kw)


def test_tracker_keeps_two_orbiting_clumps_apart():
    """Two bound clumps on their Keplerian orbits (r = 1 and 1.3) keep their own ids; outputs
    0.2 orbit apart move the inner one 1.3 rad, far more than the clumps' separation at the
    start, so position alone (without the orbit prediction) would swap them."""
    tr = FragmentTracker(DetectorParams(bound_orbits=0.5))
    for k in range(5):
        t = 0.2 * 2 * math.pi * k
        cl = [Clump(r=r, phi=(0.3 * n + t * r ** -1.5) % (2 * math.pi), mass=1e-3,
                    peak_sigma=1.0, energy_ratio=0.5, bound=True, n_cells=20,
                    hill_radius=0.07 * r, size=0.02) for n, r in enumerate((1.0, 1.3))]
        tr.update(t, cl[::-1] if k % 2 else cl, 1.0)      # the order must not matter
    ids = {round(d["r"], 6): d["id"] for d in tr.tracks}
    assert len(tr.tracks) == 2 and ids == {1.0: 0, 1.3: 1}
    assert all(d["n_outputs"] == 5 for d in tr.tracks)


def test_a_clumps_kinetic_energy_is_taken_against_the_smoothed_stars_flow():
    """With point_mass.smoothing the disc rotates at the smoothed star's circular speed; a
    clump moving with that flow has the same e_kin as one in the unsmoothed Keplerian flow
    measured against it, and measured against the unsmoothed flow instead it gains the
    shear between them (before 2026-12-25 the detector always took sqrt(GM / r))."""
    from gridisc.physics.point_mass import circular_velocity
    eps = 0.3
    f = add_clump(disc(), 1.2, 1.0, 2e-3, 0.025)
    g = dict(f)
    g["vphi"] = f["vphi"] - np.sqrt(1.0 / f["R"]) + circular_velocity(f["R"], 1.0, eps)
    args = [g[k] for k in ("r_c", "phi_c", "r_f", "sigma", "vr", "vphi", "e")]
    plain = detect(f, **FULL)[0]
    smoothed = find_clumps(*args, GAMMA, 1.0, EPS_HAT, DetectorParams(**FULL), smoothing=eps)[0]
    wrong = find_clumps(*args, GAMMA, 1.0, EPS_HAT, DetectorParams(**FULL))[0]
    # the same velocity field relative to its background: the same e_kin to round-off
    assert smoothed.e_kin == pytest.approx(plain.e_kin, rel=1e-9)
    assert wrong.e_kin > 1.01 * plain.e_kin
