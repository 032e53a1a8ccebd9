"""Grids and the one netCDF writer, shared by the map and hazard products (issue 23).

Core layer (docs/make_architecture.py, ``LAYERS``): these modules import only the core
(constants, checks, :mod:`seisliq._io`, :mod:`seisliq.geo`), so that everything above them --
the DEM, the record tables, the ground-motion routes, the map and hazard products -- may use
them without a cycle.

:mod:`~seisliq.grids.geo`     regular lat/lon grids of cell centres, bilinear interpolation
:mod:`~seisliq.grids.budget`  memory budgets, their estimates and ``format_bytes``
:mod:`~seisliq.grids.cf`      CF-1.8 metadata and the netCDF writer (atomic, chunked, streamed)

The fields that live on these grids (soil, rasters, the land mask, ShakeMap grids) are inputs:
:mod:`seisliq.fields`. The package face imports nothing, so ``import seisliq.grids.budget``
stays light.
"""
