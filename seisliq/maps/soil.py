"""Moved to :mod:`seisliq.fields.soil` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.fields.soil import DEFAULT_LAYER_DEPTH, SOIL_FIELDS, SoilFields

__all__ = ["DEFAULT_LAYER_DEPTH", "SOIL_FIELDS", "SoilFields"]
