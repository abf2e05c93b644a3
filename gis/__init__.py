"""Host tools for missions in world coordinates and for logs that standard tools open.

``auh-mission import`` reads a survey area drawn in QGroundControl (``.plan``), QGIS or
geojson.io (GeoJSON) or Google Earth (KML), projects it to the runtime's local metres and writes
B1's mission file (:mod:`controller_b1.missionfile`); ``auh-mission export`` turns a run directory
back into GeoJSON, QGC ``.plan``, KML, GPX and MCAP.

The stages, one module each: :mod:`gis.area` (what a reader returns, and the error type),
:mod:`gis.readers` (the three input formats), :mod:`gis.projection` (WGS84 to local metres and
back, with the error over an area), :mod:`gis.validate` (the geometry checks), :mod:`gis.importer`
(the import pipeline and the mission file text), :mod:`gis.rundir` (a run directory read back in
metres), :mod:`gis.exporters` (GeoJSON, ``.plan``, KML, GPX), :mod:`gis.mcaplog` (MCAP with
Foxglove's schemas) and :mod:`gis.cli` (the command).

Host only: pyproj, shapely, fastkml and mcap never reach a board, and the boards' wheel is built
without this package (``deploy.wheel.HOST_ONLY_PACKAGES``).
"""
