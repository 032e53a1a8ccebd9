"""Sites of a hazard run: a grid of land cells, or a CSV list with each site's soil.

Every site carries the soil of the buoyancy threshold (eq 3a): friction μ (the median of its
lognormal, σ of ln μ from the run's settings), grain density ρ_g, water-table depth L, layer
depth H (optionally their standard deviations), and the Vs30 of the ground-motion model's
site term.

CSV columns (header row, one site per row, ``#`` lines are comments):

===========================  ========  ===================================================
column                       unit      required
===========================  ========  ===================================================
``lon``, ``lat``             degrees   yes
``mu``                       [-]       yes, unless a soil preset fills it (``soil=``)
``rho_g``                    kg m-3    yes, unless a soil preset fills it
``water_table_depth``        m         yes (L; 0 = saturated to the surface)
``layer_depth``              m         yes, unless a soil preset fills it (H)
``vs30``                     m s-1     no (default 255: NEHRP class D)
``water_table_depth_sd``     m         no (0)
``layer_depth_sd``           m         no (0)
``name``                     text      no (row number)
===========================  ========  ===================================================

A blank or non-numeric value in a required column is an error naming the row, the site and
the column, never a default. Values are bounded as the liquefaction models' site columns
(:data:`UPPER`: μ ≤ 2, ρ_g ≤ 6000 kg m-3, L and H ≤ 1000 m, Vs30 ≤ 5000 m s-1), so that
``seisliq hazard`` and ``seisliq map`` accept the same soil; two sites at one position are
refused. Rows are numbered from 1, the first site (as the map's check numbers them).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..fields.land import land_mask as compute_land
from ..fields.land import land_source
from ..fields.soil import DEFAULT_LAYER_DEPTH, DEFAULT_VS30, SoilFields
from ..grids.budget import default_budget, format_bytes
from ..grids.geo import Grid
from ..liquefaction.buoyancy import GWD, LAYER_DEPTH, MU, POROSITY, RHO_G
from ..liquefaction.openquake import VS30
from ..materials import Soil, get_soil
from .budget import BASE_BYTES, CSV_BYTES_PER_BYTE

__all__ = ["REQUIRED_COLUMNS", "SOIL_COLUMNS", "Sites"]

#: Columns every site list needs.
REQUIRED_COLUMNS = ("lon", "lat", "water_table_depth")
#: Soil columns a preset (``soil=``) may fill when the file lacks them.
SOIL_COLUMNS = ("mu", "rho_g", "layer_depth")
_OPTIONAL = ("vs30", "water_table_depth_sd", "layer_depth_sd", "porosity")
#: Upper bounds of the site values: the liquefaction models' site columns (the map's check,
#: :mod:`seisliq.liquefaction.buoyancy` and :mod:`~seisliq.liquefaction.openquake`), so both
#: commands accept the same soil. A standard deviation of a depth is bounded by the depth's
#: own domain (an sd wider than every allowed depth says nothing about the site).
UPPER = {
    "mu": MU.upper,
    "rho_g": RHO_G.upper,
    "water_table_depth": GWD.upper,
    "layer_depth": LAYER_DEPTH.upper,
    "vs30": VS30.upper,
    "water_table_depth_sd": GWD.upper,
    "layer_depth_sd": LAYER_DEPTH.upper,
    "porosity": POROSITY.upper,
}


def _arr(v, n: int, name: str) -> NDArray[np.float64]:
    a = np.asarray(v, dtype=np.float64)
    if a.ndim == 0:
        return np.full(n, float(a))
    a = a.ravel()
    if a.size != n:
        raise ValueError(f"{name} has {a.size} values, the sites {n}")
    return a


@dataclass(frozen=True)
class Sites:
    """N sites with their soil, as flat float64 arrays (scalars are broadcast).

    Attributes
    ----------
    lon, lat : (N,)               [degrees]
    mu : (N,)                     median friction coefficient [-], > 0
    rho_g : (N,)                  grain density [kg m-3], > rho_w
    water_table_depth : (N,)      L [m], >= 0
    layer_depth : (N,)            H [m], >= 0
    vs30 : (N,)                   [m s-1], > 0
    water_table_depth_sd, layer_depth_sd : (N,)  standard deviations [m], >= 0
    rho_w : float                 pore-fluid density [kg m-3]
    names : tuple of str          one per site
    computed : (N,) bool          False where the site is not mapped (at sea)
    depth_km : (N,)               site depth for hazardlib [km] (negative: above sea level)
    z1pt0, z2pt5 : (N,) or None   basin depths [m], [km] (None: from Vs30, hazardlib's
                                  global relations); vs30measured : bool
    grid : object or None         the Grid the sites come from (row-major cells)
    """

    lon: NDArray[np.float64]
    lat: NDArray[np.float64]
    mu: ArrayLike
    rho_g: ArrayLike
    water_table_depth: ArrayLike
    layer_depth: ArrayLike
    vs30: ArrayLike = 255.0
    water_table_depth_sd: ArrayLike = 0.0
    layer_depth_sd: ArrayLike = 0.0
    rho_w: float = 1000.0
    names: tuple = ()
    computed: ArrayLike = True
    depth_km: ArrayLike = 0.0
    z1pt0: ArrayLike | None = None
    z2pt5: ArrayLike | None = None
    vs30measured: bool = False
    grid: object = None
    attrs: dict = field(default_factory=dict)
    porosity: ArrayLike = 0.4

    def __post_init__(self) -> None:
        lon = np.asarray(self.lon, dtype=np.float64).ravel()
        lat = np.asarray(self.lat, dtype=np.float64).ravel()
        if lon.shape != lat.shape or lon.size == 0:
            raise ValueError(f"sites: lon has {lon.size} values, lat {lat.size} (need >= 1)")
        n = lon.size
        object.__setattr__(self, "lon", lon)
        object.__setattr__(self, "lat", lat)
        for name in (
            "mu",
            "rho_g",
            "water_table_depth",
            "layer_depth",
            "vs30",
            "water_table_depth_sd",
            "layer_depth_sd",
            "depth_km",
            "porosity",
        ):
            object.__setattr__(self, name, _arr(getattr(self, name), n, name))
        for name in ("z1pt0", "z2pt5"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _arr(getattr(self, name), n, name))
        comp = np.broadcast_to(np.asarray(self.computed, dtype=bool), (n,)).copy()
        object.__setattr__(self, "computed", comp)
        if not self.names:
            object.__setattr__(self, "names", tuple(str(i + 1) for i in range(n)))
        elif len(self.names) != n:
            raise ValueError(f"names has {len(self.names)} values, the sites {n}")
        bad = {
            "lon": ~np.isfinite(lon) | (lon < -180) | (lon > 360),
            "lat": ~np.isfinite(lat) | (np.abs(lat) > 90),
            "mu": ~((self.mu > 0) & (self.mu <= UPPER["mu"])),
            "rho_g": ~((self.rho_g > self.rho_w) & (self.rho_g <= UPPER["rho_g"])),
            "water_table_depth": ~(
                (self.water_table_depth >= 0)
                & (self.water_table_depth <= UPPER["water_table_depth"])
            ),
            "layer_depth": ~((self.layer_depth >= 0) & (self.layer_depth <= UPPER["layer_depth"])),
            "vs30": ~((self.vs30 > 0) & (self.vs30 <= UPPER["vs30"])),
            "water_table_depth_sd": ~(
                (self.water_table_depth_sd >= 0)
                & (self.water_table_depth_sd <= UPPER["water_table_depth_sd"])
            ),
            "layer_depth_sd": ~(
                (self.layer_depth_sd >= 0) & (self.layer_depth_sd <= UPPER["layer_depth_sd"])
            ),
            "porosity": ~((self.porosity >= 0) & (self.porosity <= UPPER["porosity"])),
        }
        allowed = {
            "lon": "-180..360 degrees",
            "lat": "-90..90 degrees",
            "mu": f"> 0 and <= {UPPER['mu']:g}",
            "rho_g": f"> rho_w = {self.rho_w:g} and <= {UPPER['rho_g']:g} kg m-3",
            "water_table_depth": f"0 to {UPPER['water_table_depth']:g} m",
            "layer_depth": f"0 to {UPPER['layer_depth']:g} m",
            "vs30": f"> 0 and <= {UPPER['vs30']:g} m s-1",
            "water_table_depth_sd": f"0 to {UPPER['water_table_depth_sd']:g} m",
            "layer_depth_sd": f"0 to {UPPER['layer_depth_sd']:g} m",
            "porosity": f"0 to {UPPER['porosity']:g}",
        }
        for name, mask in bad.items():
            mask = mask & comp if name not in ("lon", "lat") else mask
            if np.any(mask):
                i = int(np.flatnonzero(mask)[0])
                value = getattr(self, name)[i]
                raise ValueError(
                    f"{_row(i)} (site {self.names[i]!r}): {name} out of domain: allowed "
                    f"{allowed[name]}, got {value:g} ({int(mask.sum())} site(s) in all)"
                )
        _check_duplicates(lon, lat, self.names)

    def __len__(self) -> int:
        return int(self.lon.size)

    def take(self, idx) -> Sites:
        """The sites at the indices ``idx`` (no grid)."""
        idx = np.asarray(idx)

        def opt(v):
            return None if v is None else v[idx]

        return Sites(
            self.lon[idx],
            self.lat[idx],
            self.mu[idx],
            self.rho_g[idx],
            self.water_table_depth[idx],
            self.layer_depth[idx],
            self.vs30[idx],
            self.water_table_depth_sd[idx],
            self.layer_depth_sd[idx],
            self.rho_w,
            tuple(self.names[i] for i in np.atleast_1d(idx)),
            self.computed[idx],
            self.depth_km[idx],
            opt(self.z1pt0),
            opt(self.z2pt5),
            self.vs30measured,
            None,
            dict(self.attrs),
            self.porosity[idx],
        )

    @classmethod
    def from_grid(
        cls,
        grid: Grid,
        soil: str | SoilFields = "clay",
        *,
        water_table_depth: float | None = None,
        layer_depth: float | None = None,
        vs30: float | None = None,
        land_mask: bool = True,
        water_table_depth_sd: float = 0.0,
        layer_depth_sd: float = 0.0,
    ) -> Sites:
        """The cells of a :class:`~seisliq.grids.geo.Grid` (row-major, lat then lon) with a
        uniform soil preset; cells at sea are not computed when ``land_mask``."""
        fields = SoilFields.from_soil(soil) if isinstance(soil, str) else soil
        lon2, lat2 = np.meshgrid(grid.lon, grid.lat)
        computed = True
        land_text = "none (every cell computed)"
        if land_mask:
            computed = compute_land(grid).ravel()
            land_text = land_source()
        L = fields.water_table_depth if water_table_depth is None else water_table_depth
        H = fields.layer_depth if layer_depth is None else layer_depth
        return cls(
            lon2.ravel(),
            lat2.ravel(),
            mu=fields.mu,
            rho_g=fields.rho_g,
            water_table_depth=L,
            layer_depth=H,
            vs30=DEFAULT_VS30 if vs30 is None else vs30,
            water_table_depth_sd=water_table_depth_sd,
            layer_depth_sd=layer_depth_sd,
            rho_w=fields.rho_w,
            computed=computed,
            grid=grid,
            attrs={**fields.attrs(), "land_mask": land_text},
            porosity=fields.porosity,
        )

    @classmethod
    def from_csv(
        cls, path: str | os.PathLike, soil: str | None = None, *, memory: int | None = None
    ) -> Sites:
        """Sites of a CSV file (module docstring); ``soil`` names a preset whose μ, ρ_g and H
        fill the columns the file lacks (never blank cells). A file too large to read within
        ``memory`` [bytes] (default: :func:`seisliq.grids.budget.default_budget`) is refused
        before it is read; so is a repeated column."""
        path = Path(path)
        _check_csv_size(path, memory)
        columns, rows = _csv_rows(path)
        preset = None if soil is None else get_soil(soil)
        need_soil = _check_columns(path, columns, preset)
        values, names = _csv_values(path, columns, rows, preset)
        attrs = {"sites_file": path.name}
        if preset is not None and need_soil:
            attrs["soil_preset_for"] = f"{preset.name}: {', '.join(need_soil)}"
        try:
            return cls(
                np.array(values["lon"]),
                np.array(values["lat"]),
                mu=values["mu"],
                rho_g=values["rho_g"],
                water_table_depth=values["water_table_depth"],
                layer_depth=values["layer_depth"],
                vs30=values["vs30"],
                water_table_depth_sd=values["water_table_depth_sd"],
                layer_depth_sd=values["layer_depth_sd"],
                porosity=values["porosity"],
                rho_w=preset.rho_w if preset is not None else 1000.0,
                names=tuple(names),
                attrs=attrs,
            )
        except ValueError as exc:
            raise ValueError(f"sites {path}: {exc}") from None


def _row(i: int) -> str:
    """Site ``i`` (from 0) as both commands number it (the map's site check too)."""
    return f"row {i + 1} (1 = the first site)"


def _check_duplicates(lon: NDArray, lat: NDArray, names: tuple) -> None:
    """Refuse two sites at one position (hazardlib's comparison: longitude wrapped to
    -180..180, exact floats), naming both rows."""
    key = np.rec.fromarrays([(lon + 180.0) % 360.0 - 180.0, lat])
    order = np.argsort(key, kind="stable")
    same = key[order][1:] == key[order][:-1]
    if np.any(same):
        j = int(np.flatnonzero(same)[0])
        a, b = sorted((int(order[j]), int(order[j + 1])))
        raise ValueError(
            f"{_row(b)} (site {names[b]!r}) is at the position of row {a + 1} (site "
            f"{names[a]!r}), lon {lon[b]:g} lat {lat[b]:g} ({int(same.sum())} repeated "
            "position(s) in all): give each position once"
        )


def _check_csv_size(path: Path, memory: int | None) -> None:
    """Refuse a site list whose reading would need more than the memory budget."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise ValueError(f"sites {path}: cannot read ({exc})") from None
    budget = default_budget() if memory is None else int(memory)
    need = BASE_BYTES + CSV_BYTES_PER_BYTE * size
    if need > budget:
        raise ValueError(
            f"sites {path}: a site list of {format_bytes(size)} needs about "
            f"{format_bytes(need)} of memory to read, more than the budget of "
            f"{format_bytes(budget)}: split the list, or give a larger --memory"
        )


def _csv_rows(path: Path) -> tuple[list[str], list[dict]]:
    """(the header's columns, the rows) of a site list without comments and blank lines;
    ValueError for a repeated column or no row."""
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    except (OSError, UnicodeError) as exc:
        raise ValueError(f"sites {path}: cannot read ({exc})") from None
    reader = csv.DictReader(lines)
    columns = [c.strip() for c in (reader.fieldnames or [])]
    repeated = sorted({c for c in columns if c and columns.count(c) > 1})
    if repeated:
        raise ValueError(
            f"sites {path}: column {repeated[0]!r} appears {columns.count(repeated[0])} "
            "times in the header: give each column once"
        )
    reader.fieldnames = columns
    rows = list(reader)
    if not rows:
        raise ValueError(f"sites {path}: no sites (a header row and one row per site)")
    return columns, rows


def _check_columns(path: Path, columns: list[str], preset: Soil | None) -> list[str]:
    """The soil columns the preset fills; ValueError naming the columns that are missing."""
    missing = [c for c in REQUIRED_COLUMNS if c not in columns]
    need_soil = [c for c in SOIL_COLUMNS if c not in columns]
    if need_soil and preset is None:
        missing += need_soil
    if missing:
        raise ValueError(
            f"sites {path}: missing column(s) {', '.join(missing)}; every site needs "
            f"{', '.join(REQUIRED_COLUMNS + SOIL_COLUMNS)} (mu, rho_g and layer_depth may "
            "come from a soil preset: --soil)"
        )
    return need_soil


def _csv_values(
    path: Path, columns: list[str], rows: list[dict], preset: Soil | None
) -> tuple[dict[str, list[float]], list[str]]:
    """(column -> one number per row, the site names); a missing column or a blank optional
    cell takes its default, a blank required or non-numeric cell is an error naming it."""
    values: dict[str, list[float]] = {c: [] for c in REQUIRED_COLUMNS + SOIL_COLUMNS}
    values.update({c: [] for c in _OPTIONAL})
    names = []
    for r, row in enumerate(rows):
        name = (row.get("name") or "").strip() or str(r + 1)
        names.append(name)
        for col in values:
            if col not in columns:
                values[col].append(_default(col, preset, DEFAULT_VS30))
                continue
            text = row.get(col)
            text = "" if text is None else text.strip()
            if text == "" and col in _OPTIONAL:
                values[col].append(_default(col, preset, DEFAULT_VS30))
                continue
            values[col].append(_cell(path, r, name, col, text))
    return values, names


def _cell(path: Path, r: int, name: str, col: str, text: str) -> float:
    """The number of one required cell (row ``r`` from 0); ValueError naming row, site and
    column."""
    where = f"sites {path}: {_row(r)} (site {name!r}): {col}"
    if text == "":
        raise ValueError(
            f"{where} is missing (blank); every site needs "
            f"{', '.join(REQUIRED_COLUMNS + SOIL_COLUMNS)}"
        )
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{where} is not a number: {text!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{where} must be finite, got {text}")
    return v


def _default(col: str, preset: Soil | None, vs30: float) -> float:
    if col == "vs30":
        return vs30
    if col in ("water_table_depth_sd", "layer_depth_sd"):
        return 0.0
    if col == "porosity":
        return float(preset.porosity) if preset is not None else 0.4
    if col == "layer_depth":
        return float(DEFAULT_LAYER_DEPTH)
    return float(getattr(preset, col))
