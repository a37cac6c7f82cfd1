"""Geometry kernels: pure functions on arrays; nothing here imports the simulator."""

from .obstacles import ObstacleSet, nearest_obstacle_distance, pack_obstacles
from .polygon import (
    area_centroid,
    as_convex_polygon,
    clip_halfplane,
    closest_point,
    convex_hull,
    encirclement_distance,
    in_hull,
    signed_distance,
)

__all__ = [
    "ObstacleSet",
    "area_centroid",
    "as_convex_polygon",
    "clip_halfplane",
    "closest_point",
    "convex_hull",
    "encirclement_distance",
    "in_hull",
    "nearest_obstacle_distance",
    "pack_obstacles",
    "signed_distance",
]
