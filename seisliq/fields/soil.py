"""Soil fields on a map: a preset or constants, or per-cell arrays read from rasters.

A :class:`SoilFields` holds the five soil inputs of the map chain, each either a float (uniform
over the grid) or an (nlat, nlon) array on the map grid:

=====================  =====  ==========================================================
field                  unit   role
=====================  =====  ==========================================================
``mu``                 -      friction coefficient μ (eqs 1a, 3a)
``rho_g``              kg m-3 grain density ρ_g (eqs 1a, 3a, 5; e = ρ_g v²)
``porosity``           -      Φ, only in ρ_eff (section 4.2) and so the building's sinking
``water_table_depth``  m      L, thickness of the dry layer above the water table (eq 3a)
``layer_depth``        m      H, depth of the bottom of the susceptible layer (eq 3a, §4.4)
=====================  =====  ==========================================================

Eq 3a decreases with H, so the contact that slides first is the deepest one of the susceptible
layer (section 4.4): the map evaluates Γ_L at H = ``layer_depth``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..constants import MIN_DENSITY, RHO_W
from ..materials import Soil, get_soil
from ..theory import THRESHOLDS

__all__ = ["DEFAULT_LAYER_DEPTH", "DEFAULT_VS30", "SOIL_FIELDS", "SoilFields"]

#: Depth of the bottom of the susceptible layer H [m] used when none is given. The paper
#: (section 4.4) cites liquefied layers "up to 20m during 2008 Wenchuan" and "12-16m for 2011
#: Tohoku"; the critical layers of the Boulanger & Idriss (2014) CPT case histories lie at
#: 1.4-11.8 m (median 4.1 m), so a susceptible layer reaching 10 m holds nearly all of them.
#: With the water table at the surface (the presets) Γ_L does not depend on H at all.
DEFAULT_LAYER_DEPTH = 10.0

#: Vs30 where no raster is given [m s-1]: the geometric middle of NEHRP site class D
#: (180-360 m s-1, stiff soil), the class of the saturated alluvium this mechanism concerns.
#: A constant is a placeholder for a real site model: give a Vs30 raster (e.g. the USGS global
#: Vs30 map) for a real map.
DEFAULT_VS30 = 255.0

#: Names of the per-cell soil fields, as variables in netCDF soil files and in the map.
SOIL_FIELDS = ("mu", "rho_g", "porosity", "water_table_depth", "layer_depth")

_UNITS = {
    "mu": "1",
    "rho_g": "kg m-3",
    "porosity": "1",
    "water_table_depth": "m",
    "layer_depth": "m",
}
_LONG_NAMES = {
    "mu": "friction coefficient of the soil grains",
    "rho_g": "grain density",
    "porosity": "soil porosity",
    "water_table_depth": "depth of the water table below ground (dry-layer thickness L)",
    "layer_depth": "depth of the bottom of the susceptible layer (H)",
}

Field = float | NDArray[np.float64]

#: Allowed ranges of uniform soil fields (per-cell fields out of range become NaN cells with
#: ``domain_flag`` = soil_out_of_domain, never an error).
_RANGES = {
    "mu": (0.0, np.inf, "finite and >= 0"),
    "porosity": (0.0, 1.0, "in [0, 1)"),
    "water_table_depth": (0.0, np.inf, "finite and >= 0 m"),
    "layer_depth": (0.0, np.inf, "finite and >= 0 m"),
}


def _check_uniform(name: str, value: float, rho_w: float) -> None:
    """Refuse a uniform soil value outside its domain (a NaN is missing data: it passes)."""
    if value != value:
        return
    if name == "rho_g":
        if not (np.isfinite(value) and value >= max(rho_w, MIN_DENSITY)):
            raise ValueError(
                f"soil rho_g out of domain: allowed finite and >= rho_w = {rho_w:g} kg m-3 "
                f"(grains lighter than the pore fluid float; SI units), got {value:g}"
            )
        return
    lo, hi, allowed = _RANGES[name]
    upper_ok = value < hi if name == "porosity" else np.isfinite(value)
    if not (value >= lo and upper_ok):
        raise ValueError(f"soil {name} out of domain: allowed {allowed}, got {value:g}")


@dataclass(frozen=True)
class SoilFields:
    """The soil inputs of a map, uniform (floats) or per cell ((nlat, nlon) NumPy or dask
    arrays; dask arrays stay lazy and are computed chunk by chunk with a chunked map).

    Attributes
    ----------
    name : str                        preset name or a description of where the fields come from
    mu, rho_g, porosity : float or ndarray                      see the module table
    water_table_depth, layer_depth : float or ndarray [m]       L and H of eq 3a
    rho_w : float                     pore-fluid density [kg m-3]
    source : str                      provenance sentence (written to the netCDF attributes)
    threshold : str                   which Γ_L (:data:`seisliq.theory.THRESHOLDS`): the paper's
                                      eq 3a (default), ``effective_stress`` (pore water dragged
                                      with the grains, uses porosity) or ``box`` (μ)
    """

    name: str
    mu: Field
    rho_g: Field
    porosity: Field = 0.4
    water_table_depth: Field = 0.0
    layer_depth: Field = DEFAULT_LAYER_DEPTH
    rho_w: float = RHO_W
    source: str = field(default="user-defined", compare=False)
    threshold: str = "paper"

    @classmethod
    def from_soil(
        cls, soil: Soil | str, layer_depth: Field = DEFAULT_LAYER_DEPTH, **fields: Field
    ) -> SoilFields:
        """Fields from a :class:`~seisliq.materials.Soil` (or preset name), with overrides."""
        s = get_soil(soil) if isinstance(soil, str) else soil
        base = cls(
            name=s.name,
            mu=s.mu,
            rho_g=s.rho_g,
            porosity=s.porosity,
            water_table_depth=s.water_table_depth,
            layer_depth=layer_depth,
            rho_w=s.rho_w,
            source=s.source,
        )
        return base.replace(**fields) if fields else base

    def replace(self, **fields: Field | str) -> SoilFields:
        """A copy with some fields replaced (arrays are converted to float64)."""
        unknown = set(fields) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise ValueError(f"unknown soil field(s) {sorted(unknown)}; allowed {SOIL_FIELDS}")
        return dataclasses.replace(self, **fields)

    def __post_init__(self) -> None:
        if self.threshold not in THRESHOLDS:
            raise ValueError(
                f"threshold must be one of {', '.join(THRESHOLDS)}, got {self.threshold!r}"
            )
        for name in SOIL_FIELDS:
            v = getattr(self, name)
            if np.ndim(v) == 0:
                object.__setattr__(self, name, float(v))
                _check_uniform(name, float(v), float(self.rho_w))
            elif hasattr(v, "dask"):  # a dask array stays lazy (grids larger than memory)
                object.__setattr__(self, name, v.astype(np.float64))
            else:
                object.__setattr__(self, name, np.asarray(v, dtype=np.float64))

    def varying(self) -> tuple[str, ...]:
        """Names of the fields given per cell."""
        return tuple(n for n in SOIL_FIELDS if np.ndim(getattr(self, n)) > 0)

    def check_shape(self, shape: tuple[int, int]) -> None:
        for name in self.varying():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(
                    f"soil field {name} has shape {np.shape(getattr(self, name))}, "
                    f"the grid is {shape} (nlat, nlon)"
                )

    def attrs(self) -> dict[str, str | float]:
        """Global netCDF attributes describing the soil (uniform fields as numbers)."""
        out: dict[str, str | float] = {"soil_name": self.name, "soil_source": self.source}
        for name in SOIL_FIELDS:
            v = getattr(self, name)
            out[f"soil_{name}"] = v if np.ndim(v) == 0 else "per cell (see variable)"
        out["soil_rho_w"] = self.rho_w
        out["threshold"] = self.threshold
        return out

    def values(self) -> dict:
        """The fields, rho_w and the threshold as the dict the map chains read."""
        return {n: getattr(self, n) for n in SOIL_FIELDS} | {
            "rho_w": self.rho_w,
            "threshold": self.threshold,
        }


def field_attrs(name: str) -> dict[str, str]:
    """CF attributes of a soil field written as a variable."""
    return {"units": _UNITS[name], "long_name": _LONG_NAMES[name]}
