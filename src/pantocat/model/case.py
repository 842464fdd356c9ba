"""A complete simulation case: catenary, pantograph, run and statistics settings.

A case is what a case file (TOML, see :mod:`pantocat.io.case_file`) describes. It is frozen; use
:func:`replace` to make a variant, which re-validates the whole case.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import pairwise
from typing import Any, Literal

import tomli_w
from pydantic import field_validator

from pantocat.errors import CaseError, CaseErrors
from pantocat.model._base import FrozenModel, quantity
from pantocat.model._translate import validate_model
from pantocat.model.catenary import Catenary
from pantocat.model.pantograph import Pantograph

SCHEMA_VERSION = 1


class WindowSettings(FrozenModel):
    """The moving window of ``run.domain = "window"`` (:mod:`pantocat.dynamics.window`)."""

    spans_behind: int | None = quantity(
        None, unit="-", description="Whole spans kept behind the trailing pantograph's span "
        "(default: derived from the wave speed, pantocat.dynamics.window.window_plan).", ge=1,
        le=50)
    spans_ahead: int | None = quantity(
        None, unit="-", description="Whole spans kept ahead of the leading pantograph's span "
        "(default: derived from the wave speed).", ge=1, le=50)


class RunSettings(FrozenModel):
    """How the pantograph runs and how the equations are discretized."""

    # 0.1 km/h is already 36 s of simulated time per metre (and a subnormal speed would
    # divide the duration by zero)
    speed_kmh: float = quantity(unit="km/h", description="Train speed.", ge=0.1, le=600)
    start_position: float = quantity(
        unit="m", description="Position of the leading pantograph (its centre) at t = 0 "
        "(static equilibrium there).", ge=0, le=1e6
    )
    end_position: float = quantity(unit="m", description="Position of the leading pantograph at "
                                   "the end.", gt=0, le=1e6)
    time_step: float = quantity(
        5e-4, unit="s", description="Integration time step.", gt=1e-6, le=0.01
    )
    element_length: float = quantity(
        0.25, unit="m", description="Largest finite-element length of the wires.", gt=0.01, le=5
    )
    contact_stiffness: float = quantity(
        5e4, unit="N/m", description="Penalty stiffness of the contact (SIA eq 14).", gt=0,
        le=1e8,
    )
    integrator: Literal["newmark", "hht"] = quantity(
        "newmark", unit="-", description="Time integrator: Newmark-beta or HHT-alpha."
    )
    newmark_beta: float = quantity(
        0.25, unit="-", description="Newmark beta (newmark only).", gt=0, le=0.5
    )
    newmark_gamma: float = quantity(
        0.5, unit="-", description="Newmark gamma (newmark only).", ge=0.5, le=1
    )
    hht_alpha: float = quantity(
        -0.05, unit="-", description="HHT alpha (hht only; beta, gamma follow from it).",
        ge=-1 / 3, le=0,
    )
    domain: Literal["full", "trimmed", "window"] | None = quantity(
        None, unit="-", description="Simulated line: 'trimmed' (the default when unset) only "
        "the whole spans the statistics can feel, the pass stopped just after the section "
        "(pantocat.dynamics.domain, docs/numerics.md); 'full' the whole catenary; 'window' a "
        "window of a few spans travelling with the pantographs, with absorbing cut ends "
        "(pantocat.dynamics.window). Results keep the original positions and say what was "
        "trimmed in their domain_* (window_*) attributes; the runs of a batch or a campaign's "
        "design point share one kept range.")
    window: WindowSettings | None = quantity(
        None, unit="-", description="Spans of the moving window (run.domain = 'window'); "
        "default: derived.")
    output_interval: float | None = quantity(
        None, unit="s", description="Sampling interval of the recorded signals (default: the "
        "time step; must be a whole multiple of it). Signals are sampled, not averaged: the "
        "statistics of a coarser record differ slightly from those of the full one.", gt=0,
    )

    @property
    def speed(self) -> float:
        """Train speed [m/s]."""
        return self.speed_kmh / 3.6

    @property
    def record_every(self) -> int:
        """Number of time steps between two recorded samples."""
        if self.output_interval is None:
            return 1
        return max(1, round(self.output_interval / self.time_step))

    @property
    def n_steps(self) -> int:
        """Number of whole time steps from the start position without passing the end position."""
        duration = (self.end_position - self.start_position) / self.speed
        return max(1, math.floor(duration / self.time_step + 1e-9))


class StatisticsSettings(FrozenModel):
    """Post-processing of the contact force (EN 50317 / EN 50318)."""

    section: tuple[float, float] = quantity(
        unit="m", description="Evaluated section [from, to] of pantograph positions (each "
        "pantograph's statistics use the samples where it is inside)."
    )
    filter_cutoff: float = quantity(
        20.0, unit="Hz", description="Low-pass cut-off of the contact force (EN 50317).", gt=0,
        le=1000,
    )
    filter_order: int = quantity(
        5, unit="-", description="Order of the Butterworth low-pass filter.", ge=1, le=12
    )
    filter_zero_phase: bool = quantity(
        True, unit="-", description="Filter forward and backward (zero phase) if true."
    )
    sigma_over_mean_max: float = quantity(
        0.3, unit="-", description="Acceptance: sigma / Fm must be below this (EN 50367 / TSI "
        "ENE 4.2.12: 0.3, as commonly quoted; pantocat.signals.criteria).", gt=0, le=10)
    contact_loss_max_pct: float = quantity(
        0.1, unit="%", description="Acceptance: the contact loss must not exceed this (default: "
        "the AC percentage of arcing NQ <= 0.1 % of TSI ENE 4.2.12 as commonly quoted, contact "
        "loss standing in for arcing; pantocat.signals.criteria).", ge=0, le=100)


class Sensor(FrozenModel):
    """A virtual sensor: vertical displacement and acceleration of one wire at a fixed position
    along the line, like the field accelerometers of Nåvik et al. §3.1."""

    name: str = quantity(unit="-", description="Name of the sensor, unique in the case (letters, "
                         "digits, '-', '_', '.').", min_length=1, max_length=64,
                         pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
    position: float = quantity(unit="m", description="Position along the line.", ge=0)
    wire: Literal["contact", "messenger", "contact2"] = quantity(
        "contact", unit="-", description="The wire the sensor is on (contact2: the second of "
        "twin contact wires).")


class Train(FrozenModel):
    """The pantographs of the train: all of the case's pantograph type, at given distances."""

    pantograph_distances: tuple[float, ...] = quantity(
        (0.0,), unit="m", description="Distance of each raised pantograph behind the leading "
        "one: 0 first, then strictly increasing (e.g. [0, 200]).", min_length=1, max_length=8)

    @field_validator("pantograph_distances")
    @classmethod
    def _leading_first(cls, distances: tuple[float, ...]) -> tuple[float, ...]:
        if distances[0] != 0.0:
            raise ValueError("the first distance (the leading pantograph) must be 0")
        if any(b <= a for a, b in pairwise(distances)):
            raise ValueError("must be strictly increasing")
        if distances[-1] > 1000.0:
            raise ValueError("must be <= 1000 m")
        return distances


class Case(FrozenModel):
    """A complete, validated simulation case."""

    schema_version: int = quantity(SCHEMA_VERSION, unit="-", description="Case-file schema.",
                                   strict=True)
    title: str = quantity("", unit="-", description="Free-text title.")
    catenary: Catenary = quantity(unit="-", description="The overhead contact line.")
    pantograph: Pantograph = quantity(unit="-", description="The pantograph (every pantograph "
                                      "of the train is of this type).")
    train: Train = quantity(Train(), unit="-", description="The train's pantographs (default: "
                            "one).")
    run: RunSettings = quantity(unit="-", description="Run and discretization settings.")
    statistics: StatisticsSettings = quantity(unit="-", description="Post-processing settings.")
    sensors: tuple[Sensor, ...] = quantity(
        (), unit="-", description="Virtual sensors: displacement and acceleration recorded at "
        "fixed positions on the contact, messenger or second contact wire (default: none).")


def replace(case: Case, changes: Mapping[str, Any] | None = None, /, **more: Any) -> Case:
    """Return a re-validated copy of ``case`` with nested changes.

    Parameters
    ----------
    case
        The case to start from (it is frozen: it is not changed).
    changes
        Dotted paths to new values, e.g. ``{"run.speed_kmh": 250.0}`` (units of
        ``docs/case-file.md``); a list is replaced whole (a path does not index into it).
    **more
        More changes, as keyword arguments (``**{"run.speed_kmh": 250.0}``); they win over
        ``changes``.

    Returns
    -------
    Case
        The new case, its fields and their relations checked (:func:`check_case`); whether the
        solver can run it is checked by :func:`pantocat.dynamics.feasibility.check_feasible`
        (which :func:`prepare <pantocat.dynamics.simulate.prepare>` calls).

    Raises
    ------
    CaseErrors
        A path that is not a field of the case, or a value out of its range.

    Examples
    --------
    >>> import pantocat
    >>> case = pantocat.load_case("en50318-2002")
    >>> faster = pantocat.replace(case, {"run.speed_kmh": 320.0})
    >>> faster.run.speed_kmh, case.run.speed_kmh
    (320.0, 300.0)
    """
    data = case.model_dump()
    for path, value in {**(changes or {}), **more}.items():
        target = data
        *parents, leaf = path.split(".")
        for depth, key in enumerate(parents):
            if not isinstance(target, dict) or key not in target:
                where = ".".join(parents[:depth + 1])
                raise CaseErrors([CaseError(path, value, f"a field of the case ({where!r} is not "
                                                         "a section of it)")])
            target = target[key]
        if not isinstance(target, dict):
            raise CaseErrors([CaseError(path, value, "a field of the case")])
        target[leaf] = value
    new = validate_model(Case, data)
    check_case(new)
    return new


def dump_case(case: Case) -> str:
    """The fully resolved case as TOML text (what a result file stores).

    Parameters
    ----------
    case
        The case.

    Returns
    -------
    str
        TOML that :func:`pantocat.io.case_file.load_case` reads back to an equal case (values
        in the case file's units; unset optional fields left out).
    """
    return tomli_w.dumps(case.model_dump(mode="json", exclude_none=True))


def check_case(case: Case) -> None:
    """Check the relations between fields that single-field validation cannot see.

    Raises
    ------
    CaseErrors
        With one :class:`CaseError` per problem found (see :func:`case_errors`).
    """
    errors = case_errors(case)
    if errors:
        raise CaseErrors(errors)


def case_errors(case: Case) -> list[CaseError]:
    """The broken relations between the fields of ``case`` (a declaration that contradicts
    itself: positions outside the line, a section outside the run, sensors off their wire...).

    Whether the solver can run the case (time step, mesh, recorder memory) is
    :func:`pantocat.dynamics.feasibility.feasibility_errors`.

    Returns
    -------
    list of CaseError
        One per problem found; empty when the case is consistent.
    """
    errors: list[CaseError] = []
    cat, run, stats, panto = case.catenary, case.run, case.statistics, case.pantograph
    length = cat.length

    if case.schema_version != SCHEMA_VERSION:
        errors.append(CaseError("schema_version", case.schema_version, f"must be {SCHEMA_VERSION}"))
    if run.start_position >= length:
        errors.append(CaseError("run.start_position", run.start_position,
                                f"must be < the line length {length:g} m"))
    if not run.start_position < run.end_position <= length:
        errors.append(CaseError("run.end_position", run.end_position,
                                f"must be in ({run.start_position:g}, {length:g}] m"))
    lo, hi = stats.section
    if not run.start_position <= lo < hi <= run.end_position:
        errors.append(CaseError(
            "statistics.section", list(stats.section),
            f"must satisfy start_position ({run.start_position:g}) <= from < to <= "
            f"end_position ({run.end_position:g}) m"))
    last = case.train.pantograph_distances[-1]
    if last > 0.0 and run.end_position - last < hi:
        errors.append(CaseError(
            "run.end_position", run.end_position,
            f"must be >= the section's end + the last pantograph's distance ({hi:g} + {last:g} "
            "m): every pantograph must pass the evaluated section"))
    strip_offsets = panto.head.strip_offsets() if panto.head is not None else (0.0,)
    rear = run.start_position - last + min(strip_offsets)
    if rear < 0.0:
        errors.append(CaseError(
            "run.start_position", run.start_position,
            f"puts the rearmost contact point at {rear:g} m, before the line's start: must be "
            f">= {last - min(strip_offsets):g} m"))
    front = run.end_position + max(strip_offsets)
    if front > length:
        errors.append(CaseError(
            "run.end_position", run.end_position,
            f"puts the front contact point at {front:g} m, beyond the line's end: must be <= "
            f"{length - max(strip_offsets):g} m"))

    wave_speed = min(cat.contact_wire.wave_speed, cat.messenger_wire.wave_speed)
    if run.speed >= wave_speed:
        errors.append(CaseError(
            "run.speed_kmh", run.speed_kmh,
            f"must be below the wire wave speed {wave_speed * 3.6:.1f} km/h (sqrt(T / rho A))"))

    # EN 50317 asks for > 200 Hz sampling for a 20 Hz low-pass; keep 10 samples per cut-off period.
    sample_interval = run.time_step * run.record_every
    max_sample = 1.0 / (10.0 * stats.filter_cutoff)
    if sample_interval > max_sample * (1 + 1e-9):
        field = "run.output_interval" if run.output_interval is not None else "run.time_step"
        errors.append(CaseError(
            field, sample_interval,
            f"must be <= 1 / (10 x filter_cutoff) = {max_sample:.3g} s to resolve the "
            f"{stats.filter_cutoff:g} Hz statistics band"))
    if run.output_interval is not None:
        ratio = run.output_interval / run.time_step
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            errors.append(CaseError("run.output_interval", run.output_interval,
                                    f"must be a whole multiple of time_step ({run.time_step:g} s)"))
    n_samples = run.n_steps // run.record_every + 1
    min_samples = 10 * stats.filter_order
    if n_samples < min_samples:
        errors.append(CaseError(
            "run.end_position", run.end_position,
            f"gives {n_samples} recorded samples; the {stats.filter_order}th-order filter needs at "
            f"least {min_samples}: run over a longer distance"))
    sample_length = run.speed * run.time_step * run.record_every
    if hi - lo < 10 * sample_length:
        errors.append(CaseError(
            "statistics.section", list(stats.section),
            f"must be at least 10 samples long ({10 * sample_length:.3g} m at this speed and "
            "sampling)"))
    if cat.steady_arm.arm_mass > 0.0 and cat.steady_arm.arm_length is None:
        errors.append(CaseError("catenary.steady_arm.arm_mass", cat.steady_arm.arm_mass,
                                "0 without catenary.steady_arm.arm_length (the arm's geometry)"))
    overlap = cat.overlap
    overlap_fits = True
    if overlap is not None:
        n_spans = len(cat.span_lengths)
        last_support = n_spans - 1 - overlap.spans
        overlap_fits = overlap.first_support <= last_support
        if not overlap_fits:
            errors.append(CaseError(
                "catenary.overlap.first_support", overlap.first_support,
                f"must be in [1, {last_support}]: each tension section keeps at least one span "
                "of its "
                f"own ({n_spans} spans, {overlap.spans} in the overlap)"))
        for name, used in (("contact_wire_count", cat.contact_wire_count == 2),
                           ("stitch_wire", cat.stitch_wire is not None),
                           ("measured_geometry", cat.measured_geometry is not None)):
            if used:
                errors.append(CaseError(f"catenary.{name}", "given",
                                        "not available together with an overlap (yet)"))
    head = panto.head
    if head is not None and head.modes:
        reach = max(head.suspension_half_width,
                    *(abs(y) for layout in lateral_layouts(cat) for y in layout))
        for k, mode in enumerate(head.modes):
            if mode.shape_position[0] > -reach or mode.shape_position[-1] < reach:
                errors.append(CaseError(
                    f"pantograph.head.modes[{k}].shape_position",
                    [mode.shape_position[0], mode.shape_position[-1]],
                    f"must cover [-{reach:g}, {reach:g}] m: both suspension points and every "
                    "lateral contact position (largest stagger and wire separation)"))
    stitch = cat.stitch_wire
    if stitch is not None and stitch.length >= min(cat.span_lengths):
        errors.append(CaseError(
            "catenary.stitch_wire.length", stitch.length,
            f"must be < the shortest span ({min(cat.span_lengths):g} m): the stitch wires of "
            "neighbouring supports may not meet"))
    geometry = cat.measured_geometry
    if geometry is not None and not (geometry.position[0] <= 1e-6
                                     and geometry.position[-1] >= length - 1e-6):
        hint = (" (read from a CSV: check origin_km and direction)" if geometry.source else "")
        errors.append(CaseError(
            "catenary.measured_geometry.position",
            [geometry.position[0], geometry.position[-1]],
            f"must cover the whole line [0, {length:g}] m (the heights are interpolated, never "
            f"extrapolated){hint}"))
    aero = panto.aerodynamic
    uplift = aero.force(run.speed)
    if abs(uplift) > 1000.0:
        field = ("pantograph.aerodynamic.polynomial" if aero.polynomial
                 else "pantograph.aerodynamic.coefficient")
        errors.append(CaseError(
            field, list(aero.polynomial) if aero.polynomial else aero.coefficient,
            f"gives {uplift:.0f} N of aerodynamic uplift at {run.speed_kmh:g} km/h: must be "
            "within ±1000 N (the law takes v in m/s)"))
    seen: dict[str, int] = {}
    for i, sensor in enumerate(case.sensors):
        if cat.overlap is not None and overlap_fits and sensor.position <= length:
            supports = cat.support_positions
            first_end = supports[cat.overlap.first_support + cat.overlap.spans]
            second_start = supports[cat.overlap.first_support]
            lo, hi = (second_start, length) if sensor.wire == "contact2" else (0.0, first_end)
            if not lo <= sensor.position <= hi:
                errors.append(CaseError(
                    f"sensors[{i}].position", sensor.position,
                    f"must be in [{lo:g}, {hi:g}] m, where the {sensor.wire} wire of "
                    f"{'the second' if sensor.wire == 'contact2' else 'the first'} tension "
                    "section exists ('contact' and 'messenger' are the first section's wires)"))
        if sensor.wire == "contact2" and cat.contact_wires != 2:
            errors.append(CaseError(f"sensors[{i}].wire", sensor.wire,
                                    "'contact' or 'messenger': the catenary has one contact wire "
                                    "(contact2 needs twin contact wires or an overlap)"))
        if sensor.position > length:
            errors.append(CaseError(f"sensors[{i}].position", sensor.position,
                                    f"must be in [0, {length:g}] m (the line)"))
        if sensor.name.lower() in seen:
            errors.append(CaseError(f"sensors[{i}].name", sensor.name,
                                    f"is already the name of sensors[{seen[sensor.name.lower()]}] "
                                    "(names must be unique, ignoring case)"))
        seen.setdefault(sensor.name.lower(), i)
    return errors


def lateral_layouts(catenary: Catenary) -> list[list[float]]:
    """Lateral positions of the contact points on each strip in the extreme layouts.

    Parameters
    ----------
    catenary
        The catenary (its stagger, measured stagger and contact wires are used).

    Returns
    -------
    list of list of float
        Three layouts: the wires centred, and at the largest stagger either side; each lists
        the lateral positions [m] of the contact points (two wires: ± half their separation).
    """
    stagger = catenary.stagger
    geometry = catenary.measured_geometry
    if geometry is not None and geometry.stagger is not None:
        stagger = max(abs(y) for y in geometry.stagger)
    shifts = ([0.0] if catenary.contact_wires == 1
              else [-catenary.contact_wire_separation / 2, catenary.contact_wire_separation / 2])
    return [[centre + shift for shift in shifts] for centre in (0.0, stagger, -stagger)]
