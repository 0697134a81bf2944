"""sheet_gravity: the shearing sheet's own razor-thin self-gravity, solved every step for the
potential that the sheet's force kick differences.

The field is :class:`gridisc.gravity.sheet.SheetGravity`: Phi_k = -2 pi G Sigma_k F(|k| eps)
/ |k| in shearing coordinates at the step's time (``ctx.clock``: the wave numbers k_x of the
sheared frame), the k = 0 mode removed, F = 1, 1/(1 + |k| eps) or exp(-|k| eps)
(``softening``; with ``follow_h`` the length eps follows the sheet's scale height, below),
and the face accelerations g_x = -(Phi_i - Phi_{i-1})/dx on the x faces and g_y = -(Phi_j -
Phi_{j-1})/dy on the y faces. The operator solves for Phi (at the cell centres, and its
shearing image row below row 0) and hands it to ``forces`` (:meth:`SheetSelfGravity.potential`),
whose kick forms the two differences itself: the accelerations are never stored, which saves
writing two face fields and reading them back (until 2026-12-24 they went through the
accumulators ``gr``, ``gphi``; the same numbers bit for bit). The transforms go through the
run's FFT provider (pyfftw, or numpy/scipy). Sheet geometry only; no time-step term of its
own (the sound and advection terms and a resolved Jeans length set it).

History (before every row, of the state's own Sigma at the state's time, as a snapshot's):

- ``alpha_grav``: the gravitational stress of the razor-thin sheet, its field's exact
  vertical integral T_grav = <int g_x g_y dz> / (4 pi G) over the box (Gammie 2001): above
  and below the plane a mode K of Phi decays as exp(-|K| |z|), so, with c_K the Fourier
  coefficients of Phi at the centres in the sheared frame (the solver's transforms, K_x of
  time t),

      T_grav = sum_K K_x k_y |c_K|^2 / (4 pi G |K|)      (every mode, both signs of K)

  (:func:`razor_thin_stress`), over q_shear <Sigma c_s^2> (:func:`sheet_alpha`). With a
  softening, the stress of the softened kernel's own force instead: the field's vertical
  integral does not exist for a softened sheet, and the stress whose divergence is the
  force -Sigma grad Phi of the pair potential U_K = -2 pi G F(|K| eps) / |K| (its virial:
  T_xy = sum_K |Sigma_K|^2 K_x k_y (-dU_K/d|K|) / (2 |K|)) is, with Phi_K = U_K Sigma_K,

      T_grav = sum_K K_x k_y |c_K|^2 w(|K| eps) / (4 pi G |K|),   w = (F - u F') / F^2,

  w = 1 + 2u (rational), (1 + u) e^u (exponential), u = |K| eps; w = 1 without softening.
  It is the rate at which the shear does work on the field's energy: a pattern carried by
  the shear alone changes its energy W by dW/dt = S T_grav Lx Ly (tested). The softened
  Phi's razor-thin formula (w = 1, before 2026-12-24) counted a factor 1 / (1 + 2u) of the
  rational kernel's stress: 0.65-0.68 of Gammie's alpha at beta = 4 while heating balanced
  cooling within 5 %.
- ``alpha_grav_2h``: the fragmentation scene's form (gridisc.analysis.disc_diagnostics) on
  the sheet, the midplane field taken constant over 2H: T = <g_x g_y> 2H / (4 pi G),
  H = c_s / Omega with c_s^2 = <Sigma c_s^2> / <Sigma>, with the field at the cell centres
  (:func:`centred_field`): g_x,c[i] = (g_x[i] + g_x[i+1]) / 2, the mean of the cell's two x
  faces (face nx, at x = +Lx/2, is the image of face 0: g_x[nx](y) = g_x[0](y + D),
  D = S Lx t, shifted exactly by the row's y spectrum), and g_y,c[j] = (g_y[j] + g_y[j+1]) / 2
  (j periodic). For a single mode the two differ by 2 |K| H: they agree at |K| H = 1/2.

- ``sg_eps``: the softening length in use (H0; ``eps`` itself unless ``follow_h``).

<Sigma c_s^2> = gamma (gamma - 1) <e>, <.> the mean over the box's cells (uniform grid).

**On MPI ranks** (``mpiexec``: each rank a block of x rows, gridisc.engine.decomposed): the
box's Sigma is gathered onto the root, which solves the whole box's field with the serial
transforms, and Phi and its image row are broadcast; each rank's kick then reads its own
rows of Phi (and the row below them: the neighbour's last, or on the first rank the image
row). H (``follow_h``) and the history's alphas are the root's, of the gathered box (Sigma
and e), sent to every rank. The numbers are the serial run's bit for bit; the field is not
divided among the ranks, so its solve bounds what more ranks gain (docs/parallel.md). (Every
rank solving the gathered box itself was slower on 2 ranks: the two solves shared the
memory bandwidth.)

**A softening that follows H** (``follow_h``): the kernel's thickness correction stands for
the vertical extent of a disc of scale height H = c_s / Omega, and H shrinks as the sheet
cools; a length fixed in H0 then over-softens a cooled sheet (at eps = H0 a beta = 8 sheet
cooled to Q = 0.2 without collapsing) while no softening lets collapse run to the grid
scale. With ``follow_h`` the length is eps H(t), H of the box means as the scene's
``cells_per_h`` and ``q_toomre`` take it,

    H = sqrt(gamma (gamma - 1) <e> / <Sigma>) / Omega,

re-measured at the start of every ``adapt_every``-th step (step 0 included) from the state the
step starts from (and for the outputs at t = 0, before any step, from the initial state: the
length step 0 will use), and held between (H changes on the cooling time, beta / Omega, hundreds of
steps). The length in use and the step count are run state (restarts continue with them), a
snapshot carries it (``sheet_gravity_eps_now``), and the scene's diagnostics and fragment
detector read the field with that length (the same kernel as the step's).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from gridisc.config.params import param
from gridisc.errors import ConfigError, PhysicalStateError
from gridisc.gravity.fft import PLANNING
from gridisc.physics.base import Operator


@dataclasses.dataclass(frozen=True)
class Params:
    """The sheet's self-gravity."""
    g: float = param(1.0, "the gravitational constant G in the sheet's units (the scene sets "
                     "it from Q)", lo=0.0, lo_open=True)
    softening: str = param("none", "the thickness softening of the razor-thin kernel: none, "
                           "rational (1/(1 + |k| eps)) or exponential (exp(-|k| eps))",
                           choices=("none", "rational", "exponential"))
    eps: float = param(0.0, "the softening length (0 with none), in H0, or with follow_h in "
                       "the current H", unit="H0", lo=0.0)
    follow_h: bool = param(False, "the softening length follows the sheet's scale height: "
                           "eps H(t), H = sqrt(gamma (gamma-1) <e> / <Sigma>) / Omega over "
                           "the box, re-measured every adapt_every steps (needs a softening)")
    adapt_every: int = param(10, "follow_h: steps between measurements of H", lo=1)
    planning: str = param("measure", "FFTW planner effort of the field's transforms (with "
                          "pyfftw): measure (timed once per size and machine, then the "
                          "saved wisdom's plans: the same bits on that cache), patient, or "
                          "estimate (no timing: the same plans, so the same bits, whatever "
                          "the wisdom cache holds)", choices=PLANNING)


def effort(p: Params) -> str:
    """The FFTW planner flag of ``planning`` (the field's and the diagnostics' plans alike)."""
    return "FFTW_" + p.planning.upper()


class SheetSelfGravity(Operator):
    name = "sheet_gravity"
    slot = "self_gravity"
    Params = Params
    gravity = True
    fields = ("sigma", "e")
    # e: the history's <Sigma c_s^2> (before_history); the field goes to forces as a
    # potential (potential), not through the accumulators gr, gphi
    reads = ("sigma", "e")
    writes = ()

    def __init__(self, ctx):
        super().__init__(ctx)
        g, p = self.grid, self.params
        if g.geometry != "sheet":
            raise ConfigError("sheet_gravity needs grid.geometry=sheet")
        from gridisc.gravity.sheet import SheetGravity
        whole = getattr(g, "global_grid", g)       # on MPI ranks: the whole box's grid
        ranks = getattr(ctx.comm, "size", 1) > 1
        # on MPI ranks the plans (and their whole-box arrays) on rank 0 only, which solves
        self.field = SheetGravity(whole.nr, whole.nphi, g.lx, g.ly, g.shear, g=p.g,
                                  softening=p.softening, eps=p.eps, fft=ctx.fft,
                                  effort=effort(p), root_only=ranks)
        # on MPI ranks (a block of x rows each): the box's Sigma (and e, for H and the
        # history) gathered onto the root, which solves the serial field and sends Phi to
        # every rank (module docstring, "On MPI ranks")
        self._ranks = ranks
        if self._ranks:
            root, shape = ctx.comm.root, (whole.nr, whole.nphi)
            self._row0 = g.offset + g.i0 - whole.i0     # the box row of local active row 0
            self._box_fields = {k: np.empty(shape) if root else None for k in ("sigma", "e")}
            # Phi (its rows padded by two doubles: the solver's buffer) and its image row:
            # the root's solver arrays, sent to the others' copies
            self._pot = self.field.plan.buf if root else \
                np.empty((whole.nr, 2 * (whole.nphi // 2 + 1)))
            self._ghost = self.field.ghost if root else np.empty(whole.nphi)
        self._row = {"alpha_grav": 0.0, "alpha_grav_2h": 0.0}     # before_history's values
        if p.follow_h and p.softening == "none":
            raise ConfigError("sheet_gravity.follow_h needs a softening (rational or "
                              "exponential) and eps > 0: without one there is no length to "
                              "follow H")
        self.steps = 0          # run state with follow_h: steps since t = 0, the length in use

    def _box(self, state, k: str) -> np.ndarray | None:
        """Field ``k`` on the box's active cells: the state's own, or on MPI ranks the whole
        box's, gathered onto the root (None on the other ranks; collective: every rank calls
        it alike)."""
        a = state[k][self.grid.active]
        if not self._ranks:
            return a
        out = self._box_fields[k]
        self.ctx.comm.gather_rows_root_into(a, out)
        return out

    def _from_root(self, fn):
        """fn() (of the gathered box) on the root, its value on every rank; an error there is
        raised on every rank. On one process, fn()."""
        if not self._ranks:
            return fn()
        from gridisc.engine.ranks import on_root
        comm = self.ctx.comm
        return comm.bcast(on_root(comm, fn))

    def scale_height(self, state) -> float:
        """H = sqrt(gamma (gamma - 1) <e> / <Sigma>) / Omega over the box's active cells."""
        g = self.grid
        gam = self.ctx.eos.gamma
        e, sigma = self._box(state, "e"), self._box(state, "sigma")

        def height():
            e_sum, s_sum = float(np.sum(e)), float(np.sum(sigma))
            if not (e_sum > 0.0 and s_sum > 0.0):
                raise PhysicalStateError(f"sheet_gravity.follow_h: the box's sums of e = "
                                         f"{e_sum} and Sigma = {s_sum} give no scale height")
            return math.sqrt(gam * (gam - 1.0) * e_sum / s_sum) / g.omega_sheet
        return self._from_root(height)

    def apply(self, state, dt):
        """Phi of this step's Sigma at the step's time, for the kick that follows
        (:meth:`potential`)."""
        p = self.params
        if p.follow_h:
            if self.steps % p.adapt_every == 0:
                self.field.set_eps(p.eps * self.scale_height(state))
            self.steps += 1
        sigma, t = self._box(state, "sigma"), self.ctx.clock.t
        if not self._ranks:
            self.field.solve(sigma, t)
            return
        comm = self.ctx.comm
        comm.agree(lambda: self.field.solve(sigma, t) if comm.root else None)
        comm.bcast_array(self._pot)
        comm.bcast_array(self._ghost)

    def potential(self):
        """(Phi, its image row, 1/dx, 1/dy) for the sheet's kick
        (:func:`gridisc.kernels.sheet_forces.sheet_forces`): Phi at the centres of the active
        rows, (nx, ny + pad): the solver's buffer, each row's first ny values Phi (the kick
        reads no others; the buffer is C-contiguous, its rows vectorise), and the shearing
        image of its last row below row 0, as
        :meth:`gridisc.gravity.sheet.SheetGravity.compute` differences them (on MPI ranks,
        this rank's rows and the row below them). The solver's own arrays, valid from
        :meth:`apply` to the field's next solve: nothing solves between this operator and
        ``forces`` in the step, and the history's alphas (:meth:`before_history`) solve
        between steps (the scene's fragment detector has a field of its own)."""
        f = self.field
        if not self._ranks:
            return f.plan.buf, f.ghost, 1.0 / f.dx, 1.0 / f.dy
        r0, pot = self._row0, self._pot         # this rank's rows of the box's Phi
        below = self._ghost if r0 == 0 else pot[r0 - 1]
        return pot[r0:r0 + self.grid.nr], below, 1.0 / f.dx, 1.0 / f.dy

    def _initial_eps(self, state) -> None:
        """Before any step (the outputs at t = 0): the length step 0 will measure."""
        if self.params.follow_h and self.steps == 0:
            self.field.set_eps(self.params.eps * self.scale_height(state))

    def refresh_outputs(self, state, stepped):
        self._initial_eps(state)

    def before_history(self, state):
        """alpha_grav and alpha_grav_2h of the state's own Sigma at the state's time (the
        clock after a step is its end), for the history row that follows."""
        self._initial_eps(state)
        g = self.grid
        sigma, e, t = self._box(state, "sigma"), self._box(state, "e"), self.ctx.clock.t
        self._row.update(zip(("alpha_grav", "alpha_grav_2h"), self._from_root(
            lambda: alpha_grav(self.field, sigma, e, t, self.ctx.eos.gamma, g.q_shear,
                               g.omega_sheet))))

    history_units = {"alpha_grav": ("1", ("gravitational alpha of the razor-thin sheet: "
                                          "<int g_x g_y dz> / (4 pi G) / (q_shear <Sigma "
                                          "c_s^2>)")),
                     "alpha_grav_2h": ("1", ("gravitational alpha with the field constant "
                                             "over 2H (the fragmentation scene's form)")),
                     "sg_eps": ("H0", "the softening length in use (eps, or eps H(t) with "
                                "follow_h)")}

    def history(self):
        out = {k: (lambda grid, state, eos, params, k=k: self._row[k])
               for k in ("alpha_grav", "alpha_grav_2h")}
        out["sg_eps"] = lambda grid, state, eos, params: self.field.eps
        return out

    def snapshot_attrs(self):
        p = self.params
        return {"sheet_gravity_g": p.g, "sheet_gravity_softening": p.softening,
                "sheet_gravity_eps": p.eps, "sheet_gravity_follow_h": bool(p.follow_h),
                "sheet_gravity_eps_now": self.field.eps}

    def run_state(self):
        if not self.params.follow_h:
            return {}
        return {"steps": float(self.steps), "eps_now": self.field.eps}

    def load_run_state(self, values):
        if not self.params.follow_h:
            return
        self.steps = int(values.get("steps", self.steps))
        if "eps_now" in values:
            self.field.set_eps(float(values["eps_now"]))


# -- diagnostics of the field (also used by the sheet scene on a snapshot) --------------------

def sheet_alpha(stress: float, e_mean: float, gamma: float, q_shear: float) -> float:
    """alpha = T / (q_shear <Sigma c_s^2>), <Sigma c_s^2> = gamma (gamma - 1) <e>: the
    fragmentation scene's normalisation, alpha = (2/3) T / <Sigma c_s^2> (Gammie 2001: T =
    q alpha Sigma c_s^2), with the sheet's q_shear in place of the Keplerian 3/2; NaN
    without shear (q_shear = 0: no alpha is defined; it raised ZeroDivisionError)."""
    if q_shear == 0.0:
        return math.nan
    return float(stress / (q_shear * gamma * (gamma - 1.0) * e_mean))


def image_row(field, row, t: float) -> np.ndarray:
    """The shearing image of a row of x-face (or centre) values one box length further out:
    f(x + Lx, y) = f(x, y + D), D = S Lx t, shifted by its y spectrum (exact for a row with
    no y-Nyquist part, as the solver's Phi and its differences)."""
    ny = row.shape[0]
    d = field.strain(t) * field.lx                 # D reduced by whole periods of the box
    k = 2.0 * math.pi * np.arange(ny // 2 + 1) / field.ly
    return np.fft.irfft(np.fft.rfft(row) * np.exp(1j * k * d), n=ny)


def centred_field(field, sigma, t: float, pot_out=None):
    """(g_x, g_y) at the cell centres, (nx, ny) each: the means of each cell's two face
    values of :meth:`SheetGravity.compute` (module docstring); Phi at the centres into
    ``pot_out`` when given."""
    nx, ny = field.nx, field.ny
    gx = np.empty((nx + 1, ny))
    gy = np.empty((nx, ny))
    field.compute(sigma, t, gx[:nx], gy, pot_out)
    gx[nx] = image_row(field, gx[0], t)
    return 0.5 * (gx[:nx] + gx[1:]), 0.5 * (gy + np.roll(gy, -1, axis=1))


def razor_thin_stress(field, pot, t: float) -> float:
    """T_grav = <int g_x g_y dz> / (4 pi G) of the potential ``pot`` at the centres (module
    docstring), with the field's own transforms (its plan's arrays are scratch between its
    solves): the y transform, the shear phase exp(-i k_y e x_c) that makes the rows periodic
    in x, the x transform, then :func:`razor_thin_sum` over (nx ny)^2 (the transforms are
    unnormalised) and 4 pi G."""
    from gridisc.gravity.sheet import razor_thin_sum     # numba: loaded with a run
    from gridisc.gravity.sheet import apply_shear_phase
    p, e = field.plan, field.strain(t)
    p.forward_y_from(pot)
    apply_shear_phase(field.x_c, field.dky, e, -1.0, p.spec)
    p.forward_x()
    total = razor_thin_sum(p.spec, field.dkx, field.dky, field.dx, e, field.ny,
                           field._soft, field.eps)
    return total / (float(field.nx * field.ny) ** 2 * 4.0 * math.pi * field.g)


def alpha_grav(field, sigma, e, t: float, gamma: float, q_shear: float, omega: float):
    """(alpha_grav, alpha_grav_2h) of the active block (module docstring)."""
    e_mean = float(np.mean(e))
    pot = np.empty((field.nx, field.ny))
    gx, gy = centred_field(field, sigma, t, pot)
    thin = razor_thin_stress(field, pot, t)
    h = math.sqrt(gamma * (gamma - 1.0) * e_mean / float(np.mean(sigma))) / omega
    two_h = float(np.mean(gx * gy)) * 2.0 * h / (4.0 * math.pi * field.g)
    return (sheet_alpha(thin, e_mean, gamma, q_shear),
            sheet_alpha(two_h, e_mean, gamma, q_shear))
