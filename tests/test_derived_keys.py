"""Derived keys (gridisc.config.derived): a key a scene's DEFAULTS computes from its own keys
is the scene's to set. Given elsewhere at another value it is refused (before 2026-12-25 it
silently won, and the run recorded scene keys it did not run with); given at the scene's value
it runs; a run's config.toml writes it as a comment, so the file re-run with another scene key
derives it anew; a derived key the scene declares free (None) still wins."""
from __future__ import annotations

import math

import pytest

from gridisc.cli.main import main
from gridisc.config.convert import parse_argv
from gridisc.config.layers import resolve
from gridisc.errors import ConfigError

SHEET = ["problem=sheet", "n=16", "L=8", "orbits=0.05"]


def _cfg(*words):
    return resolve(parse_argv(list(words)))


@pytest.mark.parametrize("word, fix", [
    ("tmax=3", "sheet.orbits"),
    ("grid.nr=32", "sheet.n"),
    ("grid.rmin=-2", "sheet.L"),
    ("sheet_gravity.g=0.5", "sheet.Q"),
])
def test_a_derived_key_at_another_value_is_refused(tmp_path, capsys, word, fix):
    """One line naming the key, where it came from and the scene key to set; no run made."""
    words = SHEET + (["sg=true"] if word.startswith("sheet_gravity") else [])
    out = tmp_path / "o"
    assert main([*words, word, f"outdir={out}"]) == 2
    err = capsys.readouterr().err.strip()
    key = word.split("=")[0]
    assert len(err.splitlines()) == 1 and "(command line) is derived by problem sheet" in err \
        and fix in err and (key in err or f"run.{key}" in err), err
    assert not out.exists()


def test_a_derived_key_at_the_scenes_value_runs():
    """The same number reached another way (2 pi * orbits by hand: equal to the derived
    value to within a few ulps, REL_TOL 1e-12) is the scene's value, and resolves."""
    derived = _cfg(*SHEET).run.tmax
    cfg = _cfg(*SHEET, f"tmax={0.05 * 2 * math.pi!r}", "grid.nr=16")
    assert cfg.run.tmax == pytest.approx(derived, rel=1e-12) and cfg.grid.nr == 16


def test_config_toml_comments_the_derived_keys_and_rederives_them(tmp_path):
    """config=run/config.toml with another scene key derives the keys anew (Q=2: G as 1/Q; orbits=0.1: twice the run time) instead of being refused; as it is, it resolves to the
    same configuration."""
    first = _cfg(*SHEET, "sg=true")
    text = first.to_toml()
    assert "# tmax = " in text and "# g = " in text and "# nr = 16" in text, text
    f = tmp_path / "config.toml"
    f.write_text(text)
    again = _cfg(f"config={f}")
    assert again.as_dict() == first.as_dict()
    other = _cfg(f"config={f}", "Q=2", "orbits=0.1")
    # G Sigma0 = c_s kappa / (pi Q): at fixed c_s and kappa, G goes as 1 / Q
    assert other.sheet_gravity.g == pytest.approx(first.sheet_gravity.g * first.sheet.Q / 2,
                                                  rel=1e-12)
    assert other.run.tmax == pytest.approx(2 * first.run.tmax, rel=1e-12)


def test_a_file_giving_a_derived_key_is_refused_by_name(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[run]\ntmax = 3.0\n")
    with pytest.raises(ConfigError, match=rf"run.tmax=3.0 \(file {f}\) .* remove it from the file"):
        _cfg(*SHEET, f"config={f}")


def test_free_derived_keys_still_win():
    """Declared None: derived, but an override is documented (fragmentation's grid.nphi,
    riemann's tmax: a case run longer)."""
    assert _cfg("problem=fragmentation", "res=32", "grid.nphi=48").grid.nphi == 48
    assert _cfg("problem=riemann", "tmax=0.05").run.tmax == 0.05


def test_two_files_are_layers_a_later_one_wins(tmp_path):
    """Each file is a layer: a key spelt [sheet] n in one and bare n in the next is one key,
    the later file's (before 2026-12-25: 'given twice')."""
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text('[run]\nproblem = "sheet"\n[sheet]\nn = 32\nL = 8.0\n')
    b.write_text("n = 16\n")
    assert _cfg(f"config={a}", f"config={b}").grid.nr == 16
    assert _cfg(f"config={b}", f"config={a}", "problem=sheet").grid.nr == 32


def test_a_restarts_config_toml_does_not_derive_another_run(tmp_path):
    """A regridded restart run on to a new tmax: its grid.nr (32) and run.tmax (2) are no
    longer what its scene keys (n = 16, orbits = 0.2) derive. Its config.toml writes them as
    they are, so the file re-run is refused by name; commented out (2026-12-25 morning) the
    file silently resolved to the 16^2 run to t = 1.26."""
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["problem=sheet", "n=16", "L=4", "orbits=0.2", "noise=0.01", "dt_out=0.5",
                 f"outdir={a}"]) == 0
    assert main([f"restart={a / 'snapshots' / 'snap_00002.h5'}", "regrid=2", "tmax=2.0",
                 f"outdir={b}"]) == 0
    text = (b / "config.toml").read_text()
    assert "\nnr = 32\n" in text and "\ntmax = 2.0\n" in text, text
    with pytest.raises(ConfigError, match=r"grid.nr=32 \(file .*\) is derived by problem sheet"):
        _cfg(f"config={b / 'config.toml'}")      # (no regrid= in it: it starts a run)
    # the first run's own file still comments them, and re-runs as it ran
    first = (a / "config.toml").read_text()
    assert "# nr = 16" in first and "# tmax = " in first
    assert _cfg(f"config={a / 'config.toml'}", f"outdir={tmp_path / 'c'}").grid.nr == 16
