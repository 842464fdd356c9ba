"""The cost of a run estimated before it starts and the limits (issue 21 item 2): the DOF count
against the built model, the time against a measured run, the memory against a traced one,
and the refusals of ``run``, ``campaign`` and ``check`` with their flags."""

from __future__ import annotations

import json
import time
import tracemalloc
from pathlib import Path

import pytest
import shared_case
import tomli_w
from cli_inprocess import assert_refused, run_cli

from pantocat.dynamics.cost import PROCESS_BYTES, Limits, check_cost, estimate_cost, modelled_case
from pantocat.dynamics.simulate import simulate
from pantocat.errors import CaseErrors
from pantocat.io.case_file import load_case
from pantocat.model.case import replace
from pantocat.system.build import build_system


@pytest.mark.parametrize("domain", [None, "full"])
@pytest.mark.parametrize("name", ["small", "twin-wire-55m", "en50318-2002"])
def test_the_dof_estimate_matches_the_built_model(name: str, domain: str | None) -> None:
    case = shared_case.case() if name == "small" else load_case(name)
    case = replace(case, {"run.domain": domain})
    modelled, counted, _ = modelled_case(case)
    assert counted == ("full" if domain == "full" or name == "small" else "trimmed")
    system, _ = build_system(modelled)
    # counted from the spans without a mesh: the line's end node and the fixed DOFs make a
    # few DOFs of difference, 0.5 % at most
    assert estimate_cost(case).dofs == pytest.approx(system.n_dofs, rel=5e-3)


def test_the_time_estimate_is_within_a_factor_3_of_a_measured_run() -> None:
    case = shared_case.case()
    simulate(case)  # compiled (or loaded from Numba's cache) before the timing
    walls = []
    for _ in range(2):
        # the process's CPU time, the faster of two: other processes share the machine's two
        # cores and stretch the wall time, not this (the run is one thread: equal when idle)
        start = time.process_time()
        simulate(case)
        walls.append(time.process_time() - start)
    estimate = estimate_cost(case).time_s
    # factor 3: the constants are rounded from benchmarks/cost_calibration.py, whose
    # per-DOF-step times spread 17-44 ns with the machine's load
    assert 1 / 3 < estimate / min(walls) < 3, (estimate, walls)


def test_the_memory_estimate_covers_the_traced_peak() -> None:
    case = shared_case.case(**{"catenary.spans.0.repeat": 8})
    tracemalloc.start()
    simulate(case)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    model = estimate_cost(case).memory_bytes - PROCESS_BYTES
    # the arrays' peak (tracemalloc sees NumPy's allocations), not below it and at most 3x
    # (benchmarks/cost_calibration.py: 1.0-1.9x on 1x-16x lines)
    assert peak <= model <= 3 * peak, (peak, model)


def _write(tmp_path: Path, **changes: object) -> Path:
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(shared_case.data(**changes)), encoding="utf-8")
    return path


def test_a_60_km_line_is_counted_as_the_model_that_runs(tmp_path: Path) -> None:
    # repeat = 1000: 480000 DOFs and 9000 droppers. A 60 m run on it keeps a few spans (the
    # default domain), so check counts those (it ended in a MemoryError of 64 GiB before
    # issue 21, and was refused for its dense dropper columns until issue 18)
    path = _write(tmp_path, **{"catenary.spans.0.repeat": 1000})
    short = run_cli("check", path, "--json")
    assert short.code == 0, short.err
    data = json.loads(short.out)
    assert data["domain"] == "trimmed" and data["dofs"] < 10_000 and data["droppers"] < 100
    # the whole 18 km line of repeat = 300 over the whole pass, recorded every 5 ms: 144000
    # DOFs x 430000 steps, about 740 s estimated, over a 300 s limit
    whole = _write(tmp_path, **{"catenary.spans.0.repeat": 300, "run.domain": "full",
                                "run.end_position": 17_900.0, "run.output_interval": 0.005,
                                "statistics.section": [1000.0, 17_000.0]})
    outcome = run_cli("run", whole, "-o", tmp_path / "out", "-q", "--max-time", "300")
    assert_refused(outcome, "run.time_step", "min (limit 5 min", "--max-time", "--no-limits")
    assert not (tmp_path / "out").exists()
    allowed = run_cli("check", whole, "--no-limits", "--json")
    assert allowed.code == 0, allowed.err
    data = json.loads(allowed.out)
    assert data["domain"] == "full" and data["dofs"] > 140_000 and data["droppers"] == 2700
    assert data["time_s"] > 300 and data["limits"]["max_time_s"] is None


@pytest.mark.slow  # 2 s: the strict-type walk of 5000 span tables
def test_5000_span_tables_are_counted_as_the_model_that_runs(tmp_path: Path) -> None:
    # 300 km of line in 5000 tables: the 60 m run keeps a few spans; the whole line is
    # 2.4 million DOFs (refused at 1730 GB for its dense dropper columns until issue 18)
    data = shared_case.data()
    span = {**data["catenary"]["spans"][0], "repeat": 1}
    data["catenary"]["spans"] = [span] * 5000
    path = tmp_path / "case.toml"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    short = run_cli("check", path, "--json")
    assert short.code == 0, short.err
    assert json.loads(short.out)["domain"] == "trimmed"
    assert json.loads(short.out)["dofs"] < 10_000
    data["run"]["domain"] = "full"
    path.write_text(tomli_w.dumps(data), encoding="utf-8")
    whole = run_cli("check", path, "--json", "--max-memory", "1")
    assert_refused(whole, "run.output_interval", "GB (limit 1 GB", "--max-memory")


def test_a_short_time_step_is_refused_over_the_time_limit_unless_allowed(tmp_path: Path
                                                                         ) -> None:
    path = _write(tmp_path, **{"run.time_step": 2e-6, "run.output_interval": 5e-4})
    # 360000 steps x 1924 DOFs: about 8.4 s estimated, over a 5 s limit
    outcome = run_cli("run", path, "-o", tmp_path / "out", "-q", "--max-time", "5")
    assert_refused(outcome, "run.time_step", "360000 steps", "--max-time")
    assert not (tmp_path / "out").exists()
    assert run_cli("check", path, "--max-time", "1000").code == 0


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_a_bad_limit_is_refused(tmp_path: Path, value: str) -> None:
    assert_refused(run_cli("check", shared_case.PATH, "--max-memory", value), "--max-memory")


def test_a_campaign_over_the_memory_limit_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "campaign.toml"
    path.write_text(tomli_w.dumps({
        "schema_version": 1, "case": str(shared_case.PATH), "samples": 2, "seed": 1,
        "irregularity": {"kind": "installation", "level": 2},
        "design_points": [{"name": "v250", "speed_kmh": 250.0}]}), encoding="utf-8")
    outcome = run_cli("campaign", path, "-o", tmp_path / "out", "-q", "--workers", "2",
                      "--max-memory", "0.5")
    # two workers of 0.4 GB each (mostly the process itself) are over 0.5 GB
    assert_refused(outcome, "design_points[0] (v250): run.output_interval", "x 2 workers")
    assert not (tmp_path / "out").exists()
    check = run_cli("check", path, "--workers", "1", "--json")
    assert check.code == 0, check.err
    data = json.loads(check.out)
    assert data["kind"] == "campaign" and data["runs"] == 3
    assert [p["name"] for p in data["design_points"]] == ["v250"]


def test_check_writes_nothing_and_prints_the_estimate(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    outcome = run_cli("check", shared_case.PATH)
    assert outcome.code == 0, outcome.err
    assert "1440 steps" in outcome.out and "DOFs" in outcome.out
    assert list(tmp_path.iterdir()) == []


def test_check_cost_raises_naming_the_field() -> None:
    case = shared_case.case()
    with pytest.raises(CaseErrors) as info:
        check_cost(case, Limits(max_memory_bytes=1.0, max_time_s=None))
    assert info.value.errors[0].field == "run.output_interval"
    assert check_cost(case, Limits.none()).steps == case.run.n_steps


def test_a_batch_over_the_time_limit_names_the_sample(tmp_path: Path) -> None:
    # at 100 km/h the 60 m run takes 4320 steps: 0.14 s estimated, over a 0.1 s limit; at
    # 300 km/h 1440 steps, 0.08 s, under it
    outcome = run_cli("batch", shared_case.PATH, "--speeds", "100,300", "-o", tmp_path / "out",
                      "-q", "--workers", "1", "--max-time", "0.1")
    assert_refused(outcome, "samples[0] (v100): run.time_step", "4320 steps")
    assert "v300" not in outcome.err
    assert not (tmp_path / "out").exists()
