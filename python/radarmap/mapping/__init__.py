"""Occupancy-grid mappers: the thesis's radar algorithm (chapter 5), a standard
log-odds filter and OctoMap as baselines. See docs/mapper.md.

    m = Mapper(resolution_m=0.05, algorithm="thesis", r_falloff=4.0)
    for rec in source.measurements(): m.integrate(rec)
    m.occupancy(), m.layers(), m.origin_xy_m, m.stats, m.params
"""

from radarmap.mapping.mapdata import MapData  # noqa: F401
from radarmap.mapping.mapper import ALGORITHMS, DEFAULT_ALGORITHM, Mapper, default_params  # noqa: F401
