"""One sample of a campaign: its generator, its inputs, its run and its statistics row.

Sample i of every design point draws from child i of the campaign's root
:class:`numpy.random.SeedSequence` (:func:`sample_rng`), so a sample's result depends on the
root seed and its index only, never on the executor or the order the samples run in.

Runs whose cases share the catenary matrices (:func:`pantocat.system.shared.shared_key`, and
the same worn section) share one :class:`~pantocat.system.shared.SharedSystem`: each
process keeps the last few in a :class:`SystemCache`, so an aerodynamic, track or sample-list
campaign factorizes once per design point and worker, not once per sample. Every design
point's runs share one trimmed line (:func:`point_domain`, issue 18 item 1) unless its case
sets ``run.domain = "full"`` or the kind is chained (wear); the inputs of a sample are cut to
it by :func:`trim_inputs` and its results put back into the line's coordinates.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pantocat.campaign.irregularities import SampleContext, SampleInputs, SampleList
from pantocat.campaign.samples import sample_entries
from pantocat.campaign.spec import NOMINAL, Campaign, DesignPoint, point_case
from pantocat.dynamics.domain import (
    DomainReport,
    covering_domain,
    domain_on,
    shift_result,
    trim_case,
    trim_element_values,
)
from pantocat.dynamics.simulate import integrate, prepare, to_dataset
from pantocat.errors import CaseError, PantocatError
from pantocat.model.case import Case, dump_case
from pantocat.signals.statistics import contact_force_statistics
from pantocat.system.shared import SharedSystem, prepare_shared, shared_key

CACHED_SYSTEMS = 4
"""Shared systems a process keeps (least recently used dropped first)."""


def sample_rng(campaign: Campaign, index: int) -> np.random.Generator:
    """The generator of sample ``index``: child ``index`` of the root SeedSequence."""
    child = np.random.SeedSequence(campaign.seed, spawn_key=(index,))
    return np.random.default_rng(child)


class SystemCache:
    """The shared systems of the last :data:`CACHED_SYSTEMS` distinct catenaries a process
    ran, keyed by :func:`~pantocat.system.shared.shared_key` and the worn section."""

    def __init__(self, size: int = CACHED_SYSTEMS) -> None:
        self.size = size
        self._systems: OrderedDict[tuple[str, str], SharedSystem] = OrderedDict()
        self.built = 0
        """Systems built (factorizations) so far: a test's window into the reuse."""

    def get(self, case: Case, section: NDArray[np.float64] | None = None) -> SharedSystem:
        """The shared system of ``case`` (with a worn contact wire's ``section``), built on
        first use."""
        digest = "" if section is None else hashlib.sha256(
            np.ascontiguousarray(section, dtype=np.float64).tobytes()).hexdigest()
        key = (shared_key(case), digest)
        system = self._systems.get(key)
        if system is None:
            system = prepare_shared(case, contact_wire_section=section)
            self.built += 1
            self._systems[key] = system
            while len(self._systems) > self.size:
                self._systems.popitem(last=False)
        else:
            self._systems.move_to_end(key)
        return system


PROCESS_CACHE = SystemCache()
"""The shared systems of this process (each worker process has its own)."""


def simulate_inputs(inputs: SampleInputs, cache: SystemCache | None = None,
                    cover: DomainReport | None = None) -> xr.Dataset:
    """Run one sample's inputs on the shared system of its case (from ``cache``, default the
    process's) and return its result dataset.

    With ``cover`` (the kept range shared by the sample's batch or design point,
    :func:`pantocat.dynamics.domain.covering_domain`) the sample runs on those spans only
    (:func:`trim_inputs`) and its result is put back into the line's coordinates; without it,
    or where the cover cuts nothing, on the full line. The ``domain_*`` attributes say which.
    """
    run, report = inputs_on_cover(inputs, cover)
    return line_result(_run_inputs(run, cache), inputs, report, cover)


def sample_cover(campaign: Campaign, base: Case, point: DesignPoint, inputs: SampleInputs
                 ) -> DomainReport | None:
    """The kept range a sample runs on: its design point's (:func:`point_domain`), or None
    (the full line) where the sample's case asks for ``run.domain = "full"``."""
    cover = point_domain(campaign, base, point)
    return None if cover is None or inputs.case.run.domain == "full" else cover


def inputs_on_cover(inputs: SampleInputs, cover: DomainReport | None
                    ) -> tuple[SampleInputs, DomainReport | None]:
    """The inputs to run: trimmed to ``cover``'s spans (:func:`trim_inputs`) with the sample's
    own report on them (to put the result back, :func:`line_result`), or as given and None
    where the cover is None or cuts nothing."""
    if cover is not None and cover.trimmed:
        report = domain_on(inputs.case, cover)
        if report.trimmed:
            return trim_inputs(inputs, report), report
    return inputs, None


def line_result(result: xr.Dataset, inputs: SampleInputs, report: DomainReport | None,
                cover: DomainReport | None) -> xr.Dataset:
    """A sample's result in the line's coordinates, with the ``domain_*`` attributes: shifted
    back by ``report`` (the run was trimmed) or marked as a full-line run."""
    if report is not None:
        result = shift_result(result, report)
        result.attrs["domain_case_toml"] = result.attrs["case_toml"]
        result.attrs["case_toml"] = dump_case(inputs.case)
        return result
    result.attrs.update({"domain": "full", "domain_reason": (
        "the design point's runs cut nothing" if cover is not None else
        "run on the full line (run.domain = 'full' or a chained kind)")})
    return result


def _run_inputs(inputs: SampleInputs, cache: SystemCache | None) -> xr.Dataset:
    shared = (cache or PROCESS_CACHE).get(inputs.case, inputs.contact_wire_section)
    prepared = prepare(inputs.case, shared=shared, contact_wire_offset=inputs.contact_wire_offset,
                       aerodynamic_force=inputs.aerodynamic_force, base_motion=inputs.base_motion)
    rec, wall = integrate(prepared)
    return to_dataset(prepared, rec, wall)


def trim_offset(offset: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
                report: DomainReport
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """A contact-wire offset ``(position [m], offset [m])`` in the coordinates of the trimmed
    line (positions moved by ``-report.offset_m``; the offset is interpolated at the nodes,
    so the kept nodes get the same values)."""
    if offset is None:
        return None
    position, value = offset
    return (np.asarray(position, dtype=float) - report.offset_m, np.asarray(value, dtype=float))


def trim_inputs(inputs: SampleInputs, report: DomainReport) -> SampleInputs:
    """A sample's inputs on the kept spans of ``report`` (:func:`~pantocat.dynamics.domain.
    domain_on` of the sample's case): the trimmed case (:func:`~pantocat.dynamics.domain.
    trim_case`: spans, run, section, sensors, measured geometry), the contact-wire offset
    shifted, the worn section per element of the kept mesh, the aerodynamic force and the
    base motion cut to the shortened pass (the time grid starts at the same instant and
    position), and the kind's recorded signals cut to the shortened record."""
    trimmed = trim_case(inputs.case, report)
    rows = trimmed.run.n_steps + 1
    recorded = trimmed.run.n_steps // trimmed.run.record_every + 1
    section = (None if inputs.contact_wire_section is None else trim_element_values(
        inputs.contact_wire_section, inputs.case, trimmed, report))
    motion = (None if inputs.base_motion is None else
              (inputs.base_motion[0][:rows], inputs.base_motion[1][:rows]))
    return dataclasses.replace(
        inputs, case=trimmed, contact_wire_section=section,
        contact_wire_offset=trim_offset(inputs.contact_wire_offset, report),
        aerodynamic_force=(None if inputs.aerodynamic_force is None
                           else inputs.aerodynamic_force[:rows]),
        base_motion=motion,
        signals={name: values[:recorded] for name, values in inputs.signals.items()})


_COVERS: OrderedDict[tuple[int, int, str], tuple[Campaign, Case, DomainReport | None]] = (
    OrderedDict())


def point_domain(campaign: Campaign, base: Case, point: DesignPoint) -> DomainReport | None:
    """The kept range every run of a design point shares (None: the full line, for
    ``run.domain = "full"`` and chained kinds, whose state covers the whole wire).

    One range per design point covers all its samples (a sample list's samples may differ in
    speed, run and section: the union of their kept spans and the latest pass end,
    :func:`~pantocat.dynamics.domain.covering_domain`), so that they share one factorization.
    Kept per process for the last few design points."""
    key = (id(campaign), id(base), point.name)
    hit = _COVERS.get(key)
    if hit is not None and hit[0] is campaign and hit[1] is base:
        return hit[2]
    case = point_case(base, point)
    cover: DomainReport | None = None
    if case.run.domain != "full" and not campaign.irregularity.chained:
        cases = [case]
        if isinstance(campaign.irregularity, SampleList):
            cases += [p.case for p in sample_entries(campaign.irregularity.samples, case,
                                                     "irregularity.samples")
                      if p.case.run.domain != "full"]
        try:
            cover = covering_domain(cases)
        except (ValueError, ArithmeticError):  # a case the rule cannot judge: the full line
            cover = None
    _COVERS[key] = (campaign, base, cover)  # the references keep the ids from being reused
    while len(_COVERS) > CACHED_SYSTEMS:
        _COVERS.popitem(last=False)
    return cover


def contact_displacement_statistics(result: xr.Dataset, section: tuple[float, float]
                                    ) -> dict[str, float]:
    """Range (peak to peak) and standard deviation [mm] of the leading pantograph's contact
    point height over ``section`` (Carnicero 2012 Fig 6-7)."""
    position = result["position"].values
    inside = (position >= section[0]) & (position <= section[1])
    height = result["contact_height"].values[inside, 0]
    return {"contact_displacement_range_mm": float(np.ptp(height) * 1e3),
            "contact_displacement_std_mm": float(height.std() * 1e3)}


def error_text(exc: BaseException) -> str:
    """A failed sample's error: pantocat's own message, or the exception with its traceback."""
    if isinstance(exc, PantocatError):
        return str(exc)
    return f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"


def failed_row(campaign: Campaign, point: str, index: int, error: str) -> dict[str, Any]:
    """The row of a run that could not run or whose worker died."""
    return {"design_point": point, "sample": index, "seed": campaign.seed, "error": error,
            "wall_s": 0.0}


class RowFeatures(Protocol):
    """Quantities a campaign adds to each sample's row, computed from the sample's result.

    Given to :func:`pantocat.campaign.run.run_campaign` by a caller (the digital twin's training
    campaigns, :mod:`pantocat.twin.training`), not by a campaign file. It must be picklable (a
    module-level class) so that worker processes and Dask can run it.
    """

    def record(self) -> dict[str, Any]:
        """Its parameters as JSON data; stored in ``campaign.json`` so that a resume with other
        features is refused."""
        ...

    def __call__(self, result: xr.Dataset, case: Case) -> dict[str, float]:
        """The row's extra columns (names must not clash with the statistics')."""
        ...


def run_campaign_sample(campaign: Campaign, base: Case, point: DesignPoint, index: int,
                        state: NDArray[np.float64] | None = None,
                        cache: SystemCache | None = None, features: RowFeatures | None = None,
                        inputs: SampleInputs | None = None,
                        simulate: Callable[[SampleInputs], xr.Dataset] | None = None
                        ) -> tuple[dict[str, Any], dict[str, NDArray[np.float64]] | None,
                                   xr.Dataset | None]:
    """Simulate sample ``index`` (or the nominal run, :data:`NOMINAL`) of a design point.

    Returns its statistics row, its signals and its result dataset (both None if it failed);
    never raises for a failing sample (the row holds the error). ``state``: a chained kind's
    state before this sample (wear: the section lost per element [mm²]). ``features``: extra
    columns computed from the result (:class:`RowFeatures`); a failure there fails the sample.
    ``inputs`` and ``simulate``: the hook of an ensemble backend
    (:mod:`pantocat.campaign.ensemble`): the sample's inputs already drawn, and the function
    giving their result (default: :func:`simulate_inputs`).
    """
    row: dict[str, Any] = {"design_point": point.name, "sample": index, "seed": campaign.seed,
                           "error": None}
    start = time.perf_counter()
    signals = result = None
    try:
        case = point_case(base, point)
        rng = None if index == NOMINAL else sample_rng(campaign, index)
        if inputs is None:
            inputs = campaign.irregularity.draw(
                case, point, SampleContext(index, campaign.samples, rng, state))
        if simulate is None:
            result = simulate_inputs(inputs, cache, sample_cover(campaign, base, point, inputs))
        else:
            result = simulate(inputs)
        row.update(inputs.row)
        row.update(contact_force_statistics(result, inputs.case.statistics).to_dict())
        row.update(contact_displacement_statistics(result, inputs.case.statistics.section))
        if features is not None:
            extra = features(result, inputs.case)
            clash = sorted(set(extra) & set(row))
            if clash:
                raise CaseError("features", clash, "column names other than the statistics'")
            row.update(extra)
        n_rec = result.sizes["time"]  # a trimmed pass records fewer samples
        signals = {"contact_force": result["contact_force"].values,
                   "contact_height": result["contact_height"].values[:, 0],
                   **{name: values[:n_rec] for name, values in inputs.signals.items()}}
    except Exception as exc:  # a failing sample is recorded, the campaign goes on
        row["error"] = error_text(exc)
        result = signals = None
    row["wall_s"] = time.perf_counter() - start
    return row, signals, result
