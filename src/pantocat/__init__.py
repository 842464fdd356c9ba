"""pantocat: pantograph-catenary dynamic interaction, fast and validated.

The pipeline is ``Case -> CatenarySystem -> simulate -> xarray.Dataset -> statistics``::

    import pantocat
    case = pantocat.load_case("en50318-2002")          # a catalog name or a TOML path
    result = pantocat.simulate(case)
    stats = pantocat.contact_force_statistics(result, case.statistics)
"""

__version__ = "0.1.0"

from pantocat.dynamics.simulate import simulate
from pantocat.io.case_file import load_case
from pantocat.signals.statistics import contact_force_statistics

__all__ = ["__version__", "contact_force_statistics", "load_case", "simulate"]
