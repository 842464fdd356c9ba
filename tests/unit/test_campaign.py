"""Monte Carlo campaigns: determinism, resume, failures recorded, bad campaign files."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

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

CASE = """schema_version = 1
base = "en50318-2002"

[[catenary.spans]]
length = 60.0
dropper_positions = [5.0, 10.5, 17.0, 23.5, 30.0, 36.5, 43.0, 49.5, 55.0]
repeat = 4

[run]
speed_kmh = 250.0
start_position = 60.0
end_position = 180.0
element_length = 0.5

[statistics]
section = [120.0, 175.0]
"""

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


def test_a_dask_local_cluster_gives_the_local_rows(tmp_path: Path) -> None:
    """Issue 5: a 20-sample campaign on a 2-worker Dask LocalCluster gives per-sample statistics
    identical to the local run (sample i's result depends on its seed only)."""
    text = CAMPAIGN.replace("samples = 4", "samples = 20").replace(
        '[[design_points]]\nname = "v280"\nspeed_kmh = 280.0\n', "")
    campaign, case = load_campaign(_files(tmp_path, text))
    local, dask = tmp_path / "local", tmp_path / "dask"
    run_campaign(campaign, case, local, workers=1)
    run_campaign(campaign, case, dask, local_cluster=2)
    rows = {name: {(r["design_point"], r["sample"]): (r["mean_N"], r["std_N"], r["max_N"])
                   for r in _rows(d)} for name, d in (("local", local), ("dask", dask))}
    assert len(rows["local"]) == 21
    assert rows["dask"] == rows["local"]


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
    from pantocat.campaign import campaign_figures

    report = campaign_report(finished)
    r = report["v250"]["correlation"]["v280"]
    assert r == report["v280"]["correlation"]["v250"] and -1.0 <= r <= 1.0
    files = campaign_figures(finished)
    assert {f.name for f in files} == {"sigma_over_mean.png", "scatter_v250_v280.png"}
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
    for part in sorted((finished / PARTS_DIR).glob("v250-*.parquet")):
        (out / PARTS_DIR / part.name).write_bytes(part.read_bytes())
    report = campaign_report(out)
    assert list(report) == ["v250"] and report["v250"]["samples"] == 4
