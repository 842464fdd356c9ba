"""Declaration of a lumped-mass pantograph (seed 002 eq 3, seed 003 Fig 2).

The pantograph is a vertical chain of masses numbered from the collector head (index 0, in contact
with the wire) down to the frame (last index). Spring and damper ``i`` connect mass ``i`` to mass
``i + 1``; the last spring and damper connect the last mass to the pantograph base on the roof.

The static uplift force is the net upward force of the raising mechanism after the pantograph's
own weight is balanced, so the masses carry no gravity load. All springs are unstretched when the
masses stand at the nominal contact-wire height; the frame spring then takes its share of the
static force as the pantograph rises (which is why the mean contact force of the EN 50318 model is
slightly below its 120 N static force).
"""

from __future__ import annotations

from pydantic import ValidationInfo, field_validator, model_validator

from pantocat.model._base import FrozenModel, quantity


class AerodynamicForce(FrozenModel):
    """Aerodynamic uplift as a function of the train speed v [m/s].

    Either ``coefficient`` (F_A = c v², the manufacturer's correction of seed 001 Table 3, e.g.
    c = 0.0068 N·s²/m² for WBL85/88) or ``polynomial`` (F_A = a0 + a1 v + a2 v² + ..., for
    measured uplift curves). The uplift law of seed 002 eq 8 (EN 50367), f_sta = 8.45e-4 V² + 100
    with V in km/h, is a static force of 100 N with c = 8.45e-4 · 3.6² = 0.010951 N·s²/m².
    """

    coefficient: float = quantity(
        0.0, unit="N·s²/m²", description="Coefficient c of F_A = c v².", ge=-1, le=1
    )
    polynomial: tuple[float, ...] = quantity(
        (), unit="N, N·s/m, N·s²/m², ...", description="Coefficients a0, a1, a2, ... of "
        "F_A = sum a_k v^k (default: none; give this or 'coefficient', not both).",
        max_length=6)
    mass_index: int = quantity(0, unit="-", description="Mass the force acts on (0 = head).", ge=0)

    @model_validator(mode="after")
    def _one_law(self) -> AerodynamicForce:
        if self.polynomial and self.coefficient != 0.0:
            raise ValueError("give either 'coefficient' (c v²) or 'polynomial', not both")
        if any(abs(a) > 1e4 for a in self.polynomial):
            raise ValueError("polynomial coefficients must be within ±1e4 (SI units, v in m/s)")
        return self

    def force(self, speed: float) -> float:
        """F_A [N] at the train speed ``speed`` [m/s]."""
        if self.polynomial:
            return float(sum(a * speed**k for k, a in enumerate(self.polynomial)))
        return self.coefficient * speed**2


class Pantograph(FrozenModel):
    """A lumped-mass pantograph chain."""

    name: str = quantity("", unit="-", description="Free-text name of the pantograph.")
    masses: tuple[float, ...] = quantity(
        unit="kg", description="Masses from the head (contact) down to the frame.", min_length=1,
        max_length=20,
    )
    stiffnesses: tuple[float, ...] = quantity(
        unit="N/m", description="Spring i joins mass i to mass i+1 (the last one to the base)."
    )
    dampings: tuple[float, ...] = quantity(
        unit="N·s/m", description="Damper i joins mass i to mass i+1 (the last one to the base)."
    )
    static_force: float = quantity(
        unit="N", description="Static uplift force of the raising mechanism.", gt=0, le=1000
    )
    static_force_mass_index: int | None = quantity(
        None, unit="-", description="Mass the static force acts on (default: the last, the frame).",
        ge=0,
    )
    aerodynamic: AerodynamicForce = quantity(
        AerodynamicForce(), unit="-", description="Aerodynamic uplift law."
    )

    @field_validator("masses")
    @classmethod
    def _positive_masses(cls, masses: tuple[float, ...]) -> tuple[float, ...]:
        if any(m <= 0 or m > 1000 for m in masses):
            raise ValueError("each mass must be > 0 and <= 1000 kg")
        return masses

    @field_validator("stiffnesses", "dampings")
    @classmethod
    def _one_per_mass(cls, values: tuple[float, ...], info: ValidationInfo) -> tuple[float, ...]:
        masses = info.data.get("masses")
        if masses is not None and len(values) != len(masses):
            raise ValueError(f"needs one value per mass ({len(masses)}), got {len(values)}")
        if any(v < 0 for v in values):
            raise ValueError("every value must be >= 0")
        if info.field_name == "stiffnesses" and any(k <= 0 for k in values[:-1]):
            raise ValueError("the springs between masses must be > 0 N/m (only the last one, "
                             "to the base, may be 0)")
        return values

    @model_validator(mode="after")
    def _indices_in_chain(self) -> Pantograph:
        n = len(self.masses)
        if self.static_force_mass_index is not None and self.static_force_mass_index >= n:
            raise ValueError(f"static_force_mass_index must be < the number of masses ({n})")
        if self.aerodynamic.mass_index >= n:
            raise ValueError(f"aerodynamic.mass_index must be < the number of masses ({n})")
        return self

    @property
    def force_mass_index(self) -> int:
        """Index of the mass the static force acts on."""
        if self.static_force_mass_index is None:
            return len(self.masses) - 1
        return self.static_force_mass_index
