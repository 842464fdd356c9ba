"""The trimmed domain by default (issue 18 item 1): the CLI line, statistics.json, the report,
stitch wires at cut ends, and campaigns and batches on one shared kept range."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import shared_case

import pantocat
from pantocat.campaign.batch import batch_domain, run_batch
from pantocat.campaign.irregularities import SampleInputs
from pantocat.campaign.samples import Sample, check_samples
from pantocat.campaign.sampling import SystemCache, simulate_inputs, trim_inputs
from pantocat.cli import main
from pantocat.dynamics.domain import (
    covering_domain,
    domain_on,
    trim_case,
    trimmed_domain,
)
from pantocat.fem.mesh import build_mesh
from pantocat.io.case_file import dump_case
from pantocat.report.html import _without_domain, run_page
from pantocat.signals.statistics import contact_force_statistics
from pantocat.verification.en50318 import reference_case

SIX_SPANS = {"catenary.spans.0.repeat": 6, "run.start_position": 180.0,
             "run.end_position": 240.0, "statistics.section": [220.0, 240.0]}
"""The shared small case on six spans, run 180-240 m: the rule keeps spans 1-5 (see
tests/unit/test_domain.py)."""

FIELDS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
          "max_uplift_support_mm")


def _six(**changes: object) -> pantocat.Case:
    return shared_case.case(**{**SIX_SPANS, **changes})


def test_cli_run_prints_the_domain_and_statistics_json_holds_it(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``pantocat run`` on a case that does not set run.domain trims it, prints one line
    saying so and writes the domain block; the case file written back has no domain field."""
    case_file = tmp_path / "case.toml"
    case_file.write_text(shared_case.text(**SIX_SPANS), encoding="utf-8")
    assert "domain" not in dump_case(_six())  # unset stays unset: dump_case unchanged
    assert main(["run", str(case_file), "-o", str(tmp_path / "out"), "--quiet"]) == 0
    out = capsys.readouterr().out
    lines = [line for line in out.splitlines() if "trimmed domain" in line]
    assert lines == ["  trimmed domain: spans 1..5 of 6 kept, pass ends at 240.0 m, estimated "
                     "cost 0.83 of the full line"]  # 300 of 360 m, the pass unchanged
    stats = json.loads((tmp_path / "out" / "statistics.json").read_text(encoding="utf-8"))
    block = stats["domain"]
    assert block["model"] == "trimmed"
    assert (block["first_span"], block["last_span"], block["spans_total"]) == (1, 6, 6)
    assert block["offset_m"] == 60.0 and "case_toml" not in block
    assert block["cost_fraction"] == pytest.approx(300.0 / 360.0, rel=1e-12)
    assert "domain" not in (tmp_path / "out" / "case.toml").read_text(encoding="utf-8")
    # the HTML run report shows the same line in its run settings
    assert '<td>simulated line</td><td>trimmed domain: spans 1..5 of 6 kept' in run_page(
        tmp_path / "out")


def test_reference_ranges_ignore_the_domain() -> None:
    """The HTML report's EN 50318 comparison leaves run.domain out: the reference case with
    either value is still the reference case, another speed is not."""
    ref = reference_case(300)
    for domain in ("full", "trimmed"):
        assert _without_domain(pantocat.replace(ref, {"run.domain": domain})) == \
            _without_domain(ref)
    assert _without_domain(pantocat.replace(ref, {"run.speed_kmh": 299.0})) != \
        _without_domain(ref)


def test_stitch_wires_hang_at_the_cut_ends() -> None:
    """Fokstua (stitch wires) mid-line at 300 km/h: a stitch-length span without droppers is
    added beyond each cut end, so every kept dropper hangs from a stitch wire exactly where it
    does on the full line (mesh of the trimmed case against the full line's mesh), and the
    zigzag keeps its phase (the stub is support 0)."""
    case = pantocat.replace(pantocat.load_case("fokstua-s20c1"), {
        "run.speed_kmh": 300.0, "run.start_position": 300.0, "run.end_position": 1000.0,
        "statistics.section": [500.0, 800.0]})
    r = trimmed_domain(case)
    stitch = case.catenary.stitch_wire
    assert stitch is not None and 0 < r.first_span and r.last_span < r.spans_total
    assert r.stub_before_m == r.stub_after_m == stitch.length + 1.0  # longer than the wire
    trimmed = trim_case(case, r)
    spans = trimmed.catenary.expanded_spans
    assert spans[0].length == spans[-1].length == stitch.length + 1.0
    assert spans[0].dropper_positions == spans[-1].dropper_positions == ()
    supports = np.asarray(case.catenary.support_positions)
    assert r.offset_m == pytest.approx(supports[r.first_span] - stitch.length - 1.0, abs=1e-9)
    full, part = (build_mesh(c.catenary, c.run.element_length) for c in (case, trimmed))
    full_x = full.node_x[full.dropper_nodes]
    kept = (full_x > supports[r.first_span]) & (full_x < supports[r.last_span])
    part_x = part.node_x[part.dropper_nodes] + r.offset_m
    np.testing.assert_allclose(part_x, full_x[kept], atol=1e-9)  # same droppers
    np.testing.assert_array_equal(part.dropper_on_stitch >= 0, full.dropper_on_stitch[kept] >= 0)
    assert np.count_nonzero(part.dropper_on_stitch >= 0) > 0
    # without the stubs the droppers next to the two cut-end supports would hang from the
    # messenger: those the stubs put back on a stitch wire
    x = np.linspace(supports[r.first_span], supports[r.last_span], 301)
    np.testing.assert_allclose(trimmed.catenary.stagger_at(x - r.offset_m),
                               case.catenary.stagger_at(x), atol=1e-12)


def test_covering_domain_is_the_union_and_each_run_keeps_its_pass_end() -> None:
    """EN 50318 at 250 and 350 km/h and a later start: one kept range holding every run's own
    kept spans, the latest pass end; each run's report on it keeps its own pass end."""
    base = pantocat.load_case("en50318-2002")
    cases = [pantocat.replace(base, {"run.speed_kmh": 250.0}),
             pantocat.replace(base, {"run.speed_kmh": 350.0, "run.start_position": 300.0})]
    own = [trimmed_domain(c) for c in cases]
    cover = covering_domain(cases)
    assert cover.first_span == min(r.first_span for r in own)
    assert cover.last_span == max(r.last_span for r in own)
    assert cover.end_position_m == max(r.end_position_m for r in own)
    for case, mine in zip(cases, own, strict=True):
        on = domain_on(case, cover)
        assert (on.first_span, on.last_span, on.offset_m) == (
            cover.first_span, cover.last_span, cover.offset_m)
        assert on.end_position_m == mine.end_position_m
    # the shared system key follows the trimmed case: the same for both runs
    from pantocat.system.shared import shared_key

    keys = {shared_key(trim_case(c, domain_on(c, cover))) for c in cases}
    assert len(keys) == 1
    narrow = trimmed_domain(pantocat.replace(base, {"run.speed_kmh": 350.0}))
    with pytest.raises(ValueError, match="do not hold"):
        domain_on(cases[0], narrow)
    with pytest.raises(ValueError, match="at least one"):
        covering_domain([])


def _inputs(case: pantocat.Case) -> SampleInputs:
    """A sample with every per-node and per-step input: a contact-wire offset, a worn patch,
    an aerodynamic force and a base motion from rest (small, smooth)."""
    node_x = build_mesh(case.catenary, case.run.element_length).node_x
    middle = 0.5 * (node_x[1:] + node_x[:-1])
    section = np.where((middle > 200.0) & (middle < 230.0), 0.9, 1.0)
    rows = case.run.n_steps + 1
    t = np.arange(rows) * case.run.time_step
    lift = 2e-3 * np.sin(2 * np.pi * 1.5 * t) * (1 - np.cos(np.pi * np.minimum(t, 0.2) / 0.2))
    velocity = np.gradient(lift, case.run.time_step)
    velocity[0] = 0.0
    position = np.linspace(0.0, 360.0, 73)
    return SampleInputs(case, contact_wire_section=section,
                        contact_wire_offset=(position, 5e-3 * np.sin(position / 9.0)),
                        aerodynamic_force=5.0 * np.sin(2 * np.pi * 3.0 * t),
                        base_motion=(lift, velocity), signals={"extra": np.arange(rows)})


def test_trim_inputs_cuts_every_input_consistently() -> None:
    """The inputs on the kept spans: offsets shifted, the worn section of the element holding
    each kept element, the per-step inputs and signals cut to the shortened pass."""
    case = _six(**{"run.end_position": 300.0, "statistics.section": [220.0, 250.0]})
    inputs = _inputs(case)
    report = trimmed_domain(case)
    assert report.first_span == 1 and report.end_position_m < 300.0
    trimmed = trim_inputs(inputs, report)
    rows = trimmed.case.run.n_steps + 1
    assert rows < case.run.n_steps + 1
    np.testing.assert_array_equal(trimmed.aerodynamic_force, inputs.aerodynamic_force[:rows])
    np.testing.assert_array_equal(trimmed.base_motion[0], inputs.base_motion[0][:rows])
    assert trimmed.signals["extra"].size == trimmed.case.run.n_steps // \
        trimmed.case.run.record_every + 1
    np.testing.assert_allclose(trimmed.contact_wire_offset[0] + report.offset_m,
                               inputs.contact_wire_offset[0], atol=1e-12)
    node_x = build_mesh(trimmed.case.catenary, 0.5).node_x + report.offset_m
    middle = 0.5 * (node_x[1:] + node_x[:-1])
    np.testing.assert_array_equal(trimmed.contact_wire_section,
                                  np.where((middle > 200.0) & (middle < 230.0), 0.9, 1.0))


def test_trimmed_campaign_sample_equals_the_full_line() -> None:
    """One campaign sample with every kind of input, on the design point's kept range and on
    the full line: statistics within 1e-5 relative (the rule's margin; measured below 1e-6),
    positions in the line's coordinates. The full path runs with a cover of None (as for
    run.domain = "full"), independent of the trimming."""
    case = _six(**{"run.end_position": 300.0, "statistics.section": [220.0, 250.0]})
    inputs = _inputs(case)
    cache = SystemCache()
    full = simulate_inputs(inputs, cache)
    cover = covering_domain([case])
    trimmed = simulate_inputs(inputs, cache, cover)
    assert full.attrs["domain"] == "full" and trimmed.attrs["domain"] == "trimmed"
    assert float(trimmed.position[0]) == pytest.approx(180.0, abs=1e-9)
    assert float(trimmed.node_x[0]) == pytest.approx(60.0, abs=1e-9)
    a = contact_force_statistics(full, case.statistics)
    b = contact_force_statistics(trimmed, case.statistics)
    for field in FIELDS:
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=1e-5), field


def test_batch_runs_its_samples_on_one_kept_range(tmp_path: Path) -> None:
    """A batch of two samples (another speed and start; a contact-wire offset) runs both on
    one kept range (one factorization), stores their statistics in the line's coordinates,
    and the speed sample equals the same sample through ``pantocat.simulate`` on the full
    line within 1e-5 relative."""
    case = _six()
    samples = [Sample("fast", {"run.speed_kmh": 320.0, "run.start_position": 190.0}),
               Sample("offset", contact_wire_offset=((0.0, 360.0), (0.0, 0.01)))]
    planned = check_samples(case, samples)
    cover = batch_domain(planned)
    assert cover is not None and (cover.first_span, cover.last_span) == (1, 6)
    summary = run_batch(case, samples, tmp_path / "batch", workers=1, signals=False)
    assert summary.ok
    blocks = [json.loads((tmp_path / "batch" / "samples" / name / "statistics.json")
                         .read_text(encoding="utf-8")) for name in ("fast", "offset")]
    assert [(b["domain"]["model"], b["domain"]["first_span"]) for b in blocks] == [
        ("trimmed", 1), ("trimmed", 1)]
    fast = planned[0].case
    full = contact_force_statistics(pantocat.simulate(
        pantocat.replace(fast, {"run.domain": "full"})), fast.statistics)
    for field in FIELDS:
        assert blocks[0][field] == pytest.approx(getattr(full, field), rel=1e-5), field


def test_virtual_sensors_keep_the_whole_run_unless_the_domain_is_set() -> None:
    """The rule covers the section's statistics, not the sensors' record: a case with virtual
    sensors runs the full line and the whole pass by default; ``"trimmed"`` trims anyway."""
    case = shared_case.case(**{"catenary.spans.0.repeat": 6, "run.element_length": 1.0,
                               "run.start_position": 180.0, "run.end_position": 200.0,
                               "statistics.section": [190.0, 200.0],
                               "sensors": [{"name": "s", "position": 195.0}]})
    assert trimmed_domain(case).trimmed  # without the sensors' rule the line would be cut
    default = pantocat.simulate(case)
    assert default.attrs["domain"] == "full"
    assert "virtual sensors" in default.attrs["domain_reason"]
    assert default.sizes["support"] == 7  # every support of the six spans
    trimmed = pantocat.simulate(pantocat.replace(case, {"run.domain": "trimmed"}))
    assert trimmed.attrs["domain"] == "trimmed"
