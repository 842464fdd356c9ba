"""`pantocat validate en50318 --json`: the documented JSON structure and exit codes."""

from __future__ import annotations

import json

import pytest

from pantocat.cli import main
from pantocat.standards.en50318 import acceptance_ranges

pytestmark = pytest.mark.slow

KEYS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N", "max_uplift_support_mm",
        "contact_loss_pct", "simulated_s", "wall_s", "pass")


def test_validate_json_at_300(capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["validate", "en50318", "--speed", "300", "--json", "--quiet"])
    report = json.loads(capsys.readouterr().out)
    assert list(report) == ["300"]
    entry = report["300"]
    for key in KEYS:
        assert key in entry, key
    ranges = acceptance_ranges()[300]
    inside = all(lo - 0.05 <= entry[k] <= hi + 0.05 for k, (lo, hi) in ranges.items())
    assert entry["pass"] is inside
    assert code == (0 if inside else 1)
    # the default trimmed domain stops the pass 5 filter periods (20 Hz) after the section's
    # end at 780 m (docs/numerics.md "Speed-aware domain"): 780 + 83.33 * 0.25 = 800.83 m
    v = 300 / 3.6
    assert entry["simulated_s"] == pytest.approx((780 + v * 5 / 20 - 240) / v, abs=1e-3)


def test_validate_exits_1_when_a_quantity_is_outside(monkeypatch: pytest.MonkeyPatch,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    from pantocat.standards import en50318

    tight = {300: {k: (v[0], v[0]) for k, v in acceptance_ranges()[300].items()}}
    monkeypatch.setattr(en50318, "acceptance_ranges", lambda: tight)
    assert main(["validate", "en50318", "--speed", "300", "--quiet"]) == 1
    assert "FAIL" in capsys.readouterr().out
