"""The examples run as written, and the numbers the catalog and docs quote are what they print."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from typing import Any

import pytest

from pantocat import catalog

pytestmark = pytest.mark.slow
EXAMPLES = Path(__file__).parents[2] / "examples"


def _load(name: str) -> object:
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_en50318_validation_example_reproduces_the_catalog_caveat(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch
                                                                  ) -> None:
    module = _load("en50318_validation")
    page = tmp_path / "validation.md"
    monkeypatch.setattr(sys, "argv", ["en50318_validation.py", "--write", str(page)])
    rows = module.main()
    by_variant = {(name, speed): (values, fails) for name, speed, values, fails in rows}
    # the catalog model passes every range at both speeds
    assert by_variant[(module.CATALOG, 250)][1] == []
    assert by_variant[(module.CATALOG, 300)][1] == []
    # the caveat of the catalog entry quotes this example's numbers (one decimal, as printed)
    caveat = next(c for c in catalog.get("en50318-2002").caveats if "250 km/h actual maximum" in c)

    def quoted(name: str, key: str, speed: int = 250) -> str:
        return f"{by_variant[(name, speed)][0][key]:.1f} N"

    massless = "massless droppers, clamps and steady arm"
    order2 = "filter: order 2 (zero phase, -3 dB at 20 Hz)"
    presag = "pre-sag 55 mm (span/1000)"
    for text in (quoted(module.CATALOG, "max_N"), quoted(massless, "max_N"),
                 quoted(order2, "stat_min_N"), quoted(module.LEGACY, "max_N"),
                 quoted(module.LEGACY, "std_N")):
        assert text in caveat, (text, caveat)
    # what the caveat says falls outside, and nothing else does
    assert by_variant[(massless, 250)][1] == ["max_N"]
    assert by_variant[(order2, 250)][1] == ["stat_min_N"]
    assert len(by_variant[(presag, 250)][1]) == 5 and len(by_variant[(presag, 300)][1]) == 6
    assert "five quantities at 250 km/h and six at 300 km/h" in caveat
    for (name, speed), (_, fails) in by_variant.items():
        if (name, speed) not in {(massless, 250), (order2, 250), (presag, 250), (presag, 300)}:
            assert fails == [], (name, speed, fails)
    # docs/validation.md is this example's output (regenerate it when the physics changes)
    committed = (Path(__file__).parents[2] / "docs" / "validation.md").read_text()
    assert page.read_text() == committed


def test_virtual_sensors_example_runs_and_reads_the_line(tmp_path: Path) -> None:
    module = _load("virtual_sensors")
    summary = module.main(["--write", str(tmp_path / "run")])
    assert list(summary) == [s["name"] for s in module.SENSORS]
    cw_mid, cw_support = summary["cw_midspan_690"], summary["cw_support_720"]
    mw_mid = summary["mw_midspan_690"]
    # the sensor at the steady arm reads the support uplift of the same run
    assert cw_support["max_displacement_mm"] == cw_support["support_uplift_max_mm"]
    # at mid-span the contact wire lifts more than the messenger above it, and moves more sharply
    assert cw_mid["max_displacement_mm"] > mw_mid["max_displacement_mm"] > 0.0
    assert cw_mid["max_abs_acceleration_m_s2"] > mw_mid["max_abs_acceleration_m_s2"]
    assert (tmp_path / "run" / "sensor_psd.csv").is_file()
    for row in summary.values():
        assert 0.0 < float(row["main_frequency_hz"]) <= 20.0


def test_measured_geometry_example(tmp_path: Path) -> None:
    module = _load("measured_geometry")
    out = module.main(["--write", str(tmp_path)])
    assert out["forward_check_mm"] < 0.1  # Vo Van 2014 §3.1
    assert out["max_dropper_change_mm"] > 1.0  # the survey really changes the droppers
    # a few millimetres of wire error leave the mean force alone and raise its scatter
    assert abs(out["surveyed_mean_N"] - out["design_mean_N"]) < 0.01 * out["design_mean_N"]
    assert out["surveyed_std_N"] > out["design_std_N"]
    assert (tmp_path / "survey.csv").is_file() and (tmp_path / "surveyed.toml").is_file()


def test_fokstua_example_reproduces_the_trends_of_seed_001_table_4(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    module = _load("fokstua_table4")
    page = tmp_path / "fokstua.md"
    rows = module.main(["--write", str(page)])
    assert len(rows) == 4
    by_key = {(r["analysis"]["pantograph"], r["analysis"]["speed_kmh"]): r for r in rows}
    for row in rows:
        ref, ours = row["analysis"], row["estimates"]
        for name in module.ESTIMATES:
            # the means follow from the static and aerodynamic forces: within 0.5 % of Table 4
            assert ours[name]["mean_N"] == pytest.approx(ref[name][0], rel=5e-3), (ref, name)
        raw, filtered = ours["interface"], ours["interface_filtered"]
        # filtering lowers sigma and the maximum and raises the minimum (Nåvik et al. §4.3.2)
        assert filtered["std_N"] < raw["std_N"] and filtered["max_N"] < raw["max_N"]
        assert filtered["min_N"] > raw["min_N"]
        # the connector force is the smoothest estimate, as in every analysis of Table 4
        assert ours["connector"]["std_N"] < filtered["std_N"]
        # the inertia correction gives back the interface force (HHT shifts it slightly; seed
        # 001's sigma is 0.8-1.8 % larger than its interface force's)
        inertia = ours["connector_inertia"]
        assert inertia["std_N"] == pytest.approx(raw["std_N"], rel=1e-3)
        # sigma of the contact force within 15 % of Nåvik et al.'s (measured: 5.3-10.7 % below,
        # with the catalog's assumed stitch wires)
        assert raw["std_N"] == pytest.approx(ref["interface"][1], rel=0.15)
    for pantograph in ("wbl85", "wbl88"):
        slow, fast = by_key[(pantograph, 80.0)], by_key[(pantograph, 130.0)]
        # the spread grows with speed, and so does the effect of the filter
        assert fast["estimates"]["interface"]["std_N"] > slow["estimates"]["interface"]["std_N"]
        reduction = [1 - r["estimates"]["interface_filtered"]["std_N"]
                     / r["estimates"]["interface"]["std_N"] for r in (slow, fast)]
        assert reduction[1] > reduction[0]
    # docs/fokstua.md is this example's output (regenerate it when the physics changes)
    committed = (Path(__file__).parents[2] / "docs" / "fokstua.md").read_text()
    assert page.read_text() == committed


def test_fokstua_cutoff_sweep_reproduces_the_directions_of_seed_001(tmp_path: Path) -> None:
    """Seed 001 §4.3.2: from 20 to 80 Hz the contact force's sigma and maximum rise and its
    minimum falls (+11 %, +36 %, -19 %); docs/filter-sweep.md is the example's output."""
    module = _load("fokstua_cutoff_sweep")
    page = tmp_path / "filter-sweep.md"
    ref, out = module.main(["--write", str(page), "--figure", str(tmp_path / "sweep.png")])
    k = list(module.CUTOFFS).index(ref["compared_Hz"])
    for variant in out.values():
        assert variant["relative_std"][k] > 0
        assert variant["relative_max"][k] > 0
        assert variant["relative_min"][k] < 0
        assert abs(variant["relative_mean"][k]) < 1e-3  # the mean does not move
        assert variant["relative_std"][list(module.CUTOFFS).index(20.0)] == 0.0
    committed = (Path(__file__).parents[2] / "docs" / "filter-sweep.md").read_text()
    assert page.read_text() == committed
    assert (tmp_path / "sweep.png").read_bytes()[:4] == b"\x89PNG"


def test_measured_vs_simulated_example_compares_the_sets(tmp_path: Path) -> None:
    """Passes of one line are more coherent with each other than with simulations of other
    random lines (Vo Van 2014 §4.1: the measurements' mutual coherence bounds the model's), and
    the FBA ranges of both sets are there for every band."""
    module = _load("measured_vs_simulated")
    out = module.main(["--write", str(tmp_path)])
    coherence = out["coherence"]["mean_coherence"]
    assert coherence["measurements/measurements"] > coherence["simulations/measurements"]
    assert 0 < coherence["simulations/measurements"] < 1
    assert "nominal/measurements" in coherence
    bands = out["bands"]
    for name in ("simulations", "measurements"):
        entry = bands[name]
        assert len(entry["min"]) == 8 and all(0 < a <= b for a, b in zip(
            entry["min"], entry["max"], strict=True))
    assert {p.name for p in (tmp_path / "figures").iterdir()} == {"fba.png", "coherence.png"}
    assert len(list(tmp_path.glob("measured-*.csv"))) == module.MEASURED


def test_track_irregularity_study_runs_and_moves_the_force_little(tmp_path: Path) -> None:
    """The study of Carnicero 2012 §5 on two classes with one profile each (the page in
    docs/track-study.md is the 30-profile run): the contact force's sigma and maximum move by a
    few percent (the minimum moves more: -22 % on class 1 in the page); the poorer track moves
    the contact point more."""
    module = _load("track_irregularity_study")
    report = module.main(["--profiles", "1", "--classes", "1", "6", "--output",
                          str(tmp_path / "study")])
    poor, good = report["class1"]["track"], report["class6"]["track"]
    for track in (poor, good):
        for key in ("std_N", "max_N"):
            assert abs(track[key]["median_change"]) < 0.1
        assert track["wheel_load_ratio_max"] < 1.0 and track["linear_contact_holds"]
    # the paired design: one sample's profiles differ between classes by sqrt(A1 / A6) only
    ratio = poor["profile_rms_mm"]["median"] / good["profile_rms_mm"]["median"]
    assert ratio == pytest.approx((15.53 / 0.98) ** 0.5, rel=1e-6)
    assert poor["contact_displacement_std_mm"]["max"] > good["contact_displacement_std_mm"]["max"]
    text = module.markdown(report, 1)
    assert "| 1 |" in text and "| 6 |" in text
    assert {p.name for p in (tmp_path / "study" / "campaign" / "figures").iterdir()} >= {
        "track_boxplots.png", "track_coherence.png"}


def test_monte_carlo_campaign_tutorial_runs_as_written(tmp_path: Path) -> None:
    module = _load("monte_carlo_campaign")
    out = module.main(["--samples", "3", "--write", str(tmp_path)])
    report = out["report"]
    assert set(report) == {"v280", "v300"}
    for entry in report.values():
        assert entry["samples"] == 3 and entry["failed"] == 0
        assert entry["Min3"] <= entry["M3"] <= entry["Max3"]
        assert -1.0 <= entry["correlation"][next(iter(entry["correlation"]))] <= 1.0
    assert out["page"].read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert {p.name for p in out["figures"]} >= {"sigma_over_mean.png", "speed_sweep.png"}


def test_monitoring_fleet_day_tutorial_recovers_its_truth(tmp_path: Path) -> None:
    """Issue 15's tutorial: a synthetic fleet day and a virtual measurement to the KPIs; main()
    raises if a KPI misses its truth, so running it is the check; the JSON is written."""
    import json

    module = _load("monitoring_fleet_day")
    day = module.main(["--out", str(tmp_path)])
    written = json.loads((tmp_path / "fleet_day.json").read_text(encoding="utf-8"))
    assert set(written) == {"truth", "tolerance", "wheel_flats", "corrugation", "shocks",
                            "strip_modes", "virtual"}
    assert module.check(day) == []
    assert [w["flat_detected"] for w in day["wheel_flats"]] == [True, True, True, False]
    assert len(day["shocks"]["locations"]) == 2 and day["virtual"]["shocks"]


def test_twin_force_tutorial_estimates_a_run_it_was_not_trained_on(tmp_path: Path) -> None:
    module = _load("twin_force_tutorial")
    out = module.main(["--write", str(tmp_path)])
    assert out["sections"] == 3  # three 60 m sections in the statistics section
    # the measured run's error stays near the training's cross-validated one: within 1.5 times
    # it plus 5 points for three sections' sampling scatter (measured when written: 6.0 % and
    # 9.4 %)
    assert out["run_error"] < 1.5 * out["cv_error"] + 0.05
    assert (tmp_path / "contact_force" / "contact_force.json").is_file()


def test_the_tutorial_runs_cell_by_cell(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                       capsys: pytest.CaptureFixture[str]) -> None:
    """examples/tutorial.py's cells (``# %%``) run in order in one namespace, as a notebook
    runs them: a catalog case at another speed, run, plotted, its verdicts."""
    source = (EXAMPLES / "tutorial.py").read_text(encoding="utf-8")
    cells = [c for c in source.split("\n# %%") if c.strip() and not c.startswith(" [markdown]")
             and not c.startswith("# %% [markdown]")]
    assert len(cells) == 6
    monkeypatch.setattr("sys.argv", ["tutorial.py", str(tmp_path)])
    namespace: dict[str, Any] = {"__name__": "__main__"}
    for cell in cells:
        exec(compile(cell, "examples/tutorial.py", "exec"), namespace)
    result, case = namespace["result"], namespace["case"]
    assert case.run.speed_kmh == 250.0
    # the run's own record: the position advances at 250 km/h (to the sampling: 1e-9)
    position, time = result["position"].values, result["time"].values
    assert (position[-1] - position[0]) / (time[-1] - time[0]) == pytest.approx(250 / 3.6,
                                                                                rel=1e-9)
    assert (tmp_path / "contact_force.png").stat().st_size > 10_000
    out = capsys.readouterr().out
    assert [v.key for v in namespace["verdicts"]] == ["sigma_over_mean", "stat_min",
                                                       "contact_loss"]
    assert all(v.text in out for v in namespace["verdicts"])
