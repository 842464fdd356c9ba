"""The speed-aware domain rule (issue 18 item 1): pantocat.dynamics.domain."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shared_case

import pantocat
from pantocat.dynamics.domain import (
    DomainReport,
    decay_rate,
    group_speed,
    shift_result,
    trim_case,
    trimmed_domain,
)
from pantocat.model.case import Case
from pantocat.model.catenary import Wire
from pantocat.signals.statistics import contact_force_statistics


def _first_reflection_meets(x_end: float, ahead: bool, c: float, v: float, x_s: float,
                            x_e: float, distances: tuple[float, ...],
                            section: tuple[float, float]) -> bool:
    """Brute force, independent of the closed form: march the wave fronts of emissions every
    2 m of travel on a 2 ms grid and see whether a first reflection from ``x_end`` meets a
    pantograph (sign change of wave minus pantograph position) while it is in the section."""
    t = np.arange(0.0, 14.0, 2e-3)[None, :]
    for d_j in distances:
        for d_k in distances:
            p0 = np.arange(x_s, x_e, 2.0)[:, None]
            t_e = (p0 - x_s) / v
            p = p0 - d_j
            run = np.maximum(t - t_e, 0.0)
            front = p + c * run if ahead else p - c * run
            wave = x_end - np.abs(front - x_end) if ahead else x_end + np.abs(front - x_end)
            # meetings after the reflection only (the direct wave is in both models)
            reflected = (front > x_end) if ahead else (front < x_end)
            panto = x_s - d_k + v * t + 0.0 * p0
            gap = np.where(reflected & (t > t_e), wave - panto, np.nan)
            cross = np.sign(gap[:, 1:]) * np.sign(gap[:, :-1]) <= 0
            at = panto[:, :-1][cross]
            if np.any((at >= section[0]) & (at <= section[1]) & (at <= x_e - d_k)):
                return True
    return False


def test_en50318_300_kmh_kept_spans_and_pass_end() -> None:
    """EN 50318 at 300 km/h: 15 of 20 spans (60-960 m), the pass ends 5 filter periods after
    the section; hand values: 780 + 83.33 * 5 / 20 = 800.83 m."""
    report = trimmed_domain(pantocat.load_case("en50318-2002"))
    assert (report.first_span, report.last_span, report.spans_total) == (1, 16, 20)
    assert report.offset_m == 60.0
    assert report.end_position_m == pytest.approx(780.0 + 300.0 / 3.6 * 5.0 / 20.0, abs=1e-9)
    # cost: 900 of 1200 m for (800.83 - 240) of 660 m of pass; rounding only
    assert report.cost_fraction == pytest.approx(900 / 1200 * 560.8333 / 660, rel=1e-5)
    assert report.trimmed and report.cost_saved == pytest.approx(1 - report.cost_fraction)


def test_kinematic_limits_against_brute_force_wave_fronts() -> None:
    """The kept ends admit no first reflection into the section, the next support inwards does
    (brute-force wave fronts, not the closed form), for one and two pantographs."""
    checked = 0
    for name, speed in (("en50318-2002", 250.0), ("en50318-2002", 300.0),
                        ("en50318-two-pantographs", 350.0)):
        case = pantocat.replace(pantocat.load_case(name), {"run.speed_kmh": speed})
        r = trimmed_domain(case)
        supports = case.catenary.support_positions
        args = (r.wave_speed_m_s, r.speed_m_s, case.run.start_position, r.end_position_m,
                case.train.pantograph_distances, case.statistics.section)
        x_f, x_r = supports[r.last_span], supports[r.first_span]
        assert not _first_reflection_meets(x_f, True, *args)
        assert not _first_reflection_meets(x_r, False, *args)
        # one span further in would be hit, where the rule (not the two-span margin) set the
        # end; count the ends checked so that the test cannot pass by skipping them all
        if x_f - 60.0 >= r.end_position_m + 120.0:
            assert _first_reflection_meets(x_f - 60.0, True, *args)
            checked += 1
        if x_r + 60.0 <= case.run.start_position - case.train.pantograph_distances[-1] - 120.0:
            assert _first_reflection_meets(x_r + 60.0, False, *args)
            checked += 1
    assert checked >= 3


def test_wave_speed_and_decay_closed_forms() -> None:
    """Without bending the group speed is sqrt(T/rho A) at any frequency; with bending it
    grows (dispersion); the Rayleigh decay rate is alpha/2 + beta omega^2 / 2."""
    string = Wire(tension=20000.0, mass_per_length=1.35, bending_stiffness=0.0)
    assert group_speed(string, 20.0) == pytest.approx(math.sqrt(20000 / 1.35), rel=1e-12)
    beam = Wire(tension=20000.0, mass_per_length=1.35, bending_stiffness=195.0)
    # k ~ omega / c: EI k^2 / T ~ 195 * 1.07 / 2e4 ~ 1 %: group speed ~ 2 % above c0
    assert 1.0 < group_speed(beam, 20.0) / string.wave_speed < 1.03
    assert decay_rate(0.0125, 1e-4, 10.0) == pytest.approx(
        0.00625 + 0.5e-4 * (2 * math.pi * 10) ** 2, rel=1e-12)


def test_bad_arguments() -> None:
    """A tolerance outside (0, 1) or a margin below one span is refused."""
    case = pantocat.load_case("en50318-2002")
    with pytest.raises(ValueError, match="tolerance"):
        trimmed_domain(case, tolerance=1.0)
    with pytest.raises(ValueError, match="margin_spans"):
        trimmed_domain(case, margin_spans=0)


def test_overlap_kept_whole_and_case_shifted() -> None:
    """The overlap keeps a span each side and its first support moves with the cut; the
    trimmed case's supports plus the offset are the original's kept supports."""
    case = pantocat.replace(pantocat.load_case("en50318-overlap"), {"run.speed_kmh": 350.0})
    r = trimmed_domain(case)
    assert r.first_span <= case.catenary.overlap.first_support - 1
    assert r.last_span >= case.catenary.overlap.first_support + case.catenary.overlap.spans + 1
    trimmed = trim_case(case, r)
    assert trimmed.catenary.overlap.first_support == case.catenary.overlap.first_support \
        - r.first_span
    np.testing.assert_allclose(np.asarray(trimmed.catenary.support_positions) + r.offset_m,
                               case.catenary.support_positions[r.first_span:r.last_span + 1],
                               atol=1e-9)
    assert trimmed.statistics.section == pytest.approx(
        tuple(s - r.offset_m for s in case.statistics.section))
    assert trimmed.run.start_position == case.run.start_position - r.offset_m
    assert trimmed.run.domain is None


def test_measured_geometry_is_cut_and_shifted() -> None:
    """A measured geometry keeps its interpolated heights at the new ends (linear data: exact)."""
    base = shared_case.case(**{"catenary.spans.0.repeat": 6, "run.start_position": 180.0,
                               "run.end_position": 240.0, "statistics.section": [220.0, 240.0]})
    x = np.linspace(0.0, 360.0, 13)
    geometry = {"position": x.tolist(), "height": (5.3 + 1e-4 * x).tolist()}
    case = pantocat.replace(base, {"catenary.measured_geometry": geometry})
    r = trimmed_domain(case)
    assert r.first_span > 0
    g = trim_case(case, r).catenary.measured_geometry
    assert g is not None and g.position[0] == 0.0
    np.testing.assert_allclose(g.height, 5.3 + 1e-4 * (np.asarray(g.position) + r.offset_m),
                               atol=1e-12)


def test_trimmed_run_matches_full_on_small_case() -> None:
    """Six 60 m spans, run 180-240 m at 300 km/h, section 220-240 m: the rule keeps spans 1-5
    (two spans behind the start and past the end). Statistics within 0.001 % of the full
    model (the issue's acceptance is ~0.01 %; measured 1e-5 %, while a one-span margin moved
    them by 0.04 %, so the tolerance tells the two apart), positions back in the original
    coordinates."""
    case = shared_case.case(**{"catenary.spans.0.repeat": 6, "run.start_position": 180.0,
                               "run.end_position": 240.0, "statistics.section": [220.0, 240.0]})
    report = trimmed_domain(case)
    assert (report.first_span, report.last_span) == (1, 6)
    # the default (run.domain unset) is the trimmed domain; "full" opts out
    full = pantocat.simulate(pantocat.replace(case, {"run.domain": "full"}))
    trimmed = pantocat.simulate(case)
    assert trimmed.attrs["domain"] == "trimmed" and full.attrs["domain"] == "full"
    assert full.attrs["domain_reason"] == "run.domain = 'full'"
    assert full.sizes["support"] == 7 and trimmed.sizes["support"] == 6
    assert trimmed.attrs["domain_first_span"] == 1 and trimmed.attrs["domain_offset_m"] == 60.0
    # the droppers of the kept spans, with the full run's span numbers and positions
    kept = full.dropper_span.values >= 1
    np.testing.assert_array_equal(trimmed.dropper_span.values, full.dropper_span.values[kept])
    np.testing.assert_allclose(trimmed.dropper_position.values,
                               full.dropper_position.values[kept], atol=1e-9)
    assert float(trimmed.position[0]) == pytest.approx(180.0, abs=1e-9)
    assert float(trimmed.support_position[0]) == pytest.approx(60.0, abs=1e-9)
    a = contact_force_statistics(full, case.statistics)
    b = contact_force_statistics(trimmed, case.statistics)
    for field in ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_uplift_support_mm"):
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=1e-5), field
    assert a.n_samples == b.n_samples


def test_nothing_to_cut_runs_the_full_line(small_case: Case) -> None:
    """The shared small case (4 spans, run 60-120 m) has no span to spare at two spans' margin
    and its pass already ends at the section's end: the full line runs, and says so."""
    report = trimmed_domain(small_case)
    assert (report.first_span, report.last_span, report.trimmed) == (0, 4, False)
    ds = pantocat.simulate(small_case)  # the default: trimmed where anything can be cut
    assert ds.attrs["domain"] == "full" and ds.attrs["domain_cost_fraction"] == 1.0
    assert ds.sizes["support"] == 5 and "domain_case_toml" not in ds.attrs


def test_design_zigzag_keeps_its_phase() -> None:
    """With a design stagger the cut is at an even support: the trimmed line's zigzag at every
    position equals the original's (a mirrored zigzag would move the contact across the
    strips)."""
    base = pantocat.replace(pantocat.load_case("en50318-2002"), {"catenary.stagger": 0.3})
    # 300 km/h: the rule's span 1 becomes span 0; 350 km/h: span 2 stays
    assert trimmed_domain(base).first_span == 0
    case = pantocat.replace(base, {"run.speed_kmh": 350.0})
    r = trimmed_domain(case)
    assert r.first_span == 2
    trimmed = trim_case(case, r)
    x = np.linspace(r.offset_m, r.offset_m + r.length_m, 401)
    np.testing.assert_allclose(trimmed.catenary.stagger_at(x - r.offset_m),
                               case.catenary.stagger_at(x), atol=1e-12)


def test_shift_result_moves_positions_only() -> None:
    """shift_result adds the offset to position coordinates and attaches the report."""
    import xarray as xr

    ds = xr.Dataset({"f": ("time", np.zeros(3))},
                    coords={"position": ("time", np.array([0.0, 1.0, 2.0])),
                            "support_position": ("support", np.array([0.0, 60.0]))})
    report = DomainReport(1, 3, 4, 1, 1, 60.0, 120.0, 170.0, 0.0, 200.0, 120.0, 80.0, 0.01,
                          600.0, 0.5, "test")
    out = shift_result(ds, report)
    np.testing.assert_array_equal(out.position.values, [60.0, 61.0, 62.0])
    np.testing.assert_array_equal(out.support_position.values, [60.0, 120.0])
    assert out.attrs["domain_offset_m"] == 60.0 and ds.position.values[0] == 0.0
