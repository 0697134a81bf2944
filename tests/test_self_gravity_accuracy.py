"""FFT self-gravity against analytic and independent references: Kuzmin disc, FargoCPT check."""
import numpy as np
import pytest

from gridisc.analysis.self_gravity_accuracy import direct_sum, kuzmin_errors, orders
from gridisc.gravity.fft import FFTProvider
from gridisc.mesh.grid import Grid
from gridisc.gravity.field import Params, SelfGravityField


@pytest.fixture(scope="module")
def fft(tmp_path_factory):
    return FFTProvider(wisdom=tmp_path_factory.mktemp("wisdom") / "w.json")


def test_kuzmin_second_order(fft):
    """Softened Kuzmin disc (plummer, eps_hat = 1.2 * 0.1), r = 0.02-20 a, errors on 0.1-3 a.

    Measured here: g_r 8.8e-3, 2.2e-3, 5.7e-4 and Pot 1.4e-3, 3.4e-4, 8.6e-5 at nr = nphi =
    128, 256, 512: orders 1.99, 1.97 (g_r) and 2.00, 2.00 (Pot). The reference's own error
    (the inner hole's O((rmin/r)^4) remainder) is < 3e-5 there, 5 % of the finest error.
    """
    rows = [kuzmin_errors(n, fft=fft) for n in (128, 256, 512)]
    for r in rows:
        print(f"Kuzmin nr={r['nr']}: err Pot {r['err_pot']:.2e}, err g_r {r['err_gr']:.2e}")
    for key in ("err_gr", "err_pot"):
        o = orders(rows, key)
        print(key, "orders", o)
        # second order: the reference's own 5 % of the finest error can move an order
        # estimate by log2(1.05) = 0.07, so 2 - 0.07 - round-off margin
        assert min(o) > 1.9
    assert rows[-1]["err_gr"] < 1e-3  # and small in absolute terms at 512 x 512


def test_fargocpt_direct_sum_with_true_areas(fft):
    """FargoCPT's test: 128x256, r = 1-12.5, Sigma ~ 1/r, symmetric kernel h = 0.05; direct sum
    with the true cell areas; <g_r>_phi within 1.4e-3 for r > 2. Measured 3.2e-5: the two mass
    quadratures differ by (du/2) coth(du/2) - 1 = du^2/12 = 3.1e-5, which is all of it."""
    g = Grid(128, 1.0, 12.5, nphi=256, spacing="log")
    sigma = np.repeat((1e-3 / g.r_c)[:, None], g.nphi, axis=1)
    p = Params(kernel="symmetric", h=0.05)
    gr, _ = SelfGravityField(g, p, fft).compute_centres(sigma)
    mass = sigma[g.active] * (g.vol_c[g.active] * g.dphi)[:, None]
    ref = direct_sum(g, sigma, p, mass=mass, cols=[0])[0][:, 0]
    err = np.abs(gr.mean(axis=1) / ref - 1)[g.r_c_active > 2]
    print(f"FargoCPT check: max rel error of <g_r> for r > 2: {err.max():.2e}")
    assert err.max() < 1.4e-3
