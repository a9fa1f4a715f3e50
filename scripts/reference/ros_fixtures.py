#!/usr/bin/env python3
"""ROS fixtures for gyrocast's bag readers, written with the rosbags package.

Writes, from the crate root:

    pip install rosbags==0.11.9
    python3 scripts/reference/ros_fixtures.py

* tests/fixtures/ros/imu.mcap: a ROS 2 bag (MCAP storage) with two
  sensor_msgs/msg/Imu topics: /imu/data (the recording) and /imu/raw (its
  first 100 stamps, other rates), plus a std_msgs/msg/String topic /status;
* tests/fixtures/ros/imu.bag: the same three topics in a ROS 1 bag
  (sensor_msgs/Imu, std_msgs/String), uncompressed chunks of 64 KiB;
* tests/fixtures/ros/imu_bz2.bag, imu_lz4.bag: /imu/raw alone, in bz2 and
  lz4 chunks;
* tests/fixtures/ros/unstamped.bag, unstamped.mcap: /imu/raw alone with
  its header stamps left at zero, as some drivers publish them; only the
  times the messages were recorded say when they were taken;
* tests/fixtures/ros/imu.csv: /imu/data as CSV (timestamp_ns, gx, gy, gz in
  rad/s, every float printed to round-trip exactly), the reference the
  bag must reproduce.

The rates are white noise from the LCG of allan_fixtures.py (1200 messages
at 50 Hz from 2026-01-01T00:00:00Z), scaled to 1e-3 rad/s, with one message
every 13 stamped 50 us late: jitter that is not a gap.
"""
import os
import sys
from pathlib import Path

from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from allan_fixtures import uniforms  # noqa: E402

N = 1200
RATE_HZ = 50
START_S = 1_767_225_600


def stamps():
    out = []
    for i in range(N):
        ns = i * (1_000_000_000 // RATE_HZ) + (50_000 if i % 13 == 5 else 0)
        out.append((START_S + ns // 1_000_000_000, ns % 1_000_000_000))
    return out


def rates(seed):
    u = uniforms(seed, 3 * N)
    return [[(u[3 * i + k] - 0.5) * 1e-3 for k in range(3)] for i in range(N)]


def imu_builder(ts):
    """sensor_msgs/msg/Imu of typestore `ts` at rest, rotating at `w`; a
    ROS 1 header has a `seq` too."""
    import numpy as np

    t = ts.types
    Header, Time = t["std_msgs/msg/Header"], t["builtin_interfaces/msg/Time"]
    Quaternion, Vector3 = t["geometry_msgs/msg/Quaternion"], t["geometry_msgs/msg/Vector3"]

    def imu(sec, nsec, w, seq=None):
        header = {"stamp": Time(sec=sec, nanosec=nsec), "frame_id": "imu_link"}
        if seq is not None:
            header["seq"] = seq
        return t["sensor_msgs/msg/Imu"](
            header=Header(**header),
            orientation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=np.zeros(9),
            angular_velocity=Vector3(x=w[0], y=w[1], z=w[2]),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=Vector3(x=0.0, y=0.0, z=9.81),
            linear_acceleration_covariance=np.zeros(9),
        )

    return imu


def main():
    out_dir = Path("tests/fixtures/ros")
    out_dir.mkdir(parents=True, exist_ok=True)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    Imu = ts.types["sensor_msgs/msg/Imu"]
    String = ts.types["std_msgs/msg/String"]
    imu = imu_builder(ts)

    data, raw = rates(21), rates(22)
    path = out_dir / "imu"
    mcap = out_dir / "imu.mcap"
    for p in (mcap,):
        if p.exists():
            p.unlink()
    if path.exists():
        for f in path.iterdir():
            f.unlink()
        path.rmdir()
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c_data = w.add_connection("/imu/data", Imu.__msgtype__, typestore=ts)
        c_raw = w.add_connection("/imu/raw", Imu.__msgtype__, typestore=ts)
        c_status = w.add_connection("/status", String.__msgtype__, typestore=ts)
        for i, (sec, nsec) in enumerate(stamps()):
            t = sec * 1_000_000_000 + nsec
            w.write(c_data, t, ts.serialize_cdr(imu(sec, nsec, data[i]), Imu.__msgtype__))
            if i < 100:
                w.write(c_raw, t, ts.serialize_cdr(imu(sec, nsec, raw[i]), Imu.__msgtype__))
            if i % 100 == 0:
                w.write(c_status, t, ts.serialize_cdr(String(data="ok"), String.__msgtype__))
    (path / "imu.mcap").rename(mcap)
    for f in path.iterdir():
        f.unlink()
    path.rmdir()

    write_ros1(out_dir, data, raw)
    write_unstamped_mcap(out_dir, raw, ts, imu)

    with open(out_dir / "imu.csv", "w") as f:
        f.write("timestamp_ns,gx,gy,gz\n")
        for (sec, nsec), w3 in zip(stamps(), data):
            f.write(f"{sec * 1_000_000_000 + nsec},{w3[0]!r},{w3[1]!r},{w3[2]!r}\n")


def write_unstamped_mcap(out_dir, raw, ts, imu):
    Imu = ts.types["sensor_msgs/msg/Imu"]
    path = out_dir / "unstamped"
    target = out_dir / "unstamped.mcap"
    for p in (target,):
        if p.exists():
            p.unlink()
    with Writer(path, version=8, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/imu/raw", Imu.__msgtype__, typestore=ts)
        for i, (sec, nsec) in enumerate(stamps()[:100]):
            t = sec * 1_000_000_000 + nsec
            w.write(c, t, ts.serialize_cdr(imu(0, 0, raw[i]), Imu.__msgtype__))
    (path / "unstamped.mcap").rename(target)
    for f in path.iterdir():
        f.unlink()
    path.rmdir()


def write_ros1(out_dir, data, raw):
    ts = get_typestore(Stores.ROS1_NOETIC)
    Imu = ts.types["sensor_msgs/msg/Imu"]
    String = ts.types["std_msgs/msg/String"]
    imu = imu_builder(ts)

    def ser(msg, t):
        return ts.serialize_ros1(msg, t.__msgtype__)

    for name, compression, topics in (
        ("imu.bag", None, ("/imu/data", "/imu/raw", "/status")),
        ("imu_bz2.bag", Writer1.CompressionFormat.BZ2, ("/imu/raw",)),
        ("imu_lz4.bag", Writer1.CompressionFormat.LZ4, ("/imu/raw",)),
        ("unstamped.bag", None, ("/imu/raw",)),
    ):
        stamped = name != "unstamped.bag"
        p = out_dir / name
        if p.exists():
            p.unlink()
        w = Writer1(p)
        w.chunk_threshold = 64 * 1024
        if compression is not None:
            w.set_compression(compression)
        with w:
            conns = {
                t: w.add_connection(t, (String if t == "/status" else Imu).__msgtype__, typestore=ts)
                for t in topics
            }
            for i, (sec, nsec) in enumerate(stamps()):
                t = sec * 1_000_000_000 + nsec
                if "/imu/data" in conns:
                    w.write(conns["/imu/data"], t, ser(imu(sec, nsec, data[i], seq=i), Imu))
                if "/imu/raw" in conns and i < 100:
                    s, ns = (sec, nsec) if stamped else (0, 0)
                    w.write(conns["/imu/raw"], t, ser(imu(s, ns, raw[i], seq=i), Imu))
                if "/status" in conns and i % 100 == 0:
                    w.write(conns["/status"], t, ser(String(data="ok"), String))


if __name__ == "__main__":
    main()
