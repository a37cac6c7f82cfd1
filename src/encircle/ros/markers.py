"""``visualization_msgs/MarkerArray`` for RViz and Foxglove: the pursuit, live.

The structs mirror ROS 2 Jazzy's ``visualization_msgs/msg/Marker`` field for field (with
the ``texture``, ``uv_coordinates`` and ``mesh_file`` fields added in Iron), with the DDS
type names of ``rmw_cyclonedds``. What is drawn, all in the world frame at z = 0:

=======================  ===========================================  ======================
topic                    markers (namespace, type)                    written by
=======================  ===========================================  ======================
``rt/<robot>/markers``   ``safe``: the safe polygon S_i (LINE_STRIP);  each robot's node
                         ``goal``: the goal (SPHERE)                  (``--markers``)
``rt/encircle/markers``  ``box``: box E (LINE_STRIP); ``hull``: the   the world process
                         pursuers' convex hull (LINE_STRIP);          (``--markers``)
                         ``obstacle``: each obstacle (LINE_STRIP)
=======================  ===========================================  ======================

Every array opens with a DELETEALL marker, so a shape that is gone this step (a box E
before the encirclement) disappears from the display.
"""

# No `from __future__ import annotations`: cyclonedds resolves the field types at run time.
from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
import numpy as np
from cyclonedds.idl import IdlStruct, types

from .messages import Header, Point, Pose, Vector3, header

__all__ = [
    "ColorRGBA",
    "Duration",
    "Marker",
    "MarkerArray",
    "delete_all",
    "outline_marker",
    "sphere_marker",
]

LINE_STRIP = 4
SPHERE = 2
ADD = 0
DELETEALL = 3


@dataclass
@annotate.final
class ColorRGBA(IdlStruct, typename="std_msgs::msg::dds_::ColorRGBA_"):
    r: types.float32 = 0.0
    g: types.float32 = 0.0
    b: types.float32 = 0.0
    a: types.float32 = 0.0


@dataclass
@annotate.final
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: types.int32 = 0
    nanosec: types.uint32 = 0


@dataclass
@annotate.final
class CompressedImage(IdlStruct, typename="sensor_msgs::msg::dds_::CompressedImage_"):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: types.sequence[types.uint8] = field(default_factory=list)


@dataclass
@annotate.final
class UVCoordinate(IdlStruct, typename="visualization_msgs::msg::dds_::UVCoordinate_"):
    u: types.float32 = 0.0
    v: types.float32 = 0.0


@dataclass
@annotate.final
class MeshFile(IdlStruct, typename="visualization_msgs::msg::dds_::MeshFile_"):
    filename: str = ""
    data: types.sequence[types.uint8] = field(default_factory=list)


@dataclass
@annotate.final
class Marker(IdlStruct, typename="visualization_msgs::msg::dds_::Marker_"):
    header: Header = field(default_factory=Header)
    ns: str = ""
    id: types.int32 = 0
    type: types.int32 = 0
    action: types.int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: types.sequence[Point] = field(default_factory=list)
    colors: types.sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: types.sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False


@dataclass
@annotate.final
class MarkerArray(IdlStruct, typename="visualization_msgs::msg::dds_::MarkerArray_"):
    markers: types.sequence[Marker] = field(default_factory=list)


def delete_all(t: float, frame_id: str = "world") -> Marker:
    """The DELETEALL marker that opens every array."""
    return Marker(header(t, frame_id), action=DELETEALL)


def outline_marker(
    t: float, ns: str, marker_id: int, polygon, rgba, width: float = 0.03, frame_id: str = "world"
) -> Marker:
    """A closed LINE_STRIP around ``polygon`` (k, 2) [m], ``width`` [m] wide, colour ``rgba`` (4,)."""
    vertices = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    points = [Point(float(x), float(y), 0.0) for x, y in vertices]
    return Marker(
        header(t, frame_id),
        ns,
        int(marker_id),
        LINE_STRIP,
        ADD,
        scale=Vector3(float(width), 0.0, 0.0),
        color=ColorRGBA(*(float(c) for c in rgba)),
        points=points + points[:1],
    )


def sphere_marker(t: float, ns: str, marker_id: int, centre, diameter: float, rgba, frame_id: str = "world") -> Marker:
    """A SPHERE of ``diameter`` [m] at ``centre`` (2,) [m], colour ``rgba`` (4,)."""
    d = float(diameter)
    return Marker(
        header(t, frame_id),
        ns,
        int(marker_id),
        SPHERE,
        ADD,
        pose=Pose(Point(float(centre[0]), float(centre[1]), 0.0)),
        scale=Vector3(d, d, d),
        color=ColorRGBA(*(float(c) for c in rgba)),
    )
