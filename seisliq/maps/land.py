"""Moved to :mod:`seisliq.fields.land` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.fields.land import land_mask, land_source

__all__ = ["land_mask", "land_source"]
