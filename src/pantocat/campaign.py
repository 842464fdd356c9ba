"""Monte Carlo campaigns of irregular lines and trains (seed 000, seed 002 §2.3.1.3).

A campaign file (TOML) names a base case, an irregularity, design points and a sample count::

    schema_version = 1
    case = "en50318-2002"          # catalog case or case file (relative to this file)
    samples = 100
    seed = 20141                   # root seed: sample i always gets SeedSequence child i

    [irregularity]
    kind = "installation"          # installation | height_spectrum | aerodynamic
    level = 2                      # installation: seed 002 level 1-3 (or sigma_dropper_m,
                                   # sigma_mast_m); the other kinds: psd = {frequency, value}

    [[design_points]]
    name = "v300"
    speed_kmh = 300.0              # optional overrides of the base case
    static_force = 120.0

Sample i of every design point uses the same irregular line (child i of the root seed), so
design points can be correlated sample by sample (seed 000 eq 6.1; for the aerodynamic kind the
force signal also depends on the run's duration, so design points of other speeds draw other
realizations, and every pantograph of a train gets the same signal); each design point also gets
the nominal run (no irregularity) for Mnom. Results stream into the campaign directory: every
finished sample writes its statistics row atomically as ``parts/<design>-<i>.parquet`` (a failed
sample a row with its error), so an interrupted campaign resumes (``resume=True``) without
recomputing, losing or duplicating a sample; ``statistics.parquet`` gathers the rows when the
campaign ends. The campaign criteria (S1 ... Mnom) come from
:func:`pantocat.variability.criteria.campaign_criteria` (:func:`campaign_report`).
"""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
import os
import time
import tomllib
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import ValidationError, field_validator, model_validator

from pantocat.errors import CaseError, CaseErrors, PantocatError
from pantocat.model._base import FrozenModel, quantity
from pantocat.model.case import Case, replace

PARTS_DIR = "parts"
STATISTICS_FILE = "statistics.parquet"
CAMPAIGN_FILE = "campaign.json"
NOMINAL = -1
"""Sample index of a design point's nominal run (no irregularity)."""


class Spectrum(FrozenModel):
    """A one-sided PSD as a table (linear interpolation, zero outside)."""

    frequency: tuple[float, ...] = quantity(unit="Hz or 1/m", description="Frequencies, "
                                            "strictly increasing.", min_length=2)
    value: tuple[float, ...] = quantity(unit="N²/Hz or m²·m", description="PSD at each "
                                        "frequency, >= 0.", min_length=2)

    @model_validator(mode="after")
    def _table(self) -> Spectrum:
        if len(self.value) != len(self.frequency):
            raise ValueError("needs one value per frequency")
        if any(b <= a for a, b in zip(self.frequency, self.frequency[1:], strict=False)):
            raise ValueError("frequencies must be strictly increasing")
        if not all(np.isfinite(self.frequency)) or not all(np.isfinite(self.value)):
            raise ValueError("frequencies and values must be finite")
        if any(v < 0 for v in self.value):
            raise ValueError("PSD values must be >= 0")
        return self


class Irregularity(FrozenModel):
    """What varies from sample to sample."""

    kind: Literal["installation", "height_spectrum", "aerodynamic"] = quantity(
        unit="-", description="installation: dropper-length and mast-height errors (seed 002); "
        "height_spectrum: contact-wire heights from a spatial PSD (seed 000 §3.1); "
        "aerodynamic: a random force on the pantograph from a PSD in time (seed 000 §3.3).")
    level: int | None = quantity(None, unit="-", description="installation: seed 002 level "
                                 "1, 2 or 3.", ge=1, le=3)
    sigma_dropper_m: float | None = quantity(None, unit="m", description="installation: sigma "
                                             "of the dropper lengths (instead of level).",
                                             ge=0, le=0.05)
    sigma_mast_m: float | None = quantity(None, unit="m", description="installation: sigma of "
                                          "the mast heights (instead of level).", ge=0, le=0.1)
    psd: Spectrum | None = quantity(None, unit="-", description="height_spectrum (m²·m over "
                                    "1/m) or aerodynamic (N²/Hz over Hz): the PSD.")

    @model_validator(mode="after")
    def _complete(self) -> Irregularity:
        if self.kind == "installation":
            sigmas = (self.sigma_dropper_m, self.sigma_mast_m)
            if (self.level is None) == all(s is None for s in sigmas):
                raise ValueError("installation needs either level or both sigma_dropper_m and "
                                 "sigma_mast_m")
            if self.level is None and any(s is None for s in sigmas):
                raise ValueError("give both sigma_dropper_m and sigma_mast_m")
            if self.psd is not None:
                raise ValueError("installation takes level or sigmas, not a psd")
        else:
            if self.psd is None:
                raise ValueError(f"{self.kind} needs a psd table")
            if self.level is not None or self.sigma_dropper_m is not None or (
                    self.sigma_mast_m is not None):
                raise ValueError(f"{self.kind} takes a psd, not level or sigmas")
        return self


class DesignPoint(FrozenModel):
    """A point of the campaign's design: the base case with a few fields changed."""

    name: str = quantity(unit="-", description="Unique name (letters, digits, '-', '_').",
                         pattern=r"^[A-Za-z0-9][A-Za-z0-9_-]*$", max_length=40)
    speed_kmh: float | None = quantity(None, unit="km/h", description="Train speed.", gt=0,
                                       le=600)
    static_force: float | None = quantity(None, unit="N", description="Pantograph static "
                                          "force (the mean force of seed 000 §5).", gt=0, le=1000)


class Campaign(FrozenModel):
    """A validated campaign file (see the module docstring)."""

    schema_version: int = quantity(1, unit="-", description="Campaign-file schema.", strict=True)
    case: str = quantity(unit="-", description="Catalog case or case file of the base case.")
    samples: int = quantity(unit="-", description="Samples per design point.", ge=1, le=100000)
    seed: int = quantity(unit="-", description="Root seed (numpy SeedSequence).", ge=0,
                         le=2**63 - 1)
    irregularity: Irregularity = quantity(unit="-", description="What varies.")
    design_points: tuple[DesignPoint, ...] = quantity(unit="-", description="Design points.",
                                                      min_length=1, max_length=50)

    @field_validator("schema_version")
    @classmethod
    def _version(cls, version: int) -> int:
        if version != 1:
            raise ValueError("must be 1")
        return version

    @field_validator("design_points")
    @classmethod
    def _unique(cls, points: tuple[DesignPoint, ...]) -> tuple[DesignPoint, ...]:
        names = [p.name.lower() for p in points]
        if len(set(names)) != len(names):
            raise ValueError("design point names must be unique (ignoring case)")
        return points


def load_campaign(path: Path | str) -> tuple[Campaign, Case]:
    """Read and validate a campaign file and its base case (errors name the field)."""
    from pantocat.io.case_file import load_case

    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CaseError("campaign", str(path), f"a readable file ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CaseError("campaign", str(path), f"valid TOML ({exc})") from None
    try:
        campaign = Campaign.model_validate(data)
    except ValidationError as exc:
        raise CaseErrors([CaseError(".".join(str(p) for p in err["loc"]) or "campaign",
                                    err.get("input"), err["msg"])
                          for err in exc.errors()]) from None
    source = campaign.case
    local = path.parent / source
    base = load_case(local if local.suffix == ".toml" and local.is_file() else source)
    if campaign.irregularity.kind != "aerodynamic" and (
            base.catenary.overlap is not None or base.catenary.measured_geometry is not None):
        raise CaseError("irregularity.kind", campaign.irregularity.kind,
                        "'aerodynamic' for a base case with an overlap or a measured geometry "
                        "(the geometric kinds start from a design line)")
    for k, point in enumerate(campaign.design_points):
        try:
            point_case(base, point)  # every design point must make a valid case
        except CaseErrors as exc:
            raise CaseErrors([CaseError(f"design_points[{k}] ({point.name}): {e.field}",
                                        e.value, e.allowed) for e in exc.errors]) from None
    return campaign, base


def point_case(base: Case, point: DesignPoint) -> Case:
    """The base case with the design point's changes (validated)."""
    changes: dict[str, Any] = {}
    if point.speed_kmh is not None:
        changes["run.speed_kmh"] = point.speed_kmh
    if point.static_force is not None:
        changes["pantograph.static_force"] = point.static_force
    return replace(base, **changes) if changes else base


def sample_rng(campaign: Campaign, index: int) -> np.random.Generator:
    """The generator of sample ``index``: child ``index`` of the root SeedSequence."""
    child = np.random.SeedSequence(campaign.seed, spawn_key=(index,))
    return np.random.default_rng(child)


def run_one(campaign: Campaign, base: Case, point: DesignPoint, index: int) -> dict[str, Any]:
    """Simulate sample ``index`` (or the nominal run, :data:`NOMINAL`) of a design point and
    return its statistics row; never raises for a failing sample (the row holds the error)."""
    from pantocat.dynamics.simulate import integrate, prepare, to_dataset
    from pantocat.signals.statistics import contact_force_statistics
    from pantocat.variability.geometry import (
        UNCERTAINTY_LEVELS,
        installation_deviations,
        spectrum_geometry,
    )
    from pantocat.variability.random_signals import synthesize

    row: dict[str, Any] = {"design_point": point.name, "sample": index, "seed": campaign.seed,
                           "error": None}
    start = time.perf_counter()
    try:
        case = point_case(base, point)
        aero = None
        irr = campaign.irregularity
        if index != NOMINAL:
            rng = sample_rng(campaign, index)
            element = case.run.element_length
            if irr.kind == "installation":
                sigma_d, sigma_m = (UNCERTAINTY_LEVELS[irr.level] if irr.level is not None
                                    else (irr.sigma_dropper_m, irr.sigma_mast_m))
                assert sigma_d is not None and sigma_m is not None
                geometry = installation_deviations(case.catenary, element, sigma_d, sigma_m, rng)
                case = replace(case, **{"catenary.measured_geometry": geometry.model_dump()})
            elif irr.kind == "height_spectrum":
                assert irr.psd is not None
                geometry = spectrum_geometry(case.catenary, element,
                                             (irr.psd.frequency, irr.psd.value), rng)
                case = replace(case, **{"catenary.measured_geometry": geometry.model_dump()})
            else:
                assert irr.psd is not None
                aero = synthesize((irr.psd.frequency, irr.psd.value), case.run.n_steps + 1,
                                  case.run.time_step, rng)
        prepared = prepare(case, aerodynamic_force=aero)
        rec, wall = integrate(prepared)
        stats = contact_force_statistics(to_dataset(prepared, rec, wall), case.statistics)
        row.update(stats.to_dict())
    except Exception as exc:  # a failing sample is recorded, the campaign goes on
        row["error"] = (str(exc) if isinstance(exc, PantocatError)
                        else f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}")
    row["wall_s"] = time.perf_counter() - start
    return row


def _part_path(directory: Path, point: str, index: int) -> Path:
    label = "nominal" if index == NOMINAL else f"{index:06d}"
    return directory / PARTS_DIR / f"{point}-{label}.parquet"


def _write_row(path: Path, row: dict[str, Any]) -> None:
    """Write one statistics row as a Parquet file atomically (temporary file, then rename)."""
    import socket
    import uuid

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist([row])
    # unique across hosts and retries of the same task (Dask workers share the directory)
    temporary = path.with_name(f".{path.name}.{socket.gethostname()}.{uuid.uuid4().hex}.tmp")
    pq.write_table(table, temporary)
    os.replace(temporary, path)


def _run_and_write(campaign_json: str, base_json: str, point_name: str, index: int,
                   directory: str) -> dict[str, Any]:
    """Worker entry point (spawned process): run one sample and write its row."""
    from pantocat.io.case_file import validate_case_data

    campaign = Campaign.model_validate_json(campaign_json)
    base = validate_case_data(json.loads(base_json))
    point = next(p for p in campaign.design_points if p.name == point_name)
    row = run_one(campaign, base, point, index)
    _write_row(_part_path(Path(directory), point_name, index), row)
    return row


def run_campaign(campaign: Campaign, base: Case, output: Path | str, *,
                 workers: int | None = None, resume: bool = False,
                 scheduler: str | None = None, local_cluster: int | None = None,
                 progress: Callable[[int, int], None] | None = None) -> Path:
    """Run every (design point, sample) and the nominal runs; return ``statistics.parquet``.

    ``resume`` continues a campaign in ``output`` made from the same campaign and case: the
    samples already written are kept, the others run. Without it ``output`` must not exist or
    be empty. Where the samples run: ``workers`` local processes (default all cores; 1 runs
    here), or a Dask cluster, the running scheduler at ``scheduler`` (``tcp://HOST:PORT``) or a
    ``local_cluster`` of that many worker processes started for the campaign. The Dask workers
    must see ``output`` (a shared file system); each sample's result depends on its seed only,
    so every way of running gives the same rows.
    """
    if scheduler is not None and local_cluster is not None:
        raise CaseError("--scheduler/--local-cluster", [scheduler, local_cluster],
                        "one of them, not both")
    if local_cluster is not None and local_cluster < 1:
        raise CaseError("--local-cluster", local_cluster, "must be >= 1 worker")
    output = Path(output)
    record = {"campaign": campaign.model_dump(mode="json"),
              "case": base.model_dump(mode="json")}
    if resume:
        try:
            stored = json.loads((output / CAMPAIGN_FILE).read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            raise CaseError("--resume", str(output), "a campaign directory (with "
                            f"{CAMPAIGN_FILE})") from None
        if stored != record:
            raise CaseError("--resume", str(output), "a directory of the same campaign and "
                            "base case (the campaign file or the case changed)")
    else:
        if output.exists() and (not output.is_dir() or any(output.iterdir())):
            raise CaseError("-o/--output", str(output), "a new or empty directory (or "
                            "--resume to continue the campaign there)")
        output.mkdir(parents=True, exist_ok=True)
        temporary = output / f".{CAMPAIGN_FILE}.tmp"
        temporary.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        os.replace(temporary, output / CAMPAIGN_FILE)
    (output / PARTS_DIR).mkdir(parents=True, exist_ok=True)
    tasks = [(p.name, i) for p in campaign.design_points
             for i in (NOMINAL, *range(campaign.samples))
             if not _part_path(output, p.name, i).exists()]
    total = len(campaign.design_points) * (campaign.samples + 1)
    done = total - len(tasks)
    if progress is not None:
        progress(done, total)
    n_workers = min(workers or os.cpu_count() or 1, max(1, len(tasks)))
    if scheduler is not None or local_cluster is not None:
        for _ in _run_on_dask(campaign, base, output, tasks, scheduler, local_cluster):
            done += 1
            if progress is not None:
                progress(done, total)
    elif n_workers == 1:
        for name, index in tasks:
            point = next(p for p in campaign.design_points if p.name == name)
            _write_row(_part_path(output, name, index), run_one(campaign, base, point, index))
            done += 1
            if progress is not None:
                progress(done, total)
    else:
        campaign_json = campaign.model_dump_json()
        base_json = json.dumps(base.model_dump(mode="json"))
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(n_workers, mp_context=context) as pool:
            futures = [pool.submit(_run_and_write, campaign_json, base_json, name, index,
                                   str(output)) for name, index in tasks]
            for future in concurrent.futures.as_completed(futures):
                future.result()
                done += 1
                if progress is not None:
                    progress(done, total)
    return gather(output)


def _run_on_dask(campaign: Campaign, base: Case, output: Path, tasks: list[tuple[str, int]],
                 scheduler: str | None, local_cluster: int | None) -> Any:
    """Run ``tasks`` on a Dask cluster; yield as each finishes."""
    from distributed import Client, LocalCluster, as_completed

    campaign_json = campaign.model_dump_json()
    base_json = json.dumps(base.model_dump(mode="json"))
    cluster = None
    try:
        if local_cluster is not None:
            cluster = LocalCluster(n_workers=local_cluster, threads_per_worker=1,
                                   processes=True, dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(scheduler, timeout=10)
            except OSError as exc:
                raise CaseError("--scheduler", scheduler,
                                f"the address of a running Dask scheduler ({exc})") from None
        with client:
            futures = [client.submit(_run_and_write, campaign_json, base_json, name, index,
                                     str(output), pure=False) for name, index in tasks]
            for future in as_completed(futures):
                future.result()
                yield future
    finally:
        if cluster is not None:
            cluster.close()


def gather(output: Path) -> Path:
    """Collect the part files into ``statistics.parquet`` (atomically) and return its path."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    parts = sorted((output / PARTS_DIR).glob("*.parquet"))
    if not parts:
        raise CaseError("campaign", str(output), "a campaign directory with results")
    table = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="permissive")
    temporary = output / f".{STATISTICS_FILE}.tmp"
    pq.write_table(table, temporary)
    os.replace(temporary, output / STATISTICS_FILE)
    return output / STATISTICS_FILE


def _design_points(output: Path) -> dict[str, tuple[list[dict[str, Any]],
                                                   dict[str, Any] | None, int]]:
    """Per design point (sorted by name): its good sample rows (by sample index), its good
    nominal row (or None) and its failed count, from ``statistics.parquet`` (gathered from the
    parts first when an interrupted campaign has none)."""
    import pyarrow.parquet as pq

    if not (output / STATISTICS_FILE).is_file():
        gather(output)
    rows = [_usable(r) for r in pq.read_table(output / STATISTICS_FILE).to_pylist()]
    points = {}
    for name in sorted({r["design_point"] for r in rows}):
        mine = [r for r in rows if r["design_point"] == name]
        good = sorted((r for r in mine if r["sample"] != NOMINAL and r["error"] is None),
                      key=lambda r: r["sample"])
        nominal = next((r for r in mine if r["sample"] == NOMINAL and r["error"] is None), None)
        points[name] = (good, nominal, sum(1 for r in mine if r["error"] is not None))
    return points


def _usable(row: dict[str, Any]) -> dict[str, Any]:
    """A row whose statistics are undefined (None) or whose mean is not positive counts as
    failed."""
    if row["error"] is None and not (isinstance(row.get("mean_N"), float)
                                     and isinstance(row.get("std_N"), float)
                                     and row["mean_N"] > 0):
        return {**row, "error": "undefined statistics (no mean contact force)"}
    return row


def _ratios(good: list[dict[str, Any]]) -> dict[int, float]:
    """sigma / Fm of each good sample, by sample index."""
    return {r["sample"]: r["std_N"] / r["mean_N"] for r in good}


def campaign_report(output: Path | str) -> dict[str, dict[str, Any]]:
    """Per design point: the criteria S1 ... Mnom (seed 000 §4.1), the sample counts, the
    failures and the correlation of sigma / Fm with every other design point (seed 000 eq 6.1,
    over the samples both have)."""
    from pantocat.variability.criteria import campaign_criteria, design_point_correlation

    points = _design_points(Path(output))
    report: dict[str, dict[str, Any]] = {}
    for name, (good, nominal, failed) in points.items():
        entry: dict[str, Any] = {"samples": len(good), "failed": failed}
        if len(good) >= 2:
            entry.update(campaign_criteria(
                [r["mean_N"] for r in good], [r["std_N"] for r in good],
                None if nominal is None else nominal["mean_N"],
                None if nominal is None else nominal["std_N"]))
        report[name] = entry
    ratio = {name: _ratios(good) for name, (good, _, _) in points.items()}
    for name in report:
        report[name]["correlation"] = {}
        for other in report:
            common = sorted(set(ratio[name]) & set(ratio[other]))
            if other != name and len(common) >= 2:
                r = design_point_correlation([ratio[name][i] for i in common],
                                             [ratio[other][i] for i in common])
                report[name]["correlation"][other] = None if r != r else r
    return report


def campaign_figures(output: Path | str) -> list[Path]:
    """Write the campaign's figures into ``output/figures`` (see
    :func:`pantocat.report.plots.plot_campaign`) and return their paths."""
    from pantocat.report.plots import plot_campaign

    output = Path(output)
    points = _design_points(output)
    ratios = {name: _ratios(good) for name, (good, _, _) in points.items() if good}
    nominal = {name: None if nom is None else nom["std_N"] / nom["mean_N"]
               for name, (_, nom, _) in points.items()}
    return plot_campaign(ratios, nominal, output / "figures")
