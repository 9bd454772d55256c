"""ROS 2 message types as Cyclone DDS IDL structs, named and ordered exactly as ROS 2 does.

ROS 2 maps ``pkg/msg/Name`` to the DDS type ``pkg::msg::dds_::Name_`` (rmw_cyclonedds) and
serialises it as plain XCDR1, little endian. Field order and types below follow the ROS 2
Galactic definitions (the robot's distribution; Foxy is identical; ``MarkerHumble`` for Humble
and later, which added fields to ``visualization_msgs/Marker``): a field out of place would
still travel but any ROS 2 node would decode garbage, which is why ``tests/robot`` compares
our bytes with what rosbags' ROS 2 serialiser makes of the same message.

``iaso_msgs/msg/Keypoints2D`` is ours; its definition is ``robot/msg/Keypoints2D.msg``.
Importing this module needs the ``cyclonedds`` package (the ``iaso-mocap[ros]`` extra).
"""

# No ``from __future__ import annotations`` here: cyclonedds resolves the field annotations
# by name in this module, and string annotations of builtins (``str``, ``bool``) fail.
from dataclasses import dataclass, field
from pathlib import Path

from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float32, float64, int32, sequence, uint8, uint32

KEYPOINTS_MSG_FILE = Path(__file__).with_name("msg") / "Keypoints2D.msg"
KEYPOINTS_TYPE = "iaso_msgs/msg/Keypoints2D"


def dds_type_name(ros_type: str) -> str:
    """``std_msgs/msg/String`` -> ``std_msgs::msg::dds_::String_`` (the rmw naming rule)."""
    pkg, kind, name = ros_type.split("/")
    return f"{pkg}::{kind}::dds_::{name}_"


@final
@dataclass
class Time(IdlStruct, typename=dds_type_name("builtin_interfaces/msg/Time")):
    sec: int32 = 0
    nanosec: uint32 = 0


@final
@dataclass
class Duration(IdlStruct, typename=dds_type_name("builtin_interfaces/msg/Duration")):
    sec: int32 = 0
    nanosec: uint32 = 0


@final
@dataclass
class Header(IdlStruct, typename=dds_type_name("std_msgs/msg/Header")):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@final
@dataclass
class String(IdlStruct, typename=dds_type_name("std_msgs/msg/String")):
    data: str = ""


@final
@dataclass
class ColorRGBA(IdlStruct, typename=dds_type_name("std_msgs/msg/ColorRGBA")):
    r: float32 = 0.0
    g: float32 = 0.0
    b: float32 = 0.0
    a: float32 = 0.0


@final
@dataclass
class Point(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Point")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class PointStamped(IdlStruct, typename=dds_type_name("geometry_msgs/msg/PointStamped")):
    header: Header = field(default_factory=Header)
    point: Point = field(default_factory=Point)


@final
@dataclass
class Quaternion(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Quaternion")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@final
@dataclass
class Pose(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Pose")):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@final
@dataclass
class Vector3(IdlStruct, typename=dds_type_name("geometry_msgs/msg/Vector3")):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0


@final
@dataclass
class Marker(IdlStruct, typename=dds_type_name("visualization_msgs/msg/Marker")):
    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_use_embedded_materials: bool = False


@final
@dataclass
class UVCoordinate(IdlStruct, typename=dds_type_name("visualization_msgs/msg/UVCoordinate")):
    u: float32 = 0.0
    v: float32 = 0.0


@final
@dataclass
class CompressedImage(IdlStruct, typename=dds_type_name("sensor_msgs/msg/CompressedImage")):
    header: Header = field(default_factory=Header)
    format: str = ""
    data: sequence[uint8] = field(default_factory=list)


@final
@dataclass
class MeshFile(IdlStruct, typename=dds_type_name("visualization_msgs/msg/MeshFile")):
    filename: str = ""
    data: sequence[uint8] = field(default_factory=list)


@final
@dataclass
class MarkerHumble(IdlStruct, typename=dds_type_name("visualization_msgs/msg/Marker")):
    """``visualization_msgs/Marker`` from Humble on (texture and mesh-file fields added)."""

    header: Header = field(default_factory=Header)
    ns: str = ""
    id: int32 = 0
    type: int32 = 0
    action: int32 = 0
    pose: Pose = field(default_factory=Pose)
    scale: Vector3 = field(default_factory=Vector3)
    color: ColorRGBA = field(default_factory=ColorRGBA)
    lifetime: Duration = field(default_factory=Duration)
    frame_locked: bool = False
    points: sequence[Point] = field(default_factory=list)
    colors: sequence[ColorRGBA] = field(default_factory=list)
    texture_resource: str = ""
    texture: CompressedImage = field(default_factory=CompressedImage)
    uv_coordinates: sequence[UVCoordinate] = field(default_factory=list)
    text: str = ""
    mesh_resource: str = ""
    mesh_file: MeshFile = field(default_factory=MeshFile)
    mesh_use_embedded_materials: bool = False


# visualization_msgs/msg/Marker constants
MARKER_LINE_LIST = 5
MARKER_SPHERE_LIST = 7
MARKER_ADD = 0
MARKER_DELETEALL = 3


@final
@dataclass
class MarkerArray(IdlStruct, typename=dds_type_name("visualization_msgs/msg/MarkerArray")):
    markers: sequence[Marker] = field(default_factory=list)


@final
@dataclass
class MarkerArrayHumble(IdlStruct,
                        typename=dds_type_name("visualization_msgs/msg/MarkerArray")):
    markers: sequence[MarkerHumble] = field(default_factory=list)


#: ROS 2 distributions whose ``visualization_msgs`` layout we speak: Foxy/Galactic, and
#: Humble and later (Iron, Jazzy). All other types are the same in both.
DISTROS = ("galactic", "humble")
MARKER_TYPES: dict[str, tuple[type, type]] = {"galactic": (Marker, MarkerArray),
                                             "humble": (MarkerHumble, MarkerArrayHumble)}


@final
@dataclass
class Keypoints2D(IdlStruct, typename=dds_type_name(KEYPOINTS_TYPE)):
    """See ``robot/msg/Keypoints2D.msg`` (the same fields in the same order)."""

    header: Header = field(default_factory=Header)
    frame_index: uint32 = 0
    time_s: float64 = 0.0
    time_base: uint8 = 0
    fps: float64 = 0.0
    width: uint32 = 0
    height: uint32 = 0
    status: uint8 = 0
    keypoints: sequence[float64] = field(default_factory=list)
    world: sequence[float64] = field(default_factory=list)


TIME_MEDIA = 0
TIME_WALL = 1
STATUS_FRAME = 0
STATUS_END_OF_STREAM = 1

#: ROS 2 type name of each IDL struct we publish.
ROS_TYPES: dict[type, str] = {
    String: "std_msgs/msg/String",
    PointStamped: "geometry_msgs/msg/PointStamped",
    MarkerArray: "visualization_msgs/msg/MarkerArray",
    MarkerArrayHumble: "visualization_msgs/msg/MarkerArray",
    Keypoints2D: KEYPOINTS_TYPE,
}
