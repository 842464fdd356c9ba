"""The campaign directory: written sample by sample, read through :class:`CampaignStore`.

Results stream into the directory; nothing is lost when a campaign stops::

    campaign.json        the campaign and its base case (what --resume compares)
    status.json          running | interrupted | finished, with start and end times
    parts/<point>-<i>.parquet
                         every finished sample's statistics row (a failed sample: a row with its
                         error), written atomically; the row is the sample's commit mark,
                         written after its signals
    signals.zarr         per design point, the leading pantograph's contact force and
                         contact-point height of every sample (``contact_force``,
                         ``contact_height``, sample x time, NaN for a failed or missing sample),
                         of the nominal run (``nominal_*``), and the kind's extra signals; one
                         chunk per sample, so processes and Dask workers write without locks
    wear/state-<i>.npy   the wear kind's section lost per element [mm²] before sample i
    statistics.parquet   all rows, gathered when the campaign ends

The writing functions are used by :mod:`pantocat.campaign.run`; everything else reads through
:class:`CampaignStore`, which never writes into the directory.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import xarray as xr
from numpy.typing import NDArray
from pydantic import ValidationError

from pantocat import __version__
from pantocat.campaign.irregularities import PointRows
from pantocat.campaign.sampling import point_domain
from pantocat.campaign.spec import NOMINAL, Campaign, DesignPoint, point_case
from pantocat.dynamics.domain import DomainReport, domain_on, trim_case
from pantocat.errors import CaseError, CaseErrors, require
from pantocat.io.atomic import atomic_path, write_text_atomic
from pantocat.model.case import Case
from pantocat.model.validation import validate_case_data

PARTS_DIR = "parts"
STATISTICS_FILE = "statistics.parquet"
CAMPAIGN_FILE = "campaign.json"
STATUS_FILE = "status.json"
SIGNALS_STORE = "signals.zarr"
WEAR_DIR = "wear"
STANDARD_SIGNALS = (("contact_force", "N"), ("contact_height", "m"))
"""(name, unit) of the signals stored for every sample and nominal run."""


def part_path(directory: Path, point: str, index: int) -> Path:
    """The row file of sample ``index`` (or the nominal run) of design point ``point``."""
    label = "nominal" if index == NOMINAL else f"{index:06d}"
    return directory / PARTS_DIR / f"{point}-{label}.parquet"


def wear_state_path(directory: Path, index: int) -> Path:
    return directory / WEAR_DIR / f"state-{index:06d}.npy"


# ---- writing (the campaign runner only) --------------------------------------------------------


def campaign_record(campaign: Campaign, base: Case, features: Any = None) -> dict[str, Any]:
    """The content of ``campaign.json`` (with the row features' record when there are any:
    :class:`pantocat.campaign.sampling.RowFeatures`)."""
    record = {"campaign": campaign.model_dump(mode="json"), "case": base.model_dump(mode="json")}
    if features is not None:
        record["features"] = features.record()
    return record


def write_campaign_record(directory: Path, campaign: Campaign, base: Case,
                          features: Any = None) -> None:
    write_text_atomic(directory / CAMPAIGN_FILE,
                      json.dumps(campaign_record(campaign, base, features), indent=1) + "\n")


def write_status(directory: Path, status: str, started: str, counts: dict[str, int]) -> None:
    """Write ``status.json``: ``running``, ``interrupted`` or ``finished``, with the times and
    how many runs are done."""
    finished = None if status == "running" else datetime.now(UTC).isoformat(timespec="seconds")
    write_text_atomic(directory / STATUS_FILE, json.dumps(
        {"status": status, "started": started, "finished": finished, "counts": counts,
         "pantocat_version": __version__}, indent=1) + "\n")


def write_row(directory: Path, row: dict[str, Any]) -> None:
    """Write one statistics row as its Parquet part file, atomically."""
    with atomic_path(part_path(directory, row["design_point"], row["sample"])) as temporary:
        pq.write_table(pa.Table.from_pylist([row]), temporary)


def write_wear_state(directory: Path, index: int, state: NDArray[np.float64]) -> None:
    with atomic_path(wear_state_path(directory, index)) as temporary, open(temporary, "wb") as f:
        np.save(f, np.asarray(state, dtype=np.float64))


def read_wear_state(directory: Path, index: int) -> NDArray[np.float64] | None:
    """The section lost per element before sample ``index`` (None: the new wire).

    Raises
    ------
    CaseError
        When the chain failed before sample ``index`` (its state was never written).
    """
    if index in (NOMINAL, 0):
        return None
    path = wear_state_path(directory, index)
    if not path.is_file():
        raise CaseError("wear", str(path), "the wear state of this sample: the wear chain "
                        f"failed before sample {index}")
    return np.asarray(np.load(path), dtype=np.float64)


def signal_length(case: Case, cover: DomainReport | None = None) -> int:
    """Recorded samples of a run of ``case``: of its trimmed pass on ``cover`` (the design
    point's kept range, :func:`pantocat.campaign.sampling.point_domain`), or of its full pass."""
    run = case.run if cover is None or not cover.trimmed else trim_case(
        case, domain_on(case, cover)).run
    return run.n_steps // run.record_every + 1


def create_signal_store(directory: Path, campaign: Campaign, base: Case) -> None:
    """Create ``signals.zarr`` with every design point's arrays (kept if it exists: resume)."""
    zarr = require("zarr", "a campaign's signal store")
    root = zarr.open_group(directory / SIGNALS_STORE, mode="a")
    extra = campaign.irregularity.extra_signals
    for point in campaign.design_points:
        # every array on its own: a store interrupted while being built is completed on resume
        case = point_case(base, point)
        n = signal_length(case, point_domain(campaign, base, point))
        group = root.require_group(point.name)
        group.attrs.update({"speed_kmh": case.run.speed_kmh,
                            "static_force_N": case.pantograph.static_force,
                            "description": "leading pantograph, first contact point"})
        t = np.arange(n) * case.run.time_step * case.run.record_every
        coordinates = {"time": (t, "s"), "position": (case.run.start_position
                                                      + case.run.speed * t, "m"),
                       "sample": (np.arange(campaign.samples), "-")}
        for name, (values, unit) in coordinates.items():
            if name in group and group[name].attrs.get("complete"):
                continue
            dim = "sample" if name == "sample" else "time"
            array = group.create_array(name, shape=values.shape, dtype=values.dtype,
                                       dimension_names=(dim,), overwrite=True)
            array[:] = values
            array.attrs.update({"units": unit, "complete": True})
        names = [(name, unit, True) for name, unit in STANDARD_SIGNALS]
        names += [(name, unit, False) for name, unit in extra]
        for name, unit, with_nominal in names:
            for prefix, shape, chunks, dims in (
                    ("", (campaign.samples, n), (1, n), ("sample", "time")),
                    ("nominal_", (n,), (n,), ("time",))):
                if prefix and not with_nominal:
                    continue
                if prefix + name in group:
                    continue  # created whole by one call: it holds finished samples' chunks
                array = group.create_array(prefix + name, shape=shape, chunks=chunks,
                                           dtype="float32", fill_value=np.nan,
                                           dimension_names=dims)
                array.attrs["units"] = unit


def write_signals(directory: Path, point: str, index: int,
                  signals: dict[str, NDArray[np.float64]]) -> None:
    """Write one sample's signals into its chunks of ``signals.zarr`` (float32); the nominal
    run stores only the standard signals."""
    standard = {name for name, _ in STANDARD_SIGNALS}
    zarr = require("zarr", "a campaign's signal store")
    for name, values in signals.items():
        if index == NOMINAL:
            if name in standard:
                zarr.open_array(directory / SIGNALS_STORE / point / f"nominal_{name}",
                                mode="r+")[:] = values.astype(np.float32)
        else:
            zarr.open_array(directory / SIGNALS_STORE / point / name,
                            mode="r+")[index, :] = values.astype(np.float32)


def gather(directory: Path | str) -> Path:
    """Collect the part files into ``statistics.parquet`` (atomically) and return its path."""
    directory = Path(directory)
    table = _parts_table(directory)
    with atomic_path(directory / STATISTICS_FILE) as temporary:
        pq.write_table(table, temporary)
    return directory / STATISTICS_FILE


def _parts_table(directory: Path) -> pa.Table:
    parts = sorted((directory / PARTS_DIR).glob("*.parquet"))
    if not parts:
        raise CaseError("campaign", str(directory), "a campaign directory with results")
    return pa.concat_tables([pq.read_table(p) for p in parts], promote_options="permissive")


# ---- reading -----------------------------------------------------------------------------------


def usable(row: dict[str, Any]) -> dict[str, Any]:
    """A row whose statistics are undefined (None) or whose mean is not positive counts as
    failed."""
    if row["error"] is None and not (isinstance(row.get("mean_N"), float)
                                     and isinstance(row.get("std_N"), float)
                                     and row["mean_N"] > 0):
        return {**row, "error": "undefined statistics (no mean contact force)"}
    return row


@dataclass(frozen=True)
class CampaignStore:
    """A campaign directory, read-only: its campaign, base case, design points, rows and
    signals. Reading never writes into the directory (an interrupted campaign is read from its
    part files).

    Raises
    ------
    CaseError
        Field ``campaign``, when the directory holds no readable ``campaign.json``.
    """

    directory: Path

    def __init__(self, directory: Path | str) -> None:
        object.__setattr__(self, "directory", Path(directory))
        _ = self._stored  # fail early on a directory that is not a campaign

    @cached_property
    def _stored(self) -> tuple[Campaign, Case]:
        try:
            stored = json.loads((self.directory / CAMPAIGN_FILE).read_text(encoding="utf-8"))
            return (Campaign.model_validate(stored["campaign"]),
                    validate_case_data(stored["case"]))
        except (OSError, json.JSONDecodeError, KeyError, TypeError, ValidationError,
                CaseErrors) as exc:
            raise CaseError("campaign", str(self.directory), "a campaign directory with a "
                            f"readable {CAMPAIGN_FILE} ({type(exc).__name__})") from None

    @property
    def campaign(self) -> Campaign:
        return self._stored[0]

    @property
    def base(self) -> Case:
        """The base case the campaign ran from."""
        return self._stored[1]

    @property
    def design_points(self) -> tuple[DesignPoint, ...]:
        return self.campaign.design_points

    def case(self, point: str) -> Case:
        """The case of design point ``point``."""
        return point_case(self.base, self.campaign.point(point))

    @property
    def status(self) -> dict[str, Any] | None:
        """The content of ``status.json`` (None for a campaign that has none)."""
        try:
            return dict(json.loads((self.directory / STATUS_FILE).read_text(encoding="utf-8")))
        except (OSError, json.JSONDecodeError):
            return None

    def rows(self) -> list[dict[str, Any]]:
        """Every stored row (a failed run's with its error), from ``statistics.parquet`` when
        it holds every part, else from the part files. Read once per store: a store of a
        running campaign is a snapshot of the rows at its first read."""
        return [dict(row) for row in self._rows]

    @cached_property
    def _rows(self) -> list[dict[str, Any]]:
        gathered = self.directory / STATISTICS_FILE
        n_parts = sum(1 for _ in (self.directory / PARTS_DIR).glob("*.parquet"))
        if gathered.is_file():
            table = pq.read_table(gathered)
            if table.num_rows >= n_parts:
                return list(table.to_pylist())
        return list(_parts_table(self.directory).to_pylist())

    def point_rows(self) -> dict[str, PointRows]:
        """Per design point with rows (in the campaign file's order): its good sample rows
        (by sample index), its good nominal row (or None) and its failed count; a row with
        undefined statistics counts as failed (:func:`usable`)."""
        rows = [usable(r) for r in self.rows()]
        points: dict[str, PointRows] = {}
        for point in self.design_points:
            mine = [r for r in rows if r["design_point"] == point.name]
            if not mine:
                continue
            good = sorted((r for r in mine if r["sample"] != NOMINAL and r["error"] is None),
                          key=lambda r: r["sample"])
            nominal = next((r for r in mine if r["sample"] == NOMINAL and r["error"] is None),
                           None)
            points[point.name] = PointRows(good, nominal,
                                           sum(1 for r in mine if r["error"] is not None))
        return points

    @property
    def has_signals(self) -> bool:
        return self.campaign.signals and (self.directory / SIGNALS_STORE).is_dir()

    def signals(self, point: str) -> xr.Dataset:
        """One design point's signals as an :class:`xarray.Dataset` (lazy, Dask)."""
        store = self.directory / SIGNALS_STORE
        if not (store / point).is_dir():
            raise CaseError("design point", point, "a design point of a campaign stored with "
                            f"signals ({store})")
        require("zarr", "a campaign's signal store")
        return xr.open_zarr(store, group=point, consolidated=False)


def load_signals(directory: Path | str, point: str) -> xr.Dataset:
    """One design point's signals of a campaign (:meth:`CampaignStore.signals`)."""
    return CampaignStore(directory).signals(point)
