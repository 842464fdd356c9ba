"""What a run will cost before it starts: time steps, degrees of freedom, memory and time.

:func:`estimate_cost` counts the model without building it (the mesh's nodes from the spans and
the element length, the DOFs per node, the droppers, the recorded samples) and turns the counts
into a peak memory and a time with constants measured on the project's machine by
``benchmarks/cost_calibration.py`` (2 cores, 23 GB; see ``docs/reliability.md``). The time is
the CPU time of the run, one thread: its wall time on an idle core (other jobs on the same
cores stretch the wall time, 2-4x on the project's machine under load):

The counts are those of the model the run builds (:func:`modelled_case`): by default the
spans of the speed-aware domain rule and the pass stopped after the section
(:func:`pantocat.dynamics.domain.trimmed_domain`), the moving window's widest window with
``run.domain = "window"``, the whole line with ``"full"`` (or virtual sensors).

- memory: the recorded signals (:func:`pantocat.dynamics.feasibility.recorded_bytes`)
  :data:`RECORD_COPIES` times (the recorder and the result Dataset), the banded matrices and
  work arrays (:data:`BYTES_PER_DOF`) and the process itself (:data:`PROCESS_BYTES`: Python,
  NumPy, SciPy, Numba and the compiled loop). The static solver's dropper influence columns
  K⁻¹ (e_mw - e_cw) are solved only for the droppers a static equilibrium slackens
  (:meth:`pantocat.statics.equilibrium.StaticSolver.dropper_columns`), a few columns at most:
  not counted;
- time: the preparation (mesh, form finding, assembly, factor: :data:`PREPARE_S_PER_DOF` per
  DOF) and the time loop (:data:`LOOP_S_PER_DOF_STEP` per DOF and step: the banded solve of
  every step runs over the whole model) plus :data:`RUN_OVERHEAD_S`.

:func:`cost_errors` compares the estimate with :class:`Limits` (by default half of this
machine's memory and one hour per run) and names the field that drives the excess.
"""

from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from pantocat.dynamics.domain import trim_case, trimmed_domain
from pantocat.dynamics.feasibility import recorded_bytes
from pantocat.dynamics.window import refuse_reason, window_plan
from pantocat.errors import CaseError, CaseErrors
from pantocat.model.case import Case

LOOP_S_PER_DOF_STEP = 1.2e-8
"""Time-loop time per DOF and time step [s] (benchmarks/cost_calibration.py: 10.5-13.8 ns of
CPU time on the small case and on 4x and 16x longer lines; the highest on the shortest run,
where the recording and the per-chunk checks weigh most)."""

RUN_OVERHEAD_S = 0.02
"""Time of a run besides its preparation and loop [s]: the static equilibrium, the result
Dataset (benchmarks/cost_calibration.py, the small case)."""

PREPARE_S_PER_DOF = 1.0e-5
"""Preparation time per DOF [s]: mesh, form finding, assembly and factor
(benchmarks/cost_calibration.py: 7-11 µs of CPU time)."""

BYTES_PER_DOF = 8 * 48
"""Memory per DOF [bytes] of the banded matrices (mass, stiffness, effective matrix and its
factor, half-bandwidth 5: 6 rows each), the static solver's and the loop's work vectors."""

RECORD_COPIES = 2
"""Copies of the recorded signals alive at the peak (the recorder and the result Dataset;
benchmarks/cost_calibration.py traced 1.2x on a 14x longer run, rounded up)."""

PROCESS_BYTES = 4e8
"""Memory of the process before any model [bytes]: Python, NumPy, SciPy, xarray, Numba and
the compiled time loop (resident size measured after one run of the small case, rounded up)."""

MEMORY_FRACTION = 0.5
"""Default memory limit: this fraction of the machine's physical memory (other processes and
the operating system's file cache need the rest)."""

DEFAULT_MAX_TIME_S = 3600.0
"""Default time limit of one run [s]: an hour (the EN 50318 reference case runs in seconds; a
run estimated above an hour is most likely a wrong time step or line length)."""


def machine_memory_bytes() -> float:
    """Physical memory of this machine [bytes] (``os.sysconf``; 16 GiB where it is unknown)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return 16.0 * 2**30


@dataclass(frozen=True)
class Limits:
    """The most one run may cost; None: no limit.

    Attributes
    ----------
    max_memory_bytes
        Peak memory of all runs at once (one per worker) [bytes].
    max_time_s
        Wall time of one run [s].
    """

    max_memory_bytes: float | None
    max_time_s: float | None

    @classmethod
    def default(cls) -> Limits:
        """:data:`MEMORY_FRACTION` of this machine's memory and :data:`DEFAULT_MAX_TIME_S`."""
        return cls(MEMORY_FRACTION * machine_memory_bytes(), DEFAULT_MAX_TIME_S)

    @classmethod
    def none(cls) -> Limits:
        """No limit at all."""
        return cls(None, None)


@dataclass(frozen=True)
class RunCost:
    """The estimated cost of one run (see the module docstring).

    Attributes
    ----------
    steps
        Time steps.
    recorded_samples
        Recorded samples of every signal.
    dofs
        Degrees of freedom of the catenary model (estimated from the mesh's node count).
    droppers
        Droppers of the model (every contact wire's own).
    line_length_m
        Length of the line [m] (the whole line's, whatever the model keeps).
    domain
        The model counted: ``"trimmed"``, ``"window"`` or ``"full"`` (:func:`modelled_case`).
    memory_bytes
        Estimated peak memory [bytes], the sum of ``memory_parts_bytes``.
    memory_parts_bytes
        ``recorded_signals``, ``matrices``, ``process`` [bytes].
    time_s
        Estimated time [s] of the simulation on an idle core (without writing its files),
        the sum of ``time_parts_s``.
    time_parts_s
        ``preparation``, ``time_loop`` [s].
    """

    steps: int
    recorded_samples: int
    dofs: int
    droppers: int
    line_length_m: float
    domain: str
    memory_bytes: float
    memory_parts_bytes: dict[str, float]
    time_s: float
    time_parts_s: dict[str, float]

    def to_dict(self) -> dict[str, Any]:
        """The estimate as JSON-ready data."""
        return asdict(self)


def estimate_dofs(case: Case) -> tuple[int, int]:
    """(DOFs, droppers) of the catenary model of ``case``, counted without building it.

    Every support and dropper is a node and the wire between two of them is split into
    ``ceil(gap / element_length)`` elements (:func:`pantocat.fem.mesh.build_mesh`); each node
    has 4 components (contact and messenger wire, w and theta), 6 with twin contact wires, 2
    more with stitch wires, and an overlap's two sections 4 each.

    Parameters
    ----------
    case
        The case.

    Returns
    -------
    tuple of int
        The estimated DOFs and the number of droppers.
    """
    cat, run = case.catenary, case.run
    nodes = 1
    droppers = 0
    for span in cat.spans:
        gaps = np.diff((0.0, *span.dropper_positions, span.length))
        nodes += span.repeat * int(np.maximum(1, np.ceil(gaps / run.element_length - 1e-9)).sum())
        droppers += span.repeat * len(span.dropper_positions)
    components = 4 + (2 if cat.contact_wire_count == 2 else 0)
    components += 2 if cat.stitch_wire is not None else 0
    if cat.overlap is not None:
        components += 4
    return nodes * components, droppers * cat.contact_wires


def modelled_case(case: Case) -> tuple[Case, str, float]:
    """The case whose model a run of ``case`` builds, as :func:`pantocat.simulate` chooses it.

    Parameters
    ----------
    case
        A validated case.

    Returns
    -------
    tuple of Case, str and float
        The case counted (the trimmed case of :func:`pantocat.dynamics.domain.trim_case` by
        default, else ``case``), the domain (``"trimmed"``, ``"window"``, ``"full"``) and the
        fraction of its DOFs the model holds at once (the widest window's spans over the
        line's with ``run.domain = "window"``, else 1).
    """
    domain = case.run.domain or "trimmed"
    if case.run.domain is None and case.sensors:
        return case, "full", 1.0  # virtual sensors record the whole run
    if domain == "trimmed":
        try:
            report = trimmed_domain(case)
            if report.trimmed:
                return trim_case(case, report), "trimmed", 1.0
        except (ValueError, ArithmeticError, CaseErrors):  # the run falls back to the full line
            pass
        return case, "full", 1.0
    if domain == "window":
        try:
            plan = window_plan(case)
        except CaseError:
            return case, "full", 1.0  # refused by the run itself, with the same error
        if refuse_reason(case, plan) is not None:
            return case, "full", 1.0
        most = max(b - a for a, b in zip(plan.first_spans, plan.last_spans, strict=True))
        return case, "window", min(1.0, most / (len(case.catenary.support_positions) - 1))
    return case, "full", 1.0


def estimate_cost(case: Case) -> RunCost:
    """Estimate what one run of ``case`` costs (see the module docstring).

    Parameters
    ----------
    case
        A validated case.

    Returns
    -------
    RunCost
        Steps, DOFs, the peak memory [bytes] and the wall time [s], with their parts, of the
        model the run builds (:func:`modelled_case`).
    """
    modelled, domain, fraction = modelled_case(case)
    run = modelled.run
    dofs, droppers = estimate_dofs(modelled)
    dofs, droppers = math.ceil(dofs * fraction), math.ceil(droppers * fraction)
    steps = run.n_steps
    memory = {
        "recorded_signals": RECORD_COPIES * recorded_bytes(modelled),
        "matrices": float(BYTES_PER_DOF * dofs),
        "process": PROCESS_BYTES,
    }
    time = {
        "preparation": PREPARE_S_PER_DOF * dofs + RUN_OVERHEAD_S,
        "time_loop": LOOP_S_PER_DOF_STEP * float(dofs) * steps,
    }
    return RunCost(steps=steps, recorded_samples=steps // run.record_every + 1, dofs=dofs,
                   droppers=droppers, line_length_m=case.catenary.length, domain=domain,
                   memory_bytes=sum(memory.values()), memory_parts_bytes=memory,
                   time_s=sum(time.values()), time_parts_s=time)


def _gb(n: float) -> str:
    return f"{n / 1e9:.3g} GB"


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "forever"
    if seconds < 120:
        return f"{seconds:.3g} s"
    if seconds < 7200:
        return f"{seconds / 60:.3g} min"
    return f"{seconds / 3600:.3g} h"


def cost_errors(case: Case, cost: RunCost, limits: Limits, *, concurrent: int = 1,
                prefix: str = "") -> list[CaseError]:
    """The limits ``cost`` exceeds, each naming the field that drives it.

    Parameters
    ----------
    case
        The case ``cost`` was estimated for.
    cost
        From :func:`estimate_cost`.
    limits
        The limits.
    concurrent
        Runs at once (a campaign's worker processes), each with ``cost.memory_bytes``.
    prefix
        Put before each field (a campaign's ``design_points[k] (name): ``).

    Returns
    -------
    list of CaseError
        Empty when the run fits. The memory error names ``run.output_interval`` when the
        recorded signals dominate, else ``run.element_length``; the time error
        ``run.time_step`` when the time loop dominates, else ``catenary.spans``.
    """
    errors: list[CaseError] = []
    run = case.run
    memory = cost.memory_bytes * concurrent
    if limits.max_memory_bytes is not None and memory > limits.max_memory_bytes:
        parts = dict(cost.memory_parts_bytes)
        parts.pop("process")
        biggest = max(parts, key=lambda k: parts[k])
        who = f" x {concurrent} workers" if concurrent > 1 else ""
        head = (f"the run would need an estimated {_gb(memory)}{who} (limit "
                f"{_gb(limits.max_memory_bytes)}; `max_memory` or `no_limits` to allow it)")
        if biggest == "recorded_signals":
            errors.append(CaseError(
                prefix + "run.output_interval", run.output_interval,
                f"{head}: {cost.recorded_samples} recorded samples; record less often or "
                "shorten the run"))
        else:
            errors.append(CaseError(
                prefix + "run.element_length", run.element_length,
                f"{head}: {cost.dofs} DOFs; longer elements or a shorter line"))
    if limits.max_time_s is not None and cost.time_s > limits.max_time_s:
        head = (f"the run would take an estimated {_duration(cost.time_s)} (limit "
                f"{_duration(limits.max_time_s)}; `max_time` or `no_limits` to allow it)")
        loop = cost.time_parts_s["time_loop"]
        if loop >= cost.time_s - loop - RUN_OVERHEAD_S:  # the loop or the line's size
            errors.append(CaseError(
                prefix + "run.time_step", run.time_step,
                f"{head}: {cost.steps} steps x {cost.dofs} DOFs; a longer time step, a "
                "shorter run or a shorter line"))
        else:
            errors.append(CaseError(
                prefix + "catenary.spans", f"{len(case.catenary.span_lengths)} spans",
                f"{head}: preparing {cost.line_length_m / 1000:.3g} km of line with "
                f"{cost.dofs} DOFs and {cost.droppers} droppers; shorten the line"))
    return errors


def check_cost(case: Case, limits: Limits | None = None, *, concurrent: int = 1) -> RunCost:
    """Estimate the cost of ``case`` and refuse it when it exceeds ``limits``.

    Parameters
    ----------
    case
        A validated case.
    limits
        The limits (default :meth:`Limits.default`).
    concurrent
        Runs at once (worker processes), for the memory limit.

    Returns
    -------
    RunCost
        The estimate.

    Raises
    ------
    CaseErrors
        One :class:`~pantocat.errors.CaseError` per exceeded limit, naming the field.
    """
    cost = estimate_cost(case)
    errors = cost_errors(case, cost, Limits.default() if limits is None else limits,
                         concurrent=concurrent)
    if errors:
        raise CaseErrors(errors)
    return cost
