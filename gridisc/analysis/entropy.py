"""Entropy measures of the Section 4 scenes (shock, linear): s = P / Sigma^gamma."""
from __future__ import annotations

import numpy as np


#: below this artificial-viscosity q ZEUS's shock heating is not converged in the time step
#: (from cfl = 0.5 to 0.05 at nr = 3000 the shock's integral moves 2.0x at q = 0.5, 16 % at
#: 0.75, 3 % at 1 and 0.1 % at 1.41; docs/entropy_study.md, "The time step at q < 1")
Q_STEP_CONVERGED = 1.0
#: what that dependence measured, for the notes that cite it (the shock's timestep_note, the
#: fragmentation verdicts' viscosity_note, the entropy report)
STEP_DEPENDENCE = ("at nr = 10000, q = 0.5 heats the shock 3.6 times below the reference at "
                   "cfl = 0.5 and 1.8 times at cfl = 0.05 (docs/entropy_study.md, \"The time "
                   "step at q < 1\")")


def step_dependent_q(config) -> float | None:
    """The artificial viscosity's q of a ZEUS run when it is below :data:`Q_STEP_CONVERGED`
    (0 without the operator: no viscosity at all), else None (a converged q, another
    solver, or no configuration)."""
    if config is None or config.run.solver != "zeus":
        return None
    q = config.artificial_viscosity.q if "artificial_viscosity" in config.physics else 0.0
    return q if q < Q_STEP_CONVERGED else None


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
