"""Entropy measures of the Section 4 scenes (shock, linear): s = P / Sigma^gamma."""
from __future__ import annotations

import numpy as np


def entropy_change(sol, s0: float) -> np.ndarray:
    """|s - s0| / s0 per cell with s = P / Sigma^gamma, azimuthally averaged: shape (nr,)
    (the paper's measure: a fall counts as much as a rise)."""
    s = sol.p / sol.sigma ** sol.gamma
    return np.mean(np.abs(s - s0) / s0, axis=1)


def signed_entropy_change(sol, s0: float) -> np.ndarray:
    """(s - s0) / s0 per cell with s = P / Sigma^gamma, azimuthally averaged: shape (nr,)
    (negative where the entropy fell, which no shock does)."""
    return np.mean(sol.p / sol.sigma ** sol.gamma / s0 - 1.0, axis=1)


def entropy_measures(sol, s0: float) -> dict:
    """``max_entropy_change`` = max_i |s_i - s0| / s0 and ``entropy_change_integral`` =
    sum_i |s_i - s0| / s0 dr_i (:func:`entropy_change`)."""
    ds = entropy_change(sol, s0)
    return {"max_entropy_change": float(np.max(ds)),
            "entropy_change_integral": float(np.sum(ds * sol.dr))}
