"""numba kernels of the reference Godunov-HLLC solver (driven by :mod:`gridisc.reference.hllc`).

Layout: every cell array is ``[k, i]`` with 4 variable rows k and i the cell over the whole grid
including ``ng`` ghost cells each side; active cells are ``i0 <= i < i1``. Face j is the left
(inner) face of cell j, so face arrays have one more column and the active faces are
``i0 <= j <= i1``. ``wl[:, j]`` / ``wr[:, j]`` are the states just left / right of face j.

Primitives ``w = (rho, u, p, vphi)``; conserved per unit length (planar) or per unit area
(cylindrical) ``U = (rho, rho u, E, rho r vphi)`` with ``E = p/(gamma-1) + rho u^2/2``: the
azimuthal kinetic energy is not in E (it is carried by the angular momentum), so the centrifugal
force appears as a work term in the energy equation. Row 3 is the passive scalar vphi of the
Riemann problem; planar runs carry it as zeros. Geometry reaches the kernels only through arrays:
planar runs pass ``inv_r = grav = 0`` (no curvature, no gravity), area = 1 and area_l = 0.

Boundary codes: 0 outflow, 1 reflecting, 2 open, 3 fixed. Limiter codes: 0 minmod, 1 van Leer,
2 MC. All kernels mutate their outputs in place and allocate nothing.

Speed: each public kernel hands 1D row views to a private ``_*_rows`` loop that starts at 0 and is
written without branches (selects only), so that LLVM vectorises it; the runtime alias checks
it inserts pass because the rows never overlap (hence always 4 rows, also in planar runs).
"""

import math

from numba import njit

from gridisc.kernels import _compile  # noqa: F401  (numba's cache directory, first)

OUTFLOW, REFLECTING, OPEN, FIXED = 0, 1, 2, 3
MINMOD, VANLEER, MC = 0, 1, 2
NVAR = 4

_JIT = dict(cache=True, error_model="numpy")


@njit(**_JIT)
def _limit(dm, dp, wmm, wmc, wvl):
    """Branch-free limiter: wmm * minmod + wmc * MC + wvl * van Leer (weights 0 or 1), 0 at extrema.

    Written with a, b = |dm|, |dp| and |dm + dp| = a + b (same signs) so that LLVM vectorises it.
    """
    a = abs(dm)
    b = abs(dp)
    mn = min(a, b)
    s = 1.0 if dm > 0.0 else -1.0
    d = s * (wmm * mn + wmc * min(2.0 * mn, 0.5 * (a + b))) + wvl * (2.0 * dm * dp / (dm + dp))
    return d if dm * dp > 0.0 else 0.0


@njit(**_JIT)
def _limiter_weights(limiter):
    """(wmm, wmc, wvl) of _limit for a limiter code."""
    wmm = 1.0 if limiter == MINMOD else 0.0
    wmc = 1.0 if limiter == MC else 0.0
    wvl = 1.0 if limiter == VANLEER else 0.0
    return wmm, wmc, wvl


@njit(**_JIT)
def limit_slope(dm, dp, limiter):
    """Limited cell difference from the one-sided differences ``dm`` (backward), ``dp`` (forward).

    0 if dm*dp <= 0; else minmod: sign*min(|dm|, |dp|); van Leer: 2 dm dp/(dm + dp);
    MC: sign*min(2|dm|, 2|dp|, |dm + dp|/2).
    """
    wmm, wmc, wvl = _limiter_weights(limiter)
    return _limit(dm, dp, wmm, wmc, wvl)


@njit(**_JIT)
def fill_ghosts(ghost_in, ghost_out, bc_in, bc_out, ng, i0, i1, w):
    """Fill the ng ghost cells of the primitives ``w`` each side (cell-centred).

    Ghost k = 1..ng from the boundary: reflecting: w[:, i0-k] = mirror of w[:, i0+k-1] (u flips
    sign); outflow: copy of the edge cell w[:, i0]; open: the copy with u clipped to u <= 0 at the
    inner and u >= 0 at the outer boundary; fixed: ``ghost_in[:, ng-k]`` (inner, increasing x) and
    ``ghost_out[:, k-1]``. Same at the outer side with w[:, i1-k] / w[:, i1-1].
    """
    for k in range(1, ng + 1):
        gi = i0 - k
        go = i1 + k - 1
        for v in range(NVAR):
            if bc_in == REFLECTING:
                w[v, gi] = w[v, i0 + k - 1]
            elif bc_in == FIXED:
                w[v, gi] = ghost_in[v, ng - k]
            else:
                w[v, gi] = w[v, i0]
            if bc_out == REFLECTING:
                w[v, go] = w[v, i1 - k]
            elif bc_out == FIXED:
                w[v, go] = ghost_out[v, k - 1]
            else:
                w[v, go] = w[v, i1 - 1]
        if bc_in == REFLECTING:
            w[1, gi] = -w[1, gi]
        elif bc_in == OPEN:
            w[1, gi] = min(w[1, gi], 0.0)
        if bc_out == REFLECTING:
            w[1, go] = -w[1, go]
        elif bc_out == OPEN:
            w[1, go] = max(w[1, go], 0.0)


@njit(**_JIT)
def _slope_rows(qm, qc, qp, cm, cp, wmm, wmc, wvl, m, d):
    """Row loop: limited difference d[j] of one primitive from cells i-1, i, i+1 (qm, qc, qp)."""
    for j in range(m):
        d[j] = _limit((qc[j] - qm[j]) * cm[j], (qp[j] - qc[j]) * cp[j], wmm, wmc, wvl)


@njit(**_JIT)
def _predict_rows(r, u, p, v, dx, inv_r, grav, first, gamma, dt, m, d0, d1, d2, d3, hr, hu, hp, hv):
    """Row loop: half-step centred state; on a positivity failure (or a forced cell) zero slopes
    (d overwritten in place) and the unevolved state. Returns the number of such cells."""
    n_first = 0
    hdt = 0.5 * dt
    for j in range(m):
        rho = r[j]
        vel = u[j]
        pre = p[j]
        vph = v[j]
        s0 = d0[j]
        s1 = d1[j]
        s2 = d2[j]
        s3 = d3[j]
        h = hdt / dx[j]
        ir = inv_r[j]
        rho_h = rho - h * (vel * s0 + rho * s1) - hdt * rho * vel * ir
        u_h = vel - h * (vel * s1 + s2 / rho) + hdt * (vph * vph * ir - grav[j])
        p_h = pre - h * (vel * s2 + gamma * pre * s1) - hdt * gamma * pre * vel * ir
        v_h = vph - h * vel * s3 - hdt * vel * vph * ir
        a0 = 0.5 * abs(s0)
        a2 = 0.5 * abs(s2)
        ok = ((first[j] == 0) & (rho - a0 > 0.0) & (pre - a2 > 0.0)
              & (rho_h - a0 > 0.0) & (p_h - a2 > 0.0))
        n_first += 0 if ok else 1
        d0[j] = s0 if ok else 0.0
        d1[j] = s1 if ok else 0.0
        d2[j] = s2 if ok else 0.0
        d3[j] = s3 if ok else 0.0
        hr[j] = rho_h if ok else rho
        hu[j] = u_h if ok else vel
        hp[j] = p_h if ok else pre
        hv[j] = v_h if ok else vph
    return n_first


@njit(**_JIT)
def _face_rows(h, d, m, left_face, right_face):
    """Row loop: face values h -/+ d/2 of one primitive."""
    for j in range(m):
        left_face[j] = h[j] - 0.5 * d[j]
        right_face[j] = h[j] + 0.5 * d[j]


@njit(**_JIT)
def reconstruct_predict(w, dx, cm, cp, inv_r, grav, first_order, gamma, dt, limiter, i0, i1,
                        slopes, wl, wr, wh):
    """MUSCL-Hancock predictor: limited linear primitives evolved by dt/2 (Toro sect. 14.4).

    For each active cell i (w, dx, inv_r = 1/r_c, grav = GM/r_c^2 cell-centred; inv_r = grav = 0
    in planar geometry), the limited difference across the cell of each primitive q is
    d = limit((q_i - q_{i-1}) cm_i, (q_{i+1} - q_i) cp_i), cm_i = dx_i/(x_i - x_{i-1}),
    cp_i = dx_i/(x_{i+1} - x_i) (stored in the scratch ``slopes``). The cell-centred half-step
    state is, with h = dt/(2 dx_i),

        rho_h  = rho  - h (u d_rho + rho d_u)     - dt/2 rho u / r
        u_h    = u    - h (u d_u + d_p / rho)     + dt/2 (vphi^2/r - GM/r^2)
        p_h    = p    - h (u d_p + gamma p d_u)  - dt/2 gamma p u / r
        vphi_h = vphi - h u d_vphi                - dt/2 u vphi / r

    and the face states are wr[:, i] = w_h - d/2 (left face of cell i) and wl[:, i+1] = w_h + d/2
    (its right face); ``wh[:, i]`` = w_h. A cell with ``first_order[i] != 0``, or whose
    reconstructed or predicted face density or pressure is not > 0 (or NaN), takes d = 0 and no
    predictor: wl[:, i+1] = wr[:, i] = wh[:, i] = w[:, i]. Returns the number of such cells.
    """
    m = i1 - i0
    wmm, wmc, wvl = _limiter_weights(limiter)
    for k in range(NVAR):
        _slope_rows(w[k, i0 - 1:i1 - 1], w[k, i0:i1], w[k, i0 + 1:i1 + 1], cm[i0:i1], cp[i0:i1],
                    wmm, wmc, wvl, m, slopes[k, i0:i1])
    n_first = _predict_rows(w[0, i0:i1], w[1, i0:i1], w[2, i0:i1], w[3, i0:i1], dx[i0:i1],
                            inv_r[i0:i1], grav[i0:i1], first_order[i0:i1], gamma, dt, m,
                            slopes[0, i0:i1], slopes[1, i0:i1], slopes[2, i0:i1], slopes[3, i0:i1],
                            wh[0, i0:i1], wh[1, i0:i1], wh[2, i0:i1], wh[3, i0:i1])
    for k in range(NVAR):
        _face_rows(wh[k, i0:i1], slopes[k, i0:i1], m, wr[k, i0:i1], wl[k, i0 + 1:i1 + 1])
    return n_first


@njit(**_JIT)
def fill_boundary_faces(w, bc_in, bc_out, i0, i1, wl, wr):
    """Outside states of the two boundary faces (face i0: wl[:, i0]; face i1: wr[:, i1]).

    From the interior face state q (wr[:, i0] or wl[:, i1]): outflow: q (a trivial Riemann
    problem, flux = F(q)); reflecting: q with u negated (a wall: zero mass, energy and angular
    momentum flux); open: like outflow while q flows out of the domain, like reflecting when it
    would flow in; fixed: the adjacent ghost cell w[:, i0-1] or w[:, i1] (first order).
    """
    for v in range(NVAR):
        wl[v, i0] = w[v, i0 - 1] if bc_in == FIXED else wr[v, i0]
        wr[v, i1] = w[v, i1] if bc_out == FIXED else wl[v, i1]
    if bc_in == REFLECTING or (bc_in == OPEN and wr[1, i0] > 0.0):
        wl[1, i0] = -wr[1, i0]
    if bc_out == REFLECTING or (bc_out == OPEN and wl[1, i1] < 0.0):
        wr[1, i1] = -wl[1, i1]


@njit(**_JIT)
def _hllc_rows(r_l, u_l, p_l, q_l, r_r, u_r, p_r, q_r, gamma, m, f0, f1, f2, f3):
    """Row loop of compute_hllc_fluxes over faces 0 <= j < m of the given views."""
    gm1 = gamma - 1.0
    for j in range(m):
        rl = r_l[j]
        ul = u_l[j]
        pl = p_l[j]
        rr = r_r[j]
        ur = u_r[j]
        pr = p_r[j]
        al = math.sqrt(gamma * pl / rl)
        ar = math.sqrt(gamma * pr / rr)
        el = pl / gm1 + 0.5 * rl * ul * ul
        er = pr / gm1 + 0.5 * rr * ur * ur
        sql = math.sqrt(rl)
        sqr = math.sqrt(rr)
        wsum = 1.0 / (sql + sqr)
        ut = (sql * ul + sqr * ur) * wsum
        ht = (sql * (el + pl) / rl + sqr * (er + pr) / rr) * wsum
        at = math.sqrt(max(gm1 * (ht - 0.5 * ut * ut), 0.0))
        sl = min(ul - al, ut - at)
        sr = max(ur + ar, ut + at)
        dl = rl * (sl - ul)
        dr = rr * (sr - ur)
        ss = (pr - pl + ul * dl - ur * dr) / (dl - dr)
        left = ss >= 0.0
        # star state on the upwind side K of the contact
        rk = rl if left else rr
        uk = ul if left else ur
        pk = pl if left else pr
        ek = el if left else er
        sk = sl if left else sr
        dk = dl if left else dr
        fac = (sk - uk) / (sk - ss)
        ps = pk + dk * (ss - uk)
        es = fac * (ek + (ss - uk) * (rk * ss + pk / (sk - uk)))
        fm = rk * fac * ss
        g1 = fm * ss + ps
        g2 = (es + ps) * ss
        # all waves to one side: the physical flux of the upwind state Q
        sup_l = sl >= 0.0
        sup = sup_l | (sr <= 0.0)
        rq = rl if sup_l else rr
        uq = ul if sup_l else ur
        pq = pl if sup_l else pr
        eq = el if sup_l else er
        fq = rq * uq
        fm = fq if sup else fm
        f0[j] = fm
        f1[j] = (fq * uq + pq) if sup else g1
        f2[j] = ((eq + pq) * uq) if sup else g2
        f3[j] = fm * (q_l[j] if left else q_r[j])


@njit(**_JIT)
def compute_hllc_fluxes(wl, wr, gamma, j0, j1, flux):
    """HLLC fluxes (Toro ch. 10) flux[:, j] from the primitive face states wl[:, j], wr[:, j],
    for faces j0 <= j < j1 (face-centred; 4 rows each).

    Wave speeds (Einfeldt/Davis as recommended by Batten et al. 1997, SIAM J. Sci. Comput. 18,
    1553): S_L = min(u_L - a_L, u~ - a~), S_R = max(u_R + a_R, u~ + a~) with Roe averages u~, H~,
    a~^2 = (gamma-1)(H~ - u~^2/2). Contact speed
    S* = (p_R - p_L + rho_L u_L (S_L - u_L) - rho_R u_R (S_R - u_R))
         / (rho_L (S_L - u_L) - rho_R (S_R - u_R)).
    Flux: F_L if S_L >= 0, F_R if S_R <= 0, else F*_K = S* U*_K + p*_K (0, 1, S*) for K = L if
    S* >= 0 and R otherwise, where U*_K = rho_K (S_K - u_K)/(S_K - S*) (1, S*, E_K/rho_K +
    (S* - u_K)(S* + p_K/(rho_K (S_K - u_K)))) and p*_K = p_K + rho_K (S_K - u_K)(S* - u_K), equal
    to Toro's F_K + S_K (U*_K - U_K). The passive scalar (row 3) is upwinded by S*: its flux is
    the mass flux times the scalar on the upwind side of the contact.
    """
    _hllc_rows(wl[0, j0:j1], wl[1, j0:j1], wl[2, j0:j1], wl[3, j0:j1],
               wr[0, j0:j1], wr[1, j0:j1], wr[2, j0:j1], wr[3, j0:j1], gamma, j1 - j0,
               flux[0, j0:j1], flux[1, j0:j1], flux[2, j0:j1], flux[3, j0:j1])


@njit(**_JIT)
def _update_rows(c0, c1, c2, c3, f0, f1, f2, f3, hr, hu, hp, hv, area, area_l, inv_vol, inv_r, grav,
                 dt, geo, m, n0, n1, n2, n3):
    """Row loop of update_conserved: cell j has faces j (inner) and j + 1 (outer)."""
    for j in range(m):
        am = area[j]
        ap = area[j + 1]
        c = dt * inv_vol[j]
        ph = hp[j] * geo
        acc = hv[j] * hv[j] * inv_r[j] - grav[j]
        src = dt * hr[j] * acc
        n0[j] = c0[j] - c * (ap * f0[j + 1] - am * f0[j])
        n1[j] = c1[j] - c * (ap * (f1[j + 1] - ph) - am * (f1[j] - ph)) + src
        n2[j] = c2[j] - c * (ap * f2[j + 1] - am * f2[j]) + src * hu[j]
        n3[j] = c3[j] - c * (area_l[j + 1] * f3[j + 1] - area_l[j] * f3[j])


@njit(**_JIT)
def _primitive_rows(c0, c1, c2, c3, inv_r, gamma, m, w0, w1, w2, w3, bad):
    """Row loop: primitives of the conserved state and the bad-cell flags; returns their number."""
    n_bad = 0
    gm1 = gamma - 1.0
    for j in range(m):
        m0 = c0[j]
        m1 = c1[j]
        vel = m1 / m0
        pres = gm1 * (c2[j] - 0.5 * m1 * vel)
        w0[j] = m0
        w1[j] = vel
        w2[j] = pres
        w3[j] = c3[j] * inv_r[j] / m0
        good = (m0 > 0.0) & (pres > 0.0) & (abs(vel) < math.inf)
        bad[j] = 0 if good else 1
        n_bad += 0 if good else 1
    return n_bad


@njit(**_JIT)
def update_conserved(u_old, flux, wh, area, area_l, inv_vol, inv_r, grav, gamma, dt, cyl,
                     i0, i1, u_new, w_new, bad):
    """Finite-volume update of the active cells, with sources at the half step.

    Planar (area = 1, area_l = 0, inv_vol = 1/dx, inv_r = grav = 0):
    U_new = U - dt/V (A_{i+1/2} F_{i+1/2} - A_{i-1/2} F_{i-1/2}).
    Cylindrical (cyl = 1; A = r_f, area_l = r_f^2 face-centred; V = (r_{i+1/2}^2 - r_{i-1/2}^2)/2,
    r = r_c, g = GM/r_c^2 cell-centred; wh = (rho, u, p, vphi)_h the half-step state of the
    cell; a = vphi_h^2/r_c - g):

        Sigma_new  = Sigma  - dt/V (A+ F0+ - A- F0-)
        (Su)_new   = (Su)   - dt/V (A+ (F1+ - p_h) - A- (F1- - p_h)) + dt rho_h a
        E_new      = E      - dt/V (A+ F2+ - A- F2-)                 + dt rho_h u_h a
        (SrV)_new  = (SrV)  - dt/V (A+ r+ F3+ - A- r- F3-)

    The momentum line is the flux divergence plus the geometric source p_h (A+ - A-)/V written so
    that a uniform pressure cancels exactly. Also writes the primitives w_new (u = m/rho,
    p = (gamma-1)(E - m u/2), vphi = L/(rho r_c)) and bad[i] = 1 where rho or p is not > 0 (or
    u not finite); returns the number of bad cells.
    """
    b = i1 + 1
    m = i1 - i0
    _update_rows(u_old[0, i0:i1], u_old[1, i0:i1], u_old[2, i0:i1], u_old[3, i0:i1],
                 flux[0, i0:b], flux[1, i0:b], flux[2, i0:b], flux[3, i0:b],
                 wh[0, i0:i1], wh[1, i0:i1], wh[2, i0:i1], wh[3, i0:i1],
                 area[i0:b], area_l[i0:b], inv_vol[i0:i1], inv_r[i0:i1], grav[i0:i1],
                 dt, 1.0 if cyl else 0.0, m,
                 u_new[0, i0:i1], u_new[1, i0:i1], u_new[2, i0:i1], u_new[3, i0:i1])
    return _primitive_rows(u_new[0, i0:i1], u_new[1, i0:i1], u_new[2, i0:i1], u_new[3, i0:i1],
                           inv_r[i0:i1], gamma, m,
                           w_new[0, i0:i1], w_new[1, i0:i1], w_new[2, i0:i1], w_new[3, i0:i1],
                           bad[i0:i1])


@njit(**_JIT)
def add_boundary_fluxes(flux, area, area_l, dt, i0, i1, bsum):
    """Accumulate dt A F through the boundary faces: bsum[0, k] += dt A_{i0} F_k(i0), bsum[1, k] at
    face i1 (positive towards +x); the angular momentum (k = 3) uses area_l = A r_f."""
    for k in range(3):
        bsum[0, k] += dt * area[i0] * flux[k, i0]
        bsum[1, k] += dt * area[i1] * flux[k, i1]
    bsum[0, 3] += dt * area_l[i0] * flux[3, i0]
    bsum[1, 3] += dt * area_l[i1] * flux[3, i1]


@njit(**_JIT)
def _crossing_rows(r, u, p, dx, gamma, m):
    t_min = math.inf
    for j in range(m):
        t_min = min(t_min, dx[j] / (abs(u[j]) + math.sqrt(gamma * p[j] / r[j])))
    return t_min


@njit(**_JIT)
def min_crossing_time(w, dx, gamma, i0, i1):
    """min over active cells of dx_i / (|u_i| + c_i), c = sqrt(gamma p/rho) (cell-centred)."""
    return _crossing_rows(w[0, i0:i1], w[1, i0:i1], w[2, i0:i1], dx[i0:i1], gamma, i1 - i0)
