"""Ring diagnostics of a self-gravitating disc: Toomre Q(r), the Sigma contrast, and the
Reynolds and gravitational stresses as alpha(r) (numpy; used by the fragmentation scene).

Arrays are the active cells, cell-centred, shape (nr, nphi); <x> is the azimuthal mean of a
ring. G = 1.

- Q(r) = c_s(r) Omega_K(r) / (pi <Sigma>), with the ring's adiabatic sound speed
  c_s^2 = gamma (gamma-1) <e> / <Sigma> and kappa = Omega_K (Keplerian epicycles).
- Reynolds stress (Lodato & Rice 2004 eq. 6; FargoCPT stress.cpp):
  T_Reyn(r) = <Sigma dvr dvphi>, dvr = vr - <Sigma vr>/<Sigma>, dvphi = vphi -
  <Sigma vphi>/<Sigma> (deviations from the mass-weighted ring means; cell-centred
  velocities: the mean of the two faces of the cell).
- Gravitational stress: T_grav = (1/4 pi G) int g_r g_phi dz over the disc's vertical extent
  (Lodato & Rice 2004 eq. 7). A 2D code knows the field in the midplane only; we take it
  constant over the thickness 2H, T_grav(r) = <g_r g_phi> 2 H / (4 pi G), H = c_s / Omega_K of
  the ring (FargoCPT uses the same form with a reference H; Gammie 2001's razor-thin form, a
  1/k-weighted sum over Fourier modes, is not this one: the two agree for modes with k H ~ 1).
  g_r, g_phi: the self-gravity (not the star's) at the cell centres (the field computed
  there, ``g_sg_r_c`` and ``g_sg_phi_c``, in the history and the snapshots alike).
- alpha(r) = (2/3) T(r) / <Sigma c_s^2> with Sigma c_s^2 = gamma (gamma-1) e (Gammie 2001:
  T = -dlnOmega/dlnr alpha Sigma c_s^2 = (3/2) alpha Sigma c_s^2 for Keplerian shear), so the
  heating balance against beta cooling gives alpha = 4 / (9 gamma (gamma-1) beta).
- A band value is the mass-weighted mean over the rings with r_lo <= r_c <= r_hi:
  sum_i alpha_i M_i / sum_i M_i, M_i = <Sigma>_i x ring area.
"""
from __future__ import annotations

import numpy as np


def cell_centred(vr_faces_full, vphi):
    """Cell-centred (vr, vphi) from vr on the inner radial faces (nr + 1 rows: the active
    faces i0..i1) and vphi on the inner azimuthal faces (nr rows)."""
    vr_c = 0.5 * (vr_faces_full[1:] + vr_faces_full[:-1])
    vphi_c = 0.5 * (vphi + np.roll(vphi, -1, axis=1))
    return vr_c, vphi_c


def toomre_q_rings(r, sigma, e, gamma, gm):
    """Q(r) of the rings (module docstring), shape (nr,)."""
    return toomre_q_means(r, sigma.mean(axis=1), e.mean(axis=1), gamma, gm)


def toomre_q_means(r, s, e_mean, gamma, gm):
    """Q(r) from the ring means <Sigma> (``s``) and <e>."""
    cs = np.sqrt(gamma * (gamma - 1.0) * e_mean / s)
    return cs * np.sqrt(gm / r ** 3) / (np.pi * s)


def sigma_contrast(sigma):
    """max over the cells of Sigma / <Sigma>_ring."""
    return float(np.max(sigma / sigma.mean(axis=1)[:, None]))


def alpha_profiles(r, sigma, e, vr_c, vphi_c, g_r, g_phi, gamma, gm):
    """(alpha_reyn(r), alpha_grav(r)), shape (nr,) each; g_r, g_phi cell-centred (or None:
    alpha_grav = 0)."""
    s = sigma.mean(axis=1)
    # mass-weighted ring means of the velocities, so the fluctuations carry no net mass flux
    mvr = (sigma * vr_c).mean(axis=1) / s
    mvp = (sigma * vphi_c).mean(axis=1) / s
    t_reyn = (sigma * (vr_c - mvr[:, None]) * (vphi_c - mvp[:, None])).mean(axis=1)
    gg = None if g_r is None else (g_r * g_phi).mean(axis=1)
    return alphas_from_means(r, s, e.mean(axis=1), t_reyn, gg, gamma, gm)


def alphas_from_means(r, s, e_mean, t_reyn, gg, gamma, gm):
    """(alpha_reyn(r), alpha_grav(r)) from the ring means <Sigma> (``s``), <e>, T_Reyn and
    <g_r g_phi> (``gg``; None: alpha_grav = 0), as the module docstring defines them."""
    pe = gamma * (gamma - 1.0) * e_mean                     # <Sigma c_s^2>
    a_reyn = (2.0 / 3.0) * t_reyn / pe
    if gg is None:
        return a_reyn, np.zeros_like(a_reyn)
    h = np.sqrt(pe / s) / np.sqrt(gm / r ** 3)                 # H = c_s / Omega_K
    t_grav = gg * 2.0 * h / (4.0 * np.pi)
    return a_reyn, (2.0 / 3.0) * t_grav / pe


def band_mean(r, ring_area, sigma, values, r_lo, r_hi):
    """Mass-weighted mean of a ring quantity over r_lo <= r <= r_hi (NaN if no ring)."""
    return band_mean_rings(r, ring_area, sigma.mean(axis=1), values, r_lo, r_hi)


def band_mean_rings(r, ring_area, s, values, r_lo, r_hi):
    """:func:`band_mean` with the rings' <Sigma> (``s``) given."""
    sel = (r >= r_lo) & (r <= r_hi)
    if not np.any(sel):
        return float("nan")
    m = s[sel] * ring_area[sel]
    return float(np.sum(values[sel] * m) / np.sum(m))
