"""The rosbags type store: ROS 2 Jazzy types plus scalf_energy_msgs from its .msg files."""
from __future__ import annotations

import functools
import pathlib

from rosbags.typesys import Stores, get_typestore, get_types_from_msg

from .. import topics
from ..shipped import candidates, shipped

PACKAGE_MSGS = "scalf_energy_msgs"
# the types of the package's topics, from the one table (topics.TABLE)
CYLINDER_STATE = topics.TABLE[topics.CYLINDER_STATES].type
HYDRAULIC_STATE = topics.TABLE[topics.HYDRAULIC_STATE].type
GAIT_PARAMETERS = topics.TABLE[topics.GAIT_PARAMETERS].type
ENERGY_ESTIMATE = topics.TABLE[topics.ENERGY].type
FOOT_TRAJECTORY = topics.TABLE[topics.FOOT_TRAJECTORY].type
ODOMETRY = topics.TABLE[topics.ODOM].type
JOINT_STATE = topics.TABLE[topics.JOINT_STATES].type
FOOT_CONTACTS = topics.TABLE[topics.FOOT_CONTACTS].type


def msg_dir() -> pathlib.Path:
    """Where the .msg files are: the install's share/ or the repository's msg_defs/msg."""
    found = shipped("msg_defs", "msg", "CylinderState.msg")
    if found is None:
        raise FileNotFoundError("scalf_energy_msgs .msg files not found in "
                                + ", ".join(str(c.parent) for c in
                                            candidates("msg_defs", "msg", "CylinderState.msg")))
    return found.parent


@functools.lru_cache(maxsize=1)
def _package_types() -> dict:
    """This package's messages, parsed once from their .msg text."""
    types = {}
    for path in sorted(msg_dir().glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"{PACKAGE_MSGS}/msg/{path.stem}"))
    return types


def fresh_typestore():
    """A new store of Jazzy's types and this package's messages: a reader's own, into which
    a bag's embedded schemas may be registered without reaching any other reader."""
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(_package_types())
    return store


# The standard types the analysis decodes besides the package's messages, as ROS 2 defines
# them: those the package's messages use, and odometry (rosbags' empty store has
# builtin_interfaces' two); tests/test_bag_reader.py holds them equal to Jazzy's
STANDARD_MSGS = {
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "geometry_msgs/msg/Point": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Vector3": "float64 x\nfloat64 y\nfloat64 z\n",
    "geometry_msgs/msg/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    "geometry_msgs/msg/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
    "geometry_msgs/msg/PoseWithCovariance": "geometry_msgs/Pose pose\nfloat64[36] covariance\n",
    "geometry_msgs/msg/Twist": "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
    "geometry_msgs/msg/TwistWithCovariance": "geometry_msgs/Twist twist\nfloat64[36] covariance\n",
    ODOMETRY: ("std_msgs/Header header\nstring child_frame_id\n"
               "geometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n"),
}


@functools.lru_cache(maxsize=1)
def package_typestore():
    """A store of this package's messages and the standard types of :data:`STANDARD_MSGS`, for
    decoding what the analysis reads: built in a few ms, where Jazzy's store imports rosbags'
    chain of distributions' stores (0.1-0.16 s), a cost every analysis of a recorded bag (its
    gait and estimate messages, its odometry's first message) paid at its start."""
    store = get_typestore(Stores.EMPTY)
    types = {}
    for msgtype, text in STANDARD_MSGS.items():
        types.update(get_types_from_msg(text, msgtype))
    store.register(types)
    store.register(_package_types())
    return store


def store_for(msgtype: str):
    """The smallest shared store that decodes ``msgtype``: :func:`package_typestore` for the
    types it holds, else Jazzy's."""
    small = package_typestore()
    return small if msgtype in small.types else typestore()


@functools.lru_cache(maxsize=1)
def typestore():
    """The shared store of the known types only (Jazzy's and this package's): for writing and
    for decoding the types the package knows; nothing read from a bag is registered here."""
    return fresh_typestore()


@functools.lru_cache(maxsize=1)
def base_types() -> frozenset:
    """The types known without reading any bag: ROS 2 Jazzy and scalf_energy_msgs."""
    return frozenset(typestore().types)


# the package's own topics' types: known without building the store (which imports rosbags'
# chain of distributions' stores: 0.12 s idle, 0.16 s under load); tests/test_bag_reader.py holds them in base_types()
TABLE_TYPES = frozenset(t.type for t in topics.TABLE.values())


def is_known(msgtype: str) -> bool:
    """Whether a type is one this package knows (not only from a bag's embedded schema)."""
    return msgtype in TABLE_TYPES or msgtype in base_types()


def register_embedded(store, msgtype: str, msgdef: str) -> bool:
    """Register a type from the definition stored in the bag; False if it cannot be parsed."""
    if msgtype in store.types:
        return True
    types = {}
    try:
        # the rosbag2 "ros2msg" schema: the type, then "====...\nMSG: pkg/Type" sections
        sections = [sec for sec in msgdef.split("\n" + "=" * 80 + "\n")]
        types.update(get_types_from_msg(sections[0], msgtype))
        for sec in sections[1:]:
            head, _, body = sec.partition("\n")
            name = head.replace("MSG:", "").strip()
            if "/msg/" not in name and name.count("/") == 1:
                name = name.replace("/", "/msg/")
            types.update(get_types_from_msg(body, name))
        store.register(types)
    except Exception:  # noqa: BLE001 - any parse failure means: unknown type
        return False
    return msgtype in store.types
