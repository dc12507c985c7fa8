"""A 2-hour, 400 Hz IMU recording in a ROS bag: `tfgyro allan BAG` beside rosbags' own iteration (issue 38).

    .venv/bin/python benchmarks/bench_robotics.py [--hours 2] [--pairs 3] [--folder DIR]

Writes 2.88 million ``sensor_msgs/Imu`` messages (white noise plus a slow wander) into a ROS 1 bag
and a ROS 2 MCAP bag with rosbags' writers. Then, for each, runs in turn (A B A B …, each a process
of its own, timed from outside):
    A  tfgyro allan BAG --topic /imu/data --axis z   (the reader, the octave Allan deviation, the noise fit)
    B  rosbags alone: AnyReader over the same topic, every message deserialised and its angular
       velocity read, nothing kept: the format library's own iteration, the floor for any reader of it,
and prints each one's wall time and peak anonymous memory (RssAnon, sampled every 20 ms), and the
ratio A/B pair by pair. The gyro's three columns are 3 × 8 bytes × 2.88e6 = 69 MB.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))
from bench_memory import paired_runs  # noqa: E402
from robotics_files import stamps_ns, write_bag  # noqa: E402

FS = 400.0

PEER = """
from pathlib import Path
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
with AnyReader([Path({path!r})], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
    connections = [c for c in reader.connections if c.topic == "/imu/data"]
    total = 0.0
    for connection, _, raw in reader.messages(connections=connections):
        total += reader.deserialize(raw, connection.msgtype).angular_velocity.z
"""


def recording(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(38)
    wander = np.cumsum(rng.normal(0.0, 2e-7, (n, 3)), axis=0)
    gyro = 0.002 + wander + 0.004 * rng.standard_normal((n, 3))
    acc = np.array([0.0, 0.0, 9.81]) + 0.02 * rng.standard_normal((n, 3))
    return stamps_ns(n, FS), gyro, acc


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=2.0)
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--folder", default=None, help="where to write the bags [a temporary folder]")
    args = parser.parse_args()
    n = int(args.hours * 3600 * FS)
    with tempfile.TemporaryDirectory(prefix="tfgyro-bench-robotics-", dir=args.folder) as scratch:
        folder = Path(scratch)
        stamps, gyro, acc = recording(n)
        bags = {"ros1": write_bag(folder / "static.bag", stamps, gyro, acc, other_topic=None),
                "mcap": write_bag(folder / "static", stamps, gyro, acc, storage="mcap", other_topic=None)}
        del stamps, gyro, acc
        print(f"{n} messages ({args.hours:g} h at {FS:g} Hz); gyro columns {3 * 8 * n / 1e6:.0f} MB")
        for kind, bag in bags.items():
            tfgyro = [sys.executable, "-m", "tfgyro.cli", "allan", str(bag), "--topic", "/imu/data", "--axis", "z"]
            peer = [sys.executable, "-c", PEER.format(path=str(bag))]
            if not paired_runs(kind, {"tfgyro": tfgyro, "rosbags": peer}, args.pairs):
                return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
