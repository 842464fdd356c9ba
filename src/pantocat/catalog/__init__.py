"""Built-in catalog of catenaries, pantographs and complete cases.

Every entry is a TOML data file in ``catalog/data`` with a ``[meta]`` table giving its kind
(``case``, ``catenary``, ``pantograph`` or ``vehicle``), title, status, sources and the items
that are assumed rather than taken from a source. The rest of the file is a case-file table that a
case file can start from with ``base = "NAME"`` (see :mod:`pantocat.io.case_file`); a vehicle is a
:class:`pantocat.model.vehicle.Vehicle` for track-irregularity campaigns.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any, Literal

from pantocat.errors import CaseError

Kind = Literal["case", "catenary", "pantograph", "vehicle"]


@dataclass(frozen=True)
class CatalogEntry:
    """One catalog entry: its metadata and its case-file table."""

    name: str
    kind: Kind
    title: str
    status: str
    sources: tuple[str, ...]
    assumptions: tuple[str, ...]
    caveats: tuple[str, ...]
    data: dict[str, Any] = field(repr=False)
    text: str = field(repr=False)


@cache
def entries() -> dict[str, CatalogEntry]:
    """All catalog entries by name."""
    found: dict[str, CatalogEntry] = {}
    for path in sorted(resources.files("pantocat.catalog").joinpath("data").iterdir(),
                       key=lambda p: p.name):
        if not path.name.endswith(".toml"):
            continue
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
        meta = data.pop("meta")
        name = path.name.removesuffix(".toml")
        found[name] = CatalogEntry(
            name=name, kind=meta["kind"], title=meta["title"], status=meta["status"],
            sources=tuple(meta.get("sources", ())), assumptions=tuple(meta.get("assumptions", ())),
            caveats=tuple(meta.get("caveats", ())), data=data, text=text,
        )
    return found


def get(name: str, kind: Kind | None = None, field_name: str = "base") -> CatalogEntry:
    """The entry ``name``; ``kind`` restricts which kinds are acceptable."""
    table = entries()
    allowed = sorted(n for n, e in table.items() if kind is None or e.kind == kind)
    entry = table.get(name)
    if entry is None or (kind is not None and entry.kind != kind):
        what = f"{kind} " if kind else ""
        raise CaseError(field_name, name, f"must be a {what}catalog entry: {', '.join(allowed)}")
    return entry
