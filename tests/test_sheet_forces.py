"""The shearing sheet's velocity kicks (gridisc.kernels.sheet_forces): the pressure terms and the
self-gravity differenced from its potential in the kick, against plain NumPy; the kick of a
run's forces against the face accelerations of SheetGravity.compute.
"""
import numpy as np
import pytest

from gridisc.errors import ConfigError
from gridisc.gravity.sheet import SheetGravity
from gridisc.kernels.sheet_forces import sheet_forces, sheet_forces_p
from gridisc.mesh.eos import IdealGas
from gridisc.mesh.grid import Grid
from gridisc.physics.base import standalone_context
from gridisc.physics.forces import Forces


def _sheet(nx=12, ny=10, lx=6.0, ly=5.0):
    return Grid(nx, -0.5 * lx, 0.5 * lx, nphi=ny, geometry="sheet", ly=ly, omega_sheet=1.0,
                q_shear=1.5)


def _random(g, seed):
    rng = np.random.default_rng(seed)
    sh = (g.n, g.nphi)
    return (rng.uniform(0.5, 2.0, sh), rng.uniform(0.5, 2.0, sh), rng.uniform(-0.3, 0.3, sh),
            rng.uniform(-0.3, 0.3, sh), rng.normal(size=(g.i1 - g.i0, g.nphi)),
            rng.normal(size=g.nphi))


def numpy_kicks(g, sigma, e, pot, ghost, gm1, dt, vx, vy):
    """The kicks of the module docstring in NumPy, each term in the kernel's order (so the
    numbers are the same to the bit): vx on the faces i0 .. i1 - 1, vy on the active rows."""
    a, b = slice(g.i0, g.i1), slice(g.i0 - 1, g.i1 - 1)
    vx, vy = vx.copy(), vy.copy()
    inv_dx, inv_dy = 1.0 / (g.lx / g.nr), 1.0 / (g.ly / g.nphi)
    idr = (1.0 / g.dr_f)[a][:, None]
    below = np.vstack([ghost[None], pot[:-1]]) if pot is not None else None
    sf = 0.5 * (sigma[b] + sigma[a])
    ax = -gm1 * (e[a] - e[b]) * idr / sf
    if pot is not None:
        ax = ax + -(pot - below) * inv_dx
    vx[a] += dt * ax
    f = gm1 / (g.h_c[a][:, None] * g.dphi)
    em, sm = np.roll(e[a], 1, axis=1), np.roll(sigma[a], 1, axis=1)
    ay = -f * (e[a] - em) / (0.5 * (sm + sigma[a]))
    if pot is not None:
        ay = ay + -(pot - np.roll(pot, 1, axis=1)) * inv_dy
    vy[a] += dt * ay
    return vx, vy


@pytest.mark.parametrize("kernel", [sheet_forces, sheet_forces_p])
@pytest.mark.parametrize("gravity", [False, True])
def test_kicks_match_numpy(kernel, gravity):
    g = _sheet()
    sigma, e, vx, vy, pot, ghost = _random(g, 3)
    gm1, dt = 0.4, 0.013
    ref_x, ref_y = numpy_kicks(g, sigma, e, pot if gravity else None, ghost, gm1, dt, vx, vy)
    kernel(sigma, e, pot, ghost, gravity, 1.0 / g.dr_f, g.h_c, 1.0 / (g.lx / g.nr), g.dphi,
           1.0 / (g.ly / g.nphi), gm1, dt, g.i0, g.i1, vx, vy)
    # the same operations in the same order: equal, not close
    np.testing.assert_array_equal(vx, ref_x)
    np.testing.assert_array_equal(vy, ref_y)


@pytest.mark.parametrize("kernel", [sheet_forces, sheet_forces_p])
def test_the_kick_reads_only_the_first_ny_values_of_padded_rows(kernel):
    """The solver hands the kick its buffer, each row of Phi padded by two doubles: NaNs in
    the padding leave the kicks those of the unpadded potential, bit for bit."""
    g = _sheet()
    sigma, e, vx, vy, pot, ghost = _random(g, 5)
    gm1, dt = 0.4, 0.013
    ref_x, ref_y = numpy_kicks(g, sigma, e, pot, ghost, gm1, dt, vx, vy)
    padded = np.full((pot.shape[0], pot.shape[1] + 2), np.nan)
    padded[:, :pot.shape[1]] = pot
    kernel(sigma, e, padded, ghost, True, 1.0 / g.dr_f, g.h_c, 1.0 / (g.lx / g.nr), g.dphi,
           1.0 / (g.ly / g.nphi), gm1, dt, g.i0, g.i1, vx, vy)
    np.testing.assert_array_equal(vx, ref_x)
    np.testing.assert_array_equal(vy, ref_y)


def test_the_kick_of_a_run_is_the_solvers_face_accelerations():
    """forces on a self-gravitating sheet, with uniform pressure and zero velocities, kicks by
    exactly dt g of SheetGravity.compute (the face accelerations it differences itself)."""
    g = _sheet(16, 12, 8.0, 6.0)
    eos = IdealGas(1.4)
    ctx = standalone_context(g, eos, physics=("sheet_gravity", "forces"), azimuthal=True)
    forces = Forces(ctx)
    from gridisc.physics.sheet_gravity import SheetSelfGravity, Params
    sg = SheetSelfGravity(ctx.for_operator(Params()))
    forces.link([sg, forces])
    rng = np.random.default_rng(5)
    sigma = rng.uniform(0.5, 1.5, (g.n, g.nphi))
    state = {"sigma": sigma, "e": np.ones((g.n, g.nphi)), "vr": np.zeros((g.n, g.nphi)),
             "vphi": np.zeros((g.n, g.nphi))}
    ctx.clock.set(0.7)                     # a sheared frame: the image row is not a copy
    dt = 0.01
    sg.apply(state, dt)
    forces.apply(state, dt)
    gx = np.empty((g.nr, g.nphi))
    gy = np.empty((g.nr, g.nphi))
    # the run's own FFT provider: the same plans (from its wisdom), so the same field
    SheetGravity(g.nr, g.nphi, g.lx, g.ly, g.shear, fft=ctx.fft).compute(
        sigma[g.active], 0.7, gx, gy)
    # uniform e: the pressure term is -0.0, so v = 0 + dt (-0.0 + g) = dt g exactly
    np.testing.assert_array_equal(state["vr"][g.active], dt * gx)
    np.testing.assert_array_equal(state["vphi"][g.active], dt * gy)
    assert np.abs(gx).max() > 1e-3 and np.abs(gy).max() > 1e-3     # a real field


def test_forces_on_the_sheet_take_only_a_potential():
    g = _sheet()
    ctx = standalone_context(g, IdealGas(1.4), physics=("forces",), azimuthal=True)
    forces = Forces(ctx)

    class _Static:
        name, gravity = "point_mass", True
    with pytest.raises(ConfigError, match="not a potential"):
        forces.link([_Static(), forces])


@pytest.mark.parametrize("physics, says", [
    (("forces", "point_mass", "orbital_advection"), "only gravity forces takes is sheet_gravity"),
    (("forces", "sheet_gravity"), "needs an azimuthal transport")])
def test_what_the_sheets_kick_cannot_take_is_refused_before_the_build(physics, says):
    """Checked when the config is resolved (one line, before any rank builds anything)."""
    import types
    sections = {"grid": types.SimpleNamespace(geometry="sheet")}
    with pytest.raises(ConfigError, match=says):
        Forces.check_physics(physics, sections, "sheet")
    Forces.check_physics(("forces", "sheet_gravity", "orbital_advection"), sections, "sheet")
