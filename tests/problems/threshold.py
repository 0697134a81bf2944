"""Test scene for sweeps: reports fragmented = (beta < threshold), at once, on a tiny grid.

A stand-in for the fragmentation scene with a known boundary: ``beta`` plays the cooling time
and ``threshold`` the true beta_crit. ``delay`` makes each run take that long (to kill a sweep
mid-way); ``explode`` makes a run with that beta raise (a failed run), ``die`` kill its
process (a lost worker). ``untracked`` and ``unsteady`` give the verdict keys that qualify
``fragmented`` (gridisc.campaign.bracket.judged): a run at beta >= untracked that did not
fragment says its candidates could not be tracked, and with ``unsteady`` every run that did
not fragment says it was not quasi-steady.
"""
import dataclasses
import time

import numpy as np

from gridisc.scene import param

PHYSICS = ("forces", "transport_r")
TABLE_COLUMNS = ("fragmented", "beta_seen", "n_clumps")


@dataclasses.dataclass(frozen=True)
class Params:
    """The synthetic boundary."""
    beta: float = param(10.0, "the swept parameter", lo=0.0)
    threshold: float = param(7.3, "fragmented when beta < threshold", lo=0.0)
    delay: float = param(0.0, "seconds each run sleeps in its analysis", unit="s", lo=0.0)
    explode: float = param(-1.0, "a run with exactly this beta raises")
    die: float = param(-1.0, "a run with exactly this beta kills its process")
    untracked: float = param(-1.0, "not fragmented at beta >= this: tracking_resolved false "
                             "(< 0: never)")
    unsteady: bool = param(False, "not fragmented: quasi_steady false")


DEFAULTS = {"grid.geometry": "planar", "grid.rmin": 0.0, "grid.rmax": 1.0, "grid.nr": 8,
            "run.tmax": 0.01}


def initial_state(grid, params, eos, config):
    return {"sigma": np.ones(grid.n), "p": np.ones(grid.n)}


def analyse(sol, params, memo):
    if params.beta == params.explode:
        raise RuntimeError(f"synthetic failure at beta={params.beta:g}")
    if params.beta == params.die:
        import os
        os._exit(17)
    if params.delay:
        time.sleep(params.delay)
    frag = bool(params.beta < params.threshold)
    out = {"fragmented": frag, "beta_seen": params.beta, "n_clumps": 3 if frag else 0,
           "profile": [1.0, 2.0]}
    if not frag and 0 <= params.untracked <= params.beta:
        out.update({"tracking_resolved": False, "tracking_note": "synthetic: not followed"})
    if params.unsteady:
        out.update({"quasi_steady": False, "alpha_mean": 0.5,
                    "alpha_cooling": 0.05})
    return out
