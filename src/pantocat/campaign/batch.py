"""Batches: runs of one base case that share its catenary matrices, on the one executor.

A batch runs N *samples* of one base case. Every sample may change what does not enter the
catenary matrices (the pantograph, the speed, the run's start and end, the contact stiffness, the
output interval, the statistics settings), add a vertical offset to the contact wire's static
height, and carry a seed; the catenary, the element length, the time step and the integrator are
those of the base case (:func:`pantocat.system.shared.shared_key`), so the matrices, their
factorizations and the dropper influence columns are built once per process
(:func:`pantocat.system.shared.prepare_shared`) and reused by every sample. Unless the base
case sets ``run.domain = "full"``, every sample runs on one trimmed line shared by the batch
(:func:`batch_domain`: the union of the samples' kept spans, issue 18 item 1), each with its
own shortened pass, and its results are stored in the line's coordinates.

Every sample is checked before anything is written. The output directory then holds::

    batch.json       base case, started / finished times, status of every sample
    samples.json     the samples as given (overrides, seeds, offsets), written once
    case.toml        the fully resolved base case
    statistics.csv   one row per finished sample (ok or failed), rewritten after each one
    samples/NAME/    statistics.json (+ result.nc with the signals), written atomically the
                     moment the sample finishes

``batch.json`` and ``statistics.csv`` are replaced atomically after every sample, so a batch that
is interrupted (Ctrl-C, SIGTERM: status ``interrupted``) or killed outright (SIGKILL, power loss:
status still ``running``) leaves a consistent record of what finished; a sample directory may
exist for a sample that finished in the instant before a kill and is not yet in the record.
A sample that raises (a static equilibrium that fails, a diverging solution, anything) is
recorded as ``failed`` with its error and the batch goes on.

:func:`run_sample` runs one sample on a given shared system; :func:`run_batch` hands the samples
to :func:`pantocat.campaign.executors.execute` (this process, or worker processes that each
build the shared system once and keep it, :data:`pantocat.campaign.sampling.PROCESS_CACHE`), so
a worker that dies fails only its own sample. The workers are started with the ``spawn``
method: a script that calls :func:`run_batch` with several workers needs the usual
``if __name__ == "__main__":`` guard. The samples themselves (files, speeds, checks) are in
:mod:`pantocat.campaign.samples`.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import shutil
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, Literal

import numpy as np

from pantocat import __version__
from pantocat.campaign.executors import check_executor, execute
from pantocat.campaign.samples import PlannedSample, Sample, check_samples
from pantocat.campaign.sampling import PROCESS_CACHE, error_text, trim_offset
from pantocat.dynamics.domain import (
    DomainReport,
    covering_domain,
    domain_on,
    shift_result,
    trim_case,
)
from pantocat.dynamics.simulate import integrate, prepare, to_dataset
from pantocat.errors import PantocatError
from pantocat.io.atomic import atomic_directory, check_output, write_text_atomic
from pantocat.io.case_file import dump_case
from pantocat.io.results import statistics_summary, write_run
from pantocat.model.case import Case
from pantocat.signals.statistics import contact_force_statistics
from pantocat.system.shared import SharedSystem, prepare_shared

BATCH_FILE = "batch.json"
SAMPLES_FILE = "samples.json"
CASE_FILE = "case.toml"
TABLE_FILE = "statistics.csv"
SAMPLES_DIR = "samples"
STATISTIC_COLUMNS = ("mean_N", "std_N", "stat_max_N", "stat_min_N", "max_N", "min_N",
                     "max_uplift_support_mm", "contact_loss_pct", "simulated_s", "wall_s")
TABLE_COLUMNS = ("name", "status", *STATISTIC_COLUMNS, "error")

Status = Literal["ok", "failed"]


@dataclass(frozen=True)
class SampleOutcome:
    """What :func:`run_sample` returns.

    ``statistics`` is the content of the sample's ``statistics.json`` (None when it failed);
    ``error`` the message of the exception that stopped it and ``traceback`` its traceback
    (only for exceptions that are not one of pantocat's deliberate errors); ``elapsed_s`` the
    wall time of the whole sample (initial equilibrium, time loop, statistics, files).
    """

    name: str
    status: Status
    statistics: dict[str, Any] | None
    error: str | None
    traceback: str | None
    elapsed_s: float

    def table_row(self) -> dict[str, Any]:
        """The sample's row of ``statistics.csv`` (statistics None when failed)."""
        stats = self.statistics or {}
        return {"name": self.name, "status": self.status,
                **{key: stats.get(key) for key in STATISTIC_COLUMNS}, "error": self.error}


@dataclass(frozen=True)
class BatchSummary:
    """The outcome of :func:`run_batch`: one :class:`SampleOutcome` per sample, in order."""

    output: Path
    samples: tuple[SampleOutcome, ...]
    wall_s: float
    workers: int

    @property
    def n_samples(self) -> int:
        return len(self.samples)

    @property
    def n_ok(self) -> int:
        return sum(s.status == "ok" for s in self.samples)

    @property
    def n_failed(self) -> int:
        return sum(s.status == "failed" for s in self.samples)

    @property
    def ok(self) -> bool:
        """True if every sample finished without error."""
        return self.n_failed == 0

    @property
    def samples_per_minute(self) -> float:
        return 60.0 * self.n_samples / self.wall_s if self.wall_s > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON (the statistics of each sample are those of statistics.csv)."""
        return {
            "output": str(self.output), "n_samples": self.n_samples, "n_ok": self.n_ok,
            "n_failed": self.n_failed, "wall_s": self.wall_s,
            "samples_per_minute": _finite(self.samples_per_minute), "workers": self.workers,
            "samples": [{**s.table_row(), "elapsed_s": s.elapsed_s} for s in self.samples],
        }


# ---- one sample -------------------------------------------------------------------------------


def run_sample(shared: SharedSystem, case: Case, sample: Sample, directory: Path | None = None,
               *, signals: bool = True, domain: DomainReport | None = None) -> SampleOutcome:
    """Run one sample on a shared system; never raises for a failing sample.

    ``case`` is the sample's case (the base case with the sample's overrides). Without
    ``domain`` it runs on the full line and must match ``shared``
    (:func:`pantocat.system.shared.shared_key`); with ``domain`` (the sample's report on the
    batch's kept range, :func:`pantocat.dynamics.domain.domain_on`) it runs on the kept
    spans, ``shared`` must match the trimmed case, and the result is put back into the line's
    coordinates (:func:`pantocat.dynamics.domain.shift_result`). When ``directory`` is given, it
    receives ``statistics.json`` (and ``result.nc`` when ``signals``) atomically
    (:func:`pantocat.io.results.write_run`). Any exception (a static equilibrium that fails, a
    diverging solution, a file that cannot be written) gives a ``failed`` outcome with its
    message.
    """
    start = time.perf_counter()
    try:
        if domain is not None:
            prepared = prepare(trim_case(case, domain), shared=shared,
                               contact_wire_offset=trim_offset(sample.contact_wire_offset,
                                                               domain))
            recorder, wall = integrate(prepared)
            result = shift_result(to_dataset(prepared, recorder, wall), domain)
            result.attrs["domain_case_toml"] = result.attrs["case_toml"]
            result.attrs["case_toml"] = dump_case(case)
        else:
            prepared = prepare(case, shared=shared,
                               contact_wire_offset=sample.contact_wire_offset)
            recorder, wall = integrate(prepared)
            result = to_dataset(prepared, recorder, wall)
            result.attrs.update({"domain": "full", "domain_reason": (
                "run.domain = 'full' or the batch's runs cut nothing")})
        result.attrs["sample_name"] = sample.name
        if sample.seed is not None:
            result.attrs["sample_seed"] = int(sample.seed)
        if sample.contact_wire_offset is not None:
            result.attrs["contact_wire_offset_position_m"] = np.asarray(
                sample.contact_wire_offset[0], dtype=float)
            result.attrs["contact_wire_offset_m"] = np.asarray(sample.contact_wire_offset[1],
                                                               dtype=float)
        if directory is not None:
            # overwrite: a retried sample may meet the output of a worker that died after
            # writing it
            summary = write_run(directory, result, case, overwrite=True, signals=signals,
                                resolved_case=False, extra={"sample": sample.to_dict()})
        else:
            stats = contact_force_statistics(result, case.statistics)
            summary = {**statistics_summary(result, stats, case), "sample": sample.to_dict()}
    except Exception as exc:
        trace = None if isinstance(exc, PantocatError) else traceback.format_exc()
        message = str(exc) if isinstance(exc, PantocatError) else f"{type(exc).__name__}: {exc}"
        return SampleOutcome(sample.name, "failed", None, message, trace,
                             time.perf_counter() - start)
    return SampleOutcome(sample.name, "ok", summary, None, None, time.perf_counter() - start)


@dataclass(frozen=True, eq=False)
class BatchTask:
    """One sample for a worker: its position in the batch, its case, the sample, its directory
    and whether to write its signals."""

    index: int
    case: Case
    sample: Sample
    directory: Path | None
    signals: bool
    domain: DomainReport | None = None
    """The sample's report on the batch's kept range (None: the full line)."""


def run_batch_task(task: BatchTask) -> SampleOutcome:
    """Run one sample on this process's shared system of its case (worker entry point)."""
    try:
        run_case = task.case if task.domain is None else trim_case(task.case, task.domain)
        shared = PROCESS_CACHE.get(run_case)
    except Exception as exc:  # the sample fails, the batch goes on
        return _failed(task.sample.name, error_text(exc))
    return run_sample(shared, task.case, task.sample, task.directory, signals=task.signals,
                      domain=task.domain)


def batch_domain(planned: Sequence[PlannedSample]) -> DomainReport | None:
    """The kept range shared by a batch's samples (:func:`pantocat.dynamics.domain.
    covering_domain` of every sample whose case does not set ``run.domain = "full"``): one
    trimmed line, so one factorization serves them all (a batch of one sample runs exactly as
    ``pantocat.simulate`` runs its case). None when no sample trims or nothing can be cut."""
    cases = [p.case for p in planned if p.case.run.domain != "full"]
    if not cases:
        return None
    try:
        cover = covering_domain(cases)
    except (ValueError, ArithmeticError):  # a case the rule cannot judge: the full line
        return None
    return cover if cover.trimmed else None


# ---- the batch ----------------------------------------------------------------------------------


def run_batch(case: Case, samples: Iterable[Sample], output: Path | str, *,
              workers: int | None = None, signals: bool = True, overwrite: bool = False,
              progress: Callable[[int, int], None] | None = None) -> BatchSummary:
    """Run ``samples`` of ``case`` sharing its catenary matrices; stream results to ``output``.

    Parameters
    ----------
    case
        The base case every sample changes.
    samples
        The samples (:func:`~pantocat.campaign.samples.load_samples`): changed case fields,
        a seed, a contact-wire offset [m].
    output
        The batch directory (one result directory per sample, and the summary).
    workers
        Worker processes (default: all cores; never more than there are samples). ``1`` runs
        every sample in this process, one after the other.
    signals
        Also write each sample's signals (``result.nc``); otherwise its statistics only.
    overwrite
        Replace an existing non-empty ``output`` directory (refused otherwise).
    progress
        ``progress(done, total)``, called once before the first sample and after each one.

    Every sample is checked first (:func:`~pantocat.campaign.samples.check_samples`), then the
    base case's shared system is built; a problem with either raises
    :class:`~pantocat.errors.CaseErrors` / :class:`~pantocat.errors.CaseError` before anything
    is written. See the module docstring for the files. A failing sample does not stop the
    batch: its outcome says why. The summary's wall time runs from the call (checks and set-up
    included).

    Returns
    -------
    BatchSummary
        One outcome per sample, in order (status, statistics or error), the output directory,
        the wall time [s] and the number of workers.
    """
    start = time.perf_counter()
    samples = list(samples)
    n_workers = check_executor(workers)
    planned = check_samples(case, samples)
    output = Path(output)
    check_output(output, overwrite)
    n_workers = min(n_workers, len(planned))
    # the base case's own problems (form finding) come out here, before anything is written;
    # the system is kept for the samples run here, and dropped when workers build their own
    cover = batch_domain(planned)
    # the base case's matrices are those of every sample: on the kept range, a trimmed
    # sample's (the base case itself need not lie inside the samples' range)
    first = next((p.case for p in planned if cover is not None and p.case.run.domain != "full"),
                 None)
    base = case if first is None or cover is None else trim_case(first, domain_on(first, cover))
    if n_workers == 1:
        PROCESS_CACHE.get(base)
    else:
        prepare_shared(base)
    record = _BatchRecord(output, case, planned, n_workers, signals)
    with atomic_directory(output, overwrite=overwrite) as staging:
        (staging / SAMPLES_DIR).mkdir()
        write_text_atomic(staging / CASE_FILE, dump_case(case))
        record.write(staging)
        write_text_atomic(staging / SAMPLES_FILE, json.dumps(
            [item.sample.to_dict() for item in planned], indent=1, allow_nan=False) + "\n")
    total = len(planned)
    done = 0

    def finished(task: BatchTask, outcome: SampleOutcome) -> None:
        nonlocal done
        record.finish(task.index, outcome)
        done += 1
        if progress is not None:
            progress(done, total)

    def lost(task: BatchTask, reason: str) -> None:
        finished(task, _failed(task.sample.name, reason))

    tasks = [BatchTask(item.index, item.case, item.sample,
                       record.sample_directory(item.sample.name), signals,
                       None if cover is None or item.case.run.domain == "full"
                       else domain_on(item.case, cover)) for item in planned]
    try:
        if progress is not None:
            progress(0, total)
        execute(tasks, run_batch_task, finished, lost, workers=n_workers)
    except BaseException:  # Ctrl-C, SIGTERM (the executor makes it SystemExit) or our error
        record.close("interrupted")
        raise
    record.close("finished")
    outcomes = tuple(record.outcomes[item.index] for item in planned)
    return BatchSummary(output, outcomes, time.perf_counter() - start, n_workers)


def _failed(name: str, message: str, trace: str | None = None) -> SampleOutcome:
    return SampleOutcome(name, "failed", None, message, trace, 0.0)
class _BatchRecord:
    """``batch.json`` and ``statistics.csv`` of a running batch, replaced atomically on every
    change."""

    def __init__(self, output: Path, case: Case, planned: list[PlannedSample], workers: int,
                 signals: bool) -> None:
        self.output = output
        self.planned = planned
        self.outcomes: dict[int, SampleOutcome] = {}
        self.data: dict[str, Any] = {
            "pantocat_version": __version__,
            "status": "running",
            "started": _now(),
            "finished": None,
            "workers": workers,
            "signals": signals,
            "counts": {"total": len(planned), "ok": 0, "failed": 0, "pending": len(planned)},
            "case_toml": dump_case(case),
            # the samples' offsets are in samples.json: this file is rewritten after each sample
            "samples": [{"name": item.sample.name, "set": dict(item.sample.overrides),
                         "seed": item.sample.seed,
                         "contact_wire_offset": item.sample.contact_wire_offset is not None,
                         "status": "pending", "error": None, "elapsed_s": None}
                        for item in planned],
        }
        self._slot = {item.index: k for k, item in enumerate(planned)}

    def sample_directory(self, name: str) -> Path:
        return self.output / SAMPLES_DIR / name

    def finish(self, index: int, outcome: SampleOutcome) -> None:
        if index in self.outcomes:  # recorded already (an interruption while finishing)
            return
        self.outcomes[index] = outcome
        entry = self.data["samples"][self._slot[index]]
        entry.update(status=outcome.status, error=outcome.error, elapsed_s=outcome.elapsed_s)
        if outcome.traceback:
            entry["traceback"] = outcome.traceback
        counts = self.data["counts"]
        counts[outcome.status] += 1
        counts["pending"] -= 1
        self.write(self.output)

    def close(self, status: str) -> None:
        self.data.update(status=status, finished=_now())
        # staging directories of samples whose worker died (the workers have stopped by now)
        for stale in (self.output / SAMPLES_DIR).glob(".*.partial-*"):
            shutil.rmtree(stale, ignore_errors=True)
        with contextlib.suppress(OSError):  # keep the original error if the disk is the problem
            self.write(self.output)

    def write(self, directory: Path) -> None:
        if not directory.is_dir():
            return
        rows = [self.outcomes[item.index].table_row() for item in self.planned
                if item.index in self.outcomes]
        write_text_atomic(directory / TABLE_FILE, _csv(rows))
        write_text_atomic(directory / BATCH_FILE,
                      json.dumps(self.data, indent=2, allow_nan=False) + "\n")


def _csv(rows: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(TABLE_COLUMNS)
    for row in rows:
        writer.writerow([_cell(row[key]) for key in TABLE_COLUMNS])
    return buffer.getvalue()


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return " ".join(str(value).split()) if isinstance(value, str) else str(value)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


__all__ = ["BATCH_FILE", "STATISTIC_COLUMNS", "TABLE_COLUMNS", "TABLE_FILE", "BatchSummary",
           "BatchTask", "SampleOutcome", "run_batch", "run_batch_task", "run_sample"]
