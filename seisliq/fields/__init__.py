"""Fields on a grid that maps and hazard read: soil, rasters, the land mask, ShakeMap grids.

Inputs layer (docs/make_architecture.py, ``LAYERS``): these modules may import the core
(:mod:`seisliq.grids` among it), the physics (:mod:`seisliq.theory`, :mod:`seisliq.materials`)
and the event files (:mod:`seisliq.events`), never a model or a product (issue 23).

:mod:`~seisliq.fields.soil`           soil fields of a map, uniform or per cell
:mod:`~seisliq.fields.rasters`        soil and water-table rasters regridded onto a grid
:mod:`~seisliq.fields.land`           the offline land/sea mask (GLOBE 1 km)
:mod:`~seisliq.fields.shakemap_grid`  the USGS ShakeMap grid.xml / uncertainty.xml reader

The package face imports nothing: import the module you need.
"""
