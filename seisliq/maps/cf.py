"""Moved to :mod:`seisliq.grids.cf` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.grids.cf import (
    DOMAIN_FLAGS,
    FLAG,
    LIQUEFIABLE_FILL,
    PAPER_REFERENCE,
    base_dataset,
    write_netcdf,
)

__all__ = [
    "DOMAIN_FLAGS",
    "FLAG",
    "LIQUEFIABLE_FILL",
    "PAPER_REFERENCE",
    "base_dataset",
    "write_netcdf",
]
