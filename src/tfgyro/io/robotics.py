"""IMU logs where robotics keeps them: ROS 1 and ROS 2 bags (`rosbag`) and PX4 ULog files (`ulog`).

The columns, their units and the checks are those of `imu`; the format's library (rosbags, pyulog)
is imported by the reader of that format only.
"""

from __future__ import annotations

from pathlib import Path

from .formats import LogError
from .imu import ULOG_SUFFIXES, ImuTopic, check_readable_log

__all__ = ["imu_topics", "read_imu"]


def imu_topics(path: str | Path) -> list[ImuTopic]:
    """Return the topics of a ROS bag or ULog, with their types and message counts.

    Parameters
    ----------
    path : str or pathlib.Path
        The log (`is_robotics_log`).

    Returns
    -------
    list of ImuTopic
        Every topic; ``readable`` marks the IMU ones.

    Raises
    ------
    LogError
        Not a robotics log, or one its library cannot open (damaged, truncated).
    """
    path = Path(path)
    check_readable_log(path)
    if path.suffix.lower() in ULOG_SUFFIXES:
        from .ulog import ulog_topics

        return ulog_topics(path)
    from .rosbag import bag_topics

    return bag_topics(path)


def read_imu(path: str | Path, topic: str | None = None, instance: int = 0,
             folder: str | Path | None = None) -> tuple[dict, dict]:
    """Read one IMU topic of a ROS bag or PX4 ULog into columns (`IMU_COLUMNS`) and metadata.

    Parameters
    ----------
    path : str or pathlib.Path
        A ROS 1 ``.bag``, a ROS 2 bag (its folder, or its ``.mcap`` / ``.db3`` file), a PX4 ``.ulg``.
    topic : str, optional
        A ``sensor_msgs/msg/Imu`` topic of a bag; ``sensor_combined``, ``sensor_gyro`` or
        ``sensor_accel`` of a ULog. By default the log's only IMU topic.
    instance : int
        A ULog message's instance (0 is the first sensor).
    folder : str or pathlib.Path, optional
        Gather the columns in files here, memory-mapped (`ImuColumns`); else in memory.

    Returns
    -------
    columns : dict
        {name: (n,) float64}: ``time_s`` and the columns the messages have.
    metadata : dict
        ``format``, ``topic``, ``message_type``, ``instance``, ``messages``, ``start_stamp_ns``,
        ``sample_rate_hz`` is not set (it comes from ``time_s``).

    Raises
    ------
    LogError
        The topic absent or not an IMU topic (the message lists what the log holds, with counts),
        stamps that repeat or go back, a damaged or truncated file.
    """
    path = Path(path)
    check_readable_log(path)
    if instance < 0:
        raise LogError(f"the instance must be 0 or more, not {instance}", file=path, parameter="instance")
    if path.suffix.lower() in ULOG_SUFFIXES:
        from .ulog import read_ulog

        return read_ulog(path, topic, instance)
    from .rosbag import read_bag

    return read_bag(path, topic, folder)
