"""Case files: TOML with a ``schema_version``, optionally starting from catalog entries.

A table with ``base = "NAME"`` starts from the catalog entry NAME and overrides it with the other
keys of the same table: at the top level (a ``case`` entry), in ``[catenary]`` (a ``catenary`` or
the catenary of a ``case``) or in ``[pantograph]``. A component table with its own ``base``
replaces the inherited one entirely; other tables are merged key by key; arrays (such as
``[[catenary.spans]]``) are replaced whole. Example::

    schema_version = 1
    base = "en50318-2002"
    [pantograph]
    base = "dsa-380e"
    [run]
    speed_kmh = 250.0

Every field is checked on load; all problems are reported together, each with the field's dotted
path, the value given and the allowed range.
"""

from __future__ import annotations

import tomllib
import types
import typing
from pathlib import Path
from typing import Any

import tomli_w
from pydantic import BaseModel, ValidationError

from pantocat import catalog
from pantocat.errors import CaseError, CaseErrors
from pantocat.model.case import Case, check_case

COMPONENTS: dict[str, catalog.Kind] = {"catenary": "catenary", "pantograph": "pantograph"}


def load_case(source: str | Path) -> Case:
    """Load and validate a case from a TOML file path or a catalog case name."""
    if isinstance(source, str) and not source.endswith(".toml") and source in catalog.entries():
        return validate_case_data(resolve({"base": source}, "case", ""))
    else:
        path = Path(source)
        if not path.is_file():
            raise CaseError("case file", str(source),
                            "must be an existing TOML file or a catalog case name "
                            f"({', '.join(n for n, e in catalog.entries().items() if e.kind == 'case')})")
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise CaseError("case file", str(path), f"is not valid TOML: {exc}") from None
    return case_from_dict(data)


def case_from_dict(data: dict[str, Any]) -> Case:
    """Resolve catalog bases, validate every field, then check the relations between fields."""
    if "schema_version" not in data:
        raise CaseError("schema_version", None, "is required (schema_version = 1)")
    return validate_case_data(resolve(data, "case", ""))


def validate_case_data(resolved: dict[str, Any]) -> Case:
    """Validate plain case data (no ``base`` left); raise CaseErrors listing every problem."""
    try:
        case = Case.model_validate(resolved)
    except ValidationError as exc:
        errors = exc.errors()
        # a failing list item also makes pydantic report the list as too short: drop that echo
        locs = [tuple(e["loc"]) for e in errors]
        errors = [e for e in errors if not (
            e["type"] == "too_short"
            and any(len(other) > len(e["loc"]) and other[: len(e["loc"])] == tuple(e["loc"])
                    for other in locs))]
        raise CaseErrors([_case_error(err) for err in errors]) from None
    check_case(case)
    return case


def resolve(data: dict[str, Any], kind: catalog.Kind, path: str) -> dict[str, Any]:
    """Expand ``base`` references of a table into plain data (see the module docstring)."""
    data = dict(data)
    base = data.pop("base", None)
    result: dict[str, Any] = {}
    if base is not None:
        field = f"{path}.base" if path else "base"
        if not isinstance(base, str):
            raise CaseError(field, base, "must be a catalog entry name (a string)")
        entry = _component_entry(base, kind, field)
        result = resolve(entry, kind, path)
    for key, value in data.items():
        sub = f"{path}.{key}" if path else key
        if kind == "case" and key in COMPONENTS and isinstance(value, dict) and "base" in value:
            result[key] = resolve(value, COMPONENTS[key], sub)
        elif isinstance(value, dict) and isinstance(result.get(key), dict):
            result[key] = _merge(result[key], value)
        else:
            result[key] = value
    return result


def _component_entry(name: str, kind: catalog.Kind, field: str) -> dict[str, Any]:
    if kind == "catenary":
        entry = catalog.entries().get(name)
        if entry is not None and entry.kind == "case":
            return dict(entry.data["catenary"])
    return dict(catalog.get(name, kind, field).data)


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def dump_case(case: Case) -> str:
    """The fully resolved case as TOML (what a result file stores)."""
    return tomli_w.dumps(case.model_dump(mode="json", exclude_none=True))


# ---- error messages ------------------------------------------------------------------------

_BOUNDS = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<",
           "less_than_equal": "<="}


def _case_error(err: Any) -> CaseError:
    loc = err["loc"]
    field = _dotted(loc)
    info = _field_info(loc)
    unit = ""
    if info is not None and isinstance(info.json_schema_extra, dict):
        unit = str(info.json_schema_extra.get("unit", ""))
        unit = "" if unit == "-" else unit
    kind = err["type"]
    ctx = err.get("ctx", {})
    value = err.get("input")
    if kind in _BOUNDS:
        bound = next(iter(ctx.values()))
        allowed = _range_hint(info, unit) or f"must be {_BOUNDS[kind]} {bound:g}"
        allowed += f" {unit}" if unit else ""
    elif kind == "missing":
        value = None
        allowed = "is required" + (f" [{unit}]" if unit else "")
    elif kind == "extra_forbidden":
        parent = _model_at(loc[:-1])
        names = ", ".join(parent.model_fields) if parent is not None else ""
        allowed = f"is not a known field{'; known here: ' + names if names else ''}"
    elif kind == "literal_error":
        allowed = f"must be one of {ctx.get('expected')}"
    elif kind == "value_error":
        allowed = str(ctx.get("error", err["msg"]))
    else:
        allowed = err["msg"][0].lower() + err["msg"][1:]
        if unit:
            allowed += f" [{unit}]"
    return CaseError(field or "(case)", value, allowed)


def _range_hint(info: Any, unit: str) -> str:
    if info is None:
        return ""
    lo = hi = None
    for meta in info.metadata:
        for name in ("gt", "ge"):
            if getattr(meta, name, None) is not None:
                lo = f"{'>' if name == 'gt' else '>='} {getattr(meta, name):g}"
        for name in ("lt", "le"):
            if getattr(meta, name, None) is not None:
                hi = f"{'<' if name == 'lt' else '<='} {getattr(meta, name):g}"
    if lo and hi:
        return f"must be {lo} and {hi}"
    return ""


def _dotted(loc: tuple[Any, ...]) -> str:
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        else:
            text += f".{part}" if text else str(part)
    return text


def _inner_model(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType, tuple, list):
        for arg in typing.get_args(annotation):
            found = _inner_model(arg)
            if found is not None:
                return found
    return None


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    model: type[BaseModel] | None = Case
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return None
        model = _inner_model(model.model_fields[part].annotation)
    return model


def _field_info(loc: tuple[Any, ...]) -> Any:
    names = [p for p in loc if isinstance(p, str)]
    if not names:
        return None
    parent = _model_at(tuple(p for p in loc if isinstance(p, str))[:-1])
    if parent is None:
        return None
    return parent.model_fields.get(names[-1])
