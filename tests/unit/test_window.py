"""The moving window (pantocat.dynamics.window): plan, state shift, end dashpots, bad settings."""

from __future__ import annotations

import numpy as np
import pytest
import shared_case

import pantocat
from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics import window
from pantocat.errors import CaseError, CaseErrors
from pantocat.fem.mesh import CW_W, MW_W
from pantocat.model.catenary import Wire
from pantocat.signals.statistics import contact_force_statistics


def _six_spans(**changes: object) -> pantocat.Case:
    # the shared small case on six spans, the run over spans 1-3 (two shifts of a 4-span window)
    return shared_case.case(**{"catenary.spans.0.repeat": 6, "run.end_position": 240.0,
                               "statistics.section": [200.0, 240.0],
                               "run.window": {"spans_behind": 1, "spans_ahead": 2}, **changes})


def test_plan_shifts_one_span_at_each_support() -> None:
    plan = window.window_plan(_six_spans())
    # behind 1 + the pantograph's span + ahead 2; the run starts at support 1 (span 1 is the
    # pantograph's: window 0-3) and crosses supports 2 and 3 (windows 1-4 and 2-5)
    assert plan.width == 4
    assert plan.first_spans == (0, 1, 2)
    dt, v = 5e-4, 300.0 / 3.6
    # each shift at the step where the pantograph reaches the support (to one step)
    assert plan.step_bounds[1] == pytest.approx(60.0 / (v * dt), abs=1.0)
    assert plan.step_bounds[2] == pytest.approx(120.0 / (v * dt), abs=1.0)
    # the string impedance sqrt(T rhoA) of EN 50318's wires (20 kN, 1.35 kg/m; 16 kN, 1.07 kg/m)
    assert plan.impedance_N_s_m == pytest.approx((np.sqrt(20000 * 1.35), np.sqrt(16000 * 1.07)),
                                                 rel=1e-12)


def test_shift_copies_the_field_by_position_and_brings_new_spans_at_rest() -> None:
    case = _six_spans()
    plan = window.window_plan(case)
    builder = window._Builder(case, plan)
    old, new = builder.build(0), builder.build(1)
    # a known field of the line position x: u = sin(x / 7) on every DOF, v = cos, a = x / 100
    x_old = old.system.mesh.node_x  # window 0 starts at the line's first support
    n = old.system.n_dofs
    u, v, a = np.zeros(n), np.zeros(n), np.zeros(n)
    for comp in range(old.system.dof_of.shape[1]):
        dof = old.system.dof_of[:, comp]
        has = dof >= 0
        u[dof[has]] = np.sin(x_old[has] / 7.0) + comp
        v[dof[has]] = np.cos(x_old[has] / 7.0)
        a[dof[has]] = x_old[has] / 100.0
    n_d = old.droppers.mw_dof.size
    slack = (np.arange(n_d) % 3 == 0).astype(np.int8)
    points, _ = pantocat.dynamics.simulate.contact_points(case, 1)
    state = kernels.State(
        u=u, v=v, a=a, up=np.arange(3.0), vp=np.ones(3), ap=np.zeros(3),
        slack_force=np.where(slack == 1, -5.0, 0.0), slack=slack, scalars=np.zeros(1),
        contact_force=np.array([120.0]), contact_active=np.ones(1, dtype=np.int64),
        contact_element=np.zeros(1, dtype=np.int64), prev_shape=np.zeros((1, 4)))
    moved = window.shift_state(state, old, new, 130.0, points)
    x_new = new.system.mesh.node_x + 60.0  # window 1 starts at support 1 (60 m)
    for comp in (CW_W, MW_W):
        dof = new.system.dof_of[:, comp]
        has = dof >= 0
        overlap = has & (x_new <= 240.0 + 1e-9)
        entering = has & (x_new > 240.0 + 1e-9)
        # exactly the old values where the windows overlap (copied, not interpolated)
        np.testing.assert_array_equal(moved.u[dof[overlap]], np.sin(x_new[overlap] / 7.0) + comp)
        np.testing.assert_array_equal(moved.v[dof[overlap]], np.cos(x_new[overlap] / 7.0))
        # the entering span at the static configuration (u = 0), at rest
        assert np.all(moved.u[dof[entering]] == 0.0) and np.all(moved.v[dof[entering]] == 0.0)
        assert entering.sum() > 100
    # the droppers' slack set follows them: window 0's droppers of spans 1-3 are window 1's 0-2
    per_span = n_d // 4
    np.testing.assert_array_equal(moved.slack[:3 * per_span], slack[per_span:])
    assert np.all(moved.slack[3 * per_span:] == 0)
    np.testing.assert_array_equal(moved.up, state.up)
    # the contact point at 130 m is in window 1's element at 70 m
    assert new.system.mesh.node_x[moved.contact_element[0]] <= 70.0 < new.system.mesh.node_x[
        moved.contact_element[0] + 1]


def test_end_dashpot_absorbs_a_pulse_a_fixed_end_reflects_it() -> None:
    # a fixed end sends the whole energy back (Newmark's average acceleration conserves it)
    fixed = window.reflection_test(end="fixed")
    assert fixed["energy_ratio"] == pytest.approx(1.0, abs=1e-9)
    # a plain string (no bending): sqrt(T rhoA) is its exact end impedance; what is left is the
    # discretization's (measured 3.6e-6 in amplitude, bound 1e-4)
    string = window.reflection_test(wire=Wire(tension=2e4, mass_per_length=1.35,
                                              bending_stiffness=0.0))
    assert string["reflection"] < 1e-4
    # EN 50318's contact wire with its bending stiffness at ~10 Hz: measured 0.17 %, bound 1 %
    assert window.reflection_test(pulse_width_m=2.0)["reflection"] < 0.01


def test_bad_window_settings_are_case_errors() -> None:
    with pytest.raises(CaseErrors, match=r"run\.window"):
        shared_case.case(**{"run.window": {"spans_behind": 0}})
    with pytest.raises(CaseError, match=r"run\.window"):  # wider than the line's 4 spans
        window.window_plan(shared_case.case(**{"run.domain": "window"}))
    # too little damping for the window: the full model runs and the result says why
    weak = _six_spans(**{"run.domain": "window", "catenary.damping.beta": 1e-6,
                         "run.end_position": 130.0, "statistics.section": [110.0, 130.0]})
    plan = window.window_plan(weak)
    assert window.return_decay(weak, plan) < window.MIN_RETURN_DECAY
    ds = pantocat.simulate(weak)
    assert ds.attrs["domain"] == "full" and "damping" in ds.attrs["domain_reason"]
    sensors = [{"name": "s", "position": 200.0, "wire": "contact"}]
    with pytest.raises(CaseError, match="sensors"):
        window.simulate_window(_six_spans(sensors=sensors))


def test_window_result_has_the_full_layout_in_line_coordinates() -> None:
    case = _six_spans(**{"run.domain": "window"})
    # enough damping: a shift's disturbance decays by 0.46 e-folds before it is back (2 spans
    # ahead, 0.58 s at c + v, 0.80 1/s at 20 Hz)
    assert window.return_decay(case, window.window_plan(case)) == pytest.approx(0.46, abs=0.01)
    ds = pantocat.simulate(case)
    assert ds.attrs["domain"] == "window" and ds.attrs["window_shifts"] == 2
    assert ds["position"].values[0] == pytest.approx(60.0)
    assert ds["position"].values[-1] == pytest.approx(240.0, abs=0.1)
    # the recorded time is uniform across the shifts (one time step)
    assert np.allclose(np.diff(ds["time"].values), 5e-4, rtol=1e-9)
    stats = contact_force_statistics(ds, case.statistics)
    assert 50.0 < stats.mean_N < 200.0  # a plausible force, the full model's in the slow test


def test_window_on_a_measured_geometry_meets_the_full_model() -> None:
    # a wavy measured contact-wire height (±10 mm): every window is form-found on its own
    x = np.linspace(0.0, 360.0, 73)
    geometry = {"position": x.tolist(), "height": (5.3 + 0.01 * np.sin(x / 13.0)).tolist()}
    case = _six_spans(**{"catenary.measured_geometry": geometry, "run.domain": "window"})
    win = pantocat.simulate(case)
    assert win.attrs["domain"] == "window" and win.attrs["window_systems"] >= 2
    full = pantocat.simulate(pantocat.replace(case, {"run.domain": "full"}))
    a = contact_force_statistics(full, case.statistics)
    b = contact_force_statistics(win, case.statistics)
    for field in ("mean_N", "std_N", "max_N", "min_N", "max_uplift_support_mm"):
        # the acceptance, 1 % of the full model (the reference)
        assert getattr(b, field) == pytest.approx(getattr(a, field), rel=0.01), field


def _overlap_line(**changes: object) -> pantocat.Case:
    # the shared small case on twelve spans with a two-span overlap over spans 5-6 (supports
    # 5-7): section 0 on spans 0-6 (anchored at support 7), section 1 on spans 5-11 (anchored
    # at support 5); a 4-span window (1 behind, 2 ahead)
    return shared_case.case(**{"catenary.spans.0.repeat": 12, "run.end_position": 240.0,
                               "statistics.section": [200.0, 240.0],
                               "catenary.overlap": {"first_support": 5, "spans": 2},
                               "run.window": {"spans_behind": 1, "spans_ahead": 2}, **changes})


def test_overlap_window_on_the_whole_line_is_the_full_models_system() -> None:
    case = _overlap_line()
    # the full model's builder (pantocat.system.overlap.build_overlap_system), another path
    full, _ = pantocat.system.build.build_system(case)
    win, _ = window.overlap_window_system(case, 0, 12, (False, False))
    np.testing.assert_array_equal(win.dof_of, full.dof_of)
    # the same element matrices merged the same way: equal to rounding (1e-9 relative)
    np.testing.assert_allclose(win.mass, full.mass, rtol=1e-9, atol=1e-9 * np.abs(full.mass).max())
    np.testing.assert_allclose(win.stiffness, full.stiffness, rtol=1e-9,
                               atol=1e-9 * np.abs(full.stiffness).max())
    np.testing.assert_allclose(win.contact_wire_static, full.contact_wire_static, atol=1e-9)
    np.testing.assert_array_equal(win.contact_wire_dof, full.contact_wire_dof)
    np.testing.assert_array_equal(win.support_contact_dof, full.support_contact_dof)
    np.testing.assert_array_equal(win.droppers.wire, full.droppers.wire)
    np.testing.assert_allclose(win.droppers.stiffness, full.droppers.stiffness, rtol=1e-9)


def test_overlap_window_cuts_each_section_and_keeps_its_anchor() -> None:
    case = _overlap_line()
    plan = window.window_plan(case)
    # window on spans 4-7 (supports 4-8): section 0 cut at support 4, anchored at 7 inside;
    # section 1 anchored at 5 inside, cut at support 8
    system, _ = window.overlap_window_system(case, 4, 8, (True, True))
    dof_of = system.dof_of
    s1 = window.SECTION_COMPONENTS
    node7, node5 = system.mesh.support_nodes[3], system.mesh.support_nodes[1]
    assert dof_of[0, CW_W] >= 0 and dof_of[0, MW_W] >= 0  # section 0's cut end: free
    assert np.all(dof_of[0, s1:] == -1)  # section 1 not there yet
    assert dof_of[node7, CW_W] == -1 and dof_of[node7, MW_W] == -1  # section 0's anchor
    assert dof_of[node5, s1 + CW_W] == -1 and dof_of[node5, s1 + MW_W] == -1  # section 1's
    assert np.all(dof_of[-1, :s1] == -1) and dof_of[-1, s1 + CW_W] >= 0
    dofs, z = window._end_dofs(system, (True, True), plan.impedance_N_s_m, 1)
    # dashpots on the cut ends only: section 0's wires at the first node, section 1's at the last
    expected = [dof_of[0, CW_W], dof_of[0, MW_W], dof_of[-1, s1 + CW_W], dof_of[-1, s1 + MW_W]]
    assert sorted(dofs.tolist()) == sorted(int(d) for d in expected)
    cw, mw = plan.impedance_N_s_m
    assert sorted(z.tolist()) == pytest.approx(sorted([cw, mw, cw, mw]), rel=1e-12)


def _field_state(win: window._Window, n_points: int) -> kernels.State:
    # u = sin(x / 7) + 10 * (the line's component) on every DOF, x the line position
    x = win.system.mesh.node_x + win.offset_m
    n = win.system.n_dofs
    u = np.zeros(n)
    for col in range(win.system.dof_of.shape[1]):
        dof = win.system.dof_of[:, col]
        has = dof >= 0
        u[dof[has]] = np.sin(x[has] / 7.0) + 10.0 * win.component[col]
    n_d = win.droppers.mw_dof.size
    return kernels.State(
        u=u, v=u.copy(), a=np.zeros(n), up=np.zeros(3), vp=np.zeros(3), ap=np.zeros(3),
        slack_force=np.zeros(n_d), slack=np.zeros(n_d, dtype=np.int8), scalars=np.zeros(1),
        contact_force=np.arange(1.0, n_points + 1), contact_active=np.ones(n_points, np.int64),
        contact_element=np.zeros(n_points, dtype=np.int64), prev_shape=np.zeros((n_points, 4)))


def _check_field(state: kernels.State, win: window._Window, kept_m: tuple[float, float]) -> int:
    # the field where the old window held the node and the component, at rest elsewhere
    x = win.system.mesh.node_x + win.offset_m
    copied = 0
    for col in range(win.system.dof_of.shape[1]):
        dof = win.system.dof_of[:, col]
        has = dof >= 0
        inside = has & (x >= kept_m[0] - 1e-9) & (x <= kept_m[1] + 1e-9)
        inside &= state.u[np.maximum(dof, 0)] != 0.0
        np.testing.assert_array_equal(state.u[dof[inside]],
                                      np.sin(x[inside] / 7.0) + 10.0 * win.component[col])
        copied += int(inside.sum())
    return copied


def test_shift_maps_the_state_by_wire_identity_through_an_overlap() -> None:
    case = _overlap_line()
    builder = window._Builder(case, window.window_plan(case))
    points, _ = pantocat.dynamics.simulate.contact_points(case, 1)
    assert points.offset.size == 2  # one point on each section's contact wire
    # a one-section first window (spans 0-3, section 0) onto an overlap window (spans 1-4)
    plain = builder.build(0, plain=True)
    assert plain.system.dof_of.shape[1] == 4 and plain.point_index is not None
    state = _field_state(plain, 1)
    state.contact_force[:] = 120.0
    ovl = builder.build(1)
    assert ovl.system.dof_of.shape[1] == 8
    moved = window.shift_state(state, plain, ovl, 130.0, points)
    # section 0's wires (columns 0-3 of both) copied; the contact force on section 0's wire
    assert _check_field(moved, ovl, (60.0, 240.0)) > 500
    sec1 = ovl.system.dof_of[:, 4:]
    assert np.all(sec1 == -1)  # spans 1-4: no section 1
    np.testing.assert_array_equal(moved.contact_force, [120.0, 0.0])
    # onto spans 2-5: section 1's first span enters at rest (u = 0), section 0 copied
    nxt = builder.build(2)
    moved2 = window.shift_state(moved, ovl, nxt, 190.0, points)
    sec1 = nxt.system.dof_of[:, 4:]
    assert np.count_nonzero(sec1 >= 0) > 100
    assert np.all(moved2.u[sec1[sec1 >= 0]] == 0.0)
    assert _check_field(moved2, nxt, (120.0, 300.0)) > 500
    # a one-section first window past the overlap (spans 8-11, section 1) onto spans 7-10:
    # its columns 0-3 are section 1's, columns 4-7 of the overlap window
    after = builder.build(8, plain=True)
    assert after.component.tolist() == [4, 5, 6, 7]
    state = _field_state(after, 1)
    back = builder.build(7)
    moved3 = window.shift_state(state, after, back, 500.0, points)
    assert _check_field(moved3, back, (480.0, 660.0)) > 500
    sec0 = back.system.dof_of[:, :4]
    assert np.all(moved3.u[sec0[sec0 >= 0]] == 0.0)  # section 0's span 7? none: it ends at 7
    np.testing.assert_array_equal(moved3.contact_force, [0.0, 1.0])


def test_overlap_reach_is_where_the_anchors_reflections_meet_the_section() -> None:
    case = pantocat.replace(pantocat.load_case("en50318-overlap"), {"run.speed_kmh": 250.0})
    cat = case.catenary
    (front_from, front_to), (rear_from, rear_to) = window.overlap_reach(case)
    x_a = cat.support_positions[13]  # the overlap's last support (the first section's anchor)
    s0, s1 = case.statistics.section
    f_cut, v = case.statistics.filter_cutoff, case.run.speed
    c = max(pantocat.dynamics.domain.group_speed(w, f_cut)
            for w in (cat.contact_wire, cat.messenger_wire))
    c = max(c, cat.contact_wire.wave_speed, cat.messenger_wire.wave_speed)
    # ahead: a wave sent forward from front_from at c, back from x_a, meets the pantograph
    # (from front_from at v) at the section's start; the meeting point is found by marching
    # both in time (an independent path), to the march's step v dt
    dt = 1e-5
    t = np.arange(0.0, 20.0, dt)
    wave = np.where(t < (x_a - front_from) / c, front_from + c * t,
                    2.0 * x_a - front_from - c * t)
    meet = front_from + v * t[np.argmax((front_from + v * t >= wave) & (t > 0.0))]
    assert meet == pytest.approx(s0, abs=2.0 * v * dt)
    # the overlap held from there, on, until the pantograph leaves the section
    assert front_to == x_a and rear_from == pytest.approx(x_a, abs=1e-9) and rear_to == s1
    # behind, a section past the overlap (840-1020 m): nothing ahead to fear; a wave sent back
    # from the reach's start, reflected at x_a, catches the pantograph at the section's start
    after = pantocat.replace(case, {"statistics.section": [840.0, 1020.0],
                                    "run.end_position": 1100.0})
    ((rear_from, rear_to),) = window.overlap_reach(after)
    wave = np.where(t < (rear_from - x_a) / c, rear_from - c * t, 2.0 * x_a - rear_from + c * t)
    meet = rear_from + v * t[np.argmax((wave >= rear_from + v * t) & (t > 0.0))]
    assert meet == pytest.approx(840.0, abs=2.0 * v * dt)
    assert rear_to == 1020.0
    # the plan holds the overlap whole (spans 9-13) while the pantograph is in the reach
    plan = window.window_plan(case)
    assert all(f <= 9 and last >= 14 for f, last in zip(plan.first_spans[:9],
                                                        plan.last_spans[:9], strict=True))
