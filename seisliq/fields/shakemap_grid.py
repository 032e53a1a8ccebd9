r"""Reader of USGS ShakeMap ``grid.xml`` files (v3.5 and v4): shaking grids and uncertainty grids.

:func:`read_shakemap` reads a ``grid.xml`` once into SI: Γ = PGA/g from PGA in %g, PGV in
m s-1 from cm/s (ShakeMap's conventions; v3.5 files leave ``units`` empty, v4 write
``%g``/``cm/s``, some write ``pctg``/``cms``); the uncertainty grid (``uncertainty.xml``:
STDPGA, STDPGV... in natural-log units) reads the same way, its standard deviations kept as
they are. The header is parsed as XML (after :func:`seisliq._xml.check_xml`: no entities) and
the ``grid_data`` block, memory-mapped, by pyarrow's multithreaded CSV reader when pyarrow is
installed (only the wanted value columns are converted; LON/LAT are rebuilt from the regular
grid specification and checked on the corner nodes and the first two nodes of the first two
rows), else by pandas' C tokenizer, which parses and checks every coordinate. Both give the
same float64 values (tested).
"""

from __future__ import annotations

import io
import itertools
import mmap
import os
import xml.etree.ElementTree as ET
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.typing import NDArray

try:  # the fast parse; without it, pandas' (the same values, slower)
    import pyarrow as pa
    import pyarrow.csv as pacsv
except ImportError:  # pragma: no cover - pyarrow is a dependency
    pa = pacsv = None

from .._xml import check_xml
from ..events import Event
from ..grids.budget import BASE_BYTES, default_budget, format_bytes
from ..grids.geo import Grid

__all__ = [
    "MAX_PGA_G",
    "MAX_PGV",
    "MAX_SIGMA_LN",
    "ShakeMapGrid",
    "check_values",
    "read_bytes_estimate",
    "read_shakemap",
]

#: Unit spellings of ShakeMap fields -> factor to SI (Γ for accelerations, m s-1 for PGV).
_ACCEL_UNITS = {"": 0.01, "%g": 0.01, "pctg": 0.01, "pct g": 0.01, "g": 1.0}
_VEL_UNITS = {"": 0.01, "cm/s": 0.01, "cms": 0.01, "cm s-1": 0.01, "m/s": 1.0}
_ACCEL_FIELDS = ("PGA", "PSA03", "PSA10", "PSA30")
#: Tolerance [degrees] between the LON/LAT columns and the grid specification (4 decimals).
_COORD_ATOL = 1e-3
#: Largest plausible PGA [g]: the largest recorded is about 4.4 g (IWTH25, 2008 Iwate-Miyagi
#: Mw 6.9, three-component vector sum 4.36 g; Aoi, Kunugi & Fujiwara 2008, Science 322,
#: 727-730, doi:10.1126/science.1163113); 10 g leaves room for a larger event, not for a
#: corrupt file or a unit error (a value in cm/s2 read as %g is ~10x too large).
MAX_PGA_G = 10.0
#: Largest plausible PGV [m s-1]: the largest recorded are about 3 m s-1 (TCU068, 1999
#: Chi-Chi Mw 7.6, ~3 m s-1; Kaikoura 2016 ~3 m s-1); 10 m s-1 leaves the same room.
MAX_PGV = 10.0
#: Largest plausible standard deviation of a ln field (STDPGA, STDPGV, STDPSA*) [ln units]: a
#: factor e^3 = 20 at one sigma. ShakeMap's grids hold 0.1-0.9 (Loma Prieta: 0.08-0.59) and
#: GMM sigmas are 0.5-1.0; a larger value is a corrupt file or a unit error (%g read as ln).
MAX_SIGMA_LN = 3.0
#: Fewest bytes one node of ``k`` fields takes in grid_data: a one-digit number and one
#: separator (blank or newline) per field.
_MIN_BYTES_PER_FIELD = 2
#: Peak bytes per node and field of a grid_data parse: the parsed table of every field
#: (pandas' C tokenizer, twice: its frame and the selected copy) [bytes].
_PARSE_BYTES_PER_FIELD = 16
#: Peak bytes per node and kept field: the column, its SI copy and its flipped copy, and the
#: coordinate checks' temporaries [bytes].
_KEEP_BYTES_PER_FIELD = 32


@dataclass(frozen=True)
class ShakeMapGrid:
    """A ShakeMap grid in SI, rows in increasing latitude.

    Attributes
    ----------
    lon, lat : ndarray     node coordinates [degrees], increasing
    fields : dict          name -> (nlat, nlon) float64; PGA and PSA* as fractions of g,
                           PGV in m s-1, other fields as in the file (MMI, SVEL m s-1, STD* ln)
    units : dict           name -> units string as written in the file
    event : dict           the ``<event>`` attributes (magnitude, depth [km], lat, lon, ...)
    attrs : dict           the ``<shakemap_grid>`` attributes (versions, timestamps)
    path : str             the file it was read from ("" when built in memory): errors name it
    """

    lon: NDArray[np.float64]
    lat: NDArray[np.float64]
    fields: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    event: dict[str, str]
    attrs: dict[str, str] = field(default_factory=dict)
    path: str = ""

    @property
    def name(self) -> str:
        """What error messages call this grid: its file, or "the ShakeMap"."""
        return self.path or "the ShakeMap"

    @property
    def grid(self) -> Grid:
        return Grid(self.lon, self.lat)

    def to_event(self) -> Event:
        """The ``<event>`` element as an :class:`Event`; ValueError naming the file when an
        attribute is missing, not a number, or out of its domain."""
        ev = self.event
        try:
            numbers = {k: float(ev[k]) for k in ("magnitude", "lon", "lat", "depth")}
        except KeyError as exc:
            raise ValueError(f"{self.name}: <event> has no {exc.args[0]} attribute") from None
        except ValueError as exc:
            raise ValueError(f"{self.name}: <event> attribute is not a number ({exc})") from None
        try:
            return Event(
                magnitude=numbers["magnitude"],
                magnitude_type="Mw",
                longitude=numbers["lon"],
                latitude=numbers["lat"],
                depth_km=numbers["depth"],
                id=ev.get("event_id", ""),
                name=ev.get("event_description", ev.get("event_id", "")),
                time=ev.get("event_timestamp") or None,
                source=f"ShakeMap {self.attrs.get('event_id', '')} "
                f"v{self.attrs.get('shakemap_version', '?')} "
                f"(code {self.attrs.get('code_version', '?')})",
            )
        except ValueError as exc:
            raise ValueError(f"{self.name}: <event>: {exc}") from None


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


#: grid_data blocks larger than this [bytes] are parsed in parallel pieces (split at newlines).
PARALLEL_BYTES = 4 << 20
#: Most threads used to parse one grid_data block.
MAX_PARSE_THREADS = 4


def _read_table(body: bytes, sep: str):
    # na_filter off: ShakeMap writes no missing values, and the NaN scan costs ~15 %;
    # low_memory off: one pass over the piece, no per-chunk concatenation (~20 %)
    frame = pd.read_csv(
        io.BytesIO(body),
        sep=sep,
        header=None,
        dtype=np.float64,
        engine="c",
        na_filter=False,
        low_memory=False,
    )
    return frame.to_numpy(dtype=np.float64)


def _pieces(raw: bytes, start: int, end: int, k: int) -> list[bytes]:
    """``raw[start:end]`` cut into ``k`` pieces at line ends (one copy of the data in all)."""
    cuts = [start]
    for i in range(1, k):
        c = raw.find(b"\n", start + (end - start) * i // k, end)
        cuts.append(end if c < 0 else c + 1)
    cuts.append(end)
    return [raw[a:b] for a, b in itertools.pairwise(cuts) if b - a > 1]


def _parse_numbers(raw: bytes, start: int, end: int, ncols: int, usecols: list[int]):
    """The numbers of ``raw[start:end]`` (the grid_data block) as (nodes, len(usecols)) float64.

    ShakeMap writes one node per line, fields separated by single spaces: pandas' C tokenizer
    parses that (in parallel pieces for large grids; it releases the GIL). Any other layout
    (runs of blanks, tabs, several nodes per line) falls back to a whitespace-agnostic parse.
    """
    k = min(MAX_PARSE_THREADS, os.cpu_count() or 1, max(1, (end - start) // PARALLEL_BYTES))

    def attempt(parse):
        try:
            return parse()
        except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
            return None  # not this layout

    def single_spaces():
        parts = _pieces(raw, start, end, k)
        if len(parts) > 1:
            with ThreadPoolExecutor(len(parts)) as pool:
                chunks = list(pool.map(lambda b: _read_table(b, " "), parts))
        else:
            chunks = [_read_table(p, " ") for p in parts]
        if not chunks or any(c.shape[1] != ncols for c in chunks):
            return None
        return np.concatenate([c[:, usecols] for c in chunks])

    def any_blanks():
        table = _read_table(raw[start:end], r"\s+")
        return table[:, usecols] if table.shape[1] == ncols else None

    values = attempt(single_spaces)
    if values is None:
        values = attempt(any_blanks)
    if values is None:  # not one node per line: parse the numbers as a flat stream (slower)
        try:
            flat = np.fromstring(raw[start:end].decode("ascii"), sep=" ")
        except ValueError:
            raise ValueError("grid_data holds a value that is not a number") from None
        if flat.size % ncols:
            raise ValueError(f"grid_data holds {flat.size} numbers, not a multiple of {ncols}")
        values = flat.reshape(-1, ncols)[:, usecols]
    return np.ascontiguousarray(values, dtype=np.float64)


def _parse_arrow(raw: bytes, start: int, end: int, ncols: int, usecols: list[int]):
    """``usecols`` of the grid_data block as (len(usecols), nodes) float64 by pyarrow's CSV
    reader (multithreaded; only the wanted columns are converted), or None when pyarrow is
    absent or the block is not one node of ``ncols`` single-space-separated fields per line
    (the caller then falls back to :func:`_parse_numbers`). The values equal pandas' parse."""
    if pa is None:
        return None
    names = [f"f{i}" for i in range(ncols)]
    wanted = [names[i] for i in usecols]
    try:
        table = pacsv.read_csv(
            pa.BufferReader(pa.py_buffer(memoryview(raw)[start:end])),
            read_options=pacsv.ReadOptions(column_names=names, block_size=1 << 22),
            parse_options=pacsv.ParseOptions(delimiter=" "),
            convert_options=pacsv.ConvertOptions(
                include_columns=wanted, column_types=dict.fromkeys(wanted, pa.float64())
            ),
        )
    except (pa.ArrowInvalid, pa.ArrowTypeError, ValueError):
        return None  # not this layout
    if any(table.column(name).null_count for name in wanted):
        return None  # empty fields: not single-space separated
    out = np.empty((len(wanted), table.num_rows), dtype=np.float64)
    for k, name in enumerate(wanted):
        out[k] = table.column(name).to_numpy()
    return out


def _map_file(path: Path):
    """The file's bytes, memory-mapped read-only (no copy of a large grid; slices are bytes)."""
    with open(path, "rb") as fh:
        if os.fstat(fh.fileno()).st_size == 0:
            return b""
        return mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ)


def _sample_rows(raw: bytes, start: int, end: int, rows: list[int], nodes: int):
    """(len(rows), fields) float64: the numbers on the given node lines of the grid_data block
    (negative indices count from the end; ``nodes`` lines in all, empty lines skipped)."""
    lines: dict[int, list[float]] = {}
    wanted = {r % nodes for r in rows}
    last = max((r for r in wanted if r < nodes // 2), default=-1)
    pos, k = start, 0
    while k <= last:  # from the start, one find per line up to the last wanted one
        nl = raw.find(b"\n", pos, end)
        nl = end if nl < 0 else nl
        text = raw[pos:nl].split()
        if text:
            if k in wanted:
                lines[k] = [float(t) for t in text]
            k += 1
        pos = nl + 1
    pos, k = end, nodes - 1
    first = min((r for r in wanted if r >= nodes // 2), default=nodes)
    while k >= first:  # from the end, backwards
        nl = raw.rfind(b"\n", start, pos)
        text = raw[nl + 1 : pos].split()
        if text:
            if k in wanted:
                lines[k] = [float(t) for t in text]
            k -= 1
        pos = max(nl, start)
        if nl < 0:
            break
    return [lines.get(r % nodes) for r in rows]


def _check_coordinates(path, lon, lat, rows) -> None:
    """LON/LAT of nodes (flat indices in file order, north to south) against the
    specification."""
    nlon = lon.size
    for k, (x, y) in rows:
        i, j = divmod(k, nlon)
        dlon = (x - lon[j] + 180.0) % 360.0 - 180.0  # a grid past 180° wraps
        if not (abs(dlon) <= _COORD_ATOL and abs(y - lat[lat.size - 1 - i]) <= _COORD_ATOL):
            raise ValueError(_coordinate_error(path, lon, lat, k, x, y))


def _coordinate_error(path, lon, lat, k: int, x: float, y: float) -> str:
    """The message of node ``k`` (file order) at (x, y) where the header puts another point:
    the header's grid_specification against the node."""
    i, j = divmod(k, lon.size)
    return (
        f"{path}: grid_data node {k + 1} is at lon {x:.6g}, lat {y:.6g}; the header's "
        f"grid_specification (lon {lon[0]:.6g} to {lon[-1]:.6g}, lat {lat[0]:.6g} to "
        f"{lat[-1]:.6g}, nlon {lon.size} x nlat {lat.size}, rows north to south) puts it at "
        f"lon {lon[j]:.6g}, lat {lat[lat.size - 1 - i]:.6g}: the header contradicts its "
        "nodes, or the LON/LAT columns are not in ShakeMap row order"
    )


def _spec_numbers(path, spec: dict[str, str]):
    """nlon, nlat and the lon/lat extremes of a grid_specification, checked: whole counts
    >= 1, finite coordinates, latitudes in [-90, 90], longitudes in [-180, 360] spanning at
    most 360 degrees, increasing where a count exceeds 1."""
    try:
        nlon, nlat = int(spec["nlon"]), int(spec["nlat"])
        bounds = [float(spec[k]) for k in ("lon_min", "lon_max", "lat_min", "lat_max")]
    except KeyError as exc:
        raise ValueError(f"{path}: grid_specification has no {exc.args[0]} attribute") from None
    except ValueError as exc:
        raise ValueError(f"{path}: grid_specification: not a number ({exc})") from None
    lon_min, lon_max, lat_min, lat_max = bounds
    if nlon < 1 or nlat < 1:
        raise ValueError(f"{path}: grid_specification nlon, nlat must be >= 1, got {nlon}, {nlat}")
    if not all(np.isfinite(bounds)):
        raise ValueError(f"{path}: grid_specification coordinates must be finite, got {bounds}")
    if not (-90 <= lat_min <= lat_max <= 90):
        raise ValueError(
            f"{path}: grid_specification latitudes out of domain: allowed -90 <= lat_min <= "
            f"lat_max <= 90 degrees, got {lat_min}, {lat_max}"
        )
    if not (-180 <= lon_min <= lon_max <= 360 and lon_max - lon_min <= 360):
        raise ValueError(
            f"{path}: grid_specification longitudes out of domain: allowed -180 <= lon_min <= "
            f"lon_max <= 360 degrees spanning <= 360, got {lon_min}, {lon_max}"
        )
    if (nlon > 1 and lon_max == lon_min) or (nlat > 1 and lat_max == lat_min):
        raise ValueError(f"{path}: grid_specification has {nlon}x{nlat} nodes on a zero extent")
    return nlon, nlat, lon_min, lon_max, lat_min, lat_max


def read_bytes_estimate(nodes: int, fields: int, kept: int) -> int:
    """Peak memory [bytes] of reading a grid of ``nodes`` nodes of ``fields`` fields, keeping
    ``kept`` of them (the parse of every field, then the kept columns and their copies)."""
    return int(
        BASE_BYTES + nodes * (_PARSE_BYTES_PER_FIELD * fields + _KEEP_BYTES_PER_FIELD * (kept + 2))
    )


def _check_size(path, nlon: int, nlat: int, ncols: int, kept: int, data_bytes: int, budget: int):
    """Refuse a header whose node count the grid_data block cannot hold, or whose parse would
    pass the memory budget -- before anything of that size is allocated."""
    nodes = nlon * nlat
    least = nodes * ncols * _MIN_BYTES_PER_FIELD - 1
    if least > data_bytes:
        raise ValueError(
            f"{path}: the header's {nlon} x {nlat} nodes of {ncols} fields need at least "
            f"{format_bytes(least)} of grid_data, the file holds {format_bytes(data_bytes)}: "
            "a corrupt or truncated grid"
        )
    need = read_bytes_estimate(nodes, ncols, kept)
    if need > budget:
        raise ValueError(
            f"{path}: the header's {nlon} x {nlat} nodes of {ncols} fields need about "
            f"{format_bytes(need)} to read, more than the memory budget of "
            f"{format_bytes(budget)} (--memory)"
        )


def check_values(path, name: str, values: NDArray[np.float64], lon, lat) -> None:
    """Refuse values no shaking can have: PGA above :data:`MAX_PGA_G`, PGV above
    :data:`MAX_PGV`, a negative standard deviation (STD*), a ln one (STD* but STDMMI) above
    :data:`MAX_SIGMA_LN`. NaN, inf and negative shaking are
    left to the map, which flags those cells."""
    if name == "PGA":
        bad, bound = np.isfinite(values) & (values > MAX_PGA_G), f"> {MAX_PGA_G:g} g"
        why = "more than any recorded (~4.4 g): a corrupt file or a unit error"
    elif name == "PGV":
        bad, bound = np.isfinite(values) & (values > MAX_PGV), f"> {MAX_PGV:g} m/s"
        why = "more than any recorded (~3 m/s): a corrupt file or a unit error"
    elif name.startswith("STD"):
        bad, bound = values < 0, "< 0"
        why = "a standard deviation is >= 0"
        if not bad.any() and name != "STDMMI":  # STDMMI is in intensity units, not ln
            bad, bound = np.isfinite(values) & (values > MAX_SIGMA_LN), f"> {MAX_SIGMA_LN:g}"
            why = (
                f"a ln standard deviation above {MAX_SIGMA_LN:g} (a factor 20 at one sigma; "
                "ShakeMaps hold 0.1-0.9): a corrupt file or a unit error"
            )
    else:
        return
    if bad.any():
        i, j = np.unravel_index(np.argmax(np.where(bad, np.abs(values), -np.inf)), values.shape)
        raise ValueError(
            f"{path}: {name} {bound} at {int(bad.sum())} node(s) (e.g. {values[i, j]:.6g} at "
            f"lon {lon[j]:.6g}, lat {lat[i]:.6g}): {why}"
        )


def read_shakemap(
    path: str | os.PathLike,
    fields: tuple[str, ...] | None = None,
    *,
    memory: int | None = None,
    optional_fields: tuple[str, ...] = (),
) -> ShakeMapGrid:
    """Read a USGS ShakeMap ``grid.xml`` (v3.5 or v4) into SI.

    Parameters
    ----------
    path : path-like        the grid.xml
    fields : tuple of str   field names to keep (e.g. ``("PGA", "PGV")``); default all. Fewer
                            fields parse faster. LON/LAT come from the grid specification and
                            are checked against the file (every node without pyarrow; the
                            corner nodes and the first two nodes of two rows with it).
    optional_fields : tuple of str  fields kept too when the file has them (a v4 grid.xml has
                            no ``STDPGA``: its uncertainty.xml holds it)
    memory : int, optional  memory budget [bytes] (default
                            :func:`seisliq.grids.budget.default_budget`): a header whose parse
                            would need more (:func:`read_bytes_estimate`) is refused before
                            anything of its size is allocated

    Any ShakeMap grid reads (shaking, uncertainty); a grid that crosses the antimeridian keeps
    the continuous longitudes of its specification. Raises ValueError naming the file when it
    is not a ShakeMap grid, when its header is out of domain (counts, coordinates) or claims
    more nodes than the file holds or the budget allows, when the data do not fill the grid
    specification, when an acceleration/velocity unit is unknown, or when a value is not
    physical (PGA > :data:`MAX_PGA_G` g, PGV > :data:`MAX_PGV` m/s, a negative STD*).
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"ShakeMap grid not found: {path}")
    check_xml(path, f"ShakeMap grid {path}")
    raw = _map_file(path)
    start, end = raw.find(b"<grid_data>"), raw.rfind(b"</grid_data>")
    if start < 0 or end < start:
        raise ValueError(f"{path}: no <grid_data> block: not a ShakeMap grid.xml")
    root, event, spec, columns = _header(path, raw[:start] + raw[end + len(b"</grid_data>") :])
    all_names, units, wanted = _field_names(path, columns, fields, optional_fields)
    nlon, nlat, lon_min, lon_max, lat_min, lat_max = _spec_numbers(path, spec)
    # the grid is regular: LON/LAT come from the specification, checked against the file
    usecols = [i for i, n in enumerate(all_names) if n in wanted and n not in ("LON", "LAT")]
    names = [all_names[i] for i in usecols]
    body = start + len(b"<grid_data>")
    budget = default_budget() if memory is None else memory
    _check_size(path, nlon, nlat, len(all_names), len(usecols), end - body, budget)
    lon = np.linspace(lon_min, lon_max, nlon)
    lat = np.linspace(lat_min, lat_max, nlat)
    try:
        table = _parse_table(path, raw, (body, end), all_names, usecols, lon, lat)
    except (ValueError, UnicodeDecodeError) as exc:
        text = str(exc)
        raise ValueError(text if text.startswith(str(path)) else f"{path}: {text}") from None
    out = _fields_in_si(path, names, table, units, lon, lat)
    return ShakeMapGrid(lon, lat, out, units, event, dict(root.attrib), str(path))


def _header(path: Path, text: bytes):
    """(root, event attributes, grid specification, grid fields: index -> (NAME, units)) of
    the grid.xml without its grid_data block."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ValueError(f"{path}: bad XML header: {exc}") from None
    if _local(root.tag) != "shakemap_grid":
        raise ValueError(f"{path}: root element is {_local(root.tag)!r}, not shakemap_grid")
    event: dict[str, str] = {}
    spec: dict[str, str] = {}
    columns: dict[int, tuple[str, str]] = {}
    for child in root:
        name = _local(child.tag)
        if name == "event":
            event = dict(child.attrib)
        elif name == "grid_specification":
            spec = dict(child.attrib)
        elif name == "grid_field":
            try:
                index = int(child.attrib["index"])
                if index in columns:
                    raise ValueError(f"{path}: grid_field index {index} given more than once")
                columns[index] = (
                    child.attrib["name"].upper(),
                    child.attrib.get("units", "").strip(),
                )
            except (KeyError, ValueError) as exc:
                if str(exc).startswith(str(path)):
                    raise
                raise ValueError(
                    f"{path}: a grid_field without a whole-number index and a name: "
                    f"{dict(child.attrib)}"
                ) from None
    if not spec or not columns:
        raise ValueError(f"{path}: missing grid_specification or grid_field elements")
    return root, event, spec, columns


def _field_names(
    path: Path, columns: dict, fields: tuple[str, ...] | None, optional: tuple[str, ...] = ()
):
    """(the file's field names in column order, their units, the names to keep)."""
    all_names = [columns[k][0] for k in sorted(columns)]
    units = {columns[k][0]: columns[k][1] for k in sorted(columns)}
    duplicated = sorted({n for n in all_names if all_names.count(n) > 1})
    if duplicated:
        raise ValueError(f"{path}: grid_field name(s) {duplicated} given more than once")
    for needed in ("LON", "LAT"):
        if needed not in all_names:
            raise ValueError(f"{path}: no {needed} field")
    wanted = set(all_names) if fields is None else {f.upper() for f in fields} | {"LON", "LAT"}
    unknown = wanted - set(all_names)
    wanted |= {f.upper() for f in optional} & set(all_names)
    if unknown:
        raise ValueError(f"{path}: no field(s) {sorted(unknown)}; the file has {all_names}")
    return all_names, units, wanted


def _parse_table(path: Path, raw: bytes, block: tuple[int, int], all_names, usecols, lon, lat):
    """The ``usecols`` of the grid_data ``block`` (start, end) as (fields, nodes), the nodes'
    coordinates checked against the grid specification (``lon``, ``lat``)."""
    body, end = block
    nlon, nlat = lon.size, lat.size
    nodes = nlon * nlat
    ilon, ilat = all_names.index("LON"), all_names.index("LAT")
    table = _parse_arrow(raw, body, end, len(all_names), usecols) if usecols else None
    if table is not None and table.shape[1] == nodes:
        # fast path: the coordinates of the corner nodes and of the first two nodes of the
        # first two rows (which tell row order from column order), not every node
        picks = sorted({0, min(1, nodes - 1), max(nlon - 1, 0), min(nlon, nodes - 1), nodes - 1})
        sampled = _sample_rows(raw, body, end, picks, nodes)
        if any(r is None or len(r) != len(all_names) for r in sampled):
            raise ValueError(f"{path}: grid_data rows do not hold {len(all_names)} fields")
        coords = [(k, (r[ilon], r[ilat])) for k, r in zip(picks, sampled, strict=True)]
        _check_coordinates(path, lon, lat, coords)
        return table
    full = _parse_numbers(raw, body, end, len(all_names), [ilon, ilat, *usecols])
    if full.shape[0] != nodes:
        raise ValueError(
            f"{path}: grid_data has {full.shape[0]} rows, the specification {nlat}x{nlon}"
        )
    cube_xy = full[:, :2].reshape(nlat, nlon, 2)[::-1]
    dlon = (cube_xy[:, :, 0] - lon[None, :] + 180.0) % 360.0 - 180.0
    off = ~(
        (np.abs(dlon) <= _COORD_ATOL) & (np.abs(cube_xy[:, :, 1] - lat[:, None]) <= _COORD_ATOL)
    )
    if off.any():
        k = int(np.flatnonzero(off[::-1].ravel())[0])  # the first in file order
        raise ValueError(_coordinate_error(path, lon, lat, k, full[k, 0], full[k, 1]))
    return full[:, 2:].T


def _fields_in_si(path: Path, names, table, units: dict, lon, lat) -> dict[str, NDArray]:
    """The kept fields on (lat, lon) in increasing latitude, accelerations as Γ and PGV in
    m s-1, each checked (:func:`check_values`)."""
    nlon, nlat = lon.size, lat.size
    out: dict[str, NDArray[np.float64]] = {}
    for name, column in zip(names, table, strict=True):
        values = column.reshape(nlat, nlon)[::-1]  # ShakeMap rows run north to south
        unit = units[name].lower()
        if name in _ACCEL_FIELDS:
            if unit not in _ACCEL_UNITS:
                raise ValueError(f"{path}: unknown unit {units[name]!r} of {name}")
            values = values * _ACCEL_UNITS[unit]
        elif name == "PGV":
            if unit not in _VEL_UNITS:
                raise ValueError(f"{path}: unknown unit {units[name]!r} of PGV")
            values = values * _VEL_UNITS[unit]
        out[name] = np.ascontiguousarray(values)
        check_values(path, name, out[name], lon, lat)
    return out
