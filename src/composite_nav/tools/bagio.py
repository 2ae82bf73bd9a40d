"""ROS 1 bag access through ``rosbags`` (no ROS install needed).

Images: sensor_msgs/Image (mono8, bgr8, rgb8, bgra8, rgba8, mono16, 8UC1/3) and
sensor_msgs/CompressedImage.  Poses: geometry_msgs/PoseStamped,
PoseWithCovarianceStamped, nav_msgs/Odometry.  Writing: PoseStamped.
"""

import os
from dataclasses import dataclass
from typing import Iterator, List, Optional, Sequence, Tuple

import numpy as np

from .errors import BagError, OutputError, TopicNotFoundError

IMAGE_TYPES = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
POSE_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped",
              "nav_msgs/msg/Odometry")


def _typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS1_NOETIC)


class BagReader:
    """Context manager around rosbags' ROS 1 reader with one-line errors."""

    def __init__(self, path: "os.PathLike[str] | str") -> None:
        self.path = str(path)
        self._reader = None
        self.typestore = _typestore()

    def __enter__(self) -> "BagReader":
        from rosbags.rosbag1 import Reader
        if not os.path.isfile(self.path):
            raise BagError(f"no such bag: {self.path}")
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except Exception as exc:  # rosbags raises its own ReaderError and friends
            raise BagError(f"cannot read bag {self.path}: {exc}") from None
        return self

    def __exit__(self, *exc) -> bool:
        if self._reader is not None:
            self._reader.close()
        return False

    def topics(self) -> dict:
        """{topic: msgtype}."""
        return {c.topic: c.msgtype for c in self._reader.connections}

    def connections(self, topic: str, allowed: Sequence[str]) -> Tuple[list, str]:
        conns = [c for c in self._reader.connections if c.topic == topic]
        if not conns:
            have = ", ".join(sorted(self.topics())) or "none"
            raise TopicNotFoundError(f"bag {self.path} has no topic {topic} (topics: {have})")
        msgtype = conns[0].msgtype
        if msgtype not in allowed:
            raise TopicNotFoundError(
                f"topic {topic} in {self.path} is {msgtype}, expected one of {', '.join(allowed)}")
        return conns, msgtype

    def count(self, conns: list) -> int:
        return sum(c.msgcount for c in conns)

    def messages(self, conns: list) -> Iterator[Tuple[int, object]]:
        """Yield (bag time ns, deserialised message)."""
        for conn, t_ns, raw in self._reader.messages(connections=conns):
            try:
                msg = self.typestore.deserialize_ros1(raw, conn.msgtype)
            except Exception as exc:
                raise BagError(f"{self.path}: cannot decode a {conn.msgtype} message: {exc}") from None
            yield t_ns, msg


def stamp_seconds(header, bag_t_ns: int) -> float:
    """Header stamp in seconds, falling back to the bag time when the stamp is zero."""
    s = header.stamp.sec + header.stamp.nanosec * 1e-9
    return s if s > 0 else bag_t_ns * 1e-9


def decode_image(msg, msgtype: str) -> np.ndarray:
    """sensor_msgs Image/CompressedImage -> uint8 mono or BGR image."""
    import cv2
    if msgtype.endswith("CompressedImage"):
        img = cv2.imdecode(np.frombuffer(bytes(msg.data), np.uint8), cv2.IMREAD_UNCHANGED)
        if img is None:
            raise BagError(f"cannot decode a CompressedImage ({msg.format})")
        return img
    enc = msg.encoding.lower()
    h, w = msg.height, msg.width
    buf = np.frombuffer(bytes(msg.data), np.uint8)
    chans = {"mono8": 1, "8uc1": 1, "bgr8": 3, "rgb8": 3, "8uc3": 3, "bgra8": 4, "rgba8": 4}
    if enc in chans:
        c = chans[enc]
        img = np.lib.stride_tricks.as_strided(buf, (h, w * c), (msg.step, 1)).reshape(h, w, c)
        img = img[:, :, 0] if c == 1 else img
        if enc == "rgb8":
            img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
        elif enc == "rgba8":
            img = cv2.cvtColor(img, cv2.COLOR_RGBA2BGR)
        elif enc == "bgra8":
            img = cv2.cvtColor(img, cv2.COLOR_BGRA2BGR)
        return np.ascontiguousarray(img)
    if enc in ("mono16", "16uc1"):
        dt = np.dtype(">u2" if msg.is_bigendian else "<u2")
        img16 = np.frombuffer(bytes(msg.data), dt).reshape(h, msg.step // 2)[:, :w]
        return (img16 >> 8).astype(np.uint8)
    raise BagError(f"unsupported image encoding {msg.encoding!r}")


def read_images(path, topic: str) -> Tuple[int, Iterator[Tuple[float, str, np.ndarray]]]:
    """(message count, iterator of (t, label, image)) for an image topic."""
    reader = BagReader(path).__enter__()
    try:
        conns, msgtype = reader.connections(topic, IMAGE_TYPES)
        n = reader.count(conns)
    except Exception:
        reader.__exit__()
        raise

    def gen():
        try:
            for k, (t_ns, msg) in enumerate(reader.messages(conns)):
                yield stamp_seconds(msg.header, t_ns), f"{topic}#{k}", decode_image(msg, msgtype)
        finally:
            reader.__exit__()

    return n, gen()


def _yaw_from_quat(q) -> float:
    return float(np.arctan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z)))


@dataclass
class PoseSeries:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    frame_id: str = ""


def read_poses(path, topic: str) -> PoseSeries:
    """All poses of a pose/odometry topic, sorted by time."""
    ts: List[float] = []
    rows: List[Tuple[float, float, float]] = []
    frame = ""
    with BagReader(path) as reader:
        conns, msgtype = reader.connections(topic, POSE_TYPES)
        for t_ns, msg in reader.messages(conns):
            pose = msg.pose if msgtype.endswith("PoseStamped") else msg.pose.pose
            ts.append(stamp_seconds(msg.header, t_ns))
            rows.append((pose.position.x, pose.position.y, _yaw_from_quat(pose.orientation)))
            frame = msg.header.frame_id
    if not ts:
        raise BagError(f"topic {topic} in {path} has no messages")
    order = np.argsort(ts, kind="stable")
    arr = np.asarray(rows)[order]
    return PoseSeries(np.asarray(ts)[order], arr[:, 0], arr[:, 1], arr[:, 2], frame)


def write_pose_stamped(path, topic: str, t: Sequence[float], x: Sequence[float],
                       y: Sequence[float], yaw: Sequence[float], z: Optional[Sequence[float]] = None,
                       frame_id: str = "map") -> None:
    """Write a new bag with one geometry_msgs/PoseStamped topic (path must not exist)."""
    from rosbags.rosbag1 import Writer
    store = _typestore()
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    PoseStamped = store.types["geometry_msgs/msg/PoseStamped"]
    Pose = store.types["geometry_msgs/msg/Pose"]
    Point = store.types["geometry_msgs/msg/Point"]
    Quaternion = store.types["geometry_msgs/msg/Quaternion"]
    zs = np.zeros(len(t)) if z is None else np.asarray(z, float)
    try:
        with Writer(str(path)) as writer:
            conn = writer.add_connection(topic, PoseStamped.__msgtype__, typestore=store)
            for k, (tk, xk, yk, ak) in enumerate(zip(t, x, y, yaw)):
                sec = int(np.floor(tk))
                nsec = int(round((tk - sec) * 1e9))
                if nsec >= 1_000_000_000:
                    sec, nsec = sec + 1, nsec - 1_000_000_000
                msg = PoseStamped(
                    header=Header(seq=k, stamp=Time(sec=sec, nanosec=nsec), frame_id=frame_id),
                    pose=Pose(position=Point(x=float(xk), y=float(yk), z=float(zs[k])),
                              orientation=Quaternion(x=0.0, y=0.0, z=float(np.sin(ak / 2)),
                                                     w=float(np.cos(ak / 2)))))
                stamp_ns = max(sec * 1_000_000_000 + nsec, 1)
                writer.write(conn, stamp_ns, store.serialize_ros1(msg, conn.msgtype))
    except OSError as exc:
        raise OutputError(f"cannot write bag {path}: {exc}") from None
