"""Exact Riemann solver for the 1D Euler equations of an ideal gas (Toro 2009, ch. 4).

The solution of the Riemann problem with left state ``(rho_l, u_l, p_l)`` for x < x0 and right
state ``(rho_r, u_r, p_r)`` for x > x0 is self-similar in ``xi = (x - x0)/t``. It consists of a
left wave (shock or rarefaction), a contact moving at the star velocity ``u*`` and a right wave,
with the star pressure ``p*`` the root of Toro's pressure function

    f(p) = f_L(p) + f_R(p) + (u_r - u_l),

    f_K(p) = (p - p_K) sqrt(A_K / (p + B_K))                   if p > p_K (shock),
    f_K(p) = 2 a_K/(gamma-1) [(p/p_K)^((gamma-1)/(2 gamma)) - 1]  if p <= p_K (rarefaction),

with A_K = 2/((gamma+1) rho_K), B_K = p_K (gamma-1)/(gamma+1), a_K = sqrt(gamma p_K/rho_K)
(Toro eqs. 4.5-4.8), and u* = (u_l + u_r)/2 + (f_R(p*) - f_L(p*))/2 (eq. 4.9). ``f`` increases
monotonically in p, so the root is found by Newton-Raphson from Toro's adaptive initial guess
(PVRS, two-rarefaction or two-shock, sect. 9.5.1), safeguarded by a bracket (a step leaving the
bracket becomes a bisection), until the relative change 2|p_new - p|/(p_new + p) < tol.

Vacuum (Toro sect. 4.6) is handled: a side given as rho = 0 and p = 0 is a vacuum (the other
side then expands into it through a rarefaction ending at the front u_K +- 2 a_K/(gamma-1)); and
vacuum is generated between two rarefactions when 2 a_l/(gamma-1) + 2 a_r/(gamma-1) <= u_r - u_l.
In a vacuum region rho = 0, p = 0 and the reported velocity (undefined for no gas) is u = xi
clipped to the vacuum front speeds, which is continuous with the rarefaction fans at the fronts.

Everything is vectorised NumPy; none of it is on a hot path.
"""

import math

import numpy as np

from gridisc.errors import ConfigError

_MAX_ITER = 200


def _check_gamma(gamma):
    gamma = float(gamma)
    if not math.isfinite(gamma) or gamma <= 1.0:
        raise ConfigError(f"gamma must be a finite number > 1 for an ideal gas, got {gamma!r}")
    return gamma


def _check_side(rho, u, p, side):
    """Validate one initial state; returns floats. rho = p = 0 is a vacuum side."""
    rho, u, p = float(rho), float(u), float(p)
    for name, value in (("rho", rho), ("u", u), ("p", p)):
        if not math.isfinite(value):
            raise ConfigError(f"{side} state: {name} must be finite, got {value!r}")
    if rho < 0.0 or p < 0.0:
        raise ConfigError(f"{side} state: density and pressure must be >= 0, "
                          f"got rho={rho!r}, p={p!r}")
    if (rho == 0.0) != (p == 0.0):
        raise ConfigError(
            f"{side} state: rho={rho!r}, p={p!r}; give either rho > 0 and p > 0, "
            "or rho = 0 and p = 0 for a vacuum"
        )
    return rho, u, p


def _pressure_function(p, rho_k, p_k, a_k, gamma):
    """Toro's f_K(p) and its derivative (eqs. 4.6, 4.7, 4.37)."""
    if p > p_k:  # shock
        a_coef = 2.0 / ((gamma + 1.0) * rho_k)
        b_coef = p_k * (gamma - 1.0) / (gamma + 1.0)
        q = math.sqrt(a_coef / (p + b_coef))
        return (p - p_k) * q, q * (1.0 - 0.5 * (p - p_k) / (p + b_coef))
    ratio = p / p_k  # rarefaction
    z = 0.5 * (gamma - 1.0) / gamma
    f = 2.0 * a_k / (gamma - 1.0) * (ratio**z - 1.0)
    df = ratio ** (-0.5 * (gamma + 1.0) / gamma) / (rho_k * a_k) if p > 0.0 else math.inf
    return f, df


def _initial_guess(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, gamma):
    """Toro's adaptive guess (sect. 9.5.1): PVRS, two-rarefaction or two-shock."""
    du = u_r - u_l
    p_min, p_max = min(p_l, p_r), max(p_l, p_r)
    p_pv = max(0.0, 0.5 * (p_l + p_r) - 0.125 * du * (rho_l + rho_r) * (a_l + a_r))
    if p_max / p_min <= 2.0 and p_min <= p_pv <= p_max:
        guess = p_pv
    elif p_pv < p_min:
        z = 0.5 * (gamma - 1.0) / gamma
        num = a_l + a_r - 0.5 * (gamma - 1.0) * du
        guess = (num / (a_l / p_l**z + a_r / p_r**z)) ** (1.0 / z)
    else:
        gm = (gamma - 1.0) / (gamma + 1.0)
        g_l = math.sqrt(2.0 / ((gamma + 1.0) * rho_l) / (p_pv + gm * p_l))
        g_r = math.sqrt(2.0 / ((gamma + 1.0) * rho_r) / (p_pv + gm * p_r))
        guess = (g_l * p_l + g_r * p_r - du) / (g_l + g_r)
    return guess if guess > 0.0 else 1e-6 * p_min


def _solve_pressure(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, gamma, tol):
    """Root of f(p) = f_L + f_R + du by bracketed Newton-Raphson (no vacuum generated)."""

    def f_total(p):
        f_l, df_l = _pressure_function(p, rho_l, p_l, a_l, gamma)
        f_r, df_r = _pressure_function(p, rho_r, p_r, a_r, gamma)
        return f_l + f_r + (u_r - u_l), df_l + df_r

    lo, hi = 0.0, math.inf  # f(lo) < 0 < f(hi); f(0) < 0 because no vacuum is generated
    p = _initial_guess(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, gamma)
    for _ in range(_MAX_ITER):
        f, df = f_total(p)
        if f == 0.0:
            return p
        if f < 0.0:
            lo = p
        else:
            hi = p
        p_new = p - f / df
        if not (lo < p_new < hi):
            p_new = 0.5 * (lo + hi) if math.isfinite(hi) else 2.0 * p
        if 2.0 * abs(p_new - p) / (p_new + p) < tol:
            return p_new
        p = p_new
    raise RuntimeError(f"exact Riemann solver: no convergence in {_MAX_ITER} iterations (p={p!r})")


class _Solution:
    """The wave pattern of one Riemann problem as a list of regions in xi.

    ``regions`` is a list of ``(xi_lo, xi_hi, kind, data)`` covering (-inf, inf) in order, with
    kind one of "const" (data = (rho, u, p)), "fan_l", "fan_r" (data = the unperturbed state) or
    "vacuum" (data = the speeds of its two fronts). A point belongs to the region with
    xi_lo <= xi < xi_hi.
    """

    def __init__(self, left, right, gamma, tol):
        self.gamma = g = _check_gamma(gamma)
        rho_l, u_l, p_l = self.left = _check_side(*left, "left")
        rho_r, u_r, p_r = self.right = _check_side(*right, "right")
        if rho_l == 0.0 and rho_r == 0.0:
            raise ConfigError("both Riemann states are vacuum (rho = p = 0); give gas on one side")
        a_l = math.sqrt(g * p_l / rho_l) if rho_l > 0.0 else 0.0
        a_r = math.sqrt(g * p_r / rho_r) if rho_r > 0.0 else 0.0
        self.a_l, self.a_r = a_l, a_r
        inf = math.inf
        if rho_r == 0.0:  # right vacuum: left rarefaction into it
            front = u_l + 2.0 * a_l / (g - 1.0)
            self.p_star, self.u_star = 0.0, front
            self.regions = [(-inf, u_l - a_l, "const", self.left),
                            (u_l - a_l, front, "fan_l", self.left),
                            (front, inf, "vacuum", (front, front))]
            return
        if rho_l == 0.0:  # left vacuum
            front = u_r - 2.0 * a_r / (g - 1.0)
            self.p_star, self.u_star = 0.0, front
            self.regions = [(-inf, front, "vacuum", (front, front)),
                            (front, u_r + a_r, "fan_r", self.right),
                            (u_r + a_r, inf, "const", self.right)]
            return
        front_l = u_l + 2.0 * a_l / (g - 1.0)
        front_r = u_r - 2.0 * a_r / (g - 1.0)
        if front_l <= front_r:  # pressure-positivity condition violated: vacuum generated
            self.p_star = 0.0
            self.u_star = front_l if front_l == front_r else math.nan
            self.regions = [(-inf, u_l - a_l, "const", self.left),
                            (u_l - a_l, front_l, "fan_l", self.left),
                            (front_l, front_r, "vacuum", (front_l, front_r)),
                            (front_r, u_r + a_r, "fan_r", self.right),
                            (u_r + a_r, inf, "const", self.right)]
            return
        p_s = _solve_pressure(rho_l, u_l, p_l, a_l, rho_r, u_r, p_r, a_r, g, tol)
        f_l, _ = _pressure_function(p_s, rho_l, p_l, a_l, g)
        f_r, _ = _pressure_function(p_s, rho_r, p_r, a_r, g)
        u_s = 0.5 * (u_l + u_r) + 0.5 * (f_r - f_l)
        self.p_star, self.u_star = p_s, u_s
        gm = (g - 1.0) / (g + 1.0)
        regions = []
        if p_s > p_l:  # left shock (Toro 4.50, 4.52)
            rho_s = rho_l * (p_s / p_l + gm) / (gm * p_s / p_l + 1.0)
            s_l = u_l - a_l * math.sqrt(0.5 * (g + 1.0) / g * p_s / p_l + 0.5 * (g - 1.0) / g)
            regions += [(-inf, s_l, "const", self.left), (s_l, u_s, "const", (rho_s, u_s, p_s))]
        else:  # left rarefaction (Toro 4.53-4.56)
            rho_s = rho_l * (p_s / p_l) ** (1.0 / g)
            tail = u_s - a_l * (p_s / p_l) ** (0.5 * (g - 1.0) / g)
            regions += [(-inf, u_l - a_l, "const", self.left),
                        (u_l - a_l, tail, "fan_l", self.left),
                        (tail, u_s, "const", (rho_s, u_s, p_s))]
        self.rho_star_l = rho_s
        if p_s > p_r:  # right shock (Toro 4.57, 4.59)
            rho_s = rho_r * (p_s / p_r + gm) / (gm * p_s / p_r + 1.0)
            s_r = u_r + a_r * math.sqrt(0.5 * (g + 1.0) / g * p_s / p_r + 0.5 * (g - 1.0) / g)
            regions += [(u_s, s_r, "const", (rho_s, u_s, p_s)), (s_r, inf, "const", self.right)]
        else:  # right rarefaction (Toro 4.60-4.63)
            rho_s = rho_r * (p_s / p_r) ** (1.0 / g)
            tail = u_s + a_r * (p_s / p_r) ** (0.5 * (g - 1.0) / g)
            regions += [(u_s, tail, "const", (rho_s, u_s, p_s)),
                        (tail, u_r + a_r, "fan_r", self.right),
                        (u_r + a_r, inf, "const", self.right)]
        self.rho_star_r = rho_s
        self.regions = regions

    def breakpoints(self):
        """Finite xi at which the solution is not smooth (sorted, with repeats removed)."""
        pts = {r[0] for r in self.regions} | {r[1] for r in self.regions}
        return np.array(sorted(x for x in pts if math.isfinite(x)))

    def sample(self, xi):
        """rho, u, p at the self-similar coordinates xi (array)."""
        xi = np.asarray(xi, dtype=float)
        g = self.gamma
        rho = np.full(xi.shape, np.nan)
        u = np.full(xi.shape, np.nan)
        p = np.full(xi.shape, np.nan)
        for lo, hi, kind, data in self.regions:
            m = (xi >= lo) & (xi < hi) if hi != math.inf else (xi >= lo)
            if not m.any():
                continue
            x = xi[m]
            if kind == "const":
                rho[m], u[m], p[m] = data
            elif kind == "vacuum":
                rho[m], u[m], p[m] = 0.0, np.clip(x, data[0], data[1]), 0.0
            else:  # rarefaction fan (Toro 4.56 left, 4.63 right)
                rho_k, u_k, p_k = data
                if kind == "fan_l":
                    a_k = self.a_l
                    c = 2.0 / (g + 1.0) * (a_k + 0.5 * (g - 1.0) * (u_k - x))
                    u[m] = 2.0 / (g + 1.0) * (a_k + 0.5 * (g - 1.0) * u_k + x)
                else:
                    a_k = self.a_r
                    c = 2.0 / (g + 1.0) * (a_k - 0.5 * (g - 1.0) * (u_k - x))
                    u[m] = 2.0 / (g + 1.0) * (-a_k + 0.5 * (g - 1.0) * u_k + x)
                # round-off can make c slightly < 0 at a vacuum front
                ratio = np.maximum(c, 0.0) / a_k
                rho[m] = rho_k * ratio ** (2.0 / (g - 1.0))
                p[m] = p_k * ratio ** (2.0 * g / (g - 1.0))
        return rho, u, p


def star_state(rho_l, u_l, p_l, rho_r, u_r, p_r, gamma, tol=1e-12):
    """Star-region pressure and velocity ``(p_star, u_star)`` of the Riemann problem.

    Newton-Raphson on Toro's pressure function until the relative change is below ``tol``.
    With vacuum: an initially vacuum side gives ``p_star = 0`` and ``u_star`` = the speed of the
    vacuum front; generated vacuum gives ``p_star = 0`` and ``u_star = nan`` (two fronts, no single
    star velocity; use :func:`sample`). Raises ConfigError for bad input.
    """
    sol = _Solution((rho_l, u_l, p_l), (rho_r, u_r, p_r), gamma, tol)
    return sol.p_star, sol.u_star


def wave_span(left, right, gamma) -> tuple[float, float]:
    """The slowest and fastest speeds of the solution's waves, (xi_min, xi_max): outside
    x0 + [xi_min, xi_max] t the initial states are untouched."""
    pts = _Solution(left, right, gamma, 1e-12).breakpoints()
    return (float(pts[0]), float(pts[-1])) if len(pts) else (0.0, 0.0)


def sample(xi, rho_l, u_l, p_l, rho_r, u_r, p_r, gamma):
    """Exact solution ``(rho, u, p)`` (arrays) at self-similar coordinates ``xi = (x - x0)/t``.

    A point exactly on a wave belongs to the region on its right. Vacuum regions give
    rho = p = 0 and u = xi clipped to the vacuum fronts.
    """
    return _Solution((rho_l, u_l, p_l), (rho_r, u_r, p_r), gamma, 1e-12).sample(xi)


def _check_time(t):
    t = float(t)
    if not math.isfinite(t) or t < 0.0:
        raise ConfigError(f"time t must be finite and >= 0, got {t!r}")
    return t


def profile(x, t, x0, left, right, gamma):
    """Exact ``(rho, u, p)`` at points ``x`` at time ``t`` for a discontinuity at ``x0``.

    ``left`` and ``right`` are ``(rho, u, p)`` tuples. At t = 0 this is the initial data
    (x < x0 left, x >= x0 right).
    """
    t = _check_time(t)
    x = np.asarray(x, dtype=float)
    sol = _Solution(left, right, gamma, 1e-12)
    if t == 0.0:
        xi = np.where(x < x0, -np.inf, np.inf)
    else:
        xi = (x - x0) / t
    return sol.sample(xi)


def cell_averages(x_faces, t, x0, left, right, gamma, nsub=8):
    """Exact cell averages of the Riemann solution on cells ``[x_faces[i], x_faces[i+1]]``.

    The conserved densities rho, rho u and E = p/(gamma-1) + rho u^2/2 are integrated over each
    cell and the returned ``(rho, u, p)`` are the primitives of the averaged conserved state
    (what a finite-volume code holds): u = <rho u>/<rho>, p = (gamma-1)(<E> - <rho u>^2/(2<rho>)),
    with u = p = 0 in an all-vacuum cell.

    Method: each cell is split at the positions x0 + s t of all waves (shock, contact, fan heads
    and tails, vacuum fronts), so that the integrand is constant or a rarefaction fan on each
    piece; each piece is integrated by ``nsub``-point Gauss-Legendre quadrature. In a fan rho,
    rho u and E are polynomials in x of degree <= 7 for gamma = 7/5 (<= 5 for gamma = 5/3), so
    nsub >= 4 is exact to round-off for those gammas; for other gammas the fan integrands are
    smooth powers and nsub = 8 gives errors far below 1e-12 of the cell values. Shocks and
    contacts are placed exactly, never smeared.
    """
    g = _check_gamma(gamma)
    t = _check_time(t)
    nsub = int(nsub)
    if nsub < 1:
        raise ConfigError(f"nsub must be >= 1, got {nsub}")
    faces = np.asarray(x_faces, dtype=float)
    if (faces.ndim != 1 or faces.size < 2 or not np.all(np.isfinite(faces))
            or np.any(np.diff(faces) <= 0)):
        raise ConfigError("x_faces must be a finite, strictly increasing 1D array of >= 2 faces")
    sol = _Solution(left, right, g, 1e-12)
    speeds = sol.breakpoints()
    cuts = np.array([x0]) if t == 0.0 else x0 + speeds * t
    cuts = cuts[(cuts > faces[0]) & (cuts < faces[-1])]
    pts = np.union1d(faces, cuts)
    mid = 0.5 * (pts[1:] + pts[:-1])
    half = 0.5 * (pts[1:] - pts[:-1])
    cell = np.searchsorted(faces, mid, side="right") - 1
    nodes, weights = np.polynomial.legendre.leggauss(nsub)
    xq = mid[:, None] + half[:, None] * nodes[None, :]
    xi = np.where(xq < x0, -np.inf, np.inf) if t == 0.0 else (xq - x0) / t
    rho, u, p = sol.sample(xi)
    wq = half[:, None] * weights[None, :]
    ncell = faces.size - 1
    width = np.diff(faces)
    m_avg = np.bincount(cell, (wq * rho).sum(axis=1), ncell) / width
    mom_avg = np.bincount(cell, (wq * rho * u).sum(axis=1), ncell) / width
    e_avg = np.bincount(cell, (wq * (p / (g - 1.0) + 0.5 * rho * u * u)).sum(axis=1), ncell) / width
    filled = m_avg > 0.0
    safe = np.where(filled, m_avg, 1.0)
    u_avg = np.where(filled, mom_avg / safe, 0.0)
    p_avg = np.where(filled, (g - 1.0) * (e_avg - 0.5 * mom_avg * u_avg), 0.0)
    return m_avg, u_avg, p_avg
