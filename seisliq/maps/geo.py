"""Moved to :mod:`seisliq.grids.geo` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.grids.geo import Grid, bilinear

__all__ = ["Grid", "bilinear"]
