"""A speed-aware domain rule: simulate only the spans the statistics can feel (issue 18 item 1).

Every run used to simulate the whole catenary of its case, although the contact-force statistics
of the evaluated section (``statistics.section``) only feel a few spans around it. This module
derives, from the wave speed, the pantograph speed, the damping and the section, which whole
spans must be kept (:func:`trimmed_domain`), builds the trimmed case (:func:`trim_case`) and
puts a trimmed result back into the original line's coordinates (:func:`shift_result`).

The rule (also in ``docs/numerics.md``, section "Speed-aware domain")
-------------------------------------------------------------------------
Cutting the line at a support replaces the rest of the line by an anchored end. The only
difference a pantograph can feel is then the wave its own passage sends towards that end and
the end reflects back. Let c be the fastest transverse wave speed of the wires (the group
speed of the tensioned Euler–Bernoulli beam at the filter cut-off, SIA §2.3.1.2, ``c0 =
sqrt(T / ρA)`` without bending), v the train speed, ``x_s`` the leading pantograph's start,
``d_j`` the distance of pantograph j behind the leading one and ``[s_a, s_b]`` the section.

*Ahead* (end at ``X_f``). A wave leaves pantograph j at the ground position p, runs ahead at
c (at c − v relative to the pantograph: the Doppler compression), is reflected at ``X_f`` and
comes back at c, closing on pantograph k at c + v. With Δ = d_j − d_k it meets k after the
time ``τ = (2 X_f − 2 p − Δ) / (c + v)`` at the position ``m = p + Δ + v τ``.

*Behind* (end at ``X_r``). A wave left behind runs back at c (c + v relative), is reflected
at ``X_r`` and chases the pantographs at c − v relative (only if v < c): ``τ = (2 p − 2 X_r +
Δ) / (c − v)``, ``m = p + Δ + v τ`` (a valid case has v < sqrt(T/ρA) <= c).

Both m are increasing linear functions of p, so the emissions of a run (p from each
pantograph's start to its end) map onto an interval of meeting positions. *Damping*: with
Rayleigh damping C = αM + βK a wave of angular frequency ω decays in time at the rate
``σ(ω) = α/2 + β ω²/2`` (modal damping ratio ζ = α/(2ω) + βω/2, rate ζω); the slowest decay
that matters is at the lowest frequency the passage excites dynamically, the span-passing
frequency ``v / L_span``, so a reflection older than ``τ_mem = ln(1/tol) / σ_min`` is below
the tolerance ``tol`` and ignored. An end is accepted when no reflection younger than
``τ_mem`` meets any pantograph inside the section. With the catalog's damping (α = 0.0125
1/s, β = 1e-4 s) τ_mem is minutes, so the rule is in practice the kinematic one: without the
memory cut, the front end must satisfy (worst pair: the leading pantograph emitting at its
start, the trailing one receiving; one pantograph: d = 0)

    X_f > (s_b (c + v) − x_s (c − v) + c d_max) / (2 v),

and the rear end, for v < c (worst pair: the trailing pantograph on itself)

    X_r < ((x_s − d_max)(c + v) − s_b (c − v)) / (2 v).

On top of it the kept range keeps two whole spans (``MARGIN_SPANS``) behind the trailing
pantograph's start and past the pass's end: the quasi-static uplift around a pantograph and its
static equilibrium at the start spread over about two spans, and an anchored end one span away
stiffens the line under it (on the small test case a one-span margin moved the statistics by
up to 0.04 %, two spans by less than 1e-4 %; the issue's probe: 1 span ahead moved σ by 7 %). Also kept: the
whole overlap with one span each side, every virtual sensor, and (with a design stagger) an
even first support, so that the zigzag keeps its phase; the pass stops
``settle = 5 / f_cut`` seconds of travel after the trailing pantograph leaves the section (the
zero-phase filter's edge). Cuts are at supports only (whole spans); the cut ends are anchored
like the line's own ends. With stitch wires, which the line's own end supports do not carry, a
span without droppers one stitch-wire length (+ 1 m) long is added beyond each cut end, so that the
cut-end support keeps its stitch wire (its outer end clamped to the messenger inside
that span) and every kept dropper hangs as in the full line. Multiple reflections (front, then
rear) travel further and are ignored. EN 50318 at 300 km/h (c = 123.9 m/s, the messenger's
group speed at 20 Hz): X_f > 911 m and X_r < 109 m, so 15 of 20 spans (60-960 m) are kept and
the pass stops at 801 m instead of 900 m.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from pantocat.fem.mesh import build_mesh
from pantocat.model.case import Case, replace
from pantocat.model.catenary import Catenary, Wire

DEFAULT_TOLERANCE = 1e-3
"""Relative amplitude below which a reflected wave is taken as decayed."""

MARGIN_SPANS = 2
"""Whole spans kept behind the trailing pantograph's start and past the pass's end at least."""

SETTLE_PERIODS = 5.0
"""Periods of the filter cut-off the pass runs on after the section (zero-phase filter edge)."""

STUB_EXTRA_M = 1.0
"""A stitch-wire stub span is this much longer than the stitch wire [m] (a catenary's spans
must be longer than its stitch wires)."""

_POSITION_COORDS = ("support_position", "node_x", "dropper_position", "sensor_position")


@dataclass(frozen=True)
class DomainReport:
    """What :func:`trimmed_domain` keeps of a case's line and why.

    Attributes
    ----------
    first_span, last_span
        Kept spans ``first_span .. last_span - 1`` (0-based, ``repeat`` expanded).
    spans_total
        Spans of the full line.
    spans_before, spans_after
        Kept whole spans behind the trailing pantograph's start and past the new run's end.
    offset_m
        Position [m] of the kept range's first support in the original line (added back to
        every position of a trimmed result).
    length_m
        Length of the kept range [m].
    end_position_m
        The leading pantograph's end of the trimmed pass [m, original coordinates].
    rear_limit_m, front_limit_m
        Where the rule lets the line end at the latest behind / the earliest ahead [m]
        (kinematic limits without the damping cut, before rounding to supports; ``-inf`` when
        no reflection from behind can catch up, v >= c).
    wave_speed_m_s, speed_m_s
        The wave speed c and the train speed v [m/s] used.
    decay_rate_1_s, memory_s
        The slowest decay rate σ_min [1/s] and the memory τ_mem = ln(1/tol)/σ_min [s].
    cost_fraction
        Trimmed over full cost, estimated as (kept length × time steps) over (line length ×
        time steps).
    reason
        One line saying what was kept and why.
    stub_before_m, stub_after_m
        Length [m] of a span without droppers added before / after the kept spans at a cut
        end (0 at the line's own ends, and without stitch wires): with stitch wires it
        carries the half of the cut-end support's stitch wire that lies outside the kept
        spans, so that every kept support has its stitch wire as in the full line. Included
        in ``offset_m`` (which is then ``stub_before_m`` before the first kept support) and
        ``length_m``.
    """

    first_span: int
    last_span: int
    spans_total: int
    spans_before: int
    spans_after: int
    offset_m: float
    length_m: float
    end_position_m: float
    rear_limit_m: float
    front_limit_m: float
    wave_speed_m_s: float
    speed_m_s: float
    decay_rate_1_s: float
    memory_s: float
    cost_fraction: float
    reason: str
    stub_before_m: float = 0.0
    stub_after_m: float = 0.0

    @property
    def trimmed(self) -> bool:
        """Whether anything is cut (spans or time steps)."""
        return self.cost_fraction < 1.0 - 1e-12

    @property
    def spans_kept(self) -> int:
        """Number of kept spans."""
        return self.last_span - self.first_span

    @property
    def first_support_m(self) -> float:
        """Position [m] of the first kept support (original coordinates)."""
        return self.offset_m + self.stub_before_m

    @property
    def cost_saved(self) -> float:
        """Estimated fraction of the full run's cost saved, 1 - :attr:`cost_fraction`."""
        return 1.0 - self.cost_fraction

    def attrs(self) -> dict[str, Any]:
        """The report as netCDF-safe result attributes (``domain_*``)."""
        return {
            "domain": "trimmed", "domain_first_span": self.first_span,
            "domain_last_span": self.last_span, "domain_spans_total": self.spans_total,
            "domain_offset_m": self.offset_m, "domain_end_position_m": self.end_position_m,
            "domain_rear_limit_m": self.rear_limit_m, "domain_front_limit_m": self.front_limit_m,
            "domain_cost_fraction": self.cost_fraction, "domain_reason": self.reason,
            "domain_stub_before_m": self.stub_before_m, "domain_stub_after_m": self.stub_after_m,
        }


def fastest_wave_speed(catenary: Catenary, frequency_hz: float) -> float:
    """The fastest transverse wave speed c [m/s] of the catenary's contact and messenger wires up
    to ``frequency_hz``: the larger of their group speeds there (:func:`group_speed`, bending
    makes it grow with frequency) and their string speeds sqrt(T / ρA)."""
    return max(group_speed(catenary.contact_wire, frequency_hz),
               group_speed(catenary.messenger_wire, frequency_hz),
               catenary.contact_wire.wave_speed, catenary.messenger_wire.wave_speed)


def group_speed(wire: Wire, frequency_hz: float) -> float:
    """Group speed [m/s] of transverse waves on a tensioned Euler–Bernoulli wire.

    Dispersion relation ``ρA ω² = T k² + EI k⁴``, group speed ``dω/dk = (T k + 2 EI k³) /
    (ρA ω)``; without bending it is ``sqrt(T / ρA)`` at every frequency.

    Parameters
    ----------
    wire
        The wire (tension T [N], mass per length ρA [kg/m], bending stiffness EI [N·m²]).
    frequency_hz
        Frequency [Hz], > 0.

    Returns
    -------
    float
        The group speed [m/s].
    """
    t, rho, ei = wire.tension, wire.mass_per_length, wire.bending_stiffness
    omega = 2.0 * math.pi * frequency_hz
    if ei <= 0.0 or omega <= 0.0:
        return wire.wave_speed
    k2 = (-t + math.sqrt(t * t + 4.0 * ei * rho * omega * omega)) / (2.0 * ei)
    k = math.sqrt(k2)
    return (t * k + 2.0 * ei * k**3) / (rho * omega)


def decay_rate(alpha: float, beta: float, frequency_hz: float) -> float:
    """Temporal decay rate σ = α/2 + β ω²/2 [1/s] of a wave under Rayleigh damping αM + βK.

    Parameters
    ----------
    alpha
        Mass-proportional coefficient [1/s].
    beta
        Stiffness-proportional coefficient [s].
    frequency_hz
        Frequency [Hz].

    Returns
    -------
    float
        The rate [1/s] (amplitude ∝ exp(−σ t)).
    """
    omega = 2.0 * math.pi * frequency_hz
    return 0.5 * alpha + 0.5 * beta * omega * omega


def _hits_section(m_lo: float, m_hi: float, section: tuple[float, float]) -> bool:
    return m_lo <= section[1] and m_hi >= section[0]


def _front_ok(x_f: float, c: float, v: float, tau_mem: float, x_s: float, x_e: float,
              distances: tuple[float, ...], section: tuple[float, float]) -> bool:
    for d_j in distances:
        for d_k in distances:
            delta = d_j - d_k
            p_lo, p_hi = x_s - d_j, x_e - d_j
            # τ decreases with p: only p >= p_tau are younger than the memory
            p_lo = max(p_lo, x_f - 0.5 * delta - 0.5 * tau_mem * (c + v))
            if p_lo > p_hi:
                continue

            def meet(p: float, delta: float = delta) -> float:
                return p + delta + v * (2.0 * x_f - 2.0 * p - delta) / (c + v)

            if _hits_section(meet(p_lo), meet(p_hi), section):
                return False
    return True


def _rear_ok(x_r: float, c: float, v: float, tau_mem: float, x_s: float, x_e: float,
             distances: tuple[float, ...], section: tuple[float, float]) -> bool:
    if v >= c:
        return True
    for d_j in distances:
        for d_k in distances:
            delta = d_j - d_k
            p_lo, p_hi = x_s - d_j, x_e - d_j
            # τ increases with p: only p <= p_tau are younger than the memory
            p_hi = min(p_hi, x_r - 0.5 * delta + 0.5 * tau_mem * (c - v))
            if p_lo > p_hi:
                continue

            def meet(p: float, delta: float = delta) -> float:
                return p + delta + v * (2.0 * p - 2.0 * x_r + delta) / (c - v)

            if _hits_section(meet(p_lo), meet(p_hi), section):
                return False
    return True


def trimmed_domain(case: Case, tolerance: float = DEFAULT_TOLERANCE,
                   margin_spans: int = MARGIN_SPANS) -> DomainReport:
    """The whole spans a run must simulate for its statistics (the rule of the module doc).

    Parameters
    ----------
    case
        The case (its line, train, run and statistics section; positions [m]).
    tolerance
        Relative amplitude [-] below which a reflected wave counts as decayed, in (0, 1).
    margin_spans
        Whole spans (of the longest span's length) kept at least behind the trailing
        pantograph's start and past the pass's end, >= 1: the quasi-static uplift around a
        pantograph and its static equilibrium at the start spread over about two spans.

    Returns
    -------
    DomainReport
        The kept spans, the new end of the pass, the limits and the estimated cost saved.

    Raises
    ------
    ValueError
        When ``tolerance`` is not in (0, 1).

    Examples
    --------
    >>> import pantocat
    >>> report = trimmed_domain(pantocat.load_case("en50318-2002"))
    >>> report.first_span, report.last_span, report.spans_total
    (1, 16, 20)
    """
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"tolerance must be in (0, 1), got {tolerance!r}")
    if margin_spans < 1:
        raise ValueError(f"margin_spans must be >= 1, got {margin_spans!r}")
    cat, run, stats = case.catenary, case.run, case.statistics
    supports = np.asarray(cat.support_positions)
    n_spans = supports.size - 1
    longest = float(max(cat.span_lengths))
    distances = tuple(float(d) for d in case.train.pantograph_distances)
    d_max = distances[-1]
    v = run.speed
    f_cut = stats.filter_cutoff
    c = fastest_wave_speed(cat, f_cut)
    sigma = decay_rate(cat.damping.alpha, cat.damping.beta, v / longest)
    tau_mem = math.log(1.0 / tolerance) / sigma if sigma > 0.0 else math.inf
    x_s = run.start_position
    section = (float(stats.section[0]), float(stats.section[1]))
    # stop the pass once the trailing pantograph has left the section and the filter settled
    x_e = min(run.end_position, section[1] + d_max + v * SETTLE_PERIODS / f_cut)
    front_kin = (section[1] * (c + v) - x_s * (c - v) + c * d_max) / (2.0 * v)
    rear_kin = (((x_s - d_max) * (c + v) - section[1] * (c - v)) / (2.0 * v) if v < c
                else -math.inf)

    # candidate ends: whole spans, margin_spans of line beyond the pantographs at least
    front_min = x_e + margin_spans * longest
    rear_max = x_s - d_max - margin_spans * longest
    last = n_spans  # support index of the front end
    for idx in range(n_spans, 0, -1):
        x_f = float(supports[idx])
        if x_f < front_min - 1e-9 or not _front_ok(x_f, c, v, tau_mem, x_s, x_e, distances,
                                                   section):
            break
        last = idx
    first = 0
    for idx in range(0, n_spans):
        x_r = float(supports[idx])
        if x_r > rear_max + 1e-9 or not _rear_ok(x_r, c, v, tau_mem, x_s, x_e, distances,
                                                 section):
            break
        first = idx
    reasons = [f"c = {c:.1f} m/s, v = {v:.1f} m/s: reflections from an end behind "
               f"{rear_kin:.0f} m or ahead of {front_kin:.0f} m never meet a pantograph in the "
               f"section {section[0]:g}-{section[1]:g} m"]
    overlap = cat.overlap
    if overlap is not None:
        o_first, o_last = overlap.first_support - 1, overlap.first_support + overlap.spans + 1
        if first > o_first or last < o_last:
            reasons.append("the overlap is kept whole, with a span each side")
        first, last = min(first, o_first), max(last, o_last)
    for sensor in case.sensors:
        lo = int(np.searchsorted(supports, sensor.position, side="right")) - 1
        lo = min(max(lo, 0), n_spans - 1)
        if lo < first or lo + 1 > last:
            reasons.append(f"sensor {sensor.name} kept")
        first, last = min(first, lo), max(last, lo + 1)
    first, last, stub_before, stub_after, more = _finish_spans(case, first, last)
    reasons.extend(more)
    offset = float(supports[first]) - stub_before
    length = float(supports[last] - supports[first]) + stub_before + stub_after
    cost = (length / cat.length) * ((x_e - x_s) / (run.end_position - x_s))
    reasons.append(f"{last - first} of {n_spans} spans kept, pass ends at {x_e:.1f} m "
                   f"(was {run.end_position:g} m)")
    behind = int(np.searchsorted(supports, x_s - d_max + 1e-9, side="right")) - 1 - first
    ahead = last - int(np.searchsorted(supports, x_e - 1e-9, side="left"))
    return DomainReport(
        first_span=first, last_span=last, spans_total=n_spans, spans_before=max(behind, 0),
        spans_after=max(ahead, 0), offset_m=offset, length_m=length, end_position_m=float(x_e),
        rear_limit_m=float(rear_kin), front_limit_m=float(front_kin), wave_speed_m_s=float(c),
        speed_m_s=float(v), decay_rate_1_s=float(sigma), memory_s=float(tau_mem),
        cost_fraction=float(cost), reason="; ".join(reasons), stub_before_m=stub_before,
        stub_after_m=stub_after)


def _finish_spans(case: Case, first: int, last: int
                  ) -> tuple[int, int, float, float, list[str]]:
    """The zigzag's phase and the stitch-wire stubs of kept spans ``first .. last - 1``."""
    cat = case.catenary
    n_spans = len(cat.support_positions) - 1
    stitch = cat.stitch_wire
    reasons: list[str] = []

    def stub(cut: bool) -> float:
        return float(stitch.length) + STUB_EXTRA_M if stitch is not None and cut else 0.0

    geometry = cat.measured_geometry
    # the design zigzag starts with +stagger at the line's first support: keep the trimmed
    # line's first kept support on the same side (a stub span before it is support 0 then)
    phase = first - (1 if stub(first > 0) else 0)
    if cat.stagger > 0.0 and phase % 2 and (geometry is None or geometry.stagger is None):
        first -= 1
        reasons.append("one more span behind to keep the zigzag's phase")
    before, after = stub(first > 0), stub(last < n_spans)
    if before or after:
        reasons.append(f"a {stub(True):g} m span without droppers at each cut end carries the "
                       "cut-end support's stitch wire")
    return first, last, before, after, reasons


def covering_domain(cases: Sequence[Case], tolerance: float = DEFAULT_TOLERANCE,
                    margin_spans: int = MARGIN_SPANS) -> DomainReport:
    """One kept range for runs of one line that share its matrices (a batch, a design point).

    The union of the runs' kept spans (:func:`trimmed_domain` of each distinct run) and the
    latest pass end, so that every run fits on the same trimmed line and one factorization
    serves them all; :func:`domain_on` then gives each run its own pass end on that range.

    Parameters
    ----------
    cases
        The runs' cases, all on the same catenary (at least one).
    tolerance, margin_spans
        As for :func:`trimmed_domain`.

    Returns
    -------
    DomainReport
        The union's spans, the latest pass end, the widest limits; the cost is the first
        case's on the union's spans.

    Raises
    ------
    ValueError
        When ``cases`` is empty or the catenaries differ.
    """
    if not cases:
        raise ValueError("covering_domain needs at least one case")
    line = cases[0].catenary
    reports: dict[tuple[Any, ...], DomainReport] = {}
    for case in cases:
        if case.catenary.model_dump(exclude={"measured_geometry"}) != line.model_dump(
                exclude={"measured_geometry"}):
            raise ValueError("covering_domain: every case must have the same catenary")
        run, stats = case.run, case.statistics
        key = (run.speed_kmh, run.start_position, run.end_position, tuple(stats.section),
               stats.filter_cutoff, tuple(case.train.pantograph_distances),
               tuple((s.name, s.position) for s in case.sensors))
        if key not in reports:
            reports[key] = trimmed_domain(case, tolerance, margin_spans)
    all_reports = list(reports.values())
    first = min(r.first_span for r in all_reports)
    last = max(r.last_span for r in all_reports)
    end = max(r.end_position_m for r in all_reports)
    union = domain_on(cases[0], dataclasses.replace(all_reports[0], first_span=first,
                                                    last_span=last), tolerance, margin_spans)
    return dataclasses.replace(
        union, end_position_m=end,
        rear_limit_m=min(r.rear_limit_m for r in all_reports),
        front_limit_m=max(r.front_limit_m for r in all_reports),
        reason=f"{union.reason}; shared by {len(cases)} runs ({len(all_reports)} distinct)")


def domain_on(case: Case, cover: DomainReport, tolerance: float = DEFAULT_TOLERANCE,
              margin_spans: int = MARGIN_SPANS) -> DomainReport:
    """The report of ``case`` on the kept spans of ``cover`` (:func:`covering_domain`): the
    case's own pass end, limits and cost, the cover's spans (and stitch-wire stubs).

    Parameters
    ----------
    case
        One of the runs ``cover`` was made for.
    cover
        The shared kept range.
    tolerance, margin_spans
        As for :func:`trimmed_domain`.

    Returns
    -------
    DomainReport
        The case's report on ``cover``'s spans.

    Raises
    ------
    ValueError
        When ``cover`` does not hold the spans the case needs.
    """
    own = trimmed_domain(case, tolerance, margin_spans)
    if own.first_span < cover.first_span or own.last_span > cover.last_span:
        raise ValueError(f"the shared kept spans {cover.first_span}..{cover.last_span - 1} do "
                         f"not hold this run's {own.first_span}..{own.last_span - 1}")
    supports = np.asarray(case.catenary.support_positions)
    first, last, before, after, _ = _finish_spans(case, cover.first_span, cover.last_span)
    offset = float(supports[first]) - before
    length = float(supports[last] - supports[first]) + before + after
    run = case.run
    cost = (length / case.catenary.length) * ((own.end_position_m - run.start_position)
                                              / (run.end_position - run.start_position))
    d_max = float(case.train.pantograph_distances[-1])
    behind = int(np.searchsorted(supports, run.start_position - d_max + 1e-9,
                                 side="right")) - 1 - first
    ahead = last - int(np.searchsorted(supports, own.end_position_m - 1e-9, side="left"))
    reason = own.reason.split("; ")[0] + (
        f"; {last - first} of {own.spans_total} spans kept (shared), pass ends at "
        f"{own.end_position_m:.1f} m (was {run.end_position:g} m)")
    return dataclasses.replace(own, first_span=first, last_span=last, offset_m=offset,
                               length_m=length, spans_before=max(behind, 0),
                               spans_after=max(ahead, 0), cost_fraction=float(cost),
                               stub_before_m=before, stub_after_m=after, reason=reason)


def _spans_table(cat: Catenary, first: int, last: int) -> list[dict[str, Any]]:
    table: list[dict[str, Any]] = []
    for span in cat.expanded_spans[first:last]:
        row = span.model_dump(mode="json")
        row["repeat"] = 1
        if table and {k: x for k, x in table[-1].items() if k != "repeat"} == {
                k: x for k, x in row.items() if k != "repeat"}:
            table[-1]["repeat"] += 1
        else:
            table.append(row)
    return table


def trim_case(case: Case, report: DomainReport) -> Case:
    """The case on the kept spans only, positions measured from the kept range's first support.

    Parameters
    ----------
    case
        The full case.
    report
        From :func:`trimmed_domain`.

    Returns
    -------
    Case
        The same catenary, pantograph and train on spans ``first_span .. last_span - 1``: the
        run's start, its end (``report.end_position_m``), the section, the sensors, the
        overlap's first support and a measured geometry shifted by ``-report.offset_m``;
        ``run.domain`` left unset (the trimmed case is a full run of its own line).

    Raises
    ------
    CaseErrors
        When the trimmed case does not validate.
    """
    x0 = report.offset_m
    x1 = x0 + report.length_m
    cat = case.catenary
    spans = _spans_table(cat, report.first_span, report.last_span)
    stubs = [{"length": length, "dropper_positions": [], "repeat": 1}
             for length in (report.stub_before_m, report.stub_after_m)]
    spans = stubs[:1] * (report.stub_before_m > 0) + spans + stubs[1:] * (report.stub_after_m > 0)
    changes: dict[str, Any] = {
        "catenary.spans": spans,
        "run.start_position": case.run.start_position - x0,
        "run.end_position": report.end_position_m - x0,
        "run.domain": None,
        "statistics.section": [s - x0 for s in case.statistics.section],
        "sensors": [{**s.model_dump(mode="json"), "position": s.position - x0}
                    for s in case.sensors],
    }
    if cat.overlap is not None:
        changes["catenary.overlap.first_support"] = (cat.overlap.first_support
                                                     - report.first_span
                                                     + (report.stub_before_m > 0))
    geometry = cat.measured_geometry
    if geometry is not None:
        pos = np.asarray(geometry.position)
        inside = (pos > x0 + 1e-9) & (pos < x1 - 1e-9)
        new_pos = np.concatenate(([x0], pos[inside], [x1]))
        data = geometry.model_dump(mode="json")
        data["position"] = (new_pos - x0).tolist()
        data["height"] = np.interp(new_pos, pos, geometry.height).tolist()
        if geometry.stagger is not None:
            data["stagger"] = np.interp(new_pos, pos, geometry.stagger).tolist()
        changes["catenary.measured_geometry"] = data
    return replace(case, changes)


def shift_result(ds: xr.Dataset, report: DomainReport) -> xr.Dataset:
    """A trimmed run's result in the original line's coordinates, with the report attached.

    Parameters
    ----------
    ds
        The result of the trimmed case (:func:`trim_case`).
    report
        Its :class:`DomainReport`.

    Returns
    -------
    xarray.Dataset
        ``position`` and the ``support_position``, ``node_x``, ``dropper_position`` and
        ``sensor_position`` coordinates moved by ``report.offset_m``, ``dropper_span`` counted
        from the original line's first span, and the ``domain_*`` attributes of
        :meth:`DomainReport.attrs`.
    """
    x0 = report.offset_m
    out = ds.copy()
    for name in ("position", *_POSITION_COORDS):
        if name in out.variables:
            attrs = out[name].attrs
            out = out.assign_coords({name: (out[name].dims, out[name].values + x0, attrs)})
    if "dropper_span" in out.variables:
        out["dropper_span"] = (out["dropper_span"] + report.first_span
                               - (report.stub_before_m > 0))
    out.attrs.update(report.attrs())
    return out


def trim_element_values(values: np.ndarray, case: Case, trimmed: Case,
                        report: DomainReport) -> np.ndarray:
    """Per-element values of ``case``'s wire mesh (e.g. a worn contact wire's section) on the
    mesh of ``trimmed`` (:func:`trim_case`): each trimmed element takes the value of the full
    line's element holding its midpoint (the meshes of the kept spans are the same element
    for element; a stitch-wire stub span takes the elements it lies on).

    Parameters
    ----------
    values
        One value per element of ``case``'s mesh, shape (n_elements,).
    case, trimmed
        The full case and its trimmed case.
    report
        The :class:`DomainReport` ``trimmed`` was made with.

    Returns
    -------
    numpy.ndarray
        One value per element of ``trimmed``'s mesh.

    Raises
    ------
    ValueError
        When ``values`` has not one value per element of ``case``'s mesh.
    """
    full_x = build_mesh(case.catenary, case.run.element_length).node_x
    values = np.asarray(values)
    if values.shape[:1] != (full_x.size - 1,):
        raise ValueError(f"need one value per element of the full line ({full_x.size - 1}), "
                         f"got shape {values.shape}")
    part_x = build_mesh(trimmed.catenary, trimmed.run.element_length).node_x + report.offset_m
    middle = 0.5 * (part_x[1:] + part_x[:-1])
    index = np.clip(np.searchsorted(full_x, middle) - 1, 0, full_x.size - 2)
    return values[index]
