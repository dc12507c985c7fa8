"""Real recordings written into the containers robotics keeps them in: ROS 1 bags, ROS 2 bags, PX4 ULog.

The bags are written with rosbags' own writers (a ROS 1 ``.bag``; a ROS 2 bag folder with MCAP or
sqlite3 storage), the messages serialised by its typestore. pyulog writes a ULog only back from one
it has read, so the ULog here is written from the format's specification (docs.px4.io, "ULog File
Format"): header, flag bits, format, subscription and data messages, the data as one packed numpy
record per message. None of this shares code with the readers under test.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

START_NS = 1_700_000_000_123_456_789
"""The first header stamp of a written bag (an epoch time, as a driver stamps it)."""


def stamps_ns(n: int, fs: float, start_ns: int = START_NS) -> np.ndarray:
    """(n,) int64 stamps of regular samples at ``fs`` Hz."""
    return start_ns + np.round(np.arange(n) * (1e9 / fs)).astype(np.int64)


def _imu_messages(typestore, stamps, gyro, acc, frame="imu_link"):
    types = typestore.types
    imu, header, time = types["sensor_msgs/msg/Imu"], types["std_msgs/msg/Header"], types["builtin_interfaces/msg/Time"]
    vector, quaternion = types["geometry_msgs/msg/Vector3"], types["geometry_msgs/msg/Quaternion"]
    ros1 = "seq" in header.__dataclass_fields__
    unknown = np.zeros(9)
    unknown[0] = -1.0  # REP 145: orientation not estimated
    for i, ns in enumerate(stamps.tolist()):
        stamp = time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        head = header(seq=i, stamp=stamp, frame_id=frame) if ros1 else header(stamp=stamp, frame_id=frame)
        yield ns, imu(header=head, orientation=quaternion(x=0.0, y=0.0, z=0.0, w=1.0), orientation_covariance=unknown,
                      angular_velocity=vector(x=float(gyro[i, 0]), y=float(gyro[i, 1]), z=float(gyro[i, 2])),
                      angular_velocity_covariance=np.zeros(9),
                      linear_acceleration=vector(x=float(acc[i, 0]), y=float(acc[i, 1]), z=float(acc[i, 2])),
                      linear_acceleration_covariance=np.zeros(9))


def _other_messages(typestore, stamps):
    """A second topic of another type (a temperature), as a real bag has."""
    types = typestore.types
    temp, header, time = (types["sensor_msgs/msg/Temperature"], types["std_msgs/msg/Header"],
                          types["builtin_interfaces/msg/Time"])
    ros1 = "seq" in header.__dataclass_fields__
    for i, ns in enumerate(stamps[::100].tolist()):
        stamp = time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
        head = header(seq=i, stamp=stamp, frame_id="imu_link") if ros1 else header(stamp=stamp, frame_id="imu_link")
        yield ns, temp(header=head, temperature=25.0, variance=0.0)


def write_bag(path: Path, stamps, gyro_rad_s, acc_mps2, topic: str = "/imu/data", storage: str = "ros1",
              receive_ns=None, other_topic: str | None = "/imu/temperature") -> Path:
    """Write a bag of ``sensor_msgs/Imu`` messages (and a temperature topic) with rosbags.

    ``storage``: ``ros1`` (a .bag file), ``mcap`` or ``sqlite3`` (a ROS 2 bag folder). ``receive_ns``:
    the bag times (default: the header stamps), to write stamps out of the bag's order.
    """
    from rosbags.typesys import Stores, get_typestore

    stamps = np.asarray(stamps, dtype=np.int64)
    receive = stamps if receive_ns is None else np.asarray(receive_ns, dtype=np.int64)
    if storage == "ros1":
        from rosbags.rosbag1 import Writer

        typestore = get_typestore(Stores.ROS1_NOETIC)
        writer, serialize = Writer(path), typestore.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        typestore = get_typestore(Stores.ROS2_HUMBLE)
        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        writer, serialize = Writer(path, version=9, storage_plugin=plugin), typestore.serialize_cdr
    with writer:
        imu = writer.add_connection(topic, "sensor_msgs/msg/Imu", typestore=typestore)
        for (_, message), at in zip(_imu_messages(typestore, stamps, gyro_rad_s, acc_mps2), receive.tolist(),
                                    strict=True):
            writer.write(imu, at, serialize(message, "sensor_msgs/msg/Imu"))
        if other_topic:
            other = writer.add_connection(other_topic, "sensor_msgs/msg/Temperature", typestore=typestore)
            for ns, message in _other_messages(typestore, stamps):
                writer.write(other, ns, serialize(message, "sensor_msgs/msg/Temperature"))
    return path


# --- ULog, from the format's specification -------------------------------------------------------

ULOG_MAGIC = b"ULog\x01\x12\x35"
SENSOR_COMBINED = [("timestamp", "uint64_t", "<u8", 1), ("gyro_rad", "float", "<f4", 3),
                   ("gyro_integral_dt", "uint32_t", "<u4", 1), ("accelerometer_timestamp_relative", "int32_t", "<i4", 1),
                   ("accelerometer_m_s2", "float", "<f4", 3), ("accelerometer_integral_dt", "uint32_t", "<u4", 1),
                   ("accelerometer_clipping", "uint8_t", "u1", 1), ("gyro_clipping", "uint8_t", "u1", 1),
                   ("accel_calibration_count", "uint8_t", "u1", 1), ("gyro_calibration_count", "uint8_t", "u1", 1)]
SENSOR_GYRO = [("timestamp", "uint64_t", "<u8", 1), ("timestamp_sample", "uint64_t", "<u8", 1),
               ("device_id", "uint32_t", "<u4", 1), ("x", "float", "<f4", 1), ("y", "float", "<f4", 1),
               ("z", "float", "<f4", 1), ("temperature", "float", "<f4", 1), ("error_count", "uint32_t", "<u4", 1),
               ("clip_counter", "uint8_t", "u1", 3), ("samples", "uint8_t", "u1", 1)]
VEHICLE_STATUS = [("timestamp", "uint64_t", "<u8", 1), ("arming_state", "uint8_t", "u1", 1)]


def _message(kind: bytes, body: bytes) -> bytes:
    return struct.pack("<HB", len(body), kind[0]) + body


def _format(name: str, fields) -> bytes:
    text = name + ":" + "".join(f"{c}[{k}] {f};" if k > 1 else f"{c} {f};" for f, c, _, k in fields)
    return _message(b"F", text.encode())


def _data(msg_id: int, fields, values: dict) -> bytes:
    """Every sample as one 'D' message: a packed record (header, msg_id, the fields)."""
    n = len(values["timestamp"])
    dtype = np.dtype([("size", "<u2"), ("kind", "u1"), ("msg_id", "<u2")]
                     + [(f, t, (k,)) if k > 1 else (f, t) for f, _, t, k in fields])
    records = np.zeros(n, dtype=dtype)
    records["size"], records["kind"], records["msg_id"] = dtype.itemsize - 3, ord("D"), msg_id
    for f, *_ in fields:
        if f in values:
            records[f] = values[f]
    return records.tobytes()


def write_ulog(path: Path, t_us, gyro_rad_s, acc_mps2=None, message: str = "sensor_combined", instances: int = 1,
               temperature_c=None, truncate_bytes: int = 0) -> Path:
    """Write a PX4 ULog of ``sensor_combined`` (gyro and accelerometer) or ``sensor_gyro`` messages.

    Each instance > 0 carries the same samples plus its index in rad/s (a second sensor); a
    ``vehicle_status`` message is logged too. ``truncate_bytes`` cuts the file short by that much.
    """
    t_us = np.asarray(t_us, dtype=np.uint64)
    fields = SENSOR_COMBINED if message == "sensor_combined" else SENSOR_GYRO
    out = bytearray(ULOG_MAGIC + b"\x01" + struct.pack("<Q", int(t_us[0])))
    out += _message(b"B", bytes(8) + bytes(8) + struct.pack("<3Q", 0, 0, 0))
    out += _format(message, fields) + _format("vehicle_status", VEHICLE_STATUS)
    info = b"char[11] sys_name" + b"PX4-tfgyro"[:11].ljust(11, b" ")
    out += _message(b"I", struct.pack("<B", len(b"char[11] sys_name")) + info)
    for instance in range(instances):
        out += _message(b"A", struct.pack("<BH", instance, instance) + message.encode())
    out += _message(b"A", struct.pack("<BH", 0, instances) + b"vehicle_status")
    for instance in range(instances):
        gyro = np.asarray(gyro_rad_s, dtype=float) + instance
        if message == "sensor_combined":
            values = {"timestamp": t_us, "gyro_rad": gyro, "gyro_integral_dt": np.full(t_us.size, 2500),
                      "accelerometer_timestamp_relative": np.zeros(t_us.size, dtype=np.int32),
                      "accelerometer_m_s2": np.asarray(acc_mps2, dtype=float)}
        else:
            values = {"timestamp": t_us + 150, "timestamp_sample": t_us, "device_id": np.full(t_us.size, 2293768),
                      "x": gyro[:, 0], "y": gyro[:, 1], "z": gyro[:, 2],
                      "temperature": 40.0 if temperature_c is None else temperature_c, "samples": 1}
        out += _data(instance, fields, values)
    out += _data(instances, VEHICLE_STATUS, {"timestamp": t_us[::1000], "arming_state": 1})
    path.write_bytes(bytes(out[:len(out) - truncate_bytes]))
    return path
