"""The GPU ensemble backend (issue 18 item 4): refusals, and the lockstep kernel against the CPU
path through Numba's CUDA simulator (CI has no GPU).

The simulator must be switched on before ``numba.cuda`` is first imported, so the kernel runs
in a subprocess with ``NUMBA_ENABLE_CUDASIM=1``; this process imports the GPU module without
it (the real CUDA target, which finds no GPU here).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import shared_case

from pantocat.campaign.ensemble import ENSEMBLE_KINDS, check_ensemble
from pantocat.campaign.spec import Campaign
from pantocat.cli import main
from pantocat.errors import CaseError
from pantocat.model.case import replace

gpu = pytest.importorskip("pantocat.dynamics.gpu")

ROOT = Path(__file__).resolve().parents[2]


def _campaign(kind: dict[str, object]) -> Campaign:
    return Campaign.model_validate({"schema_version": 1, "case": "x", "samples": 2, "seed": 1,
                                    "irregularity": kind,
                                    "design_points": [{"name": "a", "speed_kmh": 300.0}]})


class _Stepper:
    """A stand-in backend: check() as the GPU's, nothing stepped."""

    name = "gpu"

    def check(self, case: object) -> None:
        gpu.check_case(case)

    def batch_size(self, run: object) -> int:
        return 1

    def run(self, runs: object) -> list[object]:
        raise AssertionError("not stepped in these tests")


@pytest.mark.parametrize(("changes", "field"), [
    ({"train.pantograph_distances": [0.0, 20.0], "run.end_position": 140.0},
     "train.pantograph_distances"),
    ({"pantograph.base": "wbl88"}, "pantograph.head"),
])
def test_out_of_scope_cases_are_refused_naming_the_field(changes: dict[str, object],
                                                         field: str) -> None:
    case = shared_case.case(**changes)
    with pytest.raises(CaseError) as info:
        gpu.check_case(case)
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_other_refusals_name_their_field() -> None:
    base = shared_case.case()
    gpu.check_case(base)  # the shared case is inside the scope
    with pytest.raises(CaseError, match=r"^sensors"):
        gpu.check_case(replace(base, {"sensors": [{"name": "s", "position": 90.0}]}))
    stepper = _Stepper()
    installation = _campaign({"kind": "installation", "level": 2})
    check_ensemble(installation, base, stepper)  # inside the scope: no error
    aero = _campaign({"kind": "aerodynamic", "mean_force_interval": [-10.0, 10.0]})
    assert "aerodynamic" not in ENSEMBLE_KINDS
    with pytest.raises(CaseError) as info:
        check_ensemble(aero, base, stepper)
    assert info.value.field == "irregularity.kind"
    with pytest.raises(CaseError, match=r"^features"):
        check_ensemble(installation, base, stepper, features=object())  # type: ignore[arg-type]
    with pytest.raises(CaseError, match=r"^scheduler/local_cluster"):
        check_ensemble(installation, base, stepper, local_cluster=2)


def test_backend_gpu_without_a_gpu_fails_in_one_line(tmp_path: Path,
                                                     monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv(gpu.SIMULATOR_VARIABLE, raising=False)
    if gpu.cuda.is_available():
        pytest.skip("a CUDA GPU is present")
    (tmp_path / "case.toml").write_text(shared_case.TEXT, encoding="utf-8")
    (tmp_path / "c.toml").write_text(
        'schema_version = 1\ncase = "case.toml"\nsamples = 2\nseed = 1\n[irregularity]\n'
        'kind = "installation"\nlevel = 2\n[[design_points]]\nname = "a"\nspeed_kmh = 300.0\n',
        encoding="utf-8")
    out = tmp_path / "out"
    code = main(["campaign", str(tmp_path / "c.toml"), "-o", str(out), "--backend", "gpu",
                 "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert err.startswith("error: ") and "backend" in err and "\n" not in err
    assert not out.exists()  # refused before anything is written


def test_dropper_windows_hold_every_runs_columns() -> None:
    # two runs whose dropper columns have different windows: the union windows must give back
    # each run's own column entries exactly (zeros elsewhere), as the CPU lookups do
    class Drop:
        def __init__(self, start: list[int], ptr: list[int], val: list[float]) -> None:
            self.col_start, self.col_ptr = np.array(start), np.array(ptr)
            self.col_val, self.mw_dof = np.array(val), np.zeros(len(start), dtype=np.int64)

    class Run:
        def __init__(self, drop: Drop) -> None:
            self.droppers = drop

    runs = [Run(Drop([2, 10], [0, 3, 5], [1.0, 2.0, 3.0, 4.0, 5.0])),
            Run(Drop([1, 11], [0, 2, 5], [6.0, 7.0, 8.0, 9.0, 10.0]))]
    lo, length, ptr, values = gpu._dropper_windows(runs)  # type: ignore[arg-type]
    assert lo.tolist() == [1, 10] and length.tolist() == [4, 4]
    for s, run in enumerate(runs):
        d = run.droppers
        for e in range(2):
            dense = np.zeros(20)
            dense[d.col_start[e]:d.col_start[e] + d.col_ptr[e + 1] - d.col_ptr[e]] = \
                d.col_val[d.col_ptr[e]:d.col_ptr[e + 1]]
            packed = np.zeros(20)
            packed[lo[e]:lo[e] + length[e]] = values[ptr[e]:ptr[e] + length[e], s]
            assert np.array_equal(dense, packed)  # exact: a copy, no arithmetic


def _tiny_campaign(tmp_path: Path, samples: int, steps: int = 50, signals: bool = True) -> Path:
    """The shared small case cut to 2 spans of 2 m elements and ``steps`` steps (the filter
    needs 50 recorded samples), with a 300 N static force (droppers above the head are slack
    at rest), and a level-3 installation campaign of it."""
    import tomli_w

    dx = steps * 0.5e-3 * 300.0 / 3.6
    data = shared_case.data(**{"catenary.spans.0.repeat": 2, "run.element_length": 2.0,
                               "pantograph.static_force": 300.0,
                               "run.end_position": 60.0 + dx,
                               "statistics.section": [60.0, 60.0 + dx]})
    (tmp_path / "case.toml").write_text(tomli_w.dumps(data), encoding="utf-8")
    path = tmp_path / "camp.toml"
    path.write_text(
        f'schema_version = 1\ncase = "case.toml"\nsamples = {samples}\nseed = 5\n'
        f'signals = {str(signals).lower()}\n[irregularity]\nkind = "installation"\nlevel = 3\n'
        '[[design_points]]\nname = "v300"\nspeed_kmh = 300.0\n', encoding="utf-8")
    return path


class _CpuStepper(_Stepper):
    """An ensemble backend that steps each run with the CPU loop, two runs a batch: the engine's
    batching, preparation and row code tested without the simulator."""

    def __init__(self) -> None:
        self.batches: list[int] = []

    def batch_size(self, run: object) -> int:
        return 2

    def run(self, runs: object) -> list[object]:
        from pantocat.dynamics.simulate import integrate

        self.batches.append(len(runs))  # type: ignore[arg-type]
        return [integrate(r) for r in runs]  # type: ignore[attr-defined]


def test_the_ensemble_engine_gives_the_cpu_rows_in_batches_and_resumes(tmp_path: Path) -> None:
    import pandas as pd

    from pantocat.campaign import load_campaign, run_campaign
    from pantocat.campaign.store import part_path

    campaign, base = load_campaign(_tiny_campaign(tmp_path, samples=3, signals=False))
    stepper = _CpuStepper()
    run_campaign(campaign, base, tmp_path / "ens", workers=1, stepper=stepper)
    # the first run alone sets the batch size (2), then batches of 2: 4 runs in 2 batches
    assert stepper.batches == [2, 2]
    run_campaign(campaign, base, tmp_path / "cpu", workers=1)

    def rows(name: str) -> pd.DataFrame:
        table = pd.read_parquet(tmp_path / name / "statistics.parquet")
        return table.sort_values("sample").drop(columns=["wall_s"]).reset_index(drop=True)

    # the same runs through the same row code: equal, not merely close
    pd.testing.assert_frame_equal(rows("ens"), rows("cpu"), check_exact=True)
    part_path(tmp_path / "ens", "v300", 1).unlink()
    stepper.batches.clear()
    run_campaign(campaign, base, tmp_path / "ens", workers=1, stepper=stepper, resume=True)
    assert stepper.batches == [1]  # only the missing sample ran again
    pd.testing.assert_frame_equal(rows("ens"), rows("cpu"), check_exact=True)


class _SpanCountingStepper(_CpuStepper):
    """The CPU stand-in that also notes the number of spans each stepped run has."""

    def __init__(self) -> None:
        super().__init__()
        self.spans: list[int] = []

    def run(self, runs: object) -> list[object]:
        self.spans += [len(r.case.catenary.span_lengths) for r in runs]  # type: ignore[attr-defined]
        return super().run(runs)


def test_the_ensemble_engine_steps_the_cpu_paths_trimmed_line(tmp_path: Path) -> None:
    """On a line the domain rule cuts (six spans, the run in the fourth), the ensemble engine
    steps the same kept spans as the CPU path and gives the same rows, exactly."""
    import pandas as pd
    import tomli_w

    from pantocat.campaign import load_campaign, run_campaign

    data = shared_case.data(**{"catenary.spans.0.repeat": 6, "run.element_length": 2.0,
                               "run.start_position": 180.0, "run.end_position": 205.0,
                               "statistics.section": [190.0, 205.0]})
    (tmp_path / "case.toml").write_text(tomli_w.dumps(data), encoding="utf-8")
    path = tmp_path / "camp.toml"
    path.write_text('schema_version = 1\ncase = "case.toml"\nsamples = 2\nseed = 5\n'
                    'signals = false\n[irregularity]\nkind = "installation"\nlevel = 3\n'
                    '[[design_points]]\nname = "v300"\nspeed_kmh = 300.0\n', encoding="utf-8")
    campaign, base = load_campaign(path)
    stepper = _SpanCountingStepper()
    run_campaign(campaign, base, tmp_path / "ens", workers=1, stepper=stepper)
    run_campaign(campaign, base, tmp_path / "cpu", workers=1)
    assert stepper.spans and all(n < 6 for n in stepper.spans)  # the trimmed line was stepped

    def rows(name: str) -> pd.DataFrame:
        table = pd.read_parquet(tmp_path / name / "statistics.parquet")
        return table.sort_values("sample").drop(columns=["wall_s"]).reset_index(drop=True)

    assert rows("cpu")["error"].isna().all()
    pd.testing.assert_frame_equal(rows("ens"), rows("cpu"), check_exact=True)


SIMULATED = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    import numpy as np
    from pantocat.campaign import load_campaign, load_signals, run_campaign
    from pantocat.campaign.store import CampaignStore
    from scipy.linalg import cholesky_banded
    from pantocat.dynamics import gpu
    from pantocat.dynamics._kernels import _scaled_factor
    from pantocat.dynamics.gpu import GpuEnsemble
    import pandas as pd
    tmp = Path(sys.argv[1])
    # both sweeps of the device code (generic, and kd = 5 in registers), called on the host
    # (the simulator allows it), on a random diagonally dominant band matrix against LAPACK
    rng = np.random.default_rng(0)
    n, kd = 40, 5
    dense = np.zeros((n, n))
    for k in range(1, kd + 1):
        off = rng.normal(size=n - k)
        dense += np.diag(off, k) + np.diag(off, -k)
    dense += np.diag(np.abs(dense).sum(axis=1) + 1.0)
    lower = np.array([np.concatenate([np.diag(dense, -k), np.zeros(k)]) for k in range(kd + 1)])
    fwd, bwd, inv = _scaled_factor(cholesky_banded(lower, lower=True))
    rhs = rng.normal(size=n)
    exact = np.linalg.solve(dense, rhs)
    solve_error = []
    for solve in (gpu._solve, gpu._solve_kd5):
        b = rhs[:, None].copy()
        solve(fwd[:, :, None], bwd[:, :, None], inv[:, None], b, 0)
        solve_error.append(float(np.abs(b[:, 0] - exact).max() / np.abs(exact).max()))
    campaign, base = load_campaign(tmp / "camp.toml")
    # end to end with one thread per run (the cheaper kernel in the simulator)
    stepper = GpuEnsemble(chains=False)
    run_campaign(campaign, base, tmp / "gpu", workers=1, stepper=stepper)
    run_campaign(campaign, base, tmp / "cpu", workers=1)
    # the default kernel, a thread per chain of the partitioned factor: 6 steps of the nominal
    # case and of the same case with a contact-wire offset rising to 2 cm, against the CPU loop
    import dataclasses
    from pantocat.dynamics.simulate import integrate, prepare
    from pantocat.system.shared import prepare_shared
    from pantocat.campaign import point_case
    case = point_case(base, campaign.design_points[0])
    shared = prepare_shared(case)
    runs = [dataclasses.replace(prepare(case, shared=shared, contact_wire_offset=offset),
                                n_steps=6)
            for offset in (None, (np.array([0.0, 120.0]), np.array([0.0, 0.02])))]
    chains = GpuEnsemble()
    gpu_recs = chains.run(runs)
    chains_error = max(float(np.abs(g[0].contact_force - integrate(r)[0].contact_force).max())
                         for g, r in zip(gpu_recs, runs))
    offset_effect = float(np.abs(gpu_recs[1][0].contact_force
                                 - gpu_recs[0][0].contact_force).max())
    rows = {k: pd.read_parquet(tmp / k / "statistics.parquet").sort_values("sample")
            for k in ("gpu", "cpu")}
    signals = {k: load_signals(tmp / k, "v300") for k in ("gpu", "cpu")}
    print(json.dumps({
        "columns": [list(rows[k].columns) for k in ("gpu", "cpu")],
        "rows": {k: rows[k].drop(columns=["wall_s"]).to_dict("list") for k in rows},
        "force": {k: signals[k]["contact_force"].values.tolist() for k in signals},
        "solve_error": solve_error, "lanes": [stepper.lanes, chains.lanes],
        "chains_error": chains_error, "offset_effect": offset_effect,
    }))
""")


@pytest.mark.slow
def test_gpu_kernel_in_the_simulator_matches_the_cpu_path(tmp_path: Path) -> None:
    # the tiny campaign (_tiny_campaign: slack droppers above the head, so the slack rows of
    # the active set are exercised): the nominal run and one level-3 installation sample (its
    # own factor, as the dropper masses follow the built lengths; its own wire heights and
    # preloads)
    steps = 50
    _tiny_campaign(tmp_path, samples=1, steps=steps)
    env = {**os.environ, gpu.SIMULATOR_VARIABLE: "1"}
    done = subprocess.run([sys.executable, "-c", SIMULATED, str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=120, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    # a well-conditioned system (diagonally dominant): relative error at round-off, 1e-12
    assert max(out["solve_error"]) < 1e-12
    assert out["lanes"] == [1, 4]  # both kernels ran: a thread per run, a thread per chain
    assert out["chains_error"] < 1e-6  # N, the bound below
    assert out["offset_effect"] > 1e-3  # N: the offset run is another run (not a copy)
    assert out["columns"][0] == out["columns"][1]  # rows identical in form
    gpu_rows, cpu_rows = out["rows"]["gpu"], out["rows"]["cpu"]
    assert gpu_rows["sample"] == cpu_rows["sample"] == [-1, 0]
    assert gpu_rows["error"] == [None, None] and cpu_rows["error"] == [None, None]
    force_gpu, force_cpu = (np.array(out["force"][k]) for k in ("gpu", "cpu"))
    # the store keeps the samples' signals (not the nominal run's, whose row is compared below)
    assert force_gpu.shape == force_cpu.shape == (1, steps + 1)
    assert np.all(force_cpu > 100.0)  # the pantograph presses throughout
    # 1e-6 N at every recorded step: the same float64 scheme, only the order of the
    # floating-point sums differs (the CPU sweeps run on a partitioned factor): round-off
    # measured at 1e-9 N, the bound 1e-6 N
    assert np.max(np.abs(force_gpu - force_cpu)) < 1e-6
    for key in ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N"):
        assert np.allclose(gpu_rows[key], cpu_rows[key], rtol=0.0, atol=1e-6), key
    for key in ("max_uplift_support_mm", "contact_displacement_range_mm",
                "contact_displacement_std_mm"):  # mm: 1e-6 mm, the same round-off argument
        assert np.allclose(gpu_rows[key], cpu_rows[key], rtol=0.0, atol=1e-6), key
