"""self_gravity: the operator that adds the disc's FFT self-gravity to the face gravity
accumulators every step. The field solver, its discrete formulas and its parameters are
:mod:`gridisc.gravity.field`."""
from __future__ import annotations

import logging

import numpy as np

from gridisc.errors import ConfigError
from gridisc.io.history import U_ANGMOM, U_ENERGY

from gridisc.gravity.field import (CHI_H_MAX, KERNELS, MODES, PLANNING, PRECISIONS, Params,  # noqa: F401
                                   SelfGravityField, check_seed, symmetric_coefficients, validate)
from gridisc.mesh.fields import FieldSpec
from gridisc.physics.base import Operator

log = logging.getLogger(__name__)


def _wisdom_note(fft) -> str:
    """Where the planning's FFTW wisdom went, for the planning log: the file when it was
    written, a warning when writing it failed (the next run plans again), nothing without a
    wisdom file."""
    where = getattr(fft, "wisdom_path", None)
    if not where:
        return ""
    if getattr(fft, "wisdom_saved", None) is False:
        return (f" (its wisdom could not be saved in {where}: the next run of this size "
                f"plans again)")
    return f" (saved in {where}: the next run of this size plans at once)"


class SelfGravity(Operator):
    """Adds the disc's FFT self-gravity to the face gravity accumulators every step."""
    name = "self_gravity"
    slot = "self_gravity"
    Params = Params
    gravity = True
    fields = ("sigma", "gr", "gphi",
              FieldSpec("g_sg_r", centring="r_face", doc="self-gravity radial acceleration",
                        units="r0 t0^-2", save=True),
              # saved on a 1D grid too (0 there, as in axisymmetric mode): every snapshot of a
              # self-gravitating run has both components
              FieldSpec("g_sg_phi", centring="phi_face",
                        doc="self-gravity azimuthal acceleration", units="r0 t0^-2",
                        save=True),
              # the field at the cell centres, of the state's own Sigma, before every history
              # row (before_history): the gravitational stress of the history is the one the
              # snapshots' profiles use (the mean of face values would smooth it, 8-13 % low)
              FieldSpec("g_sg_r_c", centring="cell", units="r0 t0^-2",
                        doc="self-gravity radial acceleration at the cell centres (history)"),
              FieldSpec("g_sg_phi_c", centring="cell", units="r0 t0^-2",
                        doc="self-gravity azimuthal acceleration at the cell centres "
                        "(history)"))
    reads = ("sigma", "e")              # e: to re-measure h (adapt_every), narrowed below
    # (the last two fields: declared, and computed before each history row, only with
    # centred_field)
    writes = ("gr", "gphi", "g_sg_r", "g_sg_phi", "g_sg_r_c", "g_sg_phi_c")
    writes_in_history = ("g_sg_r_c", "g_sg_phi_c")

    @classmethod
    def fields_for(cls, params):
        """The centred field only with ``centred_field``."""
        return cls.fields if params is not None and params.centred_field else cls.fields[:-2]

    def __init__(self, ctx):
        super().__init__(ctx)
        if not ctx.azimuthal and ctx.params.mode == "full":
            raise ConfigError("self_gravity.mode=full needs a 2D scene (an azimuthal "
                              "transport): set self_gravity.mode=axisymmetric")
        if ctx.comm.size > 1:       # a rank's rings: the slab transpose (docs/parallel.md)
            from gridisc.gravity.slab import SlabField
            self.field = SlabField(ctx.grid.global_grid, ctx.params, ctx.fft, ctx.comm,
                                   ctx.grid)
        else:
            self.field = SelfGravityField(ctx.grid, ctx.params, ctx.fft)
        if self.field.planning_time > 0.5:      # a user waiting on a silent start wants to know
            log.info("self_gravity: planning the %dx%d FFTs took %.1f s%s", 2 * ctx.grid.nr,
                     ctx.grid.nphi, self.field.planning_time, _wisdom_note(self.field.fft))
        self.add_phi = ctx.azimuthal and self.field.full
        # full mode writes its output-only fields on output steps only (outputs_due)
        self.writes_on_outputs = ("g_sg_r", "g_sg_phi") if self.field.full else ()
        self.reads = ("sigma", "e") if self.params.adapt_every > 0 else ("sigma",)
        self.keep = True        # write g_sg_r, g_sg_phi this step (outputs_due)
        self._base = {}         # static gravity it writes under (take_gravity_reset)
        self.steps = 0                     # run state: steps since t = 0, and the h in use
        # the torque of the last step's field on the disc and its time integral (run state)
        self.torque = 0.0
        self.j_sg = 0.0
        self._torques = np.zeros(ctx.grid.n) if self.add_phi else None
        if self.params.adapt_every > 0:
            if ctx.gm is None:
                raise ConfigError("self_gravity.adapt_every needs point_mass (h = c_s / v_K)")
            g = ctx.grid
            from gridisc.physics.point_mass import circular_velocity
            self._vk = circular_velocity(g.r_c[g.active], ctx.gm, ctx.smoothing)[:, None]
            self._h_rings = None        # disc_h's per-ring sums, allocated at first use
            self._area = (g.vol_c[g.active] * g.dphi)[:, None]

    def disc_h(self, state) -> float:
        """The mass-weighted aspect ratio sum(m c_s/v_K) / sum(m), adiabatic c_s, m = sigma
        times the cell's area: each ring's two sums in one kernel pass (azimuthal order), then
        NumPy's sums of the rings' partials in ring order, gathered from the ranks in one
        message (so the same bits on any number of ranks; 0.6 -> 0.3 ms at 512 x 1024, no
        whole-field arrays)."""
        from gridisc.kernels.self_gravity import disc_h_rings
        g, gam = self.grid, self.eos.gamma
        if self._h_rings is None:
            self._h_rings = np.empty((g.nr, 2))
        rows = self._h_rings
        disc_h_rings(state["sigma"], state["e"], g.i0, self._area[:, 0], self._vk[:, 0],
                     gam * (gam - 1.0), rows)
        both = self.ctx.comm.gather_rows(rows)     # on many ranks: every ring, in ring order
        return float(np.sum(both[:, 0])) / float(np.sum(both[:, 1]))

    def warm_up(self, state) -> None:
        """``bench``'s hook: the measured h of adapt_every (its kernel loaded from numba's
        cache, its rows allocated) before the timed steps. Changes nothing."""
        if self.params.adapt_every > 0:
            self.disc_h(state)

    def apply(self, state, dt):
        every = self.params.adapt_every
        if every > 0 and self.steps > 0 and self.steps % every == 0:
            h = self.disc_h(state)
            if abs(h / self.field.h - 1.0) > self.params.adapt_tol:
                self.field.set_h(h)
        self.steps += 1
        g_phi = state["g_sg_phi"] if self.ctx.azimuthal else None
        base = self._base
        self.field.compute(state["sigma"], state["g_sg_r"], g_phi, acc_r=state["gr"],
                           acc_phi=state["gphi"] if self.add_phi else None,
                           base_r=base.get("gr"), base_phi=base.get("gphi"), keep=self.keep,
                           torques=self._torques)
        if self._torques is not None:
            g = self.grid
            self.torque = float(np.sum(self.ctx.comm.gather_rows(self._torques[g.i0:g.i1])))
            self.j_sg += dt * self.torque

    def outputs_due(self, due):
        """g_sg_r and g_sg_phi are read by outputs only: in full mode they are written on the
        steps an output follows (8 MB less to write on the others: about 0.8 ms of a
        512x1024 step)."""
        self.keep = bool(due) or not self.field.full

    def refresh_outputs(self, state, stepped):
        """g_sg_r, g_sg_phi of the state's own Sigma, before an output that the step before
        it was not told of: a snapshot, a checkpoint, a stop, the initial snapshot, a
        restart's outputs before its first step (``stepped`` False). A step writes the field
        it used, that of the Sigma before it; the refreshed one is that of the Sigma the
        output saves (the field the next step will use). One more evaluation per snapshot;
        the history rows between snapshots keep the step's field (told, not refreshed)."""
        g_phi = state["g_sg_phi"] if self.ctx.azimuthal else None
        self.field.compute(state["sigma"], state["g_sg_r"], g_phi)

    def before_history(self, state):
        """(``centred_field``) g_sg_r_c, g_sg_phi_c: the field of the state's own Sigma at the
        cell centres (one more convolution per history row,
        :meth:`SelfGravityField.compute_centres`)."""
        if not self.params.centred_field:
            return
        a = self.grid.active
        g_r, g_phi = self.field.compute_centres(state["sigma"])
        state["g_sg_r_c"][a] = g_r
        state["g_sg_phi_c"][a] = g_phi

    def take_gravity_reset(self, static):
        """Self-gravity writes gr (and gphi in full 2D mode) as static + its own field in the
        face pass, so the integrator need not copy the static part first."""
        keys = [k for k in ("gr", "gphi") if k in static and (k == "gr" or self.add_phi)]
        # a static part constant along every ring (the point mass) is kept per ring
        self._base = {k: static[k][:, 0].copy() if np.all(static[k] == static[k][:, :1])
                      else static[k] for k in keys}
        return tuple(keys)

    history_units = {
        "e_grav": (U_ENERGY, "gravitational (pair) energy of the disc"),
        "torque_sg": (U_ENERGY, "self-gravity torque on the disc in the last step"),
        "j_sg": (U_ANGMOM, "angular momentum added by the self-gravity since t = 0")}

    def history(self):
        """e_grav: the disc's gravitational (pair) energy, 1/2 sum m Pot (one more forward
        transform per history row in full mode, :meth:`SelfGravityField.energy`).
        torque_sg: the torque that the last step's field applied to the disc,
        sum m_face r g_sg_phi with the mass of the Sigma it was computed from (the state
        before that step; :func:`gridisc.kernels.self_gravity.ring_torques`), and j_sg its
        integral over the run, sum over steps of dt torque: the angular momentum the
        self-gravity added (not zero for the Plummer kernel, which conserves it only
        approximately), so that J + j_out_inner + j_out_outer - j_sg stays constant to
        round-off. Both are 0 where g_phi is (axisymmetric mode, a 1D grid)."""
        return {"e_grav": lambda grid, state, eos, params:
                self.field.energy(state["sigma"]),       # the whole disc's, on any rank
                "torque_sg": lambda grid, state, eos, params: self.torque,
                "j_sg": lambda grid, state, eos, params: self.j_sg}

    def snapshot_attrs(self):
        p = self.params
        return {"self_gravity_kernel": p.kernel, "self_gravity_mode": p.mode,
                "self_gravity_precision": p.precision,
                "self_gravity_eps": self.field.eps_hat, "self_gravity_h": self.field.h}

    def run_state(self):
        return {"steps": float(self.steps), "h": self.field.h, "torque": self.torque,
                "j_sg": self.j_sg}

    def load_run_state(self, values):
        self.steps = int(values.get("steps", self.steps))
        self.torque = float(values.get("torque", self.torque))
        self.j_sg = float(values.get("j_sg", self.j_sg))
        h = float(values.get("h", self.field.h))
        if h != self.field.h:
            self.field.set_h(h)
