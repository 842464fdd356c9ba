"""A moving window for long lines (issue 18 item 2): a few spans travelling with the pantographs.

Instead of the whole line, :func:`simulate_window` integrates a window of ``W`` whole spans: the
trailing pantograph's span with ``spans_behind`` spans behind it, the leading pantograph's span
with ``spans_ahead`` spans ahead of it, and the spans between the pantographs. Each time the
leading pantograph crosses a support the window shifts by one span: the span behind leaves, a
new span enters ahead from the static solution (zero displacement from the form-found
configuration, zero velocity and acceleration: the linear model is written about the
form-found equilibrium, so the line at rest without a pantograph is ``u = 0``), and every
other DOF, the pantographs' state, the contact points and the droppers' slack set are carried
over by node position. The cost per simulated metre is then the window's, whatever the line's
length (``docs/numerics.md``, section "Moving window").

Cut ends. A window's cut end is a support of the line. There the wires' vertical DOFs are left
free (:func:`pantocat.fem.assembly.catenary_dof_map`) and each wire gets a dashpot of the
string impedance ``Z = sqrt(T ρA)`` [N·s/m] (the exact end impedance of a semi-infinite
string, which then reflects nothing). The dashpot is implicit: ``(1 + alpha) a1 Z`` is added to
the diagonal of S = p M + q K before the factorization, and the compiled loop adds the
dashpot's history term (``pantocat.dynamics._kernels._end_dashpots``). Bending, the supports and
the droppers make the real line dispersive, so some of the wave still reflects: measured by
:func:`reflection_test` on a plain wire and reported in the docs.

Window size (:func:`window_plan`). The quasi-static uplift around a pantograph spreads over about
two spans (``pantocat.dynamics.domain.MARGIN_SPANS``: an anchored end one span away moved σ by
7 %), so at least two whole spans beyond each pantograph's span, plus one because the
pantograph may be anywhere in its span: ``spans_behind = 3``; ahead one more
(``spans_ahead = 4``), because what a shift disturbs at the front end (the entering span at
rest against the moving field, the old end's dashpot gone) comes back to the pantograph at
c + v, while what the rear cut disturbs chases it at c - v. The window is refused (the full
model runs, ``domain_reason`` says why) where the damping at the filter's cut-off cannot take
that disturbance down on its way back (:func:`return_decay` below :data:`MIN_RETURN_DECAY`).

Overlaps. On a line with an overlap every window holds both tension sections' wires
(:func:`overlap_window_system`): each section of the full model
(:func:`pantocat.system.overlap.section_catenaries`, with its rise to the anchor) is cut to the
window, free with the end dashpots where the window cuts it, anchored where it ends inside the
window, and the parts merged as in the full model (section ``s`` in the columns ``4 s .. 4 s +
3``, contact wire ``s``; a section the window does not reach has no DOF there). The state is
then carried by node position and wire identity, so a section's wires entering the window (the
second section's at its anchor) come in at rest, and the pantograph passes from one contact
wire to the other inside a window as in the full model. The first window's static state may be
that of one section (a window away from the overlap), mapped onto the section's wires; the
output's spans hold the overlap whole with a span each side. The anchored wire ends in the
overlap reflect what a plain line would carry on: while those reflections can reach a
pantograph in the statistics section (:func:`overlap_reach`) the window grows to hold the
overlap whole with a span each side, and shrinks back after it.

Limits: no virtual sensors, and the statistics section at most :data:`MAX_RECORDED_SPANS` spans (support
uplift and dropper forces are recorded there only). The error against the full model does not
fall steadily with the window's size (each shift disturbs the ends; docs/numerics.md).
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics import simulate as sim  # imports this module: attributes used at run time
from pantocat.dynamics.domain import (
    MARGIN_SPANS,
    DomainReport,
    decay_rate,
    fastest_wave_speed,
    shift_result,
    trim_case,
)
from pantocat.errors import CaseError, SimulationError
from pantocat.fem.assembly import (
    CatenarySystem,
    assemble_catenary,
    wire_triplets,
)
from pantocat.fem.banded import band_from_triplets, cholesky, pad_band
from pantocat.fem.mesh import CW2_W, CW_W, MW_W, build_mesh
from pantocat.model.case import Case, dump_case, replace
from pantocat.model.catenary import Catenary, MeasuredGeometry, Wire
from pantocat.statics.equilibrium import StaticSolver, contact_wire_element
from pantocat.statics.form_finding import StaticConfiguration, form_find
from pantocat.system.build import build_system
from pantocat.system.integrators import IntegratorCoefficients
from pantocat.system.overlap import (
    SECTION_COMPONENTS,
    SectionPart,
    merge_sections,
    section_catenaries,
)
from pantocat.system.shared import SharedSystem, shared_key

DEFAULT_SPANS_AHEAD = MARGIN_SPANS + 2
"""Whole spans ahead of the leading pantograph's span: the margin, one because the pantograph
may be anywhere in its span, and one because what a shift disturbs at the front end comes back
at c + v (behind: at c - v, slower and so more damped on the way)."""

DEFAULT_SPANS_BEHIND = MARGIN_SPANS + 1
"""Whole spans behind the trailing pantograph's span."""

MAX_RECORDED_SPANS = 60
"""Spans of the statistics section at most: support uplift and dropper forces are recorded
there, one column per support and dropper (a 50 km section would not fit in memory)."""

SUB_CASE_RUN_M = 20.0
"""Run [m] of a window's sub-case that is not the first (its run is not used: only its line)."""

_KEY_SCALE = 1e6
"""Node positions are matched between windows to 1 µm."""


@dataclass(frozen=True)
class WindowPlan:
    """The moving window of a case (:func:`window_plan`).

    Attributes
    ----------
    spans_behind, spans_ahead
        Whole spans behind the trailing pantograph's span / ahead of the leading one's.
    width
        Spans of the window, ``spans_behind + between + 1 + spans_ahead``.
    first_spans
        First span of the window in each segment (0-based, increasing).
    last_spans
        One past the last span of the window in each segment (``first + width`` but where the
        window holds an overlap whole, :func:`overlap_reach`).
    step_bounds
        Time steps where the segments start and end, shape (n_segments + 1,).
    impedance_N_s_m
        End dashpots' impedances sqrt(T ρA) [N·s/m] of the contact wire and the messenger.
    """

    spans_behind: int
    spans_ahead: int
    width: int
    first_spans: tuple[int, ...]
    last_spans: tuple[int, ...]
    step_bounds: tuple[int, ...]
    impedance_N_s_m: tuple[float, float]

    @property
    def shifts(self) -> int:
        """How many times the window shifts."""
        return len(self.first_spans) - 1


def end_impedance(tension_N: float, mass_per_length_kg_m: float) -> float:
    """The impedance sqrt(T ρA) [N·s/m] of a tensioned string: the force per unit transverse
    velocity a semi-infinite string puts on its end, F = -Z v.

    Parameters
    ----------
    tension_N
        Tension T [N].
    mass_per_length_kg_m
        Mass per length ρA [kg/m].

    Returns
    -------
    float
        Z [N·s/m].
    """
    return math.sqrt(tension_N * mass_per_length_kg_m)


def window_plan(case: Case) -> WindowPlan:
    """The window's size and its shifts for ``case`` (see the module docstring).

    Parameters
    ----------
    case
        The case (its line, train, run and ``run.window``).

    Returns
    -------
    WindowPlan
        The spans, the segments and the end impedances.

    Raises
    ------
    CaseError
        When the window settings do not fit the line.
    """
    cat, run = case.catenary, case.run
    settings = run.window
    behind = DEFAULT_SPANS_BEHIND if settings is None or settings.spans_behind is None else (
        settings.spans_behind)
    ahead = DEFAULT_SPANS_AHEAD if settings is None or settings.spans_ahead is None else (
        settings.spans_ahead)
    supports = np.asarray(cat.support_positions, dtype=float)
    n_spans = supports.size - 1
    d_max = float(case.train.pantograph_distances[-1])
    between = math.ceil(d_max / float(min(cat.span_lengths)) - 1e-9)
    width = behind + between + 1 + ahead
    if width > n_spans:
        raise CaseError("run.window", f"{width} spans",
                        f"a window narrower than the line's {n_spans} spans")
    dt, v = run.time_step, run.speed
    every = run.record_every
    n_steps = run.n_steps
    x_s = run.start_position

    reach = overlap_reach(case)
    longest = float(max(cat.span_lengths))

    def spans_at(x: float) -> tuple[int, int]:
        lead = int(np.searchsorted(supports, x + 1e-9, side="right")) - 1
        lead = min(max(lead, 0), n_spans - 1)
        f = min(max(lead + 1 + ahead - width, 0), n_spans - width)
        if reach is not None and cat.overlap is not None and any(
                lo - longest - 1e-9 <= x <= hi + 1e-9 for lo, hi in reach):  # in the span
            o0, o1 = cat.overlap.first_support, cat.overlap.first_support + cat.overlap.spans
            return min(f, o0 - 1), max(f + width, o1 + 1)
        return f, f + width

    spans = [spans_at(x_s)]
    bounds = [0]
    for x_sup in supports[1:-1]:
        if x_sup <= x_s + 1e-9:
            continue
        k = round((x_sup - x_s) / (v * dt) / every) * every
        if k >= n_steps:
            break
        f = spans_at(float(x_sup))
        if f != spans[-1] and k > bounds[-1]:
            spans.append(f)
            bounds.append(k)
    bounds.append(n_steps)
    return WindowPlan(
        spans_behind=behind, spans_ahead=ahead, width=width,
        first_spans=tuple(f for f, _ in spans), last_spans=tuple(b for _, b in spans),
        step_bounds=tuple(bounds),
        impedance_N_s_m=(end_impedance(cat.contact_wire.tension,
                                       cat.contact_wire.mass_per_length),
                         end_impedance(cat.messenger_wire.tension,
                                       cat.messenger_wire.mass_per_length)))


def overlap_reach(case: Case) -> list[tuple[float, float]] | None:
    """Where the leading pantograph [m, line coordinates] must have the whole overlap (with a
    span each side) in its window: its anchored wire ends reflect what the window's cut ends let
    through, and those reflections reach a pantograph in the statistics section.

    Kinematics as in :mod:`pantocat.dynamics.domain` (c the fastest group speed at the filter's
    cut-off, v the speed, the damping memory not counted: it is long at the span-passing
    frequency). Ahead: a wave sent forward at x_e, reflected at the anchor x_a (the overlap's
    last support, the farthest) meets the leading pantograph at x_r when
    ``x_e = ((c + v) x_r - 2 v x_a) / (c - v)``; with x_r the section's start s_0, from there on
    until the pantograph passes x_a (or the trailing one leaves the section). Behind: a wave
    sent back at x_e, reflected at x_a again (the latest), meets the trailing pantograph (``d``
    behind) at x_r when ``x_e = (x_r (c - v) + 2 v x_a) / (c + v) + d``: from the emission for
    x_r = max(s_0, x_a) (not before the overlap's first support minus a span) until the trailing
    pantograph leaves the section (s_1 + d; a reflection still on its way back when the window
    let the overlap go would be lost), if an emission past that support reaches the section.

    Parameters
    ----------
    case
        The case.

    Returns
    -------
    list of (float, float) or None
        The intervals of the leading pantograph's position; None without an overlap.
    """
    cat = case.catenary
    overlap = cat.overlap
    if overlap is None:
        return None
    supports = np.asarray(cat.support_positions, dtype=float)
    f_cut = case.statistics.filter_cutoff
    c = fastest_wave_speed(cat, f_cut)
    v = case.run.speed
    d_max = float(case.train.pantograph_distances[-1])
    s0, s1 = (float(x) for x in case.statistics.section)
    x_a = float(supports[overlap.first_support + overlap.spans])
    x_lo = float(supports[overlap.first_support - 1])
    out = []
    if v < c:
        front_from = ((c + v) * s0 - 2.0 * v * x_a) / (c - v)
        front_to = min(x_a, s1 + d_max)
        if front_from <= front_to:
            out.append((front_from, front_to))
        rear_from = max(x_lo, (max(s0, x_a) * (c - v) + 2.0 * v * x_a) / (c + v) + d_max)
        last_emission = (s1 * (c - v) + 2.0 * v * x_a) / (c + v) + d_max
        if x_lo <= last_emission and rear_from <= s1 + d_max:
            out.append((rear_from, s1 + d_max))
    return out


def _report(case: Case, first: int, last: int, end_m: float) -> DomainReport:
    supports = np.asarray(case.catenary.support_positions, dtype=float)
    return DomainReport(
        first_span=first, last_span=last, spans_total=supports.size - 1, spans_before=0,
        spans_after=0, offset_m=float(supports[first]),
        length_m=float(supports[last] - supports[first]), end_position_m=end_m,
        rear_limit_m=-math.inf, front_limit_m=math.inf, wave_speed_m_s=0.0,
        speed_m_s=case.run.speed, decay_rate_1_s=0.0, memory_s=math.inf, cost_fraction=1.0,
        reason="moving window")


def sub_case(case: Case, first: int, last: int, start_m: float | None = None,
             end_m: float | None = None) -> tuple[Case, DomainReport]:
    """The case on spans ``first .. last - 1`` (positions from its first support), with the
    leading pantograph from ``start_m`` to ``end_m`` [m, line coordinates] (default: the middle
    of the spans, over 1 m), no sensors and the statistics over the run.

    Parameters
    ----------
    case
        The full case.
    first, last
        Kept spans (0-based, ``repeat`` expanded).
    start_m, end_m
        The leading pantograph's start and end [m] in the full line's coordinates.

    Returns
    -------
    tuple of Case and DomainReport
        The sub-case (:func:`pantocat.dynamics.domain.trim_case`) and the report that shifts its
        results back.
    """
    supports = np.asarray(case.catenary.support_positions, dtype=float)
    d_max = float(case.train.pantograph_distances[-1])
    if start_m is None or end_m is None:
        start_m = float(supports[first] + d_max + 1.0)
        end_m = start_m + SUB_CASE_RUN_M + d_max
    section = [start_m, min(start_m + SUB_CASE_RUN_M, end_m - d_max)]
    moved = replace(case, {"run.start_position": start_m, "run.end_position": end_m,
                           "statistics.section": section, "sensors": [],
                           "run.domain": None, "run.window": None})
    report = _report(case, first, last, end_m)
    return trim_case(moved, report), report


@dataclass
class _Window:
    """One window's system, operators and the maps of its nodes and cut ends."""

    first: int
    offset_m: float
    shared: SharedSystem
    operator: kernels.LinearOperator
    droppers: kernels.DropperOps
    line: kernels.ContactLine  # start_position set per segment
    node_key: NDArray[np.int64]  # global node position [µm] of each node
    dropper_key: NDArray[np.int64]  # global position [µm] * 4 + wire of each dropper
    support_key: NDArray[np.int64]  # global support position [µm]
    component: NDArray[np.int64]  # the line's component of each dof_of column (wire identity)
    point_index: NDArray[np.int64] | None = None  # each contact point's index in the case's

    @property
    def system(self) -> Any:
        return self.shared.system


def _end_dofs(system: Any, free_ends: tuple[bool, bool], impedance: tuple[float, float],
              n_contact_wires: int) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    dofs: list[int] = []
    values: list[float] = []
    n_nodes = system.mesh.n_nodes
    comps = [(CW_W, impedance[0]), (MW_W, impedance[1])]
    if system.dof_of.shape[1] == 2 * SECTION_COMPONENTS:  # an overlap window: both sections
        comps += [(SECTION_COMPONENTS + CW_W, impedance[0]),
                  (SECTION_COMPONENTS + MW_W, impedance[1])]
    elif n_contact_wires > 1:
        comps.append((CW2_W, impedance[0]))
    for node, free in zip((0, n_nodes - 1), free_ends, strict=True):
        if not free:
            continue
        for comp, z in comps:
            dof = int(system.dof_of[node, comp])
            if dof >= 0:
                dofs.append(dof)
                values.append(z)
    return np.array(dofs, dtype=np.int64), np.array(values, dtype=float)


def window_shared(wcase: Case, free_ends: tuple[bool, bool], impedance: tuple[float, float],
                  built: tuple[CatenarySystem, StaticConfiguration] | None = None,
                  key: str | None = None
                  ) -> tuple[SharedSystem, NDArray[np.int64], NDArray[np.float64]]:
    """The shared system of a window: ends in ``free_ends`` free, with implicit dashpots of
    ``impedance`` (contact wire, messenger) [N·s/m] on the wires' end displacements.

    Parameters
    ----------
    wcase
        The window's case (:func:`sub_case`).
    free_ends
        Whether the first / last support is a cut end.
    impedance
        The dashpots' Z [N·s/m] of the contact wire(s) and the messenger.
    built
        The window's system and configuration where already built (an overlap window,
        :func:`overlap_window_system`); default: :func:`pantocat.system.build.build_system`.
    key
        The shared key (default: :func:`pantocat.system.shared.shared_key` of ``wcase``).

    Returns
    -------
    shared : SharedSystem
        Matrices, the factor of S + (1 + alpha) a1 Z at the dashpots and the static solver.
    end_dof, end_impedance : numpy.ndarray
        The dashpots' DOFs and Z [N·s/m].
    """
    system, configuration = build_system(wcase, None, free_ends) if built is None else built
    coefficients = IntegratorCoefficients.from_run(wcase.run)
    p, q = coefficients.effective_scalars(system.damping_alpha, system.damping_beta)
    s_lower = p * system.mass + q * system.stiffness
    dofs, z = _end_dofs(system, free_ends, impedance, wcase.catenary.contact_wire_count)
    s_lower[0, dofs] += (1.0 + coefficients.alpha) * coefficients.a1 * z
    solver = StaticSolver(system)
    shared = SharedSystem(shared_key(wcase) if key is None else key, system, configuration,
                          coefficients, s_lower, cholesky(s_lower), solver)
    return shared, dofs, z


def _section_part(section: Catenary, lo: int, a: int, b: int) -> Catenary:
    """Spans ``a .. b - 1`` (line indices) of a tension section starting at line span ``lo``
    (:func:`pantocat.system.overlap.section_catenaries`), its measured geometry (the design
    heights with the rise to the anchor) cut to them and shifted to the part's first support."""
    x = np.concatenate(([0.0], np.cumsum([s.length for s in section.spans])))
    x0, x1 = float(x[a - lo]), float(x[b - lo])
    geometry = section.measured_geometry
    assert geometry is not None
    pos, height = np.asarray(geometry.position), np.asarray(geometry.height)
    inside = (pos > x0 + 1e-9) & (pos < x1 - 1e-9)
    new_pos = np.concatenate(([x0], pos[inside], [x1]))
    cut = MeasuredGeometry(position=tuple(new_pos - x0),
                           height=tuple(np.interp(new_pos, pos, height)), source=geometry.source)
    return section.model_copy(update={"spans": section.spans[a - lo:b - lo],
                                      "measured_geometry": cut})


def overlap_window_system(case: Case, first: int, last: int, free_ends: tuple[bool, bool]
                          ) -> tuple[CatenarySystem, StaticConfiguration]:
    """The system of a window on spans ``first .. last - 1`` of a line with an overlap.

    Each tension section (:func:`pantocat.system.overlap.section_catenaries`, the full model's
    own) is cut to the window; a part is form-found and assembled as a simple catenary, its
    ends free where the window cuts the section (a cut end of the window) and anchored where
    the section ends inside the window (its anchor), and the parts are merged as
    :func:`pantocat.system.overlap.build_overlap_system` merges the whole sections. The wire
    identity is kept whatever the window sees: the columns ``4 s .. 4 s + 3`` of ``dof_of``, the
    contact wire ``s`` and the droppers' ``wire = s`` are section ``s``'s (0 the first), a
    section absent from the window has no DOF there (its wire's height ``ABSENT_HEIGHT``).

    Parameters
    ----------
    case
        The full case (with ``catenary.overlap``).
    first, last
        The window's spans (0-based, ``repeat`` expanded).
    free_ends
        Whether the window's first / last support is a cut end.

    Returns
    -------
    tuple of CatenarySystem and StaticConfiguration
        The merged system (two contact wires) and its static configuration.
    """
    cat = case.catenary
    overlap = cat.overlap
    assert overlap is not None
    sections, (_, j) = section_catenaries(cat)
    n_spans = len(cat.support_positions) - 1
    ranges = ((0, overlap.first_support + overlap.spans), (j, n_spans))
    spans = tuple(span.model_copy(update={"repeat": 1}) for span in cat.expanded_spans)
    plain = cat.model_copy(update={"overlap": None, "spans": spans[first:last],
                                   "measured_geometry": None})
    mesh = build_mesh(plain, case.run.element_length)
    parts: list[SectionPart | None] = []
    for section, (lo, hi) in zip(sections, ranges, strict=True):
        a, b = max(first, lo), min(last, hi)
        if a >= b:
            parts.append(None)
            continue
        part = _section_part(section, lo, a, b)
        part_mesh = build_mesh(part, case.run.element_length)
        node0 = int(mesh.support_nodes[a - first])
        if not np.allclose(part_mesh.node_x + mesh.node_x[node0],
                           mesh.node_x[node0:node0 + part_mesh.n_nodes], rtol=0, atol=1e-9):
            raise AssertionError("the sections' meshes do not match the window's")
        configuration = form_find(part, part_mesh)
        system = assemble_catenary(part, part_mesh, configuration, None,
                                   (a > lo and free_ends[0], b < hi and free_ends[1]))
        parts.append(SectionPart(part_mesh, configuration, system, node0))
    # the running wire at each support as in the full model, the other where the window does
    # not hold it
    return merge_sections(cat, mesh, parts, first, fill_absent_support=True)


class _Builder:
    """Builds (and reuses) the windows of one pass: a window with the same spans and cut ends
    as one already built reuses its factor and operators (a line without measured geometry),
    so that a shift costs a copy of the state, not a sub-case and a factorization."""

    def __init__(self, case: Case, plan: WindowPlan) -> None:
        self.case = case
        self.plan = plan
        self.supports = np.asarray(case.catenary.support_positions, dtype=float)
        self.n_spans = self.supports.size - 1
        self.systems: dict[str, tuple[SharedSystem, NDArray[np.int64], NDArray[np.float64]]] = {}
        self.windows: dict[tuple[Any, ...], tuple[SharedSystem, kernels.LinearOperator,
                                                 kernels.DropperOps, kernels.ContactLine]] = {}
        cat = case.catenary
        self.span_keys: list[str] | None = None
        if cat.measured_geometry is None:
            self.span_keys = [span.model_dump_json() for span in cat.expanded_spans]

    def build(self, first: int, wcase: Case | None = None, last: int | None = None,
              plain: bool = False) -> _Window:
        """The window on spans ``first .. last - 1`` (default: the plan's width); ``wcase``
        its sub-case where it is the first; on a line with an overlap every window is an
        overlap window (:func:`overlap_window_system`, both sections' wires, so that the contact
        points stay the case's) unless ``plain`` (a first window away from the overlap, whose
        static state :func:`shift_state` maps by wire identity)."""
        last = first + self.plan.width if last is None else last
        free_ends = (first > 0, last < self.n_spans)
        overlap = self.case.catenary.overlap
        section = 0
        if overlap is not None and plain:
            section = 0 if last <= overlap.first_support else 1
        fast: tuple[Any, ...] | None = None if self.span_keys is None or wcase is not None else (
            tuple(self.span_keys[first:last]), free_ends)
        if fast is not None and overlap is not None:  # reused only away from the overlap
            o0, o1 = overlap.first_support, overlap.first_support + overlap.spans
            fast = None if plain or (first < o1 and last > o0) else (*fast, last <= o0)
        if fast is None or fast not in self.windows:
            if overlap is not None and not plain:
                key = f"overlap window {first}-{last} {free_ends}"
                if key not in self.systems:
                    parts = overlap_window_system(self.case, first, last, free_ends)
                    base = self.case if wcase is None else wcase
                    self.systems[key] = window_shared(
                        base, free_ends, self.plan.impedance_N_s_m, parts,
                        None if wcase is None else shared_key(wcase))
            else:
                if wcase is None:
                    wcase, _ = sub_case(self.case if overlap is None else replace(
                        self.case, {"catenary.overlap": None}), first, last)
                key = shared_key(wcase) + repr(free_ends)
                if key not in self.systems:
                    self.systems[key] = window_shared(wcase, free_ends,
                                                      self.plan.impedance_N_s_m)
            built = self._operators(*self.systems[key])
            if fast is not None:
                self.windows[fast] = built
        else:
            built = self.windows[fast]
        shared, operator, droppers, line = built
        system = shared.system
        offset = float(self.supports[first])
        node_key = np.rint((system.mesh.node_x + offset) * _KEY_SCALE).astype(np.int64)
        drop = system.droppers
        dropper_key = node_key[drop.node] * 4 + drop.wire + section
        support_key = np.rint((system.mesh.support_x + offset) * _KEY_SCALE).astype(np.int64)
        component = np.arange(system.dof_of.shape[1], dtype=np.int64) + (
            section * SECTION_COMPONENTS)
        point_index = None
        if overlap is not None and plain:  # its points: (pantograph, strip), one wire
            n_plain = len(self.case.train.pantograph_distances) * (
                len(self.case.pantograph.head.strip_offsets())
                if self.case.pantograph.head is not None else 1)
            point_index = 2 * np.arange(n_plain, dtype=np.int64) + section
        return _Window(first, offset, shared, operator, droppers, line, node_key, dropper_key,
                       support_key, component, point_index)

    def _operators(self, shared: SharedSystem, dofs: NDArray[np.int64], z: NDArray[np.float64]
                   ) -> tuple[SharedSystem, kernels.LinearOperator, kernels.DropperOps,
                              kernels.ContactLine]:
        operator, droppers = sim.time_loop_operators(shared)
        starts, ptr, values = kernels.dropper_columns(
            operator, dofs, np.full(dofs.size, -1, np.int64), sim.COLUMN_TOLERANCE)
        system = shared.system
        run = self.case.run
        line = kernels.ContactLine(
            node_x=system.mesh.node_x.copy(),
            cw_dof=np.ascontiguousarray(system.contact_wire_dof),
            cw_static=np.ascontiguousarray(system.contact_wire_static),
            reference_height=float(system.reference_height), speed=float(run.speed),
            start_position=0.0, contact_stiffness=float(run.contact_stiffness),
            moving_force=0.0, column_tolerance=sim.COLUMN_TOLERANCE, moving_load=False,
            end_dof=dofs, end_impedance=z, end_col_start=starts, end_col_ptr=ptr,
            end_col_val=values)
        return shared, operator, droppers, line


def _match(keys_to: NDArray[np.int64], keys_from: NDArray[np.int64]
           ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Indices (into keys_to, into keys_from) of the keys present in both."""
    order = np.argsort(keys_from, kind="stable")
    pos = np.searchsorted(keys_from[order], keys_to)
    pos = np.minimum(pos, keys_from.size - 1)
    found = keys_from[order][pos] == keys_to
    return np.flatnonzero(found), order[pos[found]]


def shift_state(state: kernels.State, old: _Window, new: _Window, x_ref_m: float,
                points: kernels.ContactPoints) -> kernels.State:
    """The state of window ``old`` moved onto window ``new`` (see the module docstring): DOFs
    copied by node position and component, new nodes at rest in the static configuration, the
    pantographs, contact forces and dropper slack set carried over; ``x_ref_m`` is the leading
    pantograph's position [m, line coordinates]. DOFs are matched by node position and wire
    identity (the line's component of each window column: a section's wires keep theirs
    between a one-section window and an overlap window), contact points by their index in the
    case's (a one-section first window's points are those of its wire)."""
    n = new.system.n_dofs
    u, v, a = np.zeros(n), np.zeros(n), np.zeros(n)
    i_new, i_old = _match(new.node_key, old.node_key)
    c_new, c_old = _match(new.component, old.component)
    d_new = new.system.dof_of[i_new][:, c_new].ravel()
    d_old = old.system.dof_of[i_old][:, c_old].ravel()
    both = (d_new >= 0) & (d_old >= 0)
    u[d_new[both]] = state.u[d_old[both]]
    v[d_new[both]] = state.v[d_old[both]]
    a[d_new[both]] = state.a[d_old[both]]
    n_d = new.droppers.mw_dof.size
    slack_force, slack = np.zeros(n_d), np.zeros(n_d, dtype=np.int8)
    j_new, j_old = _match(new.dropper_key, old.dropper_key)
    slack_force[j_new] = state.slack_force[j_old]
    slack[j_new] = state.slack[j_old]
    positions = x_ref_m - new.offset_m + points.offset
    mesh = new.system.mesh
    contact_force, contact_active = state.contact_force.copy(), state.contact_active.copy()
    if old.point_index is not None:
        contact_force = np.zeros(points.offset.size)
        contact_active = np.zeros(points.offset.size, dtype=np.int64)
        contact_force[old.point_index] = state.contact_force
        contact_active[old.point_index] = state.contact_active
    return kernels.State(
        u=u, v=v, a=a, up=state.up.copy(), vp=state.vp.copy(), ap=state.ap.copy(),
        slack_force=slack_force, slack=slack, scalars=np.zeros(1),
        contact_force=contact_force, contact_active=contact_active,
        contact_element=np.array([mesh.element_at(float(x)) for x in positions],
                                 dtype=np.int64),
        prev_shape=np.array([contact_wire_element(new.system, float(x), int(w))[1]
                             for x, w in zip(positions, points.wire, strict=True)]))


MIN_RETURN_DECAY = 0.3
"""Least σ(f_cut) τ_back of an accepted window: what a shift disturbs at the front end must
decay by this many e-folds at the filter's cut-off before it is back at the pantograph
(default window, :func:`return_decay`: EN 50318 0.92 and benchmark-55m 0.80 meet 1 %;
Fokstua, β = 6.13e-6 s, 0.09 misses it by 3-13 %, docs/numerics.md)."""


def return_decay(case: Case, plan: WindowPlan) -> float:
    """σ(f_cut) τ_back [-]: the decay at the filter cut-off f_cut (Rayleigh, α/2 + β ω²/2) over
    the time ``spans_ahead L / (c + v)`` a disturbance of the front end needs to come back to
    the leading pantograph (c the fastest group speed, as in :mod:`pantocat.dynamics.domain`).

    Parameters
    ----------
    case
        The case.
    plan
        Its window (:func:`window_plan`).

    Returns
    -------
    float
        The number of e-folds [-].
    """
    cat = case.catenary
    f_cut = case.statistics.filter_cutoff
    c = fastest_wave_speed(cat, f_cut)
    back = plan.spans_ahead * float(max(cat.span_lengths)) / (c + case.run.speed)
    return decay_rate(cat.damping.alpha, cat.damping.beta, f_cut) * back


def refuse_reason(case: Case, plan: WindowPlan) -> str | None:
    """Why the window would not meet the full model to 1 % on ``case`` (None: it runs).

    Parameters
    ----------
    case
        The case.
    plan
        Its window (:func:`window_plan`).

    Returns
    -------
    str or None
        The reason (too little damping, :func:`return_decay` below
        :data:`MIN_RETURN_DECAY`), or None.
    """
    most = max(b - a for a, b in zip(plan.first_spans, plan.last_spans, strict=True))
    if most > MAX_RECORDED_SPANS:
        return (f"the moving window would hold {most} spans to keep the overlap's reflections "
                f"(statistics far from the overlap; at most {MAX_RECORDED_SPANS}); the full line "
                "was simulated")
    decay = return_decay(case, plan)
    if decay < MIN_RETURN_DECAY:
        return (f"too little damping for the moving window: a shift's disturbance decays by "
                f"{decay:.2f} e-folds at {case.statistics.filter_cutoff:g} Hz before it is "
                f"back at the pantograph (at least {MIN_RETURN_DECAY:g}); the full line was "
                "simulated")
    return None


def simulate_window(case: Case, progress: Callable[[int, int], None] | None = None
                    ) -> xr.Dataset:
    """Simulate ``case`` in a moving window (module docstring) and return the result in the
    line's coordinates, with the layout of :func:`pantocat.dynamics.simulate.to_dataset`.

    Parameters
    ----------
    case
        The case (``run.domain = "window"``; ``run.window`` sets the spans, SI units).
    progress
        Called as ``progress(done_steps, total_steps)`` after every segment.

    Returns
    -------
    xarray.Dataset
        The signals of :func:`pantocat.dynamics.simulate.to_dataset`; supports, droppers and
        nodes are those of the spans touching the statistics section (support uplift and
        dropper forces recorded while they are in the window, 0 before they enter and after they
        leave). Attributes ``domain = "window"``, ``window_spans``, ``window_spans_most`` (the
        most spans a window held: more than ``window_spans`` where it held an overlap whole),
        ``window_spans_behind``,
        ``window_spans_ahead``, ``window_shifts``, ``window_systems`` (distinct factorized
        windows), ``window_end_impedance_N_s_m`` (contact wire, messenger) and ``case_toml`` (the
        case as given). Where the window is refused (too little damping), the full model's
        result with ``domain = "full"`` and ``domain_reason``.

    Raises
    ------
    CaseError
        When the window does not fit the line, with virtual sensors, or with a statistics
        section longer than :data:`MAX_RECORDED_SPANS` spans.
    SimulationError
        When the solution diverges.
    """
    if case.sensors:
        raise CaseError("sensors", f"{len(case.sensors)} sensors",
                        "none with run.domain = 'window' (use 'full' or 'trimmed')")
    plan = window_plan(case)
    from_full = refuse_reason(case, plan)
    if from_full is not None:
        prepared = sim.prepare(case)
        ds = sim.to_dataset(prepared, *sim.integrate(prepared, progress))
        ds.attrs.update({"domain": "full", "domain_reason": from_full,
                         "case_toml": dump_case(case)})
        return ds
    run = case.run
    supports = np.asarray(case.catenary.support_positions, dtype=float)
    n_spans = supports.size - 1
    lo, hi = case.statistics.section
    r0 = int(np.clip(np.searchsorted(supports, lo, side="right") - 1, 0, n_spans - 1))
    r1 = int(np.clip(np.searchsorted(supports, hi, side="left"), r0 + 1, n_spans))
    d_max = float(case.train.pantograph_distances[-1])
    while supports[r1] - supports[r0] < 2.0 * d_max + 2.0 * SUB_CASE_RUN_M and (
            r0 > 0 or r1 < n_spans):  # room for the sub-case's own run (only its line is used)
        r0, r1 = max(r0 - 1, 0), min(r1 + 1, n_spans)
    overlap = case.catenary.overlap
    if overlap is not None:  # the recorded spans hold the overlap whole, with a span each side
        o0, o1 = overlap.first_support - 1, overlap.first_support + overlap.spans + 1
        r0, r1 = min(r0, o0), max(r1, o1)
    if r1 - r0 > MAX_RECORDED_SPANS:
        raise CaseError("statistics.section", f"{r1 - r0} spans",
                        f"at most {MAX_RECORDED_SPANS} spans with run.domain = 'window'")
    dt, v, x_s = run.time_step, run.speed, run.start_position
    bounds = plan.step_bounds
    builder = _Builder(case, plan)

    # the first window: its static equilibrium with the pantographs is the initial state
    # (on more spans ahead where the sub-case's run needs them: the trailing pantograph must
    # pass its section; the extra spans are dropped by the first shift_state)
    f0, l0 = plan.first_spans[0], plan.last_spans[0]
    x1 = max(x_s + v * bounds[1] * dt, x_s + d_max + SUB_CASE_RUN_M)
    last0 = l0
    while supports[last0] < x1 + 1.0 and last0 < n_spans:
        last0 += 1
    first0, plain = f0, False
    if overlap is not None:
        o0, o1 = overlap.first_support, overlap.first_support + overlap.spans
        if f0 < o1 and last0 > o0:  # the first window's sub-case holds the overlap whole
            first0, last0 = min(f0, o0 - 1), max(last0, o1 + 1)
        else:  # a one-section first window: its static state is mapped by wire identity
            plain = True
    base = replace(case, {"catenary.overlap": None}) if plain else case
    case0, _ = sub_case(base, first0, last0, x_s, min(x1, float(supports[last0]) - 1.0))
    window0 = builder.build(first0, case0, last0, plain=plain)
    prepared0 = sim.prepare(case0, shared=window0.shared)
    points, strip = sim.contact_points(case, run.n_steps)
    state = sim._initial_state(prepared0)
    panto = prepared0.pantograph
    window = window0
    if last0 != l0 or first0 != f0 or overlap is not None:
        window = builder.build(f0, last=l0)
        state = shift_state(state, window0, window, x_s, points)

    # the output: the spans touching the statistics section
    ref_case, ref_report = sub_case(case, r0, r1)
    ref_system, ref_configuration = build_system(ref_case)
    ref_offset = ref_report.offset_m
    every = run.record_every
    n_rec = run.n_steps // every + 1
    n_p = panto.mass.shape[0]
    n_c = points.offset.size
    ref_support_key = np.rint((ref_system.mesh.support_x + ref_offset) * _KEY_SCALE
                              ).astype(np.int64)
    ref_nodes = np.rint((ref_system.mesh.node_x + ref_offset) * _KEY_SCALE).astype(np.int64)
    ref_dropper_key = ref_nodes[ref_system.droppers.node] * 4 + ref_system.droppers.wire
    out = {
        "time": np.zeros(n_rec), "position": np.zeros(n_rec),
        "contact_force": np.zeros((n_rec, n_c)), "contact_height": np.zeros((n_rec, n_c)),
        "pantograph_displacement": np.zeros((n_rec, n_p)),
        "pantograph_acceleration": np.zeros((n_rec, n_p)),
        "pantograph_velocity": np.zeros((n_rec, n_p)),
        "support_uplift": np.zeros((n_rec, ref_support_key.size)),
        "dropper_force": np.zeros((n_rec, ref_dropper_key.size)),
    }
    counters = np.zeros(len(kernels.COUNTER_NAMES), dtype=np.int64)
    wall = 0.0
    varying = points.weights.shape[0] > 1
    for j, first in enumerate(plan.first_spans):
        k0, k1 = bounds[j], bounds[j + 1]
        x0 = x_s + v * k0 * dt
        if j > 0:
            new = builder.build(first, last=plan.last_spans[j])
            state = shift_state(state, window, new, x0, points)
            window = new
        line = window.line._replace(start_position=x0 - window.offset_m)
        seg_points = points._replace(weights=np.ascontiguousarray(points.weights[k0:k1 + 1])
                                     ) if varying else points
        seg = dataclasses.replace(prepared0, system=window.system, n_steps=k1 - k0,
                                  points=seg_points, droppers=window.droppers, line=line,
                                  operator=window.operator)
        rec = sim._recorder(seg)
        work = sim._workspace(seg)
        state.scalars[0] = 0.0
        kernels.record_sample(rec, line, seg_points, window.droppers, state, 0)
        if j == 0:  # compile (or load) the loop outside the timing
            kernels.run_steps(window.operator, line, seg_points, window.droppers, panto, state,
                              work, rec, 0, 0)
        start = _time.perf_counter()
        kernels.run_steps(window.operator, line, seg_points, window.droppers, panto, state,
                          work, rec, 0, k1 - k0)
        wall += _time.perf_counter() - start
        if not (np.isfinite(state.contact_force).all() and np.isfinite(state.u).all()):
            raise SimulationError(f"the solution diverged before t = {k1 * dt:.3f} s "
                                  "(non-finite displacements) in the moving window")
        _merge(out, rec, k0 // every, 0 if j == 0 else 1, k0 * dt,
               window.offset_m - ref_offset, window, ref_support_key, ref_dropper_key)
        _add_counters(counters, rec.counters)
        if progress is not None:
            progress(k1, run.n_steps)

    rec_all = _global_recorder(out, counters)
    ref_prepared = dataclasses.replace(
        prepared0, case=ref_case, system=ref_system, configuration=ref_configuration,
        points=points, contact_strip=strip, n_steps=run.n_steps)
    ds = shift_result(sim.to_dataset(ref_prepared, rec_all, wall), ref_report)
    for name in [a for a in ds.attrs if a.startswith("domain_")]:
        del ds.attrs[name]
    ds.attrs.update({
        "domain": "window", "case_toml": dump_case(case), "window_spans": plan.width,
        "window_spans_most": max(b - a for a, b in zip(plan.first_spans, plan.last_spans,
                                                       strict=True)),
        "window_spans_behind": plan.spans_behind, "window_spans_ahead": plan.spans_ahead,
        "window_shifts": plan.shifts, "window_systems": len(builder.systems),
        "window_end_impedance_N_s_m": np.asarray(plan.impedance_N_s_m, dtype=float),
        "n_dofs": int(window.system.n_dofs),
    })
    return ds


def _merge(out: dict[str, NDArray[np.float64]], rec: kernels.Recorder, row0: int, skip: int,
           t0: float, dx: float, window: _Window, support_key: NDArray[np.int64],
           dropper_key: NDArray[np.int64]) -> None:
    """Copy a segment's recorded rows (from ``skip``) into the whole pass's arrays."""
    rows = slice(row0 + skip, row0 + rec.time.size)
    out["time"][rows] = rec.time[skip:] + t0
    out["position"][rows] = rec.position[skip:] + dx
    for name in ("contact_force", "contact_height", "pantograph_displacement",
                 "pantograph_acceleration", "pantograph_velocity"):
        out[name][rows] = getattr(rec, name)[skip:]
    i_ref, i_win = _match(support_key, window.support_key)
    out["support_uplift"][rows, i_ref] = rec.support_uplift[skip:, i_win]
    j_ref, j_win = _match(dropper_key, window.dropper_key)
    out["dropper_force"][rows, j_ref] = rec.dropper_force[skip:, j_win]


def _add_counters(total: NDArray[np.int64], seg: NDArray[np.int64]) -> None:
    for i in range(total.size):
        total[i] = max(total[i], seg[i]) if i == kernels.C_MAX_ITER else total[i] + seg[i]


def _global_recorder(out: dict[str, NDArray[np.float64]], counters: NDArray[np.int64]
                     ) -> kernels.Recorder:
    n_rec = out["time"].size
    return kernels.Recorder(
        record_every=np.ones(1, dtype=np.int64), support_dof=np.zeros(0, dtype=np.int64),
        time=out["time"], position=out["position"], contact_force=out["contact_force"],
        contact_height=out["contact_height"],
        pantograph_displacement=out["pantograph_displacement"],
        pantograph_acceleration=out["pantograph_acceleration"],
        pantograph_velocity=out["pantograph_velocity"], support_uplift=out["support_uplift"],
        dropper_force=out["dropper_force"], counters=counters,
        sensor_dofs=np.zeros((0, 4), dtype=np.int64), sensor_shape=np.zeros((0, 4)),
        sensor_displacement=np.zeros((n_rec, 0)), sensor_acceleration=np.zeros((n_rec, 0)))



def reflection_test(wire: Wire | None = None, length_m: float = 120.0,
                    element_m: float = 0.25, pulse_width_m: float = 2.0,
                    time_step_s: float = 5e-4, end: str = "dashpot") -> dict[str, float]:
    """Energy a plain wire's end sends back: a pulse test through the compiled time loop.

    A tensioned wire of ``length_m`` (no supports, no damping; its left end anchored) carries
    a Gaussian pulse of standard deviation ``pulse_width_m`` in its middle, travelling right at
    c = sqrt(T / ρA) (u = g(x), v = -c g'(x), theta = g'). The right end is a cut end with the
    dashpot sqrt(T ρA) (``end = "dashpot"``, as in a moving window) or anchored (``"fixed"``).
    After the time the pulse needs to reach the end and come back to the middle, the energy
    left in the wire over the initial energy is the reflected energy ratio R_E (the pulse has
    either left through the dashpot or been reflected); the amplitude reflection coefficient
    is sqrt(R_E). Newmark (beta = 1/4, gamma = 1/2) with ``time_step_s``.

    Parameters
    ----------
    wire
        The wire (default: the EN 50318 contact wire, T = 20 kN, ρA = 1.35 kg/m, EI = 195 N·m²).
    length_m
        Wire length [m].
    element_m
        Element length [m].
    pulse_width_m
        Standard deviation of the Gaussian pulse [m] (its spectrum reaches about
        c / (2π width) Hz at one standard deviation).
    time_step_s
        Time step [s].
    end
        ``"dashpot"`` or ``"fixed"``.

    Returns
    -------
    dict
        ``energy_ratio`` R_E [-], ``reflection`` sqrt(R_E) [-], ``impedance_N_s_m`` Z,
        ``wave_speed_m_s`` c, ``frequency_hz`` c / (2π width).
    """
    if end not in ("dashpot", "fixed"):
        raise ValueError(f"end must be 'dashpot' or 'fixed', got {end!r}")
    if wire is None:
        wire = Wire(tension=20000.0, mass_per_length=1.35, bending_stiffness=195.0)
    n_el = round(length_m / element_m)
    node_x = np.linspace(0.0, length_m, n_el + 1)
    n_nodes = node_x.size
    full = np.arange(2 * n_nodes)
    keep = np.ones(2 * n_nodes, dtype=bool)
    keep[0] = False  # the left end anchored
    if end == "fixed":
        keep[2 * (n_nodes - 1)] = False
    free = np.full(2 * n_nodes, -1, dtype=np.int64)
    free[keep] = np.arange(int(keep.sum()))
    rows, cols, k_vals, m_vals = wire_triplets(node_x, wire, full[0::2], full[1::2])
    mask = keep[rows] & keep[cols]
    n = int(keep.sum())
    stiffness = band_from_triplets(free[rows[mask]], free[cols[mask]], k_vals[mask], n)
    mass = band_from_triplets(free[rows[mask]], free[cols[mask]], m_vals[mask], n)
    kd = max(stiffness.shape[0], mass.shape[0]) - 1
    stiffness, mass = pad_band(stiffness, kd), pad_band(mass, kd)
    co = IntegratorCoefficients(dt=time_step_s, alpha=0.0, beta=0.25, gamma=0.5)
    p, q = co.effective_scalars(0.0, 0.0)
    s_lower = p * mass + q * stiffness
    z = end_impedance(wire.tension, wire.mass_per_length)
    dofs = np.array([free[2 * (n_nodes - 1)]] if end == "dashpot" else [], dtype=np.int64)
    s_lower[0, dofs] += (1.0 + co.alpha) * co.a1 * z
    coef = np.array([co.a0, co.a1, co.a2, co.a3, co.a4, co.a5, co.alpha, 0.0, 0.0, p, q, co.dt,
                     co.gamma])
    op = kernels.linear_operator(cholesky(s_lower), mass, coef)
    starts, ptr, values = kernels.dropper_columns(op, dofs, np.full(dofs.size, -1, np.int64),
                                                  sim.COLUMN_TOLERANCE)
    cw_dof = np.stack([free[0::2], free[1::2]], axis=1)[None].astype(np.int64)
    line = kernels.ContactLine(
        node_x=node_x, cw_dof=np.ascontiguousarray(cw_dof), cw_static=np.zeros((1, n_nodes, 2)),
        reference_height=0.0, speed=0.0, start_position=0.5 * length_m, contact_stiffness=1.0,
        moving_force=0.0, column_tolerance=sim.COLUMN_TOLERANCE, moving_load=True,
        end_dof=dofs, end_impedance=np.full(dofs.size, z), end_col_start=starts,
        end_col_ptr=ptr, end_col_val=values)
    points = kernels.ContactPoints(offset=np.zeros(1), wire=np.zeros(1, dtype=np.int64),
                                   pantograph=np.zeros(1, dtype=np.int64),
                                   dofs=np.full((1, 1), -1, np.int64), weights=np.zeros((1, 1, 1)))
    empty_i, empty_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    droppers = kernels.DropperOps(
        mw_dof=empty_i, cw_dof=empty_i, stiffness=empty_f, preload=empty_f, col_start=empty_i,
        col_ptr=np.zeros(1, dtype=np.int64), col_val=empty_f, compression_ratio=1.0,
        slack_modelled=False, rayleigh_beta=0.0)
    one = np.ones((1, 1))
    panto = kernels.PantographOps(one, np.zeros((1, 1)), one, one / (co.a0 + 1.0),
                                  np.zeros((1, 1)))
    c = wire.wave_speed
    x0, sd = 0.5 * length_m, pulse_width_m
    g = np.exp(-0.5 * ((node_x - x0) / sd) ** 2)
    dg = -(node_x - x0) / sd**2 * g
    u_full = np.zeros(2 * n_nodes)
    v_full = np.zeros(2 * n_nodes)
    u_full[0::2], u_full[1::2] = g, dg
    v_full[0::2] = -c * dg
    v_full[1::2] = -c * (-(1.0 / sd**2) * g - (node_x - x0) / sd**2 * dg)
    u, v = u_full[keep].copy(), v_full[keep].copy()
    mass_full = _dense(mass)
    k_full = _dense(stiffness)
    # the wire's acceleration of the initial state
    a = np.asarray(np.linalg.solve(mass_full, -k_full @ u), dtype=np.float64)
    n_steps = round((length_m / c) / time_step_s)  # to the end and back to the middle
    state = kernels.State(
        u=u, v=v, a=a, up=np.zeros(1), vp=np.zeros(1), ap=np.zeros(1), slack_force=empty_f.copy(),
        slack=np.zeros(0, dtype=np.int8), scalars=np.zeros(1), contact_force=np.zeros(1),
        contact_active=np.zeros(1, dtype=np.int64),
        contact_element=np.array([n_el // 2], dtype=np.int64), prev_shape=np.zeros((1, 4)))
    work = kernels.Workspace(
        rhs=np.zeros(n), source=np.zeros(n), node_cols=np.zeros((2, 2, n)),
        node_win=np.zeros((2, 2, 2), dtype=np.int64), node_of_slot=np.full(2, -1, np.int64),
        t_corr=empty_f.copy(), g_wc=np.zeros((0, 1)), active=empty_i.copy(),
        small_a=np.zeros((1, 1)), small_b=np.zeros(1), rhs_p=np.zeros(1), up_free=np.zeros(1))
    rec = kernels.Recorder(
        record_every=np.array([n_steps], dtype=np.int64), support_dof=empty_i.copy(),
        time=np.zeros(2), position=np.zeros(2), contact_force=np.zeros((2, 1)),
        contact_height=np.zeros((2, 1)), pantograph_displacement=np.zeros((2, 1)),
        pantograph_acceleration=np.zeros((2, 1)), pantograph_velocity=np.zeros((2, 1)),
        support_uplift=np.zeros((2, 0)), dropper_force=np.zeros((2, 0)),
        counters=np.zeros(len(kernels.COUNTER_NAMES), dtype=np.int64),
        sensor_dofs=np.zeros((0, 4), dtype=np.int64), sensor_shape=np.zeros((0, 4)),
        sensor_displacement=np.zeros((2, 0)), sensor_acceleration=np.zeros((2, 0)))

    def energy() -> float:
        return float(0.5 * state.v @ mass_full @ state.v + 0.5 * state.u @ k_full @ state.u)

    e0 = energy()
    kernels.run_steps(op, line, points, droppers, panto, state, work, rec, 0, n_steps)
    ratio = energy() / e0
    return {"energy_ratio": ratio, "reflection": math.sqrt(max(ratio, 0.0)),
            "impedance_N_s_m": z, "wave_speed_m_s": c,
            "frequency_hz": c / (2.0 * math.pi * pulse_width_m)}


def _dense(lower: NDArray[np.float64]) -> NDArray[np.float64]:
    """A symmetric matrix from lower band storage."""
    kd1, n = lower.shape
    out = np.zeros((n, n))
    for k in range(kd1):
        idx = np.arange(n - k)
        out[idx + k, idx] = lower[k, :n - k]
        out[idx, idx + k] = lower[k, :n - k]
    return out
