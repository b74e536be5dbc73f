"""Tests for dirac.repro.report: rows, the strict status, table, JSON, assertions."""

import json

import numpy as np
import pytest

from dirac.repro import report
from dirac.repro.report import Report


def test_holds_is_computed_from_the_tolerance():
    rep = Report("fig02_willmore")
    assert rep.add("W sphere", 12.59, 12.6083, 0.05).holds is True
    assert rep.add("W torus", 19.78, 19.9236, 0.1).holds is False
    assert rep.add("edge", 1.0, 1.5, 0.5).holds is True          # <= tolerance
    assert rep.add("nan", 1.0, float("nan"), 0.5).holds is False
    assert rep.add("numpy", np.float64(2.0), np.float32(2.25), 0.5).holds is True


def test_explicit_holds_for_claims_that_are_not_one_number():
    rep = Report("fig05_tori")
    row = rep.add("Dirac spectra differ", "clearly", 9.5, "ratio > 3", holds=9.5 > 3)
    assert row.holds is True and row.paper == "clearly"
    assert rep.add("not done", 1.0, None, 0.1).holds is None
    with pytest.raises(ValueError, match="holds=True/False explicitly"):
        rep.add("string paper", "293.53 vs 293.54", 0.01, 0.1)
    with pytest.raises(ValueError, match="explicitly"):
        rep.add("no tolerance", 1.0, 1.0)
    with pytest.raises(TypeError, match="holds must be a bool"):
        rep.add("bad holds", 1.0, 1.0, 0.1, holds="yes")
    with pytest.raises(TypeError, match="ours must be a number"):
        rep.add("array", 1.0, np.ones(3), 0.1)
    with pytest.raises(ValueError, match="quantity"):
        rep.add("", 1.0, 1.0, 0.1)
    with pytest.raises(ValueError, match="file stem"):
        Report("figures/fig02")


def test_info_rows_are_shown_but_neither_claims_nor_asserted():
    rep = Report("fig06_isometric_plane")
    row = rep.info("eigenvalue range", "+-0.58", note="depends on the grid")
    assert row.holds is None and row.check is False and row.tolerance is None
    assert row.paper is None and not row.is_claim
    assert rep.status == "not computed" and rep.tally() == (0, 0)
    rep.assert_all()
    assert "| info " in rep.table()
    rep.add("claim", 0.0, 0.0, 1e-8)
    assert rep.status == "reproduced"
    with pytest.raises(TypeError):
        rep.info("a paper number is no context", 0.5, 0.58, note="x")


def test_not_comparable_rows_cap_the_status_at_partly():
    rep = Report("fig16_spectral_filtering")
    rep.add("Dirac Q, k = 6", 1.30, 1.25, 0.1)
    assert rep.status == "reproduced"
    row = rep.not_comparable("Laplace Q, k = 6", 697, 1.8, "the paper's mesh is unknown")
    assert row.check is False and row.asserted is False and not row.comparable
    assert row.note == "not comparable: the paper's mesh is unknown"
    assert rep.status == "partly" and rep.tally() == (1, 2)
    assert rep.reasons() == ["Laplace Q, k = 6: not comparable: the paper's mesh is unknown"]
    assert "| not comparable " in rep.table()
    rep.assert_all()                                   # never asserted
    with pytest.raises(ValueError, match="carries the paper's number"):
        rep.not_comparable("no paper", None, 1.0, "x")
    with pytest.raises(ValueError, match="why"):
        rep.not_comparable("no reason", 1.0, 1.0, " ")
    with pytest.raises(ValueError, match="not_comparable"):
        rep.add("sneaky", 1.0, 1.0, 0.1, note="not comparable: hidden")


def test_reasons_say_what_fails_in_words():
    rep = Report("fig09_dirac_animals")
    rep.add("cat: immersion closes", "closes", 0.05, "< 0.1", holds=True)
    rep.add("lion: residual", None, 0.25, "< 0.1", holds=False, asserted=False)
    rep.add("camel: residual", 0.0, None, 0.1)
    assert rep.reasons() == ["lion: residual: ours 0.25", "camel: residual: not computed"]
    assert rep.tally() == (1, 3) and rep.status == "partly"


def test_mesh_quality_goes_into_the_json(tmp_path):
    from dirac import shapes
    rep = Report("fig04_sphere_spectra")
    quality = rep.mesh("icosphere(2)", shapes.icosphere(2))
    assert quality["faces"] == 320 and 40 < quality["min_angle_deg"] < 60
    assert 0.0 < quality["top1pct_willmore_share"] < 0.05
    rep.add("x", 1.0, 1.0, 0.1)
    data = json.loads(rep.save(tmp_path).read_text())
    assert data["meshes"]["icosphere(2)"] == quality
    assert data["claims"] == {"held": 1, "total": 1}
    assert Report.load(tmp_path / "fig04_sphere_spectra.json").meshes == data["meshes"]


def test_floor_and_digits_keep_json_reproducible():
    rep = Report("fig06_isometric_plane", digits=3)
    row = rep.add("difference", 0.0, 2.91e-13, 1e-8, floor=1e-11)
    assert row.ours == "< 1e-11" and row.holds is True
    assert rep.add("kept", 0.0, 3.2e-9, 1e-8, floor=1e-11).ours == 3.2e-9
    assert rep.add("big", 0.0, 5e-8, 1e-8, floor=1e-11).holds is False
    assert rep.add("rho", "> 0", 0.3055049, "> 0", holds=True).ours == 0.306
    assert rep.info("obs", -1e-14, floor=1e-11).ours == "< 1e-11"
    with pytest.raises(ValueError, match="digits"):
        Report("fig01_x", digits=0)


def test_status_from_the_rows():
    rep = Report("fig04_sphere_spectra")
    assert rep.status == "not computed"
    rep.add("a", 1.0, None, 0.1)
    assert rep.status == "not reproduced"               # a claim, not computed
    rep.add("b", 1.0, 1.01, 0.1)
    assert rep.status == "partly"
    rep = Report("fig04_sphere_spectra")
    rep.add("b", 1.0, 1.01, 0.1)
    assert rep.status == "reproduced"
    rep.add("c", 1.0, 2.0, 0.1, asserted=False)
    assert rep.status == "partly"
    only_bad = Report("fig04_sphere_spectra")
    only_bad.add("c", 1.0, 2.0, 0.1)
    assert only_bad.status == "not reproduced"


def test_assert_all_lists_failing_checked_rows_only():
    rep = Report("fig04_sphere_spectra")
    rep.add("good", 1.0, 1.0, 0.1)
    rep.add("known failure", 1.0, 1.8, 0.1, asserted=False, note="slivers")
    rep.assert_all()                                   # the unasserted row is skipped
    rep.add("regression", 3.0, 3.5, 0.1, note="icosphere(4)")
    with pytest.raises(AssertionError) as err:
        rep.assert_all()
    text = str(err.value)
    assert "regression" in text and "icosphere(4)" in text and "3.5" in text
    assert "known failure" not in text and "good" not in text
    assert [r.quantity for r in rep.failures()] == ["regression"]


def test_table_has_the_contract_columns():
    rep = Report("fig02_willmore", "Willmore energy")
    rep.add("W sphere", 12.59, 12.608382161, 0.05, note="icosphere(3)")
    rep.add("claim", "identical", "yes", "1e-8", holds=True, asserted=False)
    lines = rep.table().splitlines()
    assert lines[0] == "fig02_willmore: Willmore energy (reproduced)"
    header = [c.strip() for c in lines[2].strip("|").split("|")]
    assert header == ["quantity", "paper", "ours", "tolerance", "holds", "note"]
    assert set(lines[3]) <= {"|", "-"}
    cells = [c.strip() for c in lines[4].strip("|").split("|")]
    assert cells == ["W sphere", "12.59", "12.6084", "0.05", "yes", "icosphere(3)"]
    assert "yes (not asserted)" in lines[5]
    assert len({len(line) for line in lines[2:]}) == 1       # padded columns
    assert str(rep) == rep.table()


def test_save_is_deterministic_and_round_trips(tmp_path, monkeypatch):
    monkeypatch.setenv("DIRAC_FAST", "1")
    rep = Report("fig05_tori", "tori", parameters={"n_major": 96, "r": 0.1,
                                                    "sizes": np.array([1.0, 1 / 3])})
    rep.add("LB difference", 0.0, 0.0213456789123, 0.05)
    rep.add("ratio", ">3", 9.5123456789, "> 3", holds=True)
    rep.add("inf", 0.0, float("inf"), 1.0)
    path = rep.save(tmp_path / "out")
    assert path == tmp_path / "out" / "fig05_tori.json"
    text = path.read_text()
    assert rep.save(tmp_path / "out").read_text() == text
    data = json.loads(text)
    assert list(data) == sorted(data)
    assert data["fast"] is True and data["status"] == "partly"
    assert data["parameters"] == {"n_major": 96, "r": 0.1, "sizes": [1.0, 0.333333]}
    assert data["rows"][0]["ours"] == 0.0213457
    assert data["rows"][2]["ours"] == "inf" and data["rows"][2]["holds"] is False
    back = Report.load(path)
    assert back.rows == rep.rows and back.saved_fast is True
    assert back.table() == rep.table()
    monkeypatch.setenv("DIRAC_FAST", "0")
    assert json.loads(rep.save(tmp_path).read_text())["fast"] is False


@pytest.mark.parametrize("value, expected", [(None, False), ("", False), ("0", False),
                                             (" ", False), ("1", True), ("yes", True)])
def test_fast(monkeypatch, value, expected):
    if value is None:
        monkeypatch.delenv("DIRAC_FAST", raising=False)
    else:
        monkeypatch.setenv("DIRAC_FAST", value)
    assert report.fast() is expected


def test_figures_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("DIRAC_FIGURES_DIR", str(tmp_path / "a" / "b"))
    assert report.figures_dir() == tmp_path / "a" / "b"
    assert (tmp_path / "a" / "b").is_dir()
    monkeypatch.setenv("DIRAC_FIGURES_DIR", "")
    monkeypatch.chdir(tmp_path)
    assert report.figures_dir("figs").resolve() == (tmp_path / "figs").resolve()
    assert (tmp_path / "figs").is_dir()
    # the default is the checkout's figures/, seen from notebooks/
    monkeypatch.delenv("DIRAC_FIGURES_DIR")
    (tmp_path / "notebooks").mkdir()
    monkeypatch.chdir(tmp_path / "notebooks")
    assert report.figures_dir().resolve() == (tmp_path / "figures").resolve()
