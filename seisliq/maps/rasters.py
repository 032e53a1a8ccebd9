"""Moved to :mod:`seisliq.fields.rasters` (issue 23); this name stays for one release."""

# moved (issue 23); kept for seisliq.hazard, seisliq.records, seisliq.dem, benchmarks and
# tests/hostile until they import the new place
from seisliq.fields.rasters import field_on_grid, grid_from_file, read_field, soil_from_netcdf

__all__ = ["field_on_grid", "grid_from_file", "read_field", "soil_from_netcdf"]
