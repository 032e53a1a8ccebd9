"""Moved to :mod:`seisliq.fields.shakemap_grid` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.fields.shakemap_grid import ShakeMapGrid, read_shakemap

__all__ = ["ShakeMapGrid", "read_shakemap"]
