"""Small plane geometry shared by the whole core, each piece written once.

* :mod:`~tcfpp_core.geometry.polyline`: polyline length (L_path, §6.2 of the paper) and
  dense resampling;
* :mod:`~tcfpp_core.geometry.clearance`: the clearance field of a map (obstacles and walls
  as one geometry) and the clearance of points, segments and paths;
* :mod:`~tcfpp_core.geometry.distance`: numba kernels (point–segment distance, length of
  a node array); imports numba, so it is not imported here.

The package sits at the bottom of the core: it imports only ``tcfpp_core._types``,
``tcfpp_core.problem`` (for types), numpy, shapely and numba. Nothing is re-exported here,
so that ``tcfpp_core.problem`` can use :mod:`~tcfpp_core.geometry.polyline` without a cycle.
"""
