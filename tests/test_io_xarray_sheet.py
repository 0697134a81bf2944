"""Shearing-sheet snapshots in xarray (issue 25): dimensions x, y (x_face, y_face as stored),
lengths in H0, the sheet's units, the frame and the shear in the attributes, and x-face fields
moved to the centres through the shearing image of the face at -Lx/2."""
import math

import numpy as np
import pytest

import gridisc
from gridisc.cli.main import main
from gridisc.errors import GridiscError
from gridisc.io.snapshot import write_snapshot
from gridisc.mesh.grid import Grid

xr = pytest.importorskip("xarray")

L, NX, NY, Q = 4.0, 8, 12, 1.5


def _sheet_snapshot(path, t):
    """A snapshot of a sheet grid (written by the writer itself) holding the shearing wave
    cos(ky (y + S x t)) in every field, at the field's own positions: shearing-periodic, so
    the face at +Lx/2 is the image of the face at -Lx/2 shifted by D = S Lx t."""
    g = Grid(NX, -L / 2, L / 2, nphi=NY, spacing="uniform", geometry="sheet", ly=L,
             omega_sheet=1.0, q_shear=Q)
    ky = 2 * math.pi / L

    def wave(x, y):
        return np.cos(ky * (y[None, :] + Q * x[:, None] * t))

    a = slice(g.i0, g.i1)
    fields = {"sigma": (1 + 0.1 * wave(g.r_c[a], g.phi_c), "cell"),
              "vr": (wave(g.r_f[a], g.phi_c), "r_face"),
              "vphi": (wave(g.r_c[a], g.phi_f[:-1]), "phi_face")}
    meta = {"problem": "sheet", "solver": "zeus", "physics": ["hill"],
            "config": '{"config": {}}', "gridisc_version": gridisc.__version__}
    write_snapshot(path, grid=g, fields=fields, time=t, step=3, meta=meta)
    return g, wave, fields


def test_a_sheet_snapshot_has_x_y_dims_units_and_its_frame(tmp_path):
    """As stored (centred=False): each field on the dimensions of its centring, with the
    snapshot's positions as coordinates (exact), lengths in H0, the sheet's field units and
    the frame's attributes."""
    t = 0.37
    g, _, fields = _sheet_snapshot(tmp_path / "s.h5", t)
    ds = gridisc.to_xarray(tmp_path / "s.h5", centred=False)
    assert ds.sigma.dims == ("x", "y")
    assert ds.vr.dims == ("x_face", "y") and ds.vphi.dims == ("x", "y_face")
    a = slice(g.i0, g.i1)
    np.testing.assert_array_equal(ds.x, g.r_c[a])
    np.testing.assert_array_equal(ds.x_face, g.r_f[a])
    np.testing.assert_array_equal(ds.x_edge, g.r_f[g.i0:g.i1 + 1])
    np.testing.assert_array_equal(ds.y, g.phi_c)
    np.testing.assert_array_equal(ds.y_face, g.phi_f[:-1])
    np.testing.assert_array_equal(ds.y_edge, g.phi_f)
    assert ds.x_edge[0] == -L / 2 and ds.x_edge[-1] == L / 2 and ds.y_edge[-1] == L
    for c in ("x", "y", "x_face", "y_face", "x_edge", "y_edge"):
        assert ds[c].attrs["units"] == "H0" and ds[c].attrs["long_name"]
    for name, (arr, centring) in fields.items():
        np.testing.assert_array_equal(ds[name].values, arr)
        assert ds[name].attrs["centring"] == centring
    assert ds.sigma.attrs["units"] == "Sigma0" and ds.vr.attrs["units"] == "c_s0"
    assert "deviation" in ds.vphi.attrs["long_name"]
    assert "shearing-sheet units" in ds.attrs["units_system"]
    assert ds.attrs["omega_sheet"] == 1.0 and ds.attrs["q_shear"] == Q
    assert ds.attrs["shear"] == Q and ds.attrs["lx"] == L and ds.attrs["ly"] == L
    # D = S Lx t mod Ly and vy0 = -S x: one rounding each
    assert ds.attrs["boundary_shift"] == pytest.approx(math.fmod(Q * L * t, L), abs=1e-15)
    np.testing.assert_allclose(ds.vy0, -Q * g.r_c[a], rtol=0, atol=1e-15)
    assert float(ds.time) == t and ds.attrs["step"] == 3


def test_a_sheet_snapshot_as_stored_carries_the_sheets_units(tmp_path):
    """Read with h5py alone (no to_xarray), a sheet's snapshot names its own units: lengths
    in H0, the core fields in Sigma0 and c_s0, a field given in the disc's code units (an
    operator's energy budget) translated, the sheet's units system (before 2026-12-25 the
    raw file kept the disc's strings, r0 and M_star r0^-2, and only to_xarray fixed them)."""
    import h5py
    g = Grid(NX, -L / 2, L / 2, nphi=NY, spacing="uniform", geometry="sheet", ly=L,
             omega_sheet=1.0, q_shear=Q)
    a = slice(g.i0, g.i1)
    one = np.ones((NX, NY))
    fields = {"sigma": (one, "cell"), "vr": (one, "r_face"), "vphi": (one, "phi_face"),
              "heating": (one, "cell", {"units": "M_star t0^-2", "long_name": "heating"})}
    meta = {"problem": "sheet", "solver": "zeus", "physics": ["hill"],
            "config": '{"config": {}}', "gridisc_version": gridisc.__version__}
    write_snapshot(tmp_path / "s.h5", grid=g, fields=fields, time=0.0, step=0, meta=meta)
    with h5py.File(tmp_path / "s.h5") as f:
        assert "shearing-sheet units" in f.attrs["units_system"]
        for c in ("r", "r_face", "r_edge", "phi", "phi_face", "phi_edge"):
            assert f[c].attrs["units"] == "H0", c
            assert f[c].attrs["long_name"].startswith(("x of", "y of")), c
        assert f["sigma"].attrs["units"] == "Sigma0"
        assert f["vr"].attrs["units"] == "c_s0" and f["vphi"].attrs["units"] == "c_s0"
        assert "deviation" in f["vphi"].attrs["long_name"]
        assert f["heating"].attrs["units"] == "Sigma0 c_s0^2"
    ds = gridisc.to_xarray(tmp_path / "s.h5", centred=False)     # and still reads the same
    assert ds.sigma.attrs["units"] == "Sigma0" and ds.heating.attrs["units"] == "Sigma0 c_s0^2"
    np.testing.assert_array_equal(ds.x, g.r_c[a])
    # a polar grid's snapshot keeps the disc's units
    gp = Grid(NX, 1.0, 2.0, nphi=NY)
    write_snapshot(tmp_path / "p.h5", grid=gp, fields={"sigma": (one, "cell")}, time=0.0,
                   step=0, meta=meta)
    with h5py.File(tmp_path / "p.h5") as f:
        assert f["r"].attrs["units"] == "r0" and f["sigma"].attrs["units"] == "M_star r0^-2"
        assert f.attrs["units_system"].startswith("code units")


@pytest.mark.parametrize("t", [0.0, 1 / 9, 0.37])
def test_to_the_centres_through_the_shearing_image(tmp_path, t):
    """vx at the centres is the mean of its two faces; for the last column the face at
    +Lx/2 is the image of the face at -Lx/2 shifted by D. With D a whole number of cells
    (t = 0: D = 0; t = 1/9: D = S Lx t = 2/3 = 2 dy) the remap is exact and so is the
    result (1e-14: a few roundings of numbers of order 1); at t = 0.37 (D = 6.66 dy) it
    carries the van Leer remap's second-order error: at an extremum the limiter flattens the
    slope and the shift by a fraction f of a cell is off by about f (1 - f) (ky dy)^2 / 2 of
    the amplitude, half of that in the mean of the two faces, at most (ky dy)^2 / 16 = 0.017
    at 12 cells per wavelength; measured 7.3e-3 (9.9e-3 at f = 1/2), bound 0.02. Every other
    column, and vy' (the periodic mean of its two faces), is exact."""
    g, wave, fields = _sheet_snapshot(tmp_path / "s.h5", t)
    ds = gridisc.to_xarray(tmp_path / "s.h5")
    assert ds.vr.dims == ("x", "y") == ds.vphi.dims
    assert "moved from r_face" in ds.vr.attrs["centring"]
    faces = g.r_f[g.i0:g.i1 + 1]                      # nx + 1 x faces, the last at +Lx/2
    exact = 0.5 * (wave(faces[:-1], g.phi_c) + wave(faces[1:], g.phi_c))
    err = np.abs(ds.vr.values - exact)
    np.testing.assert_allclose(err[:-1], 0, atol=1e-15)     # the same two faces, the same sum
    dy = L / NY
    whole = abs(Q * L * t / dy - round(Q * L * t / dy)) < 1e-9
    assert np.max(err[-1]) < (1e-14 if whole else 0.02), np.max(err[-1])
    if not whole:
        assert np.max(err[-1]) > 1e-4            # the remap is not the exact shift here
    vy = fields["vphi"][0]
    np.testing.assert_allclose(ds.vphi.values, 0.5 * (vy + np.roll(vy, -1, axis=1)),
                               rtol=0, atol=1e-15)
    np.testing.assert_array_equal(ds.sigma.values, fields["sigma"][0])


def test_a_sheet_run_opens_in_xarray(tmp_path):
    """End to end: a tiny sheet run's last snapshot, as stored and at the centres."""
    out = tmp_path / "tiny"
    assert main(["problem=sheet", "n=8", "L=4", "orbits=0.05", "wave=epicycle", "amp=0.1",
                 f"outdir={out}"]) == 0
    snap = gridisc.load(out)
    ds = gridisc.to_xarray(out, centred=False)
    assert snap.grid["geometry"] == "sheet"
    assert ds.vr.dims == ("x_face", "y") and ds.sizes["x"] == 8 and ds.sizes["y"] == 8
    for name in ("sigma", "e", "vr", "vphi"):
        np.testing.assert_array_equal(ds[name].values, snap[name])
    assert ds.attrs["problem"] == "sheet" and ds.attrs["q_shear"] == 1.5
    assert ds.attrs["shear"] == 1.5 and ds.attrs["ly"] == 4.0
    assert float(ds.time) == snap.time == pytest.approx(2 * math.pi * 0.05)
    cells = gridisc.to_xarray(out)
    # the epicycle keeps vx uniform: the image face is exact and so is the centred vx
    np.testing.assert_allclose(cells.vr.values, snap["vr"][0, 0], rtol=1e-13)
    assert cells.vr.dims == ("x", "y")


def test_a_polar_snapshot_is_not_a_sheet(tmp_path):
    from gridisc.io.interop import sheet_frame
    g = Grid(6, 0.5, 2.0, nphi=4, spacing="log")
    write_snapshot(tmp_path / "p.h5", grid=g, fields={"sigma": (np.ones((6, 4)), "cell")},
                   time=0.0, step=0, meta={"problem": "disc", "solver": "zeus", "physics": [],
                                           "config": '{"config": {}}'})
    with pytest.raises(GridiscError, match="not a shearing sheet"):
        sheet_frame(tmp_path / "p.h5")
    assert gridisc.to_xarray(tmp_path / "p.h5").sigma.dims == ("r", "phi")


def test_the_sheets_energy_budgets_carry_the_sheets_units(tmp_path):
    """The budget fields (written by the operators in the disc's M_star t0^-2) are energy
    per area in Sigma0 c_s0^2 in the sheet's dataset, as its e is."""
    out = tmp_path / "s"
    gridisc.run(["problem=sheet", "cooling=true", "beta=4", "n=16", "L=8", "noise=0.01",
                 "orbits=0.05", f"outdir={out}"])
    ds = gridisc.to_xarray(out)
    units = {k: ds[k].attrs.get("units") for k in ds.data_vars}
    assert units["e_cooled"] == units["e"] == "Sigma0 c_s0^2"
    assert not [k for k, u in units.items() if "M_star" in str(u)], units
