"""The five contact-force estimates compared in seed 001 §4.3.2 (Table 4).

A measured contact force is never the interface force itself: pantographs carry force sensors
in the connectors between the pan head and the frame, and EN 50317 adds the head's inertia
(mass times acceleration) and the aerodynamic force on it. The estimates are

1. ``interface``: the force between wire and head (what the model's contact computes), raw;
2. ``interface_filtered``: the same, low-pass filtered (the statistics' filter, 20 Hz);
3. ``connector``: the force the head's suspension (spring and damper 0, joining the head to the
   next mass, or to the base for a one-mass pantograph) transmits, raw;
4. ``connector_inertia``: the connector force with the EN 50317 correction,
   ``F = F_connector + F_external,head - m_head a_head`` (the external force is the aerodynamic
   uplift or static force where they act on the head), raw;
5. ``connector_inertia_filtered``: estimate 4 low-pass filtered.

For the lumped pantograph the head's equation of motion makes estimate 4 the interface force
exactly with Newmark's scheme (tested); it differs where the head is flexible or the scheme
shifts the force in time (HHT-alpha). Each estimate gets mean, standard deviation, minimum and
maximum over the evaluated section (in ``statistics.json`` under ``estimates``).
"""

from __future__ import annotations

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from pantocat.dynamics.pantograph import pantograph_external_force, pantograph_matrices
from pantocat.model.case import Case
from pantocat.signals.filters import lowpass

ESTIMATES = ("interface", "interface_filtered", "connector", "connector_inertia",
             "connector_inertia_filtered")


def force_estimates(result: xr.Dataset, case: Case) -> dict[str, NDArray[np.float64]]:
    """The five estimates [N] as time series over the whole record (see the module docstring)."""
    mass, damping, stiffness = pantograph_matrices(case.pantograph)
    u = result["pantograph_displacement"].values
    v = result["pantograph_velocity"].values
    a = result["pantograph_acceleration"].values
    # force of the suspension on the head: -(K u + C v) restricted to row 0 (the head's row holds
    # only element 0, which joins it to mass 1 or to the base)
    connector = -(u @ stiffness[0] + v @ damping[0])
    external = pantograph_external_force(case.pantograph, case.run.speed)[0]
    inertia = connector + external - mass[0, 0] * a[:, 0]
    stats = case.statistics
    time = result["time"].values
    fs = 1.0 / float(np.median(np.diff(time)))

    def filtered(signal: NDArray[np.float64]) -> NDArray[np.float64]:
        return lowpass(signal, fs, stats.filter_cutoff, stats.filter_order,
                       stats.filter_zero_phase)

    interface = result["contact_force"].values
    return {
        "interface": interface,
        "interface_filtered": filtered(interface),
        "connector": connector,
        "connector_inertia": inertia,
        "connector_inertia_filtered": filtered(inertia),
    }


def estimate_statistics(result: xr.Dataset, case: Case) -> dict[str, dict[str, float]]:
    """Mean, standard deviation, minimum and maximum [N] of each estimate over the section."""
    lo, hi = case.statistics.section
    position = result["position"].values
    inside = (position >= lo) & (position <= hi)
    out: dict[str, dict[str, float]] = {}
    for name, series in force_estimates(result, case).items():
        section = series[inside]
        out[name] = {"mean_N": float(section.mean()), "std_N": float(section.std()),
                     "min_N": float(section.min()), "max_N": float(section.max())}
    return out
