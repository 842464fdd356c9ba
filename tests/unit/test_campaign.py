"""Monte Carlo campaigns: determinism, resume, failures recorded, bad campaign files."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import shared_case

from pantocat.campaign import (
    NOMINAL,
    PARTS_DIR,
    STATISTICS_FILE,
    campaign_report,
    gather,
    load_campaign,
    run_campaign,
)
from pantocat.cli import main
from pantocat.errors import CaseErrors

CASE = shared_case.text(**{"run.speed_kmh": 250.0, "run.end_position": 180.0,
                           "statistics.section": [120.0, 175.0]})

CAMPAIGN = """schema_version = 1
case = "case.toml"
samples = 4
seed = 2014

[irregularity]
kind = "installation"
level = 2

[[design_points]]
name = "v250"

[[design_points]]
name = "v280"
speed_kmh = 280.0
"""


def _files(tmp_path: Path, campaign: str = CAMPAIGN) -> Path:
    (tmp_path / "case.toml").write_text(CASE, encoding="utf-8")
    path = tmp_path / "campaign.toml"
    path.write_text(campaign, encoding="utf-8")
    return path


def _rows(directory: Path) -> list[dict]:
    return pq.read_table(directory / STATISTICS_FILE).to_pylist()


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("campaign")
    campaign, case = load_campaign(_files(base))
    out = base / "out"
    run_campaign(campaign, case, out, workers=1)
    return out


def test_every_sample_and_nominal_run_has_one_row(finished: Path) -> None:
    rows = _rows(finished)
    keys = sorted((r["design_point"], r["sample"]) for r in rows)
    assert keys == sorted((p, i) for p in ("v250", "v280") for i in (NOMINAL, 0, 1, 2, 3))
    assert all(r["error"] is None for r in rows)
    # the irregular lines differ from each other and from the nominal line
    v250 = {r["sample"]: r["std_N"] for r in rows if r["design_point"] == "v250"}
    assert len({round(v, 9) for v in v250.values()}) == 5


@pytest.mark.integration  # starts processes: the full suite's tier
def test_samples_are_reproducible_from_their_seed(finished: Path, tmp_path: Path) -> None:
    """Sample i always gets SeedSequence child i: running the campaign again with 2 workers
    gives the same rows."""
    campaign, case = load_campaign(_files(tmp_path))
    out = tmp_path / "again"
    run_campaign(campaign, case, out, workers=2)
    first = {(r["design_point"], r["sample"]): r["std_N"] for r in _rows(finished)}
    second = {(r["design_point"], r["sample"]): r["std_N"] for r in _rows(out)}
    assert first == second


def test_resume_holds_every_sample_exactly_once(finished: Path, tmp_path: Path) -> None:
    campaign, case = load_campaign(_files(tmp_path))
    out = tmp_path / "resumed"
    out.mkdir()
    # a campaign killed midway: copy its metadata and half of its finished parts
    (out / PARTS_DIR).mkdir()
    (out / "campaign.json").write_text((finished / "campaign.json").read_text())
    parts = sorted((finished / PARTS_DIR).glob("*.parquet"))
    kept = parts[::2]
    for part in kept:
        (out / PARTS_DIR / part.name).write_bytes(part.read_bytes())
    before = {p.name: p.stat().st_mtime_ns for p in (out / PARTS_DIR).iterdir()}
    calls: list[tuple[int, int]] = []
    run_campaign(campaign, case, out, workers=1, resume=True,
                 progress=lambda done, total: calls.append((done, total)))
    assert calls[0] == (len(kept), 10) and calls[-1] == (10, 10)
    # the kept parts were not recomputed, and every sample is there once
    for name, mtime in before.items():
        assert (out / PARTS_DIR / name).stat().st_mtime_ns == mtime
    rows = _rows(out)
    assert len(rows) == 10 and len({(r["design_point"], r["sample"]) for r in rows}) == 10
    assert {(r["design_point"], r["sample"]): r["std_N"] for r in rows} == {
        (r["design_point"], r["sample"]): r["std_N"] for r in _rows(finished)}


def test_resume_refuses_another_campaign(finished: Path, tmp_path: Path) -> None:
    campaign, case = load_campaign(_files(tmp_path, CAMPAIGN.replace("seed = 2014",
                                                                     "seed = 7")))
    from pantocat.errors import CaseError

    with pytest.raises(CaseError, match="same campaign"):
        run_campaign(campaign, case, finished, workers=1, resume=True)


def test_report_gives_the_criteria_per_design_point(finished: Path) -> None:
    report = campaign_report(finished)
    assert set(report) == {"v250", "v280"}
    for entry in report.values():
        assert entry["samples"] == 4 and entry["failed"] == 0
        assert set(entry) >= {"S1", "S2", "S3", "Min3", "Max3", "M3", "Mnom"}
        assert entry["Min3"] <= entry["M3"] <= entry["Max3"]


def test_cli_report_json(finished: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["campaign-report", str(finished), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["v250"]["M3"] == pytest.approx(campaign_report(finished)["v250"]["M3"])


def test_a_failing_sample_is_recorded_and_the_campaign_goes_on(tmp_path: Path) -> None:
    """An aerodynamic force of kilonewtons pulls some pantographs off the wire at t = 0 (no
    static contact): those samples fail with that reason, the others and the nominal runs
    succeed, every row is written and the CLI exits 1."""
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            'kind = "aerodynamic"\n'
                            'psd = {frequency = [1.0, 100.0], value = [1e5, 1e5]}')
    path = _files(tmp_path, text)
    out = tmp_path / "out"
    code = main(["campaign", str(path), "-o", str(out), "--workers", "1", "--quiet"])
    rows = _rows(out)
    assert code == 1 and len(rows) == 10
    failed = [r for r in rows if r["error"] is not None]
    assert failed and all(r["sample"] != NOMINAL for r in failed)
    assert all("static contact force" in r["error"] and r["std_N"] is None for r in failed)
    assert all(r["error"] is None for r in rows if r["sample"] == NOMINAL)


@pytest.mark.parametrize(("change", "field"), [
    (("samples = 4", "samples = 0"), "samples"),
    (("kind = \"installation\"", "kind = \"snow\""), "irregularity.kind"),
    (("level = 2", "level = 9"), "irregularity.level"),
    (("name = \"v280\"", "name = \"v250\""), "design_points"),
    (("speed_kmh = 280.0", "speed_kmh = 900.0"), "design_points.1.speed_kmh"),
    (("speed_kmh = 280.0", "speed_kmh = 500.0"), "design_points[1] (v280): run.speed_kmh"),
    (("seed = 2014", "seed = 18446744073709551616"), "seed"),
    (("level = 2", "level = 2\npsd = {frequency = [1.0, 2.0], value = [1.0, 1.0]}"),
     "irregularity"),
    (("level = 2", "level = 2\nmean_force_interval = [-13.0, 13.0]"), "irregularity"),
    (("kind = \"installation\"\nlevel = 2",
      "kind = \"aerodynamic\"\nmean_force_interval = [13.0, -13.0]"), "irregularity"),
    (("kind = \"installation\"\nlevel = 2", "kind = \"aerodynamic\""), "irregularity"),
    (("kind = \"installation\"\nlevel = 2", "kind = \"wear\"\nnominal_area_mm2 = 150.0"),
     "irregularity"),
    (("kind = \"installation\"\nlevel = 2",
      "kind = \"wear\"\nnominal_area_mm2 = 150.0\n"
      "wear_law = {k1 = -1.0, k2 = 0.0, alpha = 0.0, beta = 1.0, current_A = 0.0}"),
     "irregularity.wear_law.k1"),
    (("kind = \"installation\"\nlevel = 2",
      "kind = \"wear\"\nnominal_area_mm2 = 150.0\npassages = 0.0\n"
      "wear_law = {k1 = 1.0, k2 = 0.0, alpha = 0.0, beta = 1.0, current_A = 0.0}"),
     "irregularity.passages"),
    (("seed = 2014", "seed = 2014\nmean_force_limits = {minimum = [0.0005]}"),
     "mean_force_limits.minimum"),
])
def test_bad_campaign_files_name_the_field(tmp_path: Path, change: tuple[str, str],
                                           field: str) -> None:
    path = _files(tmp_path, CAMPAIGN.replace(*change))
    with pytest.raises(CaseErrors) as info:
        load_campaign(path)
    assert any(e.field.startswith(field) for e in info.value.errors), info.value


def test_bad_campaign_file_exits_2_and_writes_nothing(tmp_path: Path) -> None:
    path = _files(tmp_path, CAMPAIGN.replace("samples = 4", "samples = -1"))
    assert main(["campaign", str(path), "-o", str(tmp_path / "out"), "--quiet"]) == 2
    assert not (tmp_path / "out").exists()


def test_gather_needs_results(tmp_path: Path) -> None:
    (tmp_path / PARTS_DIR).mkdir()
    from pantocat.errors import CaseError

    with pytest.raises(CaseError):
        gather(tmp_path)


@pytest.mark.parametrize("irregularity", [
    'kind = "height_spectrum"\npsd = {frequency = [0.005, 0.05], value = [1e-5, 1e-5]}',
    'kind = "aerodynamic"\npsd = {frequency = [1.0, 100.0], value = [1.0, 1.0]}',
])
def test_other_irregularity_kinds_run(tmp_path: Path, irregularity: str) -> None:
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2', irregularity).replace(
        "samples = 4", "samples = 2")
    campaign, case = load_campaign(_files(tmp_path, text))
    out = tmp_path / "out"
    run_campaign(campaign, case, out, workers=1)
    rows = [r for r in _rows(out) if r["design_point"] == "v250"]
    assert all(r["error"] is None for r in rows)
    sigma = {r["sample"]: r["std_N"] for r in rows}
    assert sigma[0] != sigma[NOMINAL] and sigma[1] != sigma[0]


@pytest.mark.integration  # starts processes: the full suite's tier
def test_a_dask_local_cluster_gives_the_local_rows_even_when_a_worker_is_killed(
        tmp_path: Path) -> None:
    """Issue 5: a 20-sample campaign on a 2-worker Dask LocalCluster gives per-sample statistics
    identical to the local run (sample i's result depends on its seed only). Issue 21: the same
    when one of the cluster's workers is SIGKILLed midway (its samples are run again by the
    other worker or the worker its nanny restarts): every sample once, the same rows."""
    import os
    import signal
    import threading
    import time

    from distributed import Client, LocalCluster

    text = CAMPAIGN.replace("samples = 4", "samples = 20").replace(
        '[[design_points]]\nname = "v280"\nspeed_kmh = 280.0\n', "")
    campaign, case = load_campaign(_files(tmp_path, text))
    local, dask, killed = tmp_path / "local", tmp_path / "dask", tmp_path / "killed"
    run_campaign(campaign, case, local, workers=1)
    run_campaign(campaign, case, dask, local_cluster=2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        victim = sorted(client.run(os.getpid).values())[0]
        errors: list[BaseException] = []

        def run() -> None:
            try:
                run_campaign(campaign, case, killed, scheduler=cluster.scheduler_address)
            except BaseException as exc:  # reported below, in the test's thread
                errors.append(exc)

        thread = threading.Thread(target=run)
        thread.start()
        deadline = time.monotonic() + 180
        parts = killed / PARTS_DIR
        while time.monotonic() < deadline and thread.is_alive():
            if parts.exists() and len(list(parts.glob("*.parquet"))) >= 3:
                break
            time.sleep(0.05)
        done_at_kill = len(list(parts.glob("*.parquet")))
        os.kill(victim, signal.SIGKILL)
        thread.join(timeout=300)
        assert not thread.is_alive() and errors == []
    assert 3 <= done_at_kill < 21, "the worker was meant to die midway"
    rows = {name: {(r["design_point"], r["sample"]): (r["mean_N"], r["std_N"], r["max_N"])
                   for r in _rows(d)}
            for name, d in (("local", local), ("dask", dask), ("killed", killed))}
    assert len(rows["local"]) == 21
    assert rows["dask"] == rows["local"]
    keys = [(r["design_point"], r["sample"]) for r in _rows(killed)]
    assert len(keys) == len(set(keys)) == 21  # every sample exactly once
    assert rows["killed"] == rows["local"]


@pytest.mark.integration  # starts processes: the full suite's tier
def test_a_campaign_killed_midway_resumes_with_every_sample_once(tmp_path: Path) -> None:
    """Kill a real `pantocat campaign` process after some samples, then --resume it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    text = CAMPAIGN.replace("samples = 4", "samples = 12")
    path = _files(tmp_path, text)
    out = tmp_path / "out"
    command = [sys.executable, "-m", "pantocat.cli", "campaign", str(path), "-o", str(out),
               "--workers", "1", "--quiet"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            parts = list((out / PARTS_DIR).glob("*.parquet")) if (out / PARTS_DIR).exists() else []
            if len(parts) >= 3 or process.poll() is not None:
                break
            time.sleep(0.05)
        os.kill(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    written = len(list((out / PARTS_DIR).glob("*.parquet")))
    assert 3 <= written < 26, "the campaign was meant to die midway"
    assert main(["campaign", str(path), "-o", str(out), "--workers", "1", "--quiet",
                 "--resume"]) == 0
    rows = _rows(out)
    keys = [(r["design_point"], r["sample"]) for r in rows]
    assert len(keys) == 26 and len(set(keys)) == 26


def test_report_correlates_design_points_and_draws_figures(finished: Path) -> None:
    from pantocat.campaign.figures import campaign_figures

    report = campaign_report(finished)
    r = report["v250"]["correlation"]["v280"]
    assert r == report["v280"]["correlation"]["v250"] and -1.0 <= r <= 1.0
    files = campaign_figures(finished)
    assert {f.name for f in files} == {"sigma_over_mean.png", "scatter_v250_v280.png",
                                       "speed_sweep.png"}
    assert all(f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for f in files)


def test_a_psd_must_be_finite(tmp_path: Path) -> None:
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            'kind = "aerodynamic"\npsd = {frequency = [1.0, nan], value = [1.0, 1.0]}')
    with pytest.raises(CaseErrors, match="finite"):
        load_campaign(_files(tmp_path, text))


def test_geometric_kinds_need_a_design_line(tmp_path: Path) -> None:
    from pantocat.errors import CaseError

    text = CAMPAIGN.replace('case = "case.toml"', 'case = "en50318-overlap"')
    with pytest.raises(CaseError, match=r"irregularity\.kind"):
        load_campaign(_files(tmp_path, text))


def test_report_of_an_interrupted_campaign_gathers_its_parts(finished: Path,
                                                             tmp_path: Path) -> None:
    out = tmp_path / "partial"
    (out / PARTS_DIR).mkdir(parents=True)
    (out / "campaign.json").write_text((finished / "campaign.json").read_text())
    for part in sorted((finished / PARTS_DIR).glob("v250-*.parquet")):
        (out / PARTS_DIR / part.name).write_bytes(part.read_bytes())
    report = campaign_report(out)
    assert list(report) == ["v250"] and report["v250"]["samples"] == 4


def test_the_signal_store_holds_every_samples_contact_force(finished: Path,
                                                            tmp_path: Path) -> None:
    """signals.zarr holds, per design point, each sample's and the nominal run's contact force
    and height: the same values (float32) as running the sample again by itself."""
    import numpy as np

    from pantocat.campaign import load_signals, run_campaign_sample

    campaign, case = load_campaign(_files(tmp_path))
    point = campaign.design_points[1]
    stored = load_signals(finished, point.name)
    assert stored["contact_force"].dims == ("sample", "time")
    assert stored["contact_force"].shape[0] == 4
    assert not np.isnan(stored["contact_force"].values).any()
    for index, name in ((2, "contact_force"), (NOMINAL, "nominal_contact_force")):
        _, signals, _ = run_campaign_sample(campaign, case, point, index)
        assert signals is not None
        values = stored[name].values if index == NOMINAL else stored[name].values[index]
        np.testing.assert_allclose(values, signals["contact_force"].astype(np.float32),
                                   rtol=1e-6, atol=1e-4)
    # the stored grid is the runs' own: times and leading-pantograph positions
    _, _, result = run_campaign_sample(campaign, case, point, NOMINAL)
    np.testing.assert_allclose(stored["time"].values, result["time"].values, rtol=0,
                               atol=1e-9)
    np.testing.assert_allclose(stored["position"].values, result["position"].values, rtol=0,
                               atol=1e-6)
    from pantocat.errors import CaseError

    with pytest.raises(CaseError, match="design point"):
        load_signals(finished, "v999")


def test_a_failed_samples_signals_stay_empty(tmp_path: Path) -> None:
    import numpy as np

    from pantocat.campaign import load_signals

    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            'kind = "aerodynamic"\n'
                            'psd = {frequency = [1.0, 100.0], value = [1e5, 1e5]}')
    campaign, case = load_campaign(_files(tmp_path, text))
    out = tmp_path / "out"
    run_campaign(campaign, case, out, workers=1)
    rows = [r for r in _rows(out) if r["design_point"] == "v250" and r["sample"] != NOMINAL]
    assert any(r["error"] for r in rows) and not all(r["error"] for r in rows)
    force = load_signals(out, "v250")["contact_force"].values
    for r in rows:
        assert np.isnan(force[r["sample"]]).all() == (r["error"] is not None)


def test_the_aerodynamic_mean_force_has_the_given_95_percent_interval() -> None:
    """Seed 000 §2.3: the mean aerodynamic force varies within about ±13 N (95 %)."""
    import numpy as np

    from pantocat.campaign import Aerodynamic

    irregularity = Aerodynamic(kind="aerodynamic", mean_force_interval=(-13.0, 13.0))
    offsets = np.array([irregularity.force(10, 1e-3,
                                          np.random.default_rng(k))[1] for k in range(4000)])
    inside = np.mean(np.abs(offsets) <= 13.0)
    assert abs(inside - 0.95) < 0.012  # 3.5 binomial sigmas of 4000 draws
    assert abs(offsets.mean()) < 0.4
    force, offset = irregularity.force(10, 1e-3, np.random.default_rng(1))
    np.testing.assert_array_equal(force, np.full(10, offset))


def test_an_aerodynamic_mean_force_moves_the_mean_contact_force(tmp_path: Path) -> None:
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            'kind = "aerodynamic"\nmean_force_interval = [-13.0, 13.0]')
    text = text.replace("samples = 4", "samples = 3").replace(
        '[[design_points]]\nname = "v280"\nspeed_kmh = 280.0\n', "")
    path = _files(tmp_path, text)
    # the EN 50318 pantograph's static force acts on its frame (mass 1): so does this force.
    # Under the 'unstretched' convention static_force is a plain force on the frame, as the
    # aerodynamic force is (the exact comparison below); under the default 'contact' one the
    # base spring's preload depends on the line's uplift under static_force, which an extra
    # force does not change
    (tmp_path / "case.toml").write_text(shared_case.text(**{
        "run.speed_kmh": 250.0, "run.end_position": 180.0, "statistics.section": [120.0, 175.0],
        "pantograph.aerodynamic.mass_index": 1,
        "pantograph.static_force_convention": "unstretched"}), encoding="utf-8")
    campaign, case = load_campaign(path)
    out = tmp_path / "out"
    run_campaign(campaign, case, out, workers=1)
    rows = {r["sample"]: r for r in _rows(out)}
    for index in range(3):
        shift = rows[index]["mean_N"] - rows[NOMINAL]["mean_N"]
        # the mean contact force follows the constant force (not exactly: a 55 m section's
        # mean also depends on the line's elasticity under the larger force)
        assert shift == pytest.approx(rows[index]["aerodynamic_offset_N"], rel=0.05)
    # exactly: sample 0 is the nominal line with the static force raised by its offset
    from pantocat.campaign import DesignPoint, run_campaign_sample

    raised = DesignPoint(name="raised", static_force=case.pantograph.static_force
                         + rows[0]["aerodynamic_offset_N"])
    row, _, _ = run_campaign_sample(campaign, case, raised, NOMINAL)
    assert row["std_N"] == pytest.approx(rows[0]["std_N"], rel=1e-9)
    assert row["mean_N"] == pytest.approx(rows[0]["mean_N"], rel=1e-9)


WEAR = """kind = "wear"
nominal_area_mm2 = 150.0
passages = 1e6
wear_law = {k1 = 9.03e-7, k2 = 0.0, alpha = 0.0, beta = 1.0, current_A = 0.0}"""
"""Seed 000 eq 2.1 with k2 = 0, alpha = 0, beta = 1 at 250 km/h: A = 1e-9 F² mm² per passage
(k1 = 1e-9 F0 H V0 / V)."""


@pytest.fixture(scope="module")
def worn(tmp_path_factory: pytest.TempPathFactory) -> Path:
    base = tmp_path_factory.mktemp("wear")
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2', WEAR).replace(
        "samples = 4", "samples = 3")
    campaign, case = load_campaign(_files(base, text))
    out = base / "out"
    run_campaign(campaign, case, out, workers=2)
    return out


@pytest.mark.slow  # 6 s with its wear-campaign fixture
def test_a_wear_campaign_is_the_wear_iteration(worn: Path, tmp_path: Path) -> None:
    """Sample i of the first design point is the wire after i/(n-1) of the passages, worn by
    the runs before it: the same statistics as wear_iterations; sample 0 is the new wire."""
    import numpy as np

    from pantocat.campaign import point_case
    from pantocat.variability.wear import seed000_wear_area, wear_iterations

    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2', WEAR).replace(
        "samples = 4", "samples = 3")
    campaign, case = load_campaign(_files(tmp_path, text))
    rows = {(r["design_point"], r["sample"]): r for r in _rows(worn)}
    assert all(r["error"] is None for r in rows.values()) and len(rows) == 8
    assert [rows[("v250", i)]["passages"] for i in range(3)] == [0.0, 5e5, 1e6]
    assert rows[("v250", 0)]["std_N"] == rows[("v250", NOMINAL)]["std_N"]
    law = campaign.irregularity.wear_law
    assert law is not None
    first = point_case(case, campaign.design_points[0])
    steps = wear_iterations(
        first, lambda f: seed000_wear_area(f, 0.0, first.run.speed, law.k1, 0.0, 0.0, 1.0),
        [0.0, 5e5, 1e6], nominal_area=150.0)
    for i, step in enumerate(steps):
        assert rows[("v250", i)]["std_N"] == pytest.approx(step.statistics.std_N, rel=1e-9)
    # the states grow with the passages; the other design point runs on the same wires
    state1, state2 = (np.load(worn / "wear" / f"state-{i:06d}.npy") for i in (1, 2))
    np.testing.assert_allclose(state2, steps[2].area_loss, rtol=1e-9, atol=1e-12)
    assert np.all(state2 >= state1) and state2.max() > 0.05
    assert rows[("v280", 2)]["std_N"] != rows[("v280", 0)]["std_N"]
    assert rows[("v280", 0)]["std_N"] == rows[("v280", NOMINAL)]["std_N"]


@pytest.mark.slow  # shares the wear-campaign fixture
def test_a_wear_campaign_resumes_its_chain(worn: Path, tmp_path: Path) -> None:
    import shutil

    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2', WEAR).replace(
        "samples = 4", "samples = 3")
    campaign, case = load_campaign(_files(tmp_path, text))
    out = tmp_path / "copy"
    shutil.copytree(worn, out)
    for name in ("v250-000002.parquet", "v250-000001.parquet", "v280-000001.parquet"):
        (out / PARTS_DIR / name).unlink()
    (out / "wear" / "state-000002.npy").unlink()
    run_campaign(campaign, case, out, workers=1, resume=True)
    assert {(r["design_point"], r["sample"]): r["std_N"] for r in _rows(out)} == {
        (r["design_point"], r["sample"]): r["std_N"] for r in _rows(worn)}


def test_a_wire_worn_through_stops_the_chain_and_the_campaign_goes_on(tmp_path: Path) -> None:
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            WEAR.replace("passages = 1e6", "passages = 1e9")).replace(
        "samples = 4", "samples = 3")
    path = _files(tmp_path, text)
    out = tmp_path / "out"
    assert main(["campaign", str(path), "-o", str(out), "--workers", "1", "--quiet"]) == 1
    rows = {(r["design_point"], r["sample"]): r for r in _rows(out)}
    assert len(rows) == 8
    assert "worn through" in rows[("v250", 1)]["error"]
    assert "wear chain failed before sample 2" in rows[("v250", 2)]["error"]
    assert "wear chain failed before sample 2" in rows[("v280", 2)]["error"]
    assert rows[("v280", 0)]["error"] is None


def test_a_wear_campaign_refuses_an_overlap(tmp_path: Path) -> None:
    from pantocat.errors import CaseError

    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2', WEAR).replace(
        'case = "case.toml"', 'case = "en50318-overlap"')
    with pytest.raises(CaseError, match=r"irregularity\.kind"):
        load_campaign(_files(tmp_path, text))


def test_the_report_gives_the_certification_numbers(finished: Path, tmp_path: Path) -> None:
    import shutil

    """Seed 000 §5: Fm - 3 sigma and sigma / Fm with their spread, the nominal values and the
    mean-force limit curves at each design point's speed."""
    rows = [r for r in _rows(finished) if r["design_point"] == "v280"]
    samples = [r for r in rows if r["sample"] != NOMINAL]
    nominal = next(r for r in rows if r["sample"] == NOMINAL)
    entry = campaign_report(finished)["v280"]
    minimum = [r["mean_N"] - 3 * r["std_N"] for r in samples]
    assert entry["Fm_minus_3sigma_N"]["mean"] == pytest.approx(sum(minimum) / 4, rel=1e-12)
    assert entry["Fm_minus_3sigma_N"]["min"] == pytest.approx(min(minimum), rel=1e-12)
    assert entry["nominal"]["Fm_minus_3sigma_N"] == pytest.approx(
        nominal["mean_N"] - 3 * nominal["std_N"], rel=1e-12)
    assert entry["sigma_over_Fm"]["mean"] == pytest.approx(entry["M3"], rel=1e-12)
    assert entry["speed_kmh"] == 280.0
    assert entry["mean_force_limits_N"] == pytest.approx([0.00047 * 280**2 + 60,
                                                          0.00097 * 280**2 + 70])
    assert entry["within_limits"] is True  # 116 N at 280 km/h lies between 97 and 146 N
    # limits no sample meets (Fm,min 10 kN) turn the verdict
    strict = tmp_path / "strict"
    shutil.copytree(finished, strict)
    stored = json.loads((strict / "campaign.json").read_text())
    stored["campaign"]["mean_force_limits"] = {"minimum": [0.0, 1e4], "maximum": [0.0, 2e4]}
    (strict / "campaign.json").write_text(json.dumps(stored))
    entry = campaign_report(strict)["v280"]
    assert entry["within_limits"] is False and entry["mean_force_limits_N"] == [1e4, 2e4]


def test_a_signal_store_interrupted_while_built_is_completed_on_resume(finished: Path,
                                                                      tmp_path: Path) -> None:
    import shutil

    import zarr

    campaign, case = load_campaign(_files(tmp_path))
    out = tmp_path / "half"
    shutil.copytree(finished, out)
    shutil.rmtree(out / "signals.zarr" / "v280" / "contact_height")
    shutil.rmtree(out / "signals.zarr" / "v280" / "position")
    for part in (out / PARTS_DIR).glob("v280-*.parquet"):
        part.unlink()
    run_campaign(campaign, case, out, workers=1, resume=True)
    group = zarr.open_group(out / "signals.zarr" / "v280", mode="r")
    assert {"contact_height", "position", "contact_force"} <= set(group.array_keys())
    assert len(_rows(out)) == 10


def test_an_off_centre_mean_force_interval_is_refused(tmp_path: Path) -> None:
    text = CAMPAIGN.replace('kind = "installation"\nlevel = 2',
                            'kind = "aerodynamic"\nmean_force_interval = [83.0, 109.0]')
    with pytest.raises(CaseErrors, match="centred on 0"):
        load_campaign(_files(tmp_path, text))


TRACK = CAMPAIGN.replace('kind = "installation"\nlevel = 2', 'kind = "track_irregularity"').replace(
    'name = "v250"\n', 'name = "v250"\ntrack_class = 1\n').replace(
    'speed_kmh = 280.0\n', 'track_class = 6\n').replace(
    "samples = 4", "samples = 2")


@pytest.mark.slow  # 6 s (the fast tier keeps test_a_track_campaign_stores_decimated_records)
def test_a_track_irregularity_campaign_drives_the_pantograph_base(tmp_path: Path) -> None:
    """Seed 003: each sample's track profile under the vehicle moves the pantograph base; the
    classes share each sample's random phases, so at one speed their profiles differ by
    sqrt(A1 / A6)."""
    import numpy as np

    from pantocat.campaign import load_signals

    campaign, case = load_campaign(_files(tmp_path, TRACK))
    out = tmp_path / "out"
    run_campaign(campaign, case, out, workers=1)
    rows = {(r["design_point"], r["sample"]): r for r in _rows(out)}
    assert len(rows) == 6 and all(r["error"] is None for r in rows.values())
    assert rows[("v250", 0)]["track_class"] == 1 and rows[("v280", 1)]["track_class"] == 6
    ratio = rows[("v250", 0)]["profile_rms_mm"] / rows[("v280", 0)]["profile_rms_mm"]
    assert ratio == pytest.approx(np.sqrt(15.53 / 0.98), rel=1e-6)
    assert rows[("v250", 0)]["roof_rms_mm"] > 1.0  # millimetres of roof motion
    # the runs differ from the line without irregularity
    assert rows[("v250", 0)]["std_N"] != rows[("v250", NOMINAL)]["std_N"]
    signals = load_signals(out, "v250")
    assert signals["track_profile"].shape[0] == 2
    assert np.abs(signals["roof_displacement"].values[0]).max() > 1e-3
    entry = campaign_report(out)["v250"]["track"]
    assert entry["track_class"] == 1
    for key in ("contact_displacement_range_mm", "max_N", "min_N", "std_N"):
        box = entry[key]
        assert box["min"] <= box["q1"] <= box["median"] <= box["q3"] <= box["max"]
        assert box["nominal"] == rows[("v250", NOMINAL)][key]
    assert main(["campaign-report", str(out)]) == 0
    # the HTML page carries the per-class table, with each median's full value
    assert main(["report", str(out), "--quiet"]) == 0
    page = (out / "report.html").read_text(encoding="utf-8")
    assert '<table id="track">' in page and '<tr data-track="v250">' in page
    assert f'data-value="{entry["std_N"]["median"]!r}"' in page


@pytest.mark.parametrize(("text", "match"), [
    (TRACK.replace("track_class = 1\n", ""), "track_class"),
    (TRACK.replace('kind = "track_irregularity"',
                   'kind = "track_irregularity"\nspectrum = "german"'), "german"),
    (TRACK.replace('kind = "track_irregularity"',
                   'kind = "track_irregularity"\nvehicle = "tgv"'), "vehicle"),
    (CAMPAIGN.replace('name = "v250"\n', 'name = "v250"\ntrack_class = 1\n'), "track_class"),
    (TRACK.replace('kind = "track_irregularity"',
                   'kind = "track_irregularity"\nwavelength_band = [300.0, 1.5]'),
     "wavelength_band"),
])
def test_bad_track_campaigns_say_why(tmp_path: Path, text: str, match: str) -> None:
    with pytest.raises(CaseErrors, match=match):
        load_campaign(_files(tmp_path, text))


def test_a_track_campaign_stores_decimated_records(tmp_path: Path) -> None:
    """With a coarser record (run.output_interval) the track signals are stored on the
    record's samples too."""
    import numpy as np

    from pantocat.campaign import load_signals

    path = _files(tmp_path, TRACK.replace("samples = 2", "samples = 1"))
    (tmp_path / "case.toml").write_text(shared_case.text(**{
        "run.speed_kmh": 250.0, "run.end_position": 180.0, "statistics.section": [120.0, 175.0],
        "run.output_interval": 0.001}), encoding="utf-8")
    campaign, case = load_campaign(path)
    out = tmp_path / "out"
    run_campaign(campaign, case, out, workers=1)
    assert all(r["error"] is None for r in _rows(out))
    signals = load_signals(out, "v250")
    assert signals["track_profile"].shape == signals["contact_force"].shape
    assert not np.isnan(signals["roof_displacement"].values).any()
