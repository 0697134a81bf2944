"""Snapshots open in xarray (h5netcdf) and yt with named dimensions, coordinates and units."""
import h5py
import numpy as np
import pytest

import gridisc
from gridisc.mesh.grid import Grid
from gridisc.io.snapshot import write_snapshot

xr = pytest.importorskip("xarray")
pytest.importorskip("h5netcdf")


def _snapshot(path, nr=6, nphi=10, spacing="log", fields=None, meta=None):
    """A snapshot of random fields on a small grid, written by the writer itself."""
    g = Grid(nr, 0.5, 2.0, nphi=nphi, spacing=spacing)
    rng = np.random.default_rng(4)
    if fields is None:
        fields = {"sigma": (rng.uniform(1, 2, (nr, nphi)), "cell"),
                  "e": (rng.uniform(1, 2, (nr, nphi)), "cell"),
                  "vr": (rng.normal(size=(nr, nphi)), "r_face"),
                  "vphi": (rng.normal(size=(nr, nphi)), "phi_face")}
    base = {"problem": "disc", "solver": "zeus", "physics": ["point_mass", "forces"],
            "config": '{"config": {}}', "gridisc_version": gridisc.__version__}
    write_snapshot(path, grid=g, fields=fields, time=1.25, step=7, meta={**base, **(meta or {})})
    return g


def test_xarray_opens_a_snapshot_without_arguments(tmp_path):
    """Named dimensions, coordinates, units and root attributes; a ring selected by radius
    is the same numbers h5py reads (exact: the same bytes)."""
    path = tmp_path / "s.h5"
    g = _snapshot(path)
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert ds.sigma.dims == ("r", "phi") and ds.e.dims == ("r", "phi")
    assert ds.vr.dims == ("r_face", "phi") and ds.vphi.dims == ("r", "phi_face")
    for c in ("r", "r_face", "r_edge", "phi", "phi_face", "phi_edge"):
        assert c in ds.coords and ds[c].attrs["units"] in ("r0", "rad") and ds[c].attrs["long_name"]
    np.testing.assert_array_equal(ds.r_edge, g.r_f[g.i0:g.i1 + 1])
    np.testing.assert_array_equal(ds.r_face, g.r_f[g.i0:g.i1])
    assert ds.sigma.attrs["units"] == "M_star r0^-2"
    assert ds.sigma.attrs["long_name"] == "surface density"
    assert ds.vr.attrs["centring"] == "r_face"
    assert ds.attrs["time"] == 1.25 and ds.attrs["step"] == 7 and ds.attrs["problem"] == "disc"
    assert "point_mass" in ds.attrs["physics"] and ds.attrs["format_version"] == 2
    assert ds.attrs["grid_spacing"] == "log"
    with h5py.File(path) as f:
        ring = ds.sigma.sel(r=g.r_c[g.i0 + 3])
        np.testing.assert_array_equal(ring.values, f["sigma"][3, :])
        np.testing.assert_array_equal(ds.vr.sel(r_face=g.r_f[g.i0 + 2]).values, f["vr"][2, :])
        np.testing.assert_array_equal(ds.vphi.isel(phi_face=4).values, f["vphi"][:, 4])
    ds.close()


def test_writer_takes_declared_attributes_and_extra_metadata(tmp_path):
    """Fields given as (array, centring, attrs) keep their units and long name; a field
    without attrs falls back to the default table; extra meta become root attributes."""
    nr, nphi = 5, 4
    pot = np.arange(nr * nphi, dtype=float).reshape(nr, nphi)
    fields = {"sigma": (np.ones((nr, nphi)), "cell"),
              "pot": (pot, "cell", {"units": "r0^2 t0^-2", "long_name": "gravitational potential",
                                    "doc": "softened self-gravity potential"})}
    _snapshot(tmp_path / "s.h5", nr=nr, nphi=nphi, fields=fields, meta={"self_gravity_eps": 0.03})
    ds = xr.open_dataset(tmp_path / "s.h5", engine="h5netcdf")
    assert ds.pot.attrs["units"] == "r0^2 t0^-2"
    assert ds.pot.attrs["long_name"] == "gravitational potential"
    assert ds.sigma.attrs["units"] == "M_star r0^-2"
    assert ds.attrs["self_gravity_eps"] == 0.03
    np.testing.assert_array_equal(ds.pot.values, pot)
    ds.close()
    snap = gridisc.load(tmp_path / "s.h5")
    assert snap.field_attrs["pot"]["doc"] == "softened self-gravity potential"
    np.testing.assert_array_equal(snap["pot"], pot)
    with pytest.raises(ValueError, match="centring"):
        _snapshot(tmp_path / "t.h5", nr=nr, nphi=nphi, fields={"sigma": (pot, "edge")})
    with pytest.raises(ValueError, match="shape"):
        _snapshot(tmp_path / "t.h5", nr=nr, nphi=nphi, fields={"sigma": (pot[1:], "cell")})


def test_to_xarray_moves_staggered_fields_to_the_centres(tmp_path):
    """Fields linear in r (on r faces) and in cos(phi) (on phi faces): the centred values are
    the linear interpolation, exact for the linear profile even in the outermost ring, where
    the outer face is extrapolated."""
    nr, nphi = 7, 12
    g = Grid(nr, 0.5, 2.0, nphi=nphi, spacing="log")
    a = slice(g.i0, g.i1)
    r_face = np.broadcast_to(g.r_f[a][:, None], (nr, nphi))
    phi_face = np.broadcast_to(g.phi_f[:-1][None, :], (nr, nphi))
    fields = {"sigma": (np.ones((nr, nphi)), "cell"), "vr": (3.0 - 2.0 * r_face, "r_face"),
              "vphi": (np.cos(phi_face), "phi_face")}
    _snapshot(tmp_path / "s.h5", nr=nr, nphi=nphi, fields=fields)
    ds = gridisc.to_xarray(tmp_path / "s.h5")
    assert ds.vr.dims == ("r", "phi") == ds.vphi.dims
    # 1e-14: a few roundings of numbers of order 1
    np.testing.assert_allclose(ds.vr.values, 3.0 - 2.0 * np.broadcast_to(g.r_c_active[:, None], (nr, nphi)),
                               rtol=0, atol=1e-14)
    mean = 0.5 * (np.cos(phi_face) + np.roll(np.cos(phi_face), -1, axis=1))
    np.testing.assert_allclose(ds.vphi.values, mean, rtol=0, atol=1e-15)
    assert ds.vr.attrs["units"] == "r0 t0^-1" and "moved from r_face" in ds.vr.attrs["centring"]
    np.testing.assert_allclose(ds.x.values, g.r_c_active[:, None] * np.cos(g.phi_c)[None, :])
    assert float(ds.time) == 1.25
    raw = gridisc.to_xarray(tmp_path / "s.h5", centred=False)
    assert raw.vr.dims == ("r_face", "phi")
    np.testing.assert_array_equal(raw.vr.values, fields["vr"][0])


def test_a_run_opens_in_xarray(run):
    """End to end: a 2D run's last snapshot opens without arguments and agrees with load."""
    summary, _ = run("problem=disc", "nr=8", "nphi=8", "tmax=0.05")
    snap = gridisc.load(summary["outdir"])
    with xr.open_dataset(snap.path, engine="h5netcdf") as ds:
        for name in ("sigma", "e", "vr", "vphi"):
            np.testing.assert_array_equal(ds[name].values, snap[name])
        assert ds.attrs["problem"] == "disc" and ds.attrs["time"] == snap.time


def test_yt_loads_a_log_polar_snapshot(tmp_path):
    """yt's polar geometry with the log grid's cell widths: the total mass is sum(Sigma dA)
    and a sampled point gives its cell's value."""
    yt = pytest.importorskip("yt")
    yt.set_log_level("error")
    path = tmp_path / "s.h5"
    g = _snapshot(path, nr=8, nphi=8, spacing="log")
    ds = gridisc.to_yt(path)
    assert ds.geometry == "polar"
    with h5py.File(path) as f:
        sigma, r_edge, phi_edge = f["sigma"][()], f["r_edge"][()], f["phi_edge"][()]
    area = 0.5 * np.diff(r_edge ** 2)[:, None] * np.diff(phi_edge)[None, :]
    mass = float(ds.all_data().quantities.total_quantity(("gas", "mass")))
    # 1e-13: yt's cell volume r_c dr dphi equals the annulus area here (arithmetic centres),
    # up to summation-order rounding
    assert mass == pytest.approx(float((sigma * area).sum()), rel=1e-13)
    dr = ds.all_data()["index", "dr"].d
    np.testing.assert_allclose(np.unique(np.round(dr, 12)), np.round(np.diff(r_edge), 12))
    i, j = 5, 2
    p = ds.point([g.r_c[g.i0 + i], g.phi_c[j], 0.5])
    assert float(p["gas", "density"][0]) == sigma[i, j]


def test_a_planar_tube_has_no_mirrored_x(tmp_path):
    """A planar grid's r is the position: no x = r cos(phi) (its phi cell is centred at pi,
    so x was -r, and ds.plot(x="x") drew the tube mirrored)."""
    out = tmp_path / "sod"
    gridisc.run(["problem=riemann", "case=sod", "nr=40", f"outdir={out}"])
    ds = gridisc.to_xarray(out)
    assert "x" not in ds.coords and "y" not in ds.coords
    assert (ds["r"].values > 0).all()
    # a tube's fields, coordinates and units under their own names, in the file and in
    # xarray (before 2026-12-25: "surface density, M_star r0^-2" and radii in r0)
    assert ds.sigma.attrs["long_name"].startswith("density") and ds.sigma.attrs["units"] == "1"
    assert ds.vr.attrs["long_name"] == "velocity along x"
    assert ds["r"].attrs == {"units": "1", "long_name": "position x of the cell centres"}
    assert ds.attrs["units_system"].startswith("planar tube") and "vphi" not in ds
    import h5py
    with h5py.File(sorted((out / "snapshots").glob("snap_*.h5"))[-1], "r") as f:
        assert f["sigma"].attrs["units"] == "1" and f["r_edge"].attrs["units"] == "1"
        assert f["r_edge"].attrs["long_name"] == "position x of the faces (nr + 1)"
