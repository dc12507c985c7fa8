"""ROS 1 and ROS 2 bags, read with `rosbags` (its `AnyReader`: ROS 1 ``.bag``, ROS 2 folders, ``.mcap``, ``.db3``).

Only ``sensor_msgs/msg/Imu`` topics are read: ``angular_velocity`` (rad/s), ``linear_acceleration``
(m/s²) and the header stamp, message by message into `imu.ImuColumns`. The bag's own message
definitions are used where it has them (ROS 1 bags and MCAP carry them); a ``.db3`` without any is
read with the ROS 2 Humble definitions.
"""

from __future__ import annotations

import sqlite3
import struct
from contextlib import contextmanager
from pathlib import Path

from .formats import LogError
from .imu import ACC_COLUMNS, GYRO_COLUMNS, ImuColumns, ImuTopic, chosen_topic

__all__ = ["IMU_TYPE", "bag_topics", "read_bag"]

IMU_TYPE = "sensor_msgs/msg/Imu"
"""The message type read (rosbags names ROS 1's ``sensor_msgs/Imu`` the same way)."""


STORAGE = {".mcap": "MCAP", ".db3": "sqlite3"}


def _kind(path: Path) -> str:
    """Return what the bag is, for messages and the metadata: ROS 1, or ROS 2 with its storage."""
    files = [q.suffix.lower() for q in path.iterdir()] if path.is_dir() else [path.suffix.lower()]
    storage = sorted({STORAGE[s] for s in files if s in STORAGE})
    if path.is_dir() or storage:
        return f"ROS 2 bag ({', '.join(storage) or 'no storage file'})"
    return "ROS 1 bag"


@contextmanager
def _bag_errors(path: Path):
    """Turn what rosbags (and the storage under it) raises on a damaged bag into one `LogError`."""
    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error
    from rosbags.serde import SerdeError

    try:
        yield
    except LogError:
        raise
    except (AnyReaderError, Reader1Error, Reader2Error, SerdeError, sqlite3.Error, struct.error, EOFError,
            ValueError, KeyError, IndexError, AssertionError, OSError) as exc:
        first = (str(exc).splitlines() or [type(exc).__name__])[0] or type(exc).__name__
        raise LogError(f"cannot read it as a {_kind(path)} ({first}); is it complete? a bag cut short (a recorder "
                       "killed) must be reindexed (rosbag reindex) first", file=path) from None


def _reader(path: Path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    return AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))


def _topics(reader) -> list[ImuTopic]:
    counts: dict[tuple[str, str], int] = {}
    for connection in reader.connections:
        key = (connection.topic, connection.msgtype)
        counts[key] = counts.get(key, 0) + int(connection.msgcount)
    return [ImuTopic(topic, kind, count, 0, kind == IMU_TYPE) for (topic, kind), count in sorted(counts.items())]


def bag_topics(path: str | Path) -> list[ImuTopic]:
    """Return a bag's topics, their types and message counts (from its index: no message is read).

    Parameters
    ----------
    path : str or pathlib.Path
        The bag.

    Returns
    -------
    list of ImuTopic
        One per topic; ``readable`` for ``sensor_msgs/msg/Imu``.

    Raises
    ------
    LogError
        A bag rosbags cannot open.
    """
    path = Path(path)
    with _bag_errors(path), _reader(path) as reader:
        return _topics(reader)


def read_bag(path: str | Path, topic: str | None = None, folder: str | Path | None = None) -> tuple[dict, dict]:
    """Read one ``sensor_msgs/msg/Imu`` topic of a bag into tfgyro's columns (see `robotics.read_imu`).

    Parameters
    ----------
    path : str or pathlib.Path
        The bag.
    topic : str, optional
        The topic; by default the bag's only IMU topic.
    folder : str or pathlib.Path, optional
        Gather the columns in files here (bounded memory).

    Returns
    -------
    columns, metadata : dict
        As `robotics.read_imu`.

    Raises
    ------
    LogError
        As `robotics.read_imu`.
    """
    path = Path(path)
    names = (*GYRO_COLUMNS, *ACC_COLUMNS)
    with _bag_errors(path), _reader(path) as reader:   # opened once: a ROS 1 bag's index is read on opening
        chosen = chosen_topic(_topics(reader), topic, 0, path)
        sink = ImuColumns(names, f"{path} topic {chosen.name}", folder)
        try:
            connections = [c for c in reader.connections if c.topic == chosen.name]
            deserialize = reader.deserialize
            for connection, _, raw in reader.messages(connections=connections):
                message = deserialize(raw, connection.msgtype)
                stamp, rate, force = message.header.stamp, message.angular_velocity, message.linear_acceleration
                sink.add(stamp.sec * 1_000_000_000 + stamp.nanosec, (rate.x, rate.y, rate.z, force.x, force.y, force.z))
            columns = sink.columns()
        finally:
            sink.close()
    metadata = {"format": _kind(path), "topic": chosen.name, "message_type": chosen.kind, "instance": 0,
                "messages": sink.rows, "start_stamp_ns": sink.first, "units": {"gyro": "rad/s", "specific_force": "m/s^2"}}
    return columns, metadata
