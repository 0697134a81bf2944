"""Self-gravity dynamics: axisymmetric ring waves follow the softened WKB dispersion relation
omega^2 = kappa^2 - 2 pi G Sigma |k| e^{-|k| eps} + c_s^2 k^2 (eps = eps_hat r).

The set-up, and what makes the WKB relation apply here, are in the docstring of
:mod:`gridisc.campaign.self_gravity_waves`, which makes and measures the runs.
"""
import math

import numpy as np
import pytest

from gridisc.campaign.self_gravity_waves import AMP, measured_omega2


def test_ring_oscillation_frequency(tmp_path):
    """Q = 1.5, kH = 0.8, eps_h = 0.3 at nr = 300 (41 cells per wavelength), 1.5 periods:
    measured omega^2 = 0.9995 of the theory (0.05 %)."""
    w2, th, amps = measured_omega2(tmp_path, 1.5, 0.8, 1.5)
    # the self-gravity term is as large as omega^2 here (1.01 of it), so 5 % in omega^2
    # resolves it to 5 %
    assert th["sg"] > 0.8 * th["omega2"]
    # the 5 % (measured 0.05 %; 1.2 % over 3 periods at nr = 600, from phase mixing)
    assert w2 == pytest.approx(th["omega2"], rel=0.05)
    # the test can fail: without the self-gravity term the relation is 2x the measured omega^2
    assert not w2 == pytest.approx(th["omega2"] + th["sg"], rel=0.5)
    assert np.max(np.abs(amps)) < 2 * AMP         # a pure oscillation, not an instability


def test_ring_growth_rate(tmp_path):
    """Q = 0.6 < 1: the same relation gives omega^2 < 0; the standing wave grows as
    cosh(gamma t). Measured gamma = 0.995 of the theory over t = 2 pi / gamma (x 280)."""
    w2, th, amps = measured_omega2(tmp_path, 0.6, 0.8, 1.0)
    assert th["omega2"] < 0
    gam, gam_th = math.sqrt(-w2), math.sqrt(-th["omega2"])
    assert gam == pytest.approx(gam_th, rel=0.10)     # the 10 % (measured 0.5 %)
    assert amps[-1] > 100 * AMP                          # it did grow, and stayed linear:
    assert amps[-1] < 1e-2
    # the actual kappa matters: the Keplerian kappa gives a rate 10 % higher (kappa^2 is
    # 7.8 % above Omega_K^2 here, from the disc's own gravity)
    gam_kep = math.sqrt(-th["omega2_kepler_kappa"])
    assert gam_kep > 1.08 * gam


def test_ring_oscillation_without_self_gravity(tmp_path):
    """The same disc without self-gravity: omega^2 = kappa^2 + c_s^2 k^2 (the measurement,
    not the self-gravity, is what this checks; 1 %, measured 0.03 %)."""
    w2, th, _ = measured_omega2(tmp_path, 1.5, 0.8, 1.5, sg=False)
    assert w2 == pytest.approx(th["omega2"], rel=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("eps_h,q,kh", [(e, 1.5, kh) for e in (0.3, 0.6, 1.2) for kh in
                                        (0.5, 0.8)] + [(0.3, 0.6, 0.8), (1.2, 0.6, 0.8)])
def test_dispersion_converged(tmp_path, eps_h, q, kh):
    """nr = 600 (82 cells per wavelength), cfl 0.25: 2 % in omega^2 for every eps_h.

    Left out: Q = 0.6, kH = 0.8, eps_h = 0.6, where omega^2 = 0.06 kappa^2 is near marginal;
    there omega = sqrt(omega^2) varies fast with r, the standing wave phase-mixes within its
    one long period, and the measured omega^2 is 0.11 (an error of 5 % of kappa^2)."""
    w2, th, _ = measured_omega2(tmp_path, q, kh, 1.5 if q > 1 else 1.0, nr=600, eps_h=eps_h,
                                cfl=0.25)
    # phase mixing over 1.5 periods leaves < 0.5 %; 2 % keeps the assertion robust
    assert w2 == pytest.approx(th["omega2"], rel=0.02)
