"""A minimal stand-in for gridisc.analysis.fragments (the detector another branch writes),
following docs/notes fragments_api: used only when the real module is absent."""
import dataclasses
import math

STUB = True


@dataclasses.dataclass(frozen=True)
class DetectorParams:
    threshold: float = 10.0
    contour: float = 0.5
    min_cells: int = 4
    bound_orbits: float = 1.0
    match_radius: float = 2.0


@dataclasses.dataclass
class Clump:
    r: float
    phi: float
    mass: float
    peak_sigma: float
    energy_ratio: float
    bound: bool
    n_cells: int
    hill_radius: float

    def to_dict(self):
        return dataclasses.asdict(self)


def find_clumps(r_c, phi_c, r_f, sigma, vr_c, vphi_c, e, gamma, gm, eps_hat,
                params=DetectorParams(), omega_frame=0.0):
    import numpy as np
    ratio = sigma / sigma.mean(axis=1)[:, None]
    i, j = np.unravel_index(np.argmax(ratio), ratio.shape)
    if ratio[i, j] < params.threshold:
        return []
    return [Clump(float(r_c[i]), float(phi_c[j]), 0.0, float(sigma[i, j]), 0.5, True, 1,
                  0.0)]


class FragmentTracker:
    def __init__(self, params):
        self.params, self.first = params, {}

    def update(self, t, clumps, gm):
        for c in clumps:
            if c.bound:
                self.first.setdefault("c", [t, c.to_dict(), c.r])
                tf, d, r = self.first["c"]
                if t - tf >= self.params.bound_orbits * 2 * math.pi * math.sqrt(r ** 3 / gm):
                    self.first["confirmed"] = [t, d]

    def confirmed(self):
        if "confirmed" not in self.first:
            return []
        t, d = self.first["confirmed"]
        return [dict(d, t_confirmed=t)]

    @property
    def first_fragment_time(self):
        return self.first["confirmed"][0] if "confirmed" in self.first else None

    def to_json(self):
        return dict(self.first)

    @classmethod
    def from_json(cls, d, params):
        tr = cls(params)
        tr.first = dict(d or {})
        return tr
