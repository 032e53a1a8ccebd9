"""Memory of a map, sized before it is allocated: refuse, or choose the chunks from a budget.

A map held in memory needs about :data:`IN_MEMORY_BYTES_PER_CELL` per cell (its float64 and
int8 variables, the copies the netCDF writer makes) on top of :data:`BASE_BYTES`. A chunked
map streams its chunks to the file through a window of chunks in flight
(:func:`seisliq.maps.cf.write_netcdf`): its peak is about ``BASE_BYTES + window ×
CHUNK_BYTES_PER_CELL × chunk cells``, whatever the size of the grid. The per-cell constants
were measured with ``/usr/bin/time -f %M`` on maps of every variable (docs/maps.md, "Memory");
they are upper bounds of those measurements. A map on the sites of a CSV
(:func:`sites_bytes`) costs per site and per column of the file.
"""

from __future__ import annotations

import math
import os

__all__ = [
    "BASE_BYTES",
    "DEFAULT_BUDGET_BYTES",
    "check_csv_read",
    "check_in_memory",
    "choose_chunks",
    "default_budget",
    "format_bytes",
    "in_memory_bytes",
    "sites_bytes",
]

#: Interpreter, libraries (hazardlib imported) and a small map [bytes]. Measured
#: (``/usr/bin/time -f %M``, 2 CPUs, gmm route): ``import seisliq.cli, openquake.hazardlib``
#: 472 MiB; a 16-cell map 566 MiB; the default map (1.2e5 cells) 602 MiB, 613 MiB with its
#: PNG. 592 MiB keeps the default map with its PNG under the estimate. A cold numba cache
#: (the first run after an install) adds the compilation once: the 16-cell map 905 MiB, 44 s.
BASE_BYTES = 592 << 20
#: Peak bytes per cell of a map computed and written in memory (13 variables) [bytes].
#: Measured on the gmm route (16 variables): 1e6 cells 833 MiB, 4e6 cells 1567 MiB, i.e.
#: 263-280 bytes per cell above the 16-cell map (228 per 13 variables); 240 x 16/13 = 295.
IN_MEMORY_BYTES_PER_CELL = 240
#: Peak bytes of a map on the sites of a CSV, per site and per column of the file [bytes].
#: Measured (gmm route, buoyancy): 5e5 sites x 4 columns 692 MiB, 2e6 x 4 1122 MiB (300 per
#: site), 5e5 x 12 763 MiB (18.5 per extra column): 240 + 20 per column bound them.
SITE_BYTES_PER_SITE = 240
SITE_BYTES_PER_COLUMN = 20
#: Peak bytes of reading a site CSV with pandas, per byte of the file [bytes]: 3.25 measured
#: (58 MB, 2e6 x 4 columns: +189 MB), 2.8 (56 MB, 5e5 x 12).
SITE_READ_BYTES_PER_BYTE = 4
#: Peak bytes per cell of a chunk in flight (its stacked variables and the per-variable
#: arrays the writer compresses) [bytes].
CHUNK_BYTES_PER_CELL = 300
#: Largest default budget [bytes]; the default is the smaller of this and half the memory.
DEFAULT_BUDGET_BYTES = 4 << 30
#: Smallest chunk side chosen from a budget [cells] (smaller chunks cost more than they save).
MIN_CHUNK = 64
#: Largest chunk side chosen automatically [cells]: larger chunks gain no speed (measured:
#: 512² to 2048² within 5 % on 2.5e7 cells) and cost memory.
MAX_AUTO_CHUNK = 1024
#: Memory of the task graph per chunk (about 20 dask tasks of ~2 KiB each) [bytes].
GRAPH_BYTES_PER_CHUNK = 40 << 10


def default_budget() -> int:
    """The default memory budget [bytes]: half the physical memory, at most 4 GiB."""
    try:
        physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        physical = 2 * DEFAULT_BUDGET_BYTES
    return int(min(DEFAULT_BUDGET_BYTES, physical // 2))


def format_bytes(n: float) -> str:
    """``n`` bytes as a short human number (KiB, MiB, GiB, TiB)."""
    for unit, shift in (("TiB", 40), ("GiB", 30), ("MiB", 20), ("KiB", 10)):
        if n >= 1 << shift:
            return f"{n / (1 << shift):.4g} {unit}"
    return f"{n:.0f} B"


def in_memory_bytes(cells: int, variables: int = 13) -> int:
    """Estimated peak memory [bytes] of a map of ``cells`` cells computed in memory."""
    per_cell = IN_MEMORY_BYTES_PER_CELL * max(variables, 1) / 13
    return int(BASE_BYTES + per_cell * cells)


def check_in_memory(cells: int, budget: int, variables: int = 13) -> None:
    """Refuse an in-memory map whose estimate exceeds ``budget``: ValueError saying why."""
    need = in_memory_bytes(cells, variables)
    if need > budget:
        raise ValueError(
            f"{cells:,} cells need about {format_bytes(need)} in memory, more than the budget "
            f"of {format_bytes(budget)}: use --chunks (streamed, bounded memory), a coarser "
            "--res, a smaller --bbox or a larger --memory"
        )


def sites_bytes(sites: int, columns: int, size: int) -> int:
    """Estimated peak memory [bytes] of a map on ``sites`` sites of a CSV of ``columns`` columns
    and ``size`` bytes: the larger of its read (pandas' parse, freed before the map) and its
    map (the table held, the shaking and the chain per site), on top of :data:`BASE_BYTES`."""
    read = SITE_READ_BYTES_PER_BYTE * size
    held = (SITE_BYTES_PER_SITE + SITE_BYTES_PER_COLUMN * columns) * sites
    return int(BASE_BYTES + max(read, held))


def check_csv_read(name: str, size: int, need: int, budget: int, use: str = "read") -> None:
    """Refuse a site list (``name``: e.g. ``"sites FILE"``) of ``size`` bytes whose ``use``
    (reading, mapping) needs ``need`` bytes, more than ``budget``: ValueError in one line."""
    if need > budget:
        raise ValueError(
            f"{name}: a site list of {format_bytes(size)} needs about {format_bytes(need)} of "
            f"memory to {use}, more than the budget of {format_bytes(budget)}: split the list, "
            "or give a larger --memory"
        )


def choose_chunks(
    shape: tuple[int, int],
    budget: int,
    window: int,
    asked: int | tuple[int, int] | None = None,
    variables: int = 13,
) -> tuple[tuple[int, int], str]:
    """(lat, lon) chunk sizes of a streamed map that keep its peak under ``budget``, and a
    sentence saying what was chosen and why.

    ``window`` is the number of chunks in flight; ``asked`` the user's chunks (kept when they
    fit the budget, shrunk when not). ValueError when even the smallest chunk does not fit.
    """
    per_cell = CHUNK_BYTES_PER_CELL * max(variables, 1) / 13
    room = budget - BASE_BYTES
    smallest = MIN_CHUNK * MIN_CHUNK * per_cell * window
    if room < smallest:
        need = format_bytes(BASE_BYTES + smallest)
        raise ValueError(
            f"a memory budget of {format_bytes(budget)} leaves no room for {window} chunk(s) "
            f"of {MIN_CHUNK}x{MIN_CHUNK} cells in flight (need {need}): give a larger --memory"
        )
    fit = int(math.sqrt(room / (per_cell * window)))
    fit = max(MIN_CHUNK, fit - fit % MIN_CHUNK)
    if asked is None:
        side = (min(fit, MAX_AUTO_CHUNK, shape[0]), min(fit, MAX_AUTO_CHUNK, shape[1]))
        why = f"chosen from the memory budget, at most {MAX_AUTO_CHUNK}"
    else:
        cy, cx = (asked, asked) if isinstance(asked, int) else asked
        cy, cx = min(cy, shape[0]), min(cx, shape[1])
        if cy * cx * per_cell * window <= room:
            _check_graph(shape, (cy, cx), room - cy * cx * per_cell * window)
            peak = BASE_BYTES + cy * cx * per_cell * window
            return (cy, cx), (
                f"chunks {cy}x{cx} as asked: about {format_bytes(peak)} peak with {window} in "
                f"flight (budget {format_bytes(budget)})"
            )
        side = (min(cy, fit), min(cx, fit))
        why = f"the asked {cy}x{cx} would pass the budget; reduced"
    peak = BASE_BYTES + side[0] * side[1] * per_cell * window
    _check_graph(shape, side, budget - peak)
    return side, (
        f"chunks {side[0]}x{side[1]} ({why}): about {format_bytes(peak)} peak with {window} "
        f"in flight (budget {format_bytes(budget)})"
    )


def _check_graph(shape: tuple[int, int], chunks: tuple[int, int], room: float) -> None:
    """Refuse a chunking whose task graph alone would not fit the memory left (``room``)."""
    blocks = math.ceil(shape[0] / chunks[0]) * math.ceil(shape[1] / chunks[1])
    need = blocks * GRAPH_BYTES_PER_CHUNK
    if need > room:
        cells = shape[0] * shape[1]
        raise ValueError(
            f"{cells:,} cells in {blocks:,} chunks of {chunks[0]}x{chunks[1]}: the task graph "
            f"alone needs about {format_bytes(need)}, more than the budget leaves "
            f"({format_bytes(max(room, 0))}): use a coarser --res or a smaller --bbox"
        )
