"""An overlap of two tension sections: geometry, statics and the pantograph's passage."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import shared_case

from pantocat.dynamics._reference import reference_run
from pantocat.dynamics.simulate import integrate, prepare, to_dataset
from pantocat.errors import CaseErrors
from pantocat.fem.mesh import build_mesh
from pantocat.statics.equilibrium import static_contact_wire_height
from pantocat.statics.form_finding import form_find, static_shape
from pantocat.system.build import build_system
from pantocat.system.overlap import section_catenaries

# 9 spans of 60 m, overlap over spans 3-5 (180-360 m): the line is symmetric about 270 m, the
# middle of the overlap, where the two contact wires cross
CROSSING = 270.0


def _case(**changes: Any) -> Any:
    """The shared small case with nine spans and the overlap, at 200 km/h over 300 m."""
    return shared_case.case(**{
        "catenary.spans.0.repeat": 9,
        "catenary.overlap": {"first_support": 3, "spans": 3, "rise": 0.3},
        "run.speed_kmh": 200.0, "run.start_position": 120.0, "run.end_position": 420.0,
        "statistics.section": [150.0, 400.0], **changes})


def test_the_wires_leave_the_running_height_towards_their_anchors() -> None:
    system, _ = build_system(_case())
    height = {w: np.array([static_contact_wire_height(system, x, w)
                           for x in (190.0, 240.0, CROSSING, 300.0, 350.0)]) for w in (0, 1)}
    # first section: running in the first overlap span, rising to +0.3 m at its anchor (360 m)
    assert abs(height[0][0] - 5.3) < 0.01 and height[0][-1] > 5.3 + 0.2
    # second section: the mirror image
    assert abs(height[1][-1] - 5.3) < 0.01 and height[1][0] > 5.3 + 0.2
    # they cross in the middle of the overlap, at the same height
    assert height[0][2] == pytest.approx(height[1][2], abs=1e-6)
    assert height[0][1] < height[1][1] and height[0][3] > height[1][3]
    # each section's form finding passes the forward static check (0.1 mm)
    for section in section_catenaries(_case().catenary)[0]:
        mesh = build_mesh(section, 0.5)
        configuration = form_find(section, mesh)
        contact_wire, _ = static_shape(section, mesh, configuration)
        error = contact_wire[mesh.dropper_nodes] - configuration.contact_wire_target
        assert np.abs(error).max() < 1e-4


def test_a_pantograph_at_the_crossing_presses_both_wires_equally() -> None:
    case = _case(**{"pantograph.base": "wbl88", "run.speed_kmh": 100.0,
                    "run.start_position": CROSSING, "statistics.section": [280.0, 400.0]})
    prepared = prepare(case)
    forces = prepared.initial.contact_force
    assert prepared.points.offset.size == 4  # two strips x two wires
    # symmetric about the crossing: strip 0 on wire 0 mirrors strip 1 on wire 1
    wire = prepared.points.wire
    assert forces[wire == 0].sum() == pytest.approx(forces[wire == 1].sum(), rel=1e-6)
    # and together they balance the uplift (no spring holds the WBL frame)
    assert forces.sum() == pytest.approx(55.0 + 0.0068 * case.run.speed**2, rel=1e-10)


def test_the_pantograph_passes_from_one_wire_to_the_other() -> None:
    prepared = prepare(_case())
    rec, wall = integrate(prepared)
    result = to_dataset(prepared, rec, wall)
    position = result["position"].values
    point = result["contact_point_force"].values
    before = position < 230.0
    after = position > 310.0
    assert (point[before, 1] == 0.0).all() and (point[after, 0] == 0.0).all()
    assert point[before, 0].mean() > 80.0 and point[after, 1].mean() > 80.0
    shared = (point[:, 0] > 0.0) & (point[:, 1] > 0.0)
    # both wires touch only around the crossing
    assert shared.any() and np.abs(position[shared] - CROSSING).max() < 40.0
    # no contact loss through the overlap (the idle wire's points do not count as a loss)
    assert (result["contact_force"].values > 0.0).all()
    assert result.attrs["counter_contact_loss_steps"] == 0


def test_kernel_matches_numpy_twin_through_the_overlap() -> None:
    prepared = prepare(_case(**{"run.start_position": 262.0, "run.end_position": 320.0,
                                "statistics.section": [265.0, 315.0]}))
    n_steps = 500
    rec, _ = integrate(prepared)
    twin = reference_run(prepared, n_steps)
    np.testing.assert_allclose(rec.contact_force[1:n_steps + 1], twin["contact_force"], rtol=0,
                               atol=1e-6)
    assert (rec.contact_force[1:n_steps + 1, 1] > 0.0).any()  # reached the second wire


@pytest.mark.parametrize(("changes", "field"), [
    ({"catenary.overlap.first_support": 6}, "catenary.overlap.first_support"),
    ({"catenary.overlap.first_support": 7,
      "sensors": [{"name": "a", "position": 100.0}]}, "catenary.overlap.first_support"),
    ({"catenary.contact_wire_count": 2}, "catenary.contact_wire_count"),
])
def test_bad_overlaps_name_the_field(changes: dict[str, Any], field: str) -> None:
    with pytest.raises(CaseErrors) as info:
        _case(**changes)
    assert any(e.field == field for e in info.value.errors), info.value


@pytest.mark.slow  # 3 s: the catalog overlap case's whole run
def test_the_catalog_overlap_case_transfers_the_pantograph() -> None:
    from pantocat import load_case
    from pantocat.model.case import replace

    case = replace(load_case("en50318-overlap"), **{
        "run.start_position": 540.0, "run.end_position": 800.0,
        "statistics.section": [560.0, 790.0]})
    prepared = prepare(case)
    rec, wall = integrate(prepared)
    result = to_dataset(prepared, rec, wall)
    position = result["position"].values
    point = result["contact_point_force"].values
    assert point[position < 640.0, 0].min() > 0.0 and (point[position < 640.0, 1] == 0).all()
    assert (point[position > 740.0, 0] == 0).all() and point[position > 740.0, 1].max() > 100.0


def test_sensors_must_sit_on_an_existing_wire() -> None:
    with pytest.raises(CaseErrors) as info:
        _case(sensors=[{"name": "a", "position": 400.0, "wire": "contact"},
                       {"name": "b", "position": 100.0, "wire": "contact2"}])
    fields = {e.field for e in info.value.errors}
    assert {"sensors[0].position", "sensors[1].position"} <= fields
