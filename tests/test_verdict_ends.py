"""What a fragmentation verdict says of the clumps its tracker holds at the end, and of a
condensed clump (2026-12-25; docs/fragmentation.md, "The verdict"):

- a centrally condensed clump, fewer than min_cells cells above half its peak, is judged on
  its envelope (region_levels) and found bound, by the polar and the sheet detectors; a
  lone spike on a warm disc still is not;
- track_verdict: confirmed fragments no longer followed (fragment_lost_note), clumps bound
  and unconfirmed at the end (pending_clumps, pending_note), a collapse without a bound
  candidate (collapse_note);
- the bracket: such a collapse is inconclusive, the other two are caveats;
- cells per H over the coarser side of a polar cell;
- a cooling ramp still on in the judged interval is not full beta cooling.
"""
import math
from types import SimpleNamespace

import numpy as np

from gridisc.analysis import fragmentation as fv
from gridisc.analysis.fragments import DetectorParams, FragmentTracker, find_clumps
from gridisc.analysis.sheet_fragments import find_sheet_clumps
from gridisc.campaign.bracket import judged
from gridisc.gravity.sheet import SheetGravity

# a log grid as in the fragmentation scene's inner disc
NR, NPHI = 128, 384
RF = np.geomspace(0.4, 2.5, NR + 1)
R = np.sqrt(RF[1:] * RF[:-1])
PHI = (np.arange(NPHI) + 0.5) * 2 * np.pi / NPHI
RR, PP = np.meshgrid(R, PHI, indexing="ij")
SIG0 = 1e-3 / RR
CS2 = 0.05 ** 2 / RR
GAMMA = 5.0 / 3.0
AREA = 0.5 * (RF[1:] ** 2 - RF[:-1] ** 2) * (2 * np.pi / NPHI)


def _condensed(a, m=3e-3, r0=1.5, phi0=2.0, cold=1e-6):
    """Sigma0 + A exp(-d / 0.1) / (1 + d / a): a clump of mass m whose core (a) is below a
    cell (dr ~ 0.025 and r dphi ~ 0.025 at r0 = 1.5 for a = 0.005), nearly cold, at rest in
    the Keplerian flow."""
    d = np.hypot(RR * np.cos(PP) - r0 * math.cos(phi0), RR * np.sin(PP) - r0 * math.sin(phi0))
    prof = np.exp(-d / 0.1) / (1.0 + d / a)
    add = m * prof / np.sum(prof * AREA[:, None])
    sigma = SIG0 + add
    e = SIG0 * CS2 / (GAMMA * (GAMMA - 1.0)) + cold * add
    return sigma, e


def _find(sigma, e, params=DetectorParams()):
    return find_clumps(R, PHI, RF, sigma, np.zeros_like(sigma), np.sqrt(1.0 / RR), e, GAMMA,
                       1.0, 0.015, params)


def test_a_condensed_clump_is_bound_on_its_envelope():
    sigma, e = _condensed(0.005)
    c = _find(sigma, e)[0]
    ring = np.median(sigma[c.i_peak])
    # the clump: hundreds of times its ring's median, its cells above half the peak fewer than
    # min_cells (before 2026-12-25 it was judged on those: 1 cell, energy ratio infinite)
    assert c.peak_sigma > 300 * ring
    above_half = np.sum(sigma >= 0.5 * c.peak_sigma)
    assert above_half < DetectorParams().min_cells
    assert c.bound and c.n_cells >= DetectorParams().min_cells
    assert c.contour_used < DetectorParams().contour
    # its envelope holds most of its mass (the grown region stops at 0.5^k of the peak, well
    # above the ring median, so 20 % is a loose floor that the 1-cell region missed by far)
    assert c.mass > 0.2 * 3e-3
    # the same clump warm is not bound: growing the region does not make everything bound
    hot, e_hot = _condensed(0.005, cold=1.0)
    assert not _find(hot, e_hot)[0].bound


def test_a_resolved_clump_keeps_its_contour_region():
    sigma, e = _condensed(0.05)
    c = _find(sigma, e)[0]
    assert c.bound and c.contour_used == DetectorParams().contour
    assert np.all(sigma.ravel()[np.argsort(-sigma.ravel())[:c.n_cells]] >= 0.5 * c.peak_sigma)


def test_the_sheet_detector_grows_a_condensed_clump_too():
    n, box = 64, 16.0
    field = SheetGravity(n, n, box, box, 1.5, g=1.0 / math.pi)
    x = field.x_c[:, None]
    y = (np.arange(n) + 0.5) * field.dy
    d = np.hypot(x - 0.1, y[None, :] - 8.05)
    prof = np.exp(-d / 2.0) / (1.0 + d / 0.05)          # a core far below a cell (dx = 0.25)
    sigma = 1.0 + 40.0 * prof / prof.max() * 40.0
    e = 1e-4 * sigma
    zero = np.zeros_like(sigma)
    c = find_sheet_clumps(sigma, zero, zero, e, field, 0.0, 1.0)[0]
    assert np.sum(sigma >= 0.5 * c.peak_sigma) < DetectorParams().min_cells
    assert c.bound and c.n_cells >= DetectorParams().min_cells
    assert c.contour_used < DetectorParams().contour


def _tracker(looks, params=DetectorParams(bound_orbits=1.0)):
    """A tracker fed one clump at r = 1.5 at the looks (t, bound) given; orbit 2 pi 1.5^1.5."""
    tr = FragmentTracker(params)
    for t, bound in looks:
        phi = (2.0 + math.sqrt(1 / 1.5 ** 3) * t) % (2 * math.pi)
        c = {"r": 1.5, "phi": phi, "mass": 1e-3, "peak_sigma": 1.0, "energy_ratio": 0.1,
             "bound": bound, "n_cells": 9, "hill_radius": 0.1, "size": 0.05}
        tr.update(t, [c] if bound is not None else [], 1.0)
    return tr


ORBIT = 2 * math.pi * 1.5 ** 1.5


def test_a_clump_bound_at_the_end_is_pending():
    tr = _tracker([(0.0, True), (0.3 * ORBIT, True), (0.6 * ORBIT, True)])
    v = fv.track_verdict(tr, False, False, 0.6 * ORBIT)
    assert v["pending_clumps"] == 1 and v["fragments_alive"] is None
    assert math.isclose(v["pending_bound_fraction"], 0.6, rel_tol=1e-12)
    assert "pending_note" in v and "0.60 of bound_orbits" in v["pending_note"]
    # judged: a caveat, not a refusal (bound knots come and go in gravito-turbulence)
    run = SimpleNamespace(summary={"results": {"fragmented": False, **v}})
    why, caveats = judged(run, "fragmented")
    assert why is None and v["pending_note"] in caveats
    # a knot bound briefly at the end (0.3 of bound_orbits, below PENDING_NOTE_FRACTION) is
    # counted, but is no note: gravito-turbulence has one at almost every look
    tr = _tracker([(0.0, None), (0.3 * ORBIT, True), (0.6 * ORBIT, True)])
    v = fv.track_verdict(tr, False, False, 0.6 * ORBIT)
    assert v["pending_clumps"] == 1 and "pending_note" not in v
    assert math.isclose(v["pending_bound_fraction"], 0.3, rel_tol=1e-12)


def test_a_confirmed_fragment_lost_later_is_said():
    tr = _tracker([(0.0, True), (0.5 * ORBIT, True), (1.0 * ORBIT, True), (1.3 * ORBIT, None)])
    frag, *_ = fv.fragment_outcome(tr, {}, 1.3 * ORBIT)
    v = fv.track_verdict(tr, frag, False, 1.3 * ORBIT)
    assert frag and v["fragments_alive"] == 0 and "fragment_lost_note" in v
    run = SimpleNamespace(summary={"results": {"fragmented": True, **v}})
    assert v["fragment_lost_note"] in judged(run, "fragmented")[1]
    alive = _tracker([(0.0, True), (1.0 * ORBIT, True)])
    v = fv.track_verdict(alive, True, False, ORBIT)
    assert v["fragments_alive"] == 1 and "fragment_lost_note" not in v


def test_a_collapse_without_a_bound_candidate_is_inconclusive():
    tr = _tracker([(0.0, None)])
    memo = {"stop": "the time step fell below run.dt_floor: a collapse", "candidates": []}
    frag, _, _, collapsed = fv.fragment_outcome(tr, memo, 5.0)
    assert (frag, collapsed) == (False, True)
    v = fv.track_verdict(tr, frag, collapsed, 5.0)
    run = SimpleNamespace(summary={"results": {"fragmented": False, "collapsed": True, **v}})
    why, _ = judged(run, "fragmented")
    assert why == v["collapse_note"]


def test_cells_per_h_take_the_coarser_side():
    sigma = np.ones((NR, 24))          # 24 azimuthal cells: r dphi ~ 9 dr
    e = np.full_like(sigma, 1e-4)
    sol = SimpleNamespace(sigma=sigma, gamma=GAMMA, gm=1.0, r=R, r_f=RF)
    params = SimpleNamespace(q_active=1.5)
    n_h, r_at = fv._cells_per_h(fv._ring_cells_per_h(sol, e), np.ones(NR), R, params)
    cs = math.sqrt(GAMMA * (GAMMA - 1.0) * 1e-4)
    k = int(np.searchsorted(R, r_at))
    h = cs / math.sqrt(1.0 / R[k] ** 3)
    assert math.isclose(n_h, h / (R[k] * 2 * math.pi / 24), rel_tol=1e-12)
    assert n_h < h / (RF[k + 1] - RF[k])                # fewer than over dr alone


def test_a_cooling_ramp_still_on_is_not_full_cooling():
    # cooling rows (t, e_cooled, e_floor, floor mass fraction, nx): no floor, steady cooling
    memo = {"cooling": [[t, 0.1 * t, 0.0, 0.0, 32.0] for t in np.linspace(0, 25, 26)]}
    full = fv.cooling_judged(memo, 12.5, 25.0, 10.0, 2.0)
    assert full["cooling_fraction"] == 1.0 and not full["cooling_limited"]
    t_ramp = 2 * math.pi * 100                          # a 100-orbit ramp in a 4-orbit run
    ramped = fv.cooling_judged(memo, 12.5, 25.0, 10.0, 2.0, t_ramp=t_ramp)
    ts = 12.5 + (np.arange(20000) + 0.5) * (12.5 / 20000)
    f = np.mean(np.sin(0.5 * np.pi * ts / t_ramp) ** 2)
    # the mean of sin^2 over the interval (the verdict's closed form) against the midpoint rule
    # on 20000 points, whose error is ~ (h^2 / 24) f'' / f ~ 1e-10 relative here
    assert math.isclose(ramped["cooling_fraction"], f, rel_tol=1e-8)
    assert ramped["cooling_limited"] and "ramp" in ramped["cooling_note"]
    assert math.isclose(ramped["beta_eff"], 10.0 / ramped["cooling_fraction"], rel_tol=1e-12)
    # a ramp over before the interval changes nothing; one ending inside it counts its part
    assert fv.cooling_judged(memo, 12.5, 25.0, 10.0, 2.0, t_ramp=10.0) == full
    part = fv.cooling_judged(memo, 12.5, 25.0, 10.0, 2.0, t_ramp=20.0)["cooling_fraction"]
    ts = 12.5 + (np.arange(20000) + 0.5) * (12.5 / 20000)
    f = np.mean(np.where(ts < 20.0, np.sin(0.5 * np.pi * ts / 20.0) ** 2, 1.0))
    # the midpoint rule across the ramp's end, where f' is continuous: ~1e-9 relative
    assert math.isclose(part, f, rel_tol=1e-7)


def test_frozen_rings_do_not_set_t_turbulent():
    # a band of 8 rings, one of them frozen (unstable, H of 1e-3 cells) with alpha 30: it
    # alone lifts the band's mass-weighted alpha over alpha_cooling / 2 (its |alpha| share is 30 / 30.07)
    r = np.linspace(2.0, 9.0, 8)
    area, s = np.ones(8), np.ones(8)
    alpha = np.full(8, 0.01)
    alpha[0] = 30.0
    frozen = np.zeros(8, bool)
    frozen[0] = True
    share = fv.frozen_share(r, area, s, alpha, frozen, 2.0, 20.0)
    assert math.isclose(share, 30.0 / 30.07, rel_tol=1e-12)
    assert fv.frozen_share(r, area, s, alpha, ~frozen, 2.0, 20.0) == 0.07 / 30.07
    assert fv.frozen_share(r, area, s, alpha, frozen, 3.0, 20.0) == 0.0   # out of the band
    # the verdict: t_turbulent came from a frozen output, so it is not judged
    band = float(np.sum(alpha * s * area) / np.sum(s * area))
    series = np.array([[0.0, 0.0, 0.0, 2.0, 1.0], [10.0, band, 0.0, 0.1, 1.0]])
    out = fv.transient_verdict(series, 0.13, 10.0, True, 1.0)
    assert out["t_turbulent"] == 10.0 and out["fragment_in_transient"] is False
    out["quasi_steady"] = False
    fv.frozen_verdict({"frozen": [[0.0, 0.0], [10.0, share]]}, out, [10.0], True)
    assert out["t_turbulent"] is None and out["fragment_in_transient"] is None
    assert out["alpha_frozen_share"] == share and "alpha_note" in out
    # fragmented: quasi_steady stays False (judged), and the note does not say otherwise
    assert out["quasi_steady"] is False and "quasi_steady" not in out["alpha_note"]
    run = SimpleNamespace(summary={"results": {"fragmented": True, **out}})
    assert out["alpha_note"] in judged(run, "fragmented")[1]
    # a run begun before the record: nothing judged away
    kept = fv.transient_verdict(series, 0.13, 10.0, True, 1.0)
    fv.frozen_verdict({}, kept, [10.0], True)
    assert kept["t_turbulent"] == 10.0 and kept["alpha_frozen_share"] is None
    # continued from such a snapshot: the record from the restart on, a settled output
    # before it has none, so the share is not judged (a review found 0.0 reported there)
    part = {"quasi_steady": True, "t_turbulent": None}
    fv.frozen_verdict({"frozen": [[10.0, 0.1]]}, part, [5.0, 10.0], False)
    assert part["alpha_frozen_share"] is None and part["quasi_steady"] is True
    none = {"t_turbulent": None}
    fv.frozen_verdict({"frozen": [[10.0, 0.1]]}, none, [], True)
    assert none["alpha_frozen_share"] == 0.0              # no settled output at all


def test_a_frozen_settled_band_leaves_quasi_steady_unjudged():
    out = {"quasi_steady": True, "t_turbulent": None, "alpha_mean": 0.02}
    fv.frozen_verdict({"frozen": [[5.0, 0.2], [10.0, 0.9]]}, out, [5.0, 10.0], False)
    assert out["quasi_steady"] is None and out["alpha_frozen_share"] == 0.9
    assert "alpha_mean is theirs" in out["alpha_note"]
    # with too few settled outputs alpha_mean is NaN: the note does not call it theirs (an
    # audit found "alpha_mean is theirs" beside a blank alpha_mean, 2026-12-25)
    nan = {"quasi_steady": False, "t_turbulent": None, "alpha_mean": math.nan}
    fv.frozen_verdict({"frozen": [[5.0, 0.9]]}, nan, [5.0], False)
    assert "alpha_mean is theirs" not in nan["alpha_note"]
    assert "were it measured" in nan["alpha_note"]
    out = {"quasi_steady": True, "t_turbulent": None}
    fv.frozen_verdict({"frozen": [[5.0, 0.2], [10.0, 0.4]]}, out, [5.0, 10.0], False)
    assert out["quasi_steady"] is True and "alpha_note" not in out


def test_a_disc_never_unstable_is_inconclusive():
    params = SimpleNamespace(q_active=1.5)
    series = np.array([[t, 0.0, 0.0, q, 1.0] for t, q in ((0, 2.0), (1, 1.9), (2, 1.6))])
    v = fv.active_verdict(series, params, False)
    assert v["q_min_run"] == 1.6 and "inactive_note" in v
    run = SimpleNamespace(summary={"results": {"fragmented": False, **v}})
    assert judged(run, "fragmented")[0] == v["inactive_note"]
    series[2, 3] = 1.4                                 # one output below q_active
    assert "inactive_note" not in fv.active_verdict(series, params, False)
    assert "inactive_note" not in fv.active_verdict(series[:2], params, True)


def test_too_few_settled_outputs_are_said():
    note = fv.settled_note(2, False)["settled_note"]
    run = SimpleNamespace(summary={"results": {"fragmented": False, "settled_note": note}})
    assert note in judged(run, "fragmented")[1]
    assert fv.settled_note(fv.MIN_SETTLED, False) == {} and fv.settled_note(0, True) == {}
    assert note.endswith("raise outputs")                  # the disc's key
    # the sheet has no outputs= key: its note names its own (samples per orbit)
    from gridisc.config.layers import resolve
    from gridisc.config.convert import parse_argv
    cfg = resolve(parse_argv(["problem=sheet"]))
    assert not hasattr(cfg.sheet, "outputs") and hasattr(cfg.sheet, "samples")
    assert fv.settled_note(2, False, "raise samples (per orbit)")["settled_note"].endswith(
        "raise samples (per orbit)")


def test_a_disc_fragment_bound_before_the_regrid_is_judged_on_the_coarse_grid_too():
    """The global disc's rule as the sheet's (tests/test_regrid_sheet.py): the resolution
    samples [t, cells per H, r] of the coarse grid from the first fragment's binding on
    count when it was bound before the regrid."""
    params = SimpleNamespace(min_cells_per_h=4.0, q_active=1.5)
    memo = {"resolution": [[2.0, 1.0, 5.0], [4.0, 1.5, 5.0], [6.0, 2.0, 5.0],
                           [12.0, 9.0, 5.0], [14.0, 10.0, 5.0]]}
    early = fv._resolution_verdict(memo, params, True, 10.0, 5.0)
    assert early["resolved"] is False and early["cells_per_h_min"] == 1.5
    assert "regrid_fragment_note" in early and "resolution_note" in early
    late = fv._resolution_verdict(memo, params, True, 10.0, 13.0)
    assert late["resolved"] is True and late["cells_per_h_min"] == 9.0
    assert "regrid_fragment_note" not in late
    kept = fv._resolution_verdict(memo, params, False, 10.0, None)
    assert kept["resolved"] is True and "regrid_fragment_note" not in kept


def test_a_weak_viscosity_is_said_and_is_a_brackets_caveat():
    """q < 1 under-heats shocks by an amount that depends on the time step (problems/shock.py,
    timestep_note): a fragmentation verdict at such a q says so, with the run's cfl, and a
    bracket carries it as a caveat; q >= 1, and a run without the viscosity, say nothing."""
    def cfg(q, physics=("artificial_viscosity",)):
        return SimpleNamespace(physics=physics, artificial_viscosity=SimpleNamespace(q=q),
                               run=SimpleNamespace(cfl=0.3, solver="zeus"))
    note = fv.viscosity_note(cfg(0.5))["viscosity_note"]
    assert "q = 0.5" in note and "run.cfl (= 0.3 here)" in note
    assert fv.viscosity_note(cfg(1.0)) == {} and fv.viscosity_note(cfg(1.41)) == {}
    assert fv.viscosity_note(cfg(0.5, physics=())) == {} and fv.viscosity_note(None) == {}
    for frag in (True, False):
        run = SimpleNamespace(summary={"results": {"fragmented": frag, "viscosity_note": note}})
        assert note in judged(run, "fragmented")[1]
