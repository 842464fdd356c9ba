"""A batch on the EN 50318 model gives exactly the single-run results.

One batch of one sample per speed (250 and 300 km/h) builds the shared matrices once; the single
runs (``en50318_runs``, shared with the other validation tests) build everything per run. Both
run the default trimmed domain: a batch of one sample keeps that sample's own kept spans, so
the results are the same to the last bit (a batch of both speeds shares the union of their kept
spans, which moved the 300 km/h mean by 2e-10 relative).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pantocat.campaign.batch import STATISTIC_COLUMNS, run_batch
from pantocat.campaign.samples import Sample
from pantocat.io.case_file import load_case
from pantocat.io.results import read_dataset

pytestmark = pytest.mark.slow


def test_batch_equals_single_runs(en50318_runs: dict[int, tuple[object, object, object]],
                                  tmp_path: Path) -> None:
    base = load_case("en50318-2002")
    for speed in (250, 300):
        summary = run_batch(base, [Sample(f"v{speed}", {"run.speed_kmh": float(speed)})],
                            tmp_path / f"batch{speed}", workers=1)
        assert summary.ok, [s.error for s in summary.samples]
        (outcome,) = summary.samples
        _, result, stats = en50318_runs[speed]
        expected = stats.to_dict()  # type: ignore[attr-defined]
        assert outcome.statistics is not None
        for key in STATISTIC_COLUMNS:
            if key in ("simulated_s", "wall_s"):
                continue
            assert outcome.statistics[key] == pytest.approx(expected[key], rel=1e-12, abs=1e-12), (
                speed, key)
        assert outcome.statistics["simulated_s"] == result.attrs["simulated_s"]  # type: ignore[attr-defined]
        signals = read_dataset(tmp_path / f"batch{speed}" / "samples" / outcome.name)
        np.testing.assert_array_equal(signals["contact_force"].values,
                                      result["contact_force"].values)  # type: ignore[index]
        np.testing.assert_array_equal(signals["support_uplift"].values,
                                      result["support_uplift"].values)  # type: ignore[index]
