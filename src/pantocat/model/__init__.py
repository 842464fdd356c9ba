"""Frozen, validated declarations of catenaries, pantographs and simulation cases."""

from pantocat.model.case import Case, RunSettings, StatisticsSettings, check_case, replace
from pantocat.model.catenary import (
    Catenary,
    Droppers,
    MessengerSupport,
    RayleighDamping,
    Span,
    SteadyArm,
    Wire,
)
from pantocat.model.pantograph import AerodynamicForce, Pantograph

__all__ = [
    "AerodynamicForce",
    "Case",
    "Catenary",
    "Droppers",
    "MessengerSupport",
    "Pantograph",
    "RayleighDamping",
    "RunSettings",
    "Span",
    "StatisticsSettings",
    "SteadyArm",
    "Wire",
    "check_case",
    "replace",
]
