"""Closed-form reference solutions used to verify the finite-element model.

Like the analytic test systems shipped with other simulation packages, these functions are part
of the public package so that users can reproduce the verification cases themselves. See
:mod:`pantocat.verification.analytic`.
"""

from pantocat.verification.analytic import (
    moving_force_on_string,
    taut_string_frequencies,
    tensioned_beam_frequencies,
    tensioned_beam_point_load_deflection,
)

__all__ = [
    "moving_force_on_string",
    "taut_string_frequencies",
    "tensioned_beam_frequencies",
    "tensioned_beam_point_load_deflection",
]
