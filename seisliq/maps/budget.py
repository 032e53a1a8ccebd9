"""Moved to :mod:`seisliq.grids.budget` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.grids.budget import BASE_BYTES, check_in_memory, default_budget, format_bytes

__all__ = ["BASE_BYTES", "check_in_memory", "default_budget", "format_bytes"]
