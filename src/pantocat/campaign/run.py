"""Running a campaign: every (design point, sample) and the nominal runs, streamed to its
directory (:mod:`pantocat.campaign.store`) by the one executor
(:mod:`pantocat.campaign.executors`), resumable.

A chained kind (wear) runs its chain here first, in order: the first design point's samples,
each on the state the ones before it left (Vo Van 2014 §3.2); every other run is independent
and goes to the executor.
"""

from __future__ import annotations

import contextlib
import json
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from pantocat.campaign.ensemble import EnsembleStepper, check_ensemble, run_ensemble
from pantocat.campaign.executors import check_executor, execute
from pantocat.campaign.sampling import RowFeatures, failed_row, run_campaign_sample
from pantocat.campaign.spec import NOMINAL, Campaign, campaign_cost, point_case
from pantocat.campaign.store import (
    CAMPAIGN_FILE,
    PARTS_DIR,
    WEAR_DIR,
    campaign_record,
    create_signal_store,
    gather,
    part_path,
    read_wear_state,
    write_campaign_record,
    write_row,
    write_signals,
    write_status,
    write_wear_state,
)
from pantocat.dynamics.cost import Limits
from pantocat.errors import CaseError, OutputError
from pantocat.io.atomic import output_error
from pantocat.io.lock import LOCK_FILE, directory_lock
from pantocat.model.case import Case
from pantocat.model.validation import validate_case_data


@dataclass(frozen=True)
class CampaignTask:
    """One run for a worker: the campaign and base case as JSON (cheap to send), the design
    point, the sample index, the campaign directory and the row's extra features (if any)."""

    campaign_json: str
    base_json: str
    point: str
    index: int
    directory: str
    features: RowFeatures | None = None


def run_task(task: CampaignTask) -> dict[str, Any]:
    """Run one sample and store it, signals first, then its row (worker entry point: this
    process, a spawned process or a Dask task); return the row."""
    campaign = Campaign.model_validate_json(task.campaign_json)
    base = validate_case_data(json.loads(task.base_json))
    directory = Path(task.directory)
    point = campaign.point(task.point)
    state = None
    if campaign.irregularity.chained:
        try:
            state = read_wear_state(directory, task.index)
        except CaseError as exc:
            row = failed_row(campaign, task.point, task.index, str(exc))
            write_row(directory, row)
            return row
    row, signals, _ = run_campaign_sample(campaign, base, point, task.index, state,
                                          features=task.features)
    _store(directory, campaign, row, signals)
    return row


def _store(directory: Path, campaign: Campaign, row: dict[str, Any],
           signals: dict[str, Any] | None) -> None:
    """Store a finished run: its signals first, then its row (the commit mark)."""
    try:
        if campaign.signals and signals is not None:
            write_signals(directory, row["design_point"], row["sample"], signals)
        write_row(directory, row)
    except OSError as exc:  # a full disk: name the campaign directory, not a chunk file
        raise output_error(directory, exc) from exc


def run_campaign(campaign: Campaign, base: Case, output: Path | str, *,
                 workers: int | None = None, resume: bool = False,
                 scheduler: str | None = None, local_cluster: int | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 features: RowFeatures | None = None,
                 notice: Callable[[str], None] | None = None,
                 limits: Limits | None = None, stepper: EnsembleStepper | None = None) -> Path:
    """Run every (design point, sample) and the nominal runs; return ``statistics.parquet``.

    Parameters
    ----------
    campaign, base
        The campaign and its base case (:func:`pantocat.campaign.spec.load_campaign`).
    output
        The campaign directory: new or empty, or with ``resume`` one made from the same
        campaign and case, whose finished samples are kept.
    workers
        Local worker processes (default all cores; 1 runs here).
    scheduler, local_cluster
        Run on the Dask scheduler at ``scheduler`` (``tcp://HOST:PORT``) or on a local cluster
        of that many worker processes; the workers must see ``output`` (a shared file system).
    progress
        ``progress(done, total)`` runs, called at the start and after each run.
    features
        Extra row columns computed from each sample's result
        (:class:`~pantocat.campaign.sampling.RowFeatures`; the digital twin's training
        campaigns). Its ``record()`` is stored with the campaign: a resume must give the same.
    notice
        Called with a one-line message when the lock of a process that died is taken over
        (default: a :class:`UserWarning`).
    limits
        The most one run may cost (:class:`pantocat.dynamics.cost.Limits`; default: half of
        this machine's memory for all local workers together, an hour per run), checked
        before anything is written (:func:`pantocat.campaign.spec.campaign_cost`).
    stepper
        An ensemble backend (:mod:`pantocat.campaign.ensemble`, e.g.
        :class:`pantocat.dynamics.gpu.GpuEnsemble`): each design point's samples are prepared
        in ``workers`` processes and stepped together by it; None: each sample on its own (the
        CPU backend).

    Each sample's result depends on its seed only, so every way of running gives the same
    rows. A run that fails is recorded with its error and the campaign goes on; a worker that
    dies fails only its own sample. Ctrl-C or SIGTERM stop the campaign at once (the running
    samples are dropped, to run again on a resume) with ``status.json`` saying
    ``interrupted``; the finished samples stay, and so they do when the disk fills up
    (:class:`~pantocat.errors.OutputError`). One process at a time writes the directory: it
    holds ``pantocat.lock`` (:func:`pantocat.io.lock.directory_lock`) while it runs, and its
    worker processes die with it.

    Returns
    -------
    pathlib.Path
        ``output/statistics.parquet``: one row per run (design point, sample; forces in N,
        uplift in mm, speeds in km/h, as the column names say).

    Raises
    ------
    CaseError
        Naming ``output`` (not new or empty, or owned by another live process) or ``resume``
        (not a directory of the same campaign and case), or the executor's options
        (``workers``, ``scheduler``, ``local_cluster``).
    OutputError
        When the file system refuses a write (full, read-only); the finished samples stay.
    """
    n_local = check_executor(workers, scheduler, local_cluster)
    if stepper is not None:
        check_ensemble(campaign, base, stepper, features=features, scheduler=scheduler,
                       local_cluster=local_cluster)
    # runs at once on this machine: the local workers (or cluster), one per remote worker
    here = local_cluster or 1 if scheduler is not None or local_cluster is not None else n_local
    campaign_cost(campaign, base, limits, concurrent=min(
        here, (campaign.samples + 1) * len(campaign.design_points)))
    output = Path(output)
    if not resume:
        if output.exists() and not output.is_dir():
            raise CaseError("output", str(output), "a new or empty directory (or `resume` to "
                            "continue the campaign there)")
        try:
            output.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise output_error(output, exc) from exc
    elif not output.is_dir():
        raise CaseError("resume", str(output), f"a campaign directory (with {CAMPAIGN_FILE})")

    def warn(message: str) -> None:
        warnings.warn(message, stacklevel=3)

    with directory_lock(output, notice=notice or warn):
        return _run_locked(campaign, base, output, workers=workers, resume=resume,
                           scheduler=scheduler, local_cluster=local_cluster, progress=progress,
                           features=features, stepper=stepper)


def _run_locked(campaign: Campaign, base: Case, output: Path, *, workers: int | None,
                resume: bool, scheduler: str | None, local_cluster: int | None,
                progress: Callable[[int, int], None] | None,
                features: RowFeatures | None, stepper: EnsembleStepper | None = None) -> Path:
    """:func:`run_campaign` in its directory, once it holds the directory's lock."""
    if resume:
        try:
            stored = json.loads((output / CAMPAIGN_FILE).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            raise CaseError("resume", str(output), "a campaign directory (with "
                            f"{CAMPAIGN_FILE})") from None
        if stored != campaign_record(campaign, base, features):
            raise CaseError("resume", str(output), "a directory of the same campaign and "
                            "base case (the campaign file or the case changed)")
    else:
        if any(p.name != LOCK_FILE for p in output.iterdir()):
            raise CaseError("output", str(output), "a new or empty directory (or `resume` to "
                            "continue the campaign there)")
        write_campaign_record(output, campaign, base, features)
    (output / PARTS_DIR).mkdir(parents=True, exist_ok=True)
    for folder in (PARTS_DIR, WEAR_DIR):  # temporaries of killed processes: we hold the lock
        for leftover in (output / folder).glob(".*.tmp"):
            with contextlib.suppress(OSError):
                leftover.unlink()
    if campaign.signals:
        create_signal_store(output, campaign, base)
    runs = [(p.name, i) for p in campaign.design_points
            for i in (NOMINAL, *range(campaign.samples))]
    started = datetime.now(UTC).isoformat(timespec="seconds")
    done = sum(1 for name, i in runs if part_path(output, name, i).exists())
    total = len(runs)

    def counts() -> dict[str, int]:
        return {"total": total, "done": done, "pending": total - done}

    def advance(*_: object) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    def lost(task: CampaignTask, reason: str) -> None:
        write_row(output, failed_row(campaign, task.point, task.index, reason))
        advance()

    write_status(output, "running", started, counts())
    if progress is not None:
        progress(done, total)
    try:
        if campaign.irregularity.chained:
            _run_chain(campaign, base, output, advance, features)
        campaign_json = campaign.model_dump_json()
        base_json = json.dumps(base.model_dump(mode="json"))
        tasks = [CampaignTask(campaign_json, base_json, name, index, str(output), features)
                 for name, index in runs if not part_path(output, name, index).exists()]
        if stepper is None:
            execute(tasks, run_task, advance, lost, workers=workers, scheduler=scheduler,
                    local_cluster=local_cluster)
        else:  # an ensemble backend: a design point's samples stepped together
            run_ensemble(campaign, base, tasks, stepper,
                         lambda row, signals: _store(output, campaign, row, signals), advance,
                         execute, workers)
    except BaseException:  # Ctrl-C, SIGTERM, a full disk or an error of ours: the finished
        # samples stay; a status that cannot be written (the disk is full) says "running"
        with contextlib.suppress(OSError, OutputError):
            write_status(output, "interrupted", started, counts())
        raise
    write_status(output, "finished", started, counts())
    return gather(output)


def _run_chain(campaign: Campaign, base: Case, output: Path, advance: Callable[[], None],
               features: RowFeatures | None = None) -> None:
    """Run a chained kind's chain: the first design point's samples in order, each on the
    state the ones before it left (wear: the wire they wore, Vo Van 2014 §3.2), writing the next
    state before each row; resumable."""
    point = campaign.design_points[0]
    case = point_case(base, point)
    (output / WEAR_DIR).mkdir(exist_ok=True)
    for index in range(campaign.samples):
        if part_path(output, point.name, index).exists():
            continue
        try:
            state = read_wear_state(output, index)
        except CaseError as exc:
            write_row(output, failed_row(campaign, point.name, index, str(exc)))
            advance()
            continue
        row, signals, result = run_campaign_sample(campaign, base, point, index, state,
                                                   features=features)
        if result is not None and index + 1 < campaign.samples:
            write_wear_state(output, index + 1,
                             campaign.irregularity.next_state(case, result, state, index,
                                                             campaign.samples))
        _store(output, campaign, row, signals)
        advance()
