"""seisliq: seismic hazard mapping of buoyancy-controlled liquefaction.

After Clément, Toussaint & Aharonov, "Shake and sink: liquefaction without pressurization".
``import seisliq`` is light: it loads the closed-form physics only (no numba compilation, no
I/O libraries). Submodules: :mod:`seisliq.theory` (eqs 1–4, §3.2, §4.2–4.4, §7.1–7.2),
:mod:`seisliq.seismic` (eqs 5–8), :mod:`seisliq.materials` (soil presets), and, imported on
demand, ``seisliq.dem``, ``seisliq.records``, ``seisliq.maps``, ``seisliq.catalogs``,
``seisliq.liquefaction`` (buoyancy beside OpenQuake's liquefaction models: docs/models.md).
"""

from importlib.metadata import PackageNotFoundError, version

from . import materials, seismic, theory
from .materials import PRESETS, Soil, get_soil
from .theory import Regime

try:
    __version__ = version("seisliq")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "PRESETS",
    "Regime",
    "Soil",
    "__version__",
    "get_soil",
    "materials",
    "seismic",
    "theory",
]
