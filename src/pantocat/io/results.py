"""Result directories: written atomically, read back with checks.

``pantocat run`` writes into a temporary sibling directory and renames it to the requested name
only when every file is complete, so an interrupted or failed run leaves nothing half-written.
A result directory holds::

    result.nc          signals and metadata (NetCDF 4 through xarray / h5netcdf)
    statistics.json    standard statistics plus simulated_s, wall_s and solver counters
    contact_force.png  contact force against position
    case.toml          the fully resolved case
    dropper_schedule.csv  span, dropper, position, unstretched and installed length, preload
    sensor_psd.csv     PSDs of the virtual sensors' displacement and acceleration (if any)

``result.nc`` follows the CF conventions (``Conventions``, ``history``, ``long_name`` on every
variable; :mod:`pantocat.dynamics.conventions`); ``position`` is a coordinate of the signals.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Final

import numpy as np
import pandas as pd
import xarray as xr

from pantocat.dynamics.estimates import estimate_statistics
from pantocat.errors import ResultFileError
from pantocat.io.atomic import (
    atomic_directory,
    write_bytes_atomic,
    write_text_atomic,
)
from pantocat.io.case_file import dump_case
from pantocat.model.case import Case
from pantocat.signals.criteria import run_verdicts, verdicts_json
from pantocat.signals.spectra import sensor_spectra, sensor_summary, spectra_csv
from pantocat.signals.statistics import ContactForceStatistics, contact_force_statistics

RESULT_FILE = "result.nc"
STATISTICS_FILE = "statistics.json"
SENSOR_PSD_FILE = "sensor_psd.csv"
CASE_FILE = "case.toml"
DROPPER_SCHEDULE_FILE = "dropper_schedule.csv"
NETCDF_ENGINE: Final = "h5netcdf"


def write_dataset(dataset: xr.Dataset, path: Path) -> None:
    """Write signals to NetCDF with compression of the large variables.

    Parameters
    ----------
    dataset
        A result (:func:`pantocat.dynamics.simulate.to_dataset`); two-dimensional variables
        are compressed (zlib, level 4).
    path
        The NetCDF file to write (h5netcdf engine), atomically
        (:func:`pantocat.io.atomic.write_bytes_atomic`).

    The file is made in memory (its compressed size) and then written: HDF5 writing straight
    into a file that the disk cannot hold crashes the process on closing it (a segmentation
    fault in h5py after "No space left on device"); written from memory, a full disk is an
    ordinary error (:class:`pantocat.errors.OutputError`).
    """
    encoding: dict[Any, dict[str, Any]] = {
        name: {"zlib": True, "complevel": 4} for name in dataset.data_vars
        if dataset[name].ndim == 2}
    data = dataset.to_netcdf(None, engine=NETCDF_ENGINE, encoding=encoding)
    write_bytes_atomic(path, data if data is not None else b"")


def read_dataset(path: Path) -> xr.Dataset:
    """Read a result file written by :func:`write_dataset`; raise ResultFileError if it is not.

    Parameters
    ----------
    path
        The NetCDF file, or a result directory holding ``result.nc``.

    Returns
    -------
    xarray.Dataset
        The result, loaded into memory (signals in the units of their ``units`` attributes),
        with ``position`` a coordinate (also of a file written before it was one).

    Raises
    ------
    ResultFileError
        When the file is missing, unreadable, or not a pantocat result.
    """
    path = Path(path)
    if path.is_dir():
        path = path / RESULT_FILE
    if not path.is_file():
        raise ResultFileError(f"{path}: no such result file")
    try:
        with xr.open_dataset(path, engine=NETCDF_ENGINE) as ds:
            dataset = ds.load()
    except Exception as exc:  # h5py raises OSError, xarray ValueError on corrupt files
        raise ResultFileError(f"{path}: not a readable NetCDF result file ({exc})") from None
    missing = [v for v in ("contact_force", "position", "support_uplift")
               if v not in dataset.variables]
    if missing or "pantocat_version" not in dataset.attrs:
        raise ResultFileError(f"{path}: not a pantocat result (missing {missing or 'metadata'})")
    if "position" in dataset.data_vars:  # written before position became a coordinate
        dataset = dataset.set_coords("position")
    return dataset


def statistics_summary(result: xr.Dataset, stats: ContactForceStatistics,
                       case: Case) -> dict[str, Any]:
    """The content of statistics.json: the standard statistics, simulated_s, wall_s, the
    realtime factor, the filter and the solver counters.

    Parameters
    ----------
    result
        The run's signals (:func:`pantocat.dynamics.simulate.to_dataset`).
    stats
        The leading pantograph's statistics
        (:func:`pantocat.signals.statistics.contact_force_statistics`).
    case
        The run's case.

    Returns
    -------
    dict
        JSON-ready: the statistics (forces in N, uplift in mm, contact loss in %, section in m),
        the ``verdict`` (``pass`` / ``fail``) and its ``criteria``
        (:func:`pantocat.signals.criteria.run_verdicts`),
        ``simulated_s`` and ``wall_s`` [s], ``realtime_factor``, ``filter`` (cut-off in Hz),
        ``solver`` (time step in s, element length in m, counters), ``speed_kmh``, the force
        estimates (``estimates``), and per pantograph, strip and sensor when there are several
        or any.
    """
    attrs = result.attrs
    counters = {k.removeprefix("counter_"): int(v) for k, v in attrs.items()
                if k.startswith("counter_")}
    simulated, wall = float(attrs["simulated_s"]), float(attrs["wall_s"])
    settings = case.statistics
    return {
        **stats.to_dict(),
        **verdicts_json(run_verdicts(stats.to_dict(), settings)),
        "simulated_s": simulated,
        "wall_s": wall,
        "realtime_factor": simulated / wall if wall > 0 else None,
        "filter": {
            "type": "butterworth-lowpass", "cutoff_hz": settings.filter_cutoff,
            "order": settings.filter_order, "zero_phase": settings.filter_zero_phase,
            "note": "-3 dB at cutoff_hz; zero phase = forward-backward with a compensated design",
        },
        "solver": {"n_dofs": int(attrs["n_dofs"]), "half_bandwidth": int(attrs["half_bandwidth"]),
                   "integrator": case.run.integrator, "time_step_s": case.run.time_step,
                   "element_length_m": case.run.element_length, **counters},
        "speed_kmh": case.run.speed_kmh,
        "pantocat_version": attrs["pantocat_version"],
        **_pantograph_extras(result, case, 0),
        **({"pantographs": [_pantograph_entry(result, case, p, distance)
                            for p, distance in enumerate(case.train.pantograph_distances)]}
           if len(case.train.pantograph_distances) > 1 else {}),
        **({"sensors": sensor_summary(result)} if case.sensors else {}),
        **({"domain": domain} if (domain := domain_summary(result)) is not None else {}),
    }


def domain_summary(result: xr.Dataset) -> dict[str, Any] | None:
    """What a run simulated of its line (:mod:`pantocat.dynamics.domain`): the ``domain_*``
    attributes without their prefix, ``model`` (``"trimmed"`` or ``"full"``) for ``domain``;
    None for a result without them (made before the trimmed domain existed).

    Parameters
    ----------
    result
        A run's result (:func:`pantocat.simulate`).

    Returns
    -------
    dict or None
        JSON-ready: ``model``, ``reason`` and, where the rule was applied, ``first_span``,
        ``last_span`` (kept spans first .. last - 1), ``spans_total``, ``offset_m``,
        ``end_position_m``, ``rear_limit_m``, ``front_limit_m``, ``cost_fraction``,
        ``stub_before_m``, ``stub_after_m``.
    """
    attrs = result.attrs
    if "domain" not in attrs:
        return None
    out: dict[str, Any] = {"model": str(attrs["domain"])}
    for key, value in attrs.items():
        if key.startswith("domain_") and key != "domain_case_toml":
            item = value.item() if isinstance(value, np.generic) else value
            if isinstance(item, float) and not math.isfinite(item):
                item = None
            out[key.removeprefix("domain_")] = item
    return out


def domain_line(block: Mapping[str, Any]) -> str:
    """One line saying what a run simulated of its line, for a terminal or a report: the kept
    spans, the pass end and the estimated cost, or ``full line: <reason>``.

    Parameters
    ----------
    block
        The ``domain`` block of statistics.json (:func:`domain_summary`).

    Returns
    -------
    str
        The line.
    """
    if block.get("model") == "trimmed":
        return (f"trimmed domain: spans {block['first_span']}..{int(block['last_span']) - 1} "
                f"of {block['spans_total']} kept, pass ends at {block['end_position_m']:.1f} m, "
                f"estimated cost {block['cost_fraction']:.2f} of the full line")
    return f"full line: {block.get('reason') or 'run.domain = full'}"


def _pantograph_entry(result: xr.Dataset, case: Case, pantograph: int,
                      distance: float) -> dict[str, Any]:
    """One pantograph's statistics, verdicts (:func:`pantocat.signals.criteria.run_verdicts`)
    and extras."""
    stats = contact_force_statistics(result, case.statistics, pantograph).to_dict()
    return {"pantograph": pantograph, "distance_m": distance, **stats,
            **verdicts_json(run_verdicts(stats, case.statistics)),
            **_pantograph_extras(result, case, pantograph)}


def _pantograph_extras(result: xr.Dataset, case: Case, pantograph: int) -> dict[str, Any]:
    """The force estimates of one pantograph and, with several collector strips, each strip's
    statistics (the standard ones, of that strip's force)."""
    extras: dict[str, Any] = {
        "estimates": {
            **estimate_statistics(result, case, pantograph),
            "note": "Nåvik et al. Table 4: interface force, filtered; connector force; connector + "
                    "EN 50317 inertia (and head external force) correction, filtered",
        },
    }
    head = case.pantograph.head
    if head is not None and head.strips > 1:
        extras["strips"] = [
            {"strip": s, "offset_m": offset,
             **contact_force_statistics(result, case.statistics, pantograph, s).to_dict()}
            for s, offset in enumerate(head.strip_offsets())]
    return extras


def json_ready(value: Any) -> Any:
    """``value`` with non-finite floats as ``None`` (strict JSON has no NaN), NumPy scalars as
    Python numbers, tuples as lists and mapping keys as text."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json(data: Mapping[str, Any], path: Path) -> None:
    """Write strict JSON (no NaN or Infinity tokens), atomically.

    Parameters
    ----------
    data
        JSON-serializable data; a NaN or infinite float raises ``ValueError``.
    path
        The file to write (indented, with a final newline).
    """
    write_text_atomic(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def dropper_schedule(result: xr.Dataset) -> pd.DataFrame:
    """The dropper schedule of a run: the form-found droppers it starts from.

    Parameters
    ----------
    result
        A run's signals (:func:`pantocat.dynamics.simulate.to_dataset`), with the dropper
        variables of :func:`pantocat.dynamics.conventions.add_static_geometry`.

    Returns
    -------
    pandas.DataFrame
        One row per dropper, along the line: ``span`` and ``dropper`` (its index in the span,
        both from 0), ``position_m``, ``wire`` (the contact wire it holds),
        ``unstretched_length_m``, ``installed_length_m`` and ``preload_N``.

    Raises
    ------
    ResultFileError
        When the result holds no dropper schedule (written before pantocat stored one).
    """
    names = ("dropper_span", "dropper_index", "dropper_unstretched_length",
             "dropper_installed_length", "dropper_preload")
    if any(name not in result.variables for name in names):
        raise ResultFileError("this result holds no dropper schedule (run it again with this "
                              "version of pantocat)")
    table = pd.DataFrame({
        "span": result["dropper_span"].values, "dropper": result["dropper_index"].values,
        "position_m": result["dropper_position"].values,
        "wire": result["dropper_wire"].values,
        "unstretched_length_m": result["dropper_unstretched_length"].values,
        "installed_length_m": result["dropper_installed_length"].values,
        "preload_N": result["dropper_preload"].values})
    return table.sort_values(["position_m", "wire"], kind="stable").reset_index(drop=True)


def write_dropper_schedule(result: xr.Dataset, path: Path) -> None:
    """Write :func:`dropper_schedule` as CSV (six decimals: lengths to the micrometre, the
    preload to the micronewton), atomically."""
    write_text_atomic(path, dropper_schedule(result).to_csv(index=False, float_format="%.6f"))


RunFigures = Callable[[xr.Dataset, Case, ContactForceStatistics, Path], None]
"""Draws a run's figures into a directory (``pantocat run`` draws the contact force with
:func:`pantocat.plotting.figures.plot_contact_force`)."""


def write_run(directory: Path | str, result: xr.Dataset, case: Case, *,
              overwrite: bool = False, signals: bool = True, resolved_case: bool = True,
              figures: RunFigures | None = None,
              extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write one run's result directory atomically and return its statistics summary.

    Parameters
    ----------
    directory
        The result directory; it appears only once every file is complete (see
        :func:`pantocat.io.atomic.atomic_directory`).
    result, case
        The run's signals (:func:`pantocat.dynamics.simulate.to_dataset`) and its case.
    overwrite
        Replace an existing non-empty ``directory``.
    signals
        Write ``result.nc`` (otherwise only the statistics).
    resolved_case
        Write ``case.toml``, the fully resolved case.
    figures
        Called with the result, the case, its statistics and the staging directory, to add
        figures (the I/O layer draws nothing itself).
    extra
        Fields added to ``statistics.json`` (e.g. a batch sample's definition).

    Returns
    -------
    dict
        The content of ``statistics.json`` (:func:`statistics_summary` plus ``extra``).
    """
    stats = contact_force_statistics(result, case.statistics)
    summary = {**statistics_summary(result, stats, case), **(extra or {})}
    with atomic_directory(Path(directory), overwrite=overwrite) as staging:
        if signals:
            write_dataset(result, staging / RESULT_FILE)
        write_json(summary, staging / STATISTICS_FILE)
        if resolved_case:
            write_text_atomic(staging / CASE_FILE, dump_case(case))
        if "dropper_preload" in result.variables:
            write_dropper_schedule(result, staging / DROPPER_SCHEDULE_FILE)
        if case.sensors:
            write_text_atomic(staging / SENSOR_PSD_FILE, spectra_csv(sensor_spectra(result)))
        if figures is not None:
            figures(result, case, stats, staging)
    return summary
