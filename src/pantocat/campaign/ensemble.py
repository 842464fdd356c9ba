"""An ensemble backend of the campaign engine: a design point's samples stepped together.

The CPU backend (the default) runs each sample on its own (:func:`pantocat.campaign.run.run_task`
through :mod:`pantocat.campaign.executors`). An ensemble backend (the GPU's,
:class:`pantocat.dynamics.gpu.GpuEnsemble`, given to :func:`pantocat.campaign.run.run_campaign`
as ``stepper``) takes a design point's samples in batches: each sample's inputs are drawn and
its run prepared on the CPU (statics, contact-wire offsets, factor, dropper columns; in
``workers`` processes), the batch is stepped together by the backend, and every sample's row,
signals and verdicts are then made and stored by the CPU path's own code
(:func:`pantocat.campaign.sampling.run_campaign_sample` with the result handed in), so the rows,
the resume and the report are the same in form.

This module does not import the backend: the caller (the command line) does, so that the CPU
path never loads a GPU toolkit.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import xarray as xr

from pantocat.campaign.irregularities import SampleContext, SampleInputs
from pantocat.campaign.sampling import (
    RowFeatures,
    SystemCache,
    inputs_on_cover,
    line_result,
    run_campaign_sample,
    sample_cover,
    sample_rng,
)
from pantocat.campaign.spec import NOMINAL, Campaign, point_case
from pantocat.dynamics import _kernels as kernels
from pantocat.dynamics.domain import DomainReport
from pantocat.dynamics.simulate import PreparedRun, prepare, to_dataset
from pantocat.errors import CaseError
from pantocat.model.case import Case
from pantocat.model.validation import validate_case_data

ENSEMBLE_KINDS = ("installation", "height_spectrum")
"""Irregularity kinds an ensemble backend runs: they change only the catenary's geometry (its
built contact-wire heights), so a design point's samples share the mesh, the droppers, the
pantograph and the run."""


class EnsembleStepper(Protocol):
    """What the campaign engine needs of an ensemble backend."""

    name: str
    """The backend's name (``"gpu"``), for messages."""

    def check(self, case: Case) -> None:
        """Raise a :class:`~pantocat.errors.CaseError` naming the field of ``case`` the
        backend does not model."""
        ...

    def batch_size(self, run: PreparedRun) -> int:
        """How many runs like ``run`` one batch may hold."""
        ...

    def run(self, runs: Sequence[PreparedRun]) -> list[tuple[kernels.Recorder, float] | Exception]:
        """Step the runs; per run its recorder and stepping wall time [s], or its error."""
        ...


def check_ensemble(campaign: Campaign, base: Case, stepper: EnsembleStepper, *,
                   features: RowFeatures | None = None, scheduler: str | None = None,
                   local_cluster: int | None = None) -> None:
    """Refuse, before anything is written, a campaign the ensemble backend cannot run.

    Parameters
    ----------
    campaign, base
        The campaign and its base case.
    stepper
        The backend.
    features, scheduler, local_cluster
        The other options of :func:`pantocat.campaign.run.run_campaign`.

    Raises
    ------
    CaseError
        Naming the field: ``irregularity.kind`` (not one of :data:`ENSEMBLE_KINDS`),
        ``features``, ``scheduler`` / ``local_cluster`` (the backend runs in this process), or
        the case field the backend does not model (its ``check``).
    """
    kind = campaign.irregularity.kind
    if kind not in ENSEMBLE_KINDS:
        raise CaseError("irregularity.kind", kind, f"one of {', '.join(ENSEMBLE_KINDS)} with "
                        f"--backend {stepper.name} (other kinds: --backend cpu)")
    if features is not None:
        raise CaseError("features", type(features).__name__,
                        f"none with --backend {stepper.name}")
    if scheduler is not None or local_cluster is not None:
        raise CaseError("scheduler/local_cluster", scheduler or local_cluster,
                        f"none with --backend {stepper.name} (it runs in this process)")
    for point in campaign.design_points:
        stepper.check(point_case(base, point))


@dataclass(frozen=True)
class _Job:
    """One sample to prepare (picklable: crosses to worker processes)."""

    campaign_json: str
    base_json: str
    point: str
    index: int


@dataclass(frozen=True)
class PreparedSample:
    """A sample drawn and prepared on the CPU, ready to be stepped on the device."""

    inputs: SampleInputs
    """The sample's inputs on the whole line (its row and statistics are taken from these)."""
    run: PreparedRun
    """The run to step: on the design point's kept spans where the domain is trimmed."""
    report: DomainReport | None
    """The sample's own domain report on the kept spans (None: the run is the full line)."""
    cover: DomainReport | None
    """The design point's kept range (:func:`pantocat.campaign.sampling.sample_cover`)."""


def prepare_sample(job: _Job) -> PreparedSample | Exception:
    """Draw a sample's inputs and prepare its run (worker entry point) on the same kept spans
    as the CPU path (:func:`pantocat.campaign.sampling.inputs_on_cover`); its error instead of
    raising."""
    try:
        campaign = Campaign.model_validate_json(job.campaign_json)
        base = validate_case_data(json.loads(job.base_json))
        point = campaign.point(job.point)
        case = point_case(base, point)
        rng = None if job.index == NOMINAL else sample_rng(campaign, job.index)
        inputs = campaign.irregularity.draw(
            case, point, SampleContext(job.index, campaign.samples, rng, None))
        if inputs.contact_wire_section is not None or inputs.aerodynamic_force is not None \
                or inputs.base_motion is not None:
            raise CaseError("irregularity.kind", campaign.irregularity.kind,
                            "a kind that changes only the catenary's geometry")
        cover = sample_cover(campaign, base, point, inputs)
        run, report = inputs_on_cover(inputs, cover)
        shared = SystemCache(1).get(run.case)
        prepared = prepare(run.case, shared=shared, contact_wire_offset=run.contact_wire_offset)
        return PreparedSample(inputs, prepared, report, cover)
    except Exception as exc:  # a failing sample is recorded, the campaign goes on
        return exc


def run_ensemble(campaign: Campaign, base: Case, tasks: Sequence[Any], stepper: EnsembleStepper,
                 store: Callable[[dict[str, Any], dict[str, Any] | None], None],
                 on_done: Callable[[Any, dict[str, Any]], None],
                 execute: Callable[..., None], workers: int | None = None) -> None:
    """Run campaign tasks (objects with ``point`` and ``index``) design point by design point,
    in batches on the backend; store and report each sample as its batch ends.

    Parameters
    ----------
    campaign, base
        The campaign and its base case (already checked by :func:`check_ensemble`).
    tasks
        The runs to do (:class:`pantocat.campaign.run.CampaignTask`).
    stepper
        The backend.
    store
        ``store(row, signals)``: writes a finished sample (signals first, then its row).
    on_done
        ``on_done(task, row)`` after each stored sample (progress).
    execute
        The engine's executor (:func:`pantocat.campaign.executors.execute`), which prepares the
        samples in ``workers`` processes.
    workers
        Local worker processes for the preparation (None: all cores).
    """
    campaign_json = campaign.model_dump_json()
    base_json = json.dumps(base.model_dump(mode="json"))
    for point in campaign.design_points:
        pending = [t for t in tasks if t.point == point.name]
        size = 0
        while pending:
            prepared: dict[int, PreparedSample | Exception] = {}
            if size == 0:  # the point's first sample, prepared here, sets the batch size
                first = pending[0]
                outcome = prepare_sample(_Job(campaign_json, base_json, point.name, first.index))
                prepared[first.index] = outcome
                if not isinstance(outcome, Exception):
                    size = max(1, stepper.batch_size(outcome.run))
                batch, pending = pending[:max(size, 1)], pending[max(size, 1):]
            else:
                batch, pending = pending[:size], pending[size:]

            def done(job: _Job, outcome: PreparedSample | Exception,
                     prepared: dict[int, Any] = prepared) -> None:
                prepared[job.index] = outcome

            def lost(job: _Job, reason: str, prepared: dict[int, Any] = prepared) -> None:
                prepared[job.index] = RuntimeError(reason)

            jobs = [_Job(campaign_json, base_json, point.name, t.index) for t in batch
                    if t.index not in prepared]
            if jobs:
                execute(jobs, prepare_sample, done, lost, workers=workers)
            ready = [(i, o) for i, o in prepared.items() if not isinstance(o, Exception)]
            results: dict[int, tuple[kernels.Recorder, float] | Exception] = {}
            if ready:
                try:
                    outcomes = stepper.run([o.run for _, o in ready])
                except Exception as exc:  # the whole batch fails: its rows say why
                    outcomes = [exc] * len(ready)
                results = {i: out for (i, _), out in zip(ready, outcomes, strict=True)}
            for task in batch:
                row, signals = _sample_row(campaign, base, point.name, task.index,
                                           prepared.get(task.index, RuntimeError("not run")),
                                           results.get(task.index))
                store(row, signals)
                on_done(task, row)


def _sample_row(campaign: Campaign, base: Case, point_name: str, index: int,
                prepared: PreparedSample | Exception,
                result: tuple[kernels.Recorder, float] | Exception | None
                ) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """A sample's row and signals by the CPU path's code, with its result handed in."""
    inputs = None if isinstance(prepared, Exception) else prepared.inputs

    def simulate(_: SampleInputs) -> xr.Dataset:
        if isinstance(prepared, Exception):
            raise prepared
        if isinstance(result, Exception):
            raise result
        assert result is not None
        rec, wall = result
        return line_result(to_dataset(prepared.run, rec, wall), prepared.inputs,
                           prepared.report, prepared.cover)

    row, signals, _ = run_campaign_sample(campaign, base, campaign.point(point_name), index,
                                          inputs=inputs, simulate=simulate)
    return row, signals
