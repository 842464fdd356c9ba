"""Common configuration of the frozen, validated model declarations."""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel, ConfigDict, Field


class FrozenModel(BaseModel):
    """Immutable declaration: unknown fields are errors, values are checked on creation.

    Variants are made by copy (``model.model_copy(update=...)`` re-validated through
    :func:`pantocat.model.case.replace`), never by mutation.
    """

    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)


def quantity(default: Any = ..., *, unit: str, description: str, **constraints: Any) -> Any:
    """A model field carrying its SI unit, used by the error messages and the generated docs."""
    return Field(default, description=description, json_schema_extra={"unit": unit}, **constraints)
