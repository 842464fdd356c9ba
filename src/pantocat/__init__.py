"""pantocat: pantograph-catenary dynamic interaction, fast and validated.

The pipeline is ``Case -> CatenarySystem -> simulate -> xarray.Dataset -> statistics``::

    import pantocat
    case = pantocat.load_case("en50318-2002")          # a catalog name or a TOML path
    result = pantocat.simulate(case)
    stats = pantocat.contact_force_statistics(result, case.statistics)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = ["__version__", "contact_force_statistics", "load_case", "simulate"]

if TYPE_CHECKING:
    from pantocat.dynamics.simulate import simulate
    from pantocat.io.case_file import load_case
    from pantocat.signals.statistics import contact_force_statistics

_EXPORTS = {
    "simulate": "pantocat.dynamics.simulate",
    "load_case": "pantocat.io.case_file",
    "contact_force_statistics": "pantocat.signals.statistics",
}


def __getattr__(name: str) -> Any:
    """Import the public functions on first use, so that ``pantocat --help`` and the light
    commands do not pay for Numba, xarray and SciPy."""
    if name in _EXPORTS:
        import importlib

        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'pantocat' has no attribute {name!r}")
