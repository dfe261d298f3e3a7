#!/usr/bin/env python3
"""A SensorCL recording read by the official MCAP reader (mcap, mcap-ros2-support).

    mcap_read_test.py DIR      DIR holds run.mcap, counts.csv and expected.json
                               (written by mcap_record_sample)

Checks, failing with a message naming what differs:
  - the file reads linearly with CRC validation (chunks and data section) and
    through its summary (chunk indexes), with the same messages both ways;
  - EVERY message decodes with mcap_ros2.decoder.DecoderFactory;
  - messages per topic equal counts.csv (the recorder's own counts) and the
    Statistics record;
  - PointCloud2: the field layout, point_step, is_dense, data size, header
    frame, per-point time within [0, window] after the stamp, rings < 16;
  - stamps: header stamp <= log time; lidar log time - stamp = its window;
  - images and CameraInfo: sizes, encodings, optical frame ids, K and P sizes;
  - Imu / NavSatFix / MagneticField: unknown orientation (-1), plausible values;
  - TF: /tf_static once, and every sensor frame and optical frame connects to
    the world frame through /tf_static and /tf.
"""
import csv
import json
import math
import struct
import sys
from collections import Counter, defaultdict
from pathlib import Path

from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Chunk, DataEnd, MessageIndex, Statistics
from mcap_ros2.decoder import DecoderFactory

FAILURES = []


def check(ok, what):
    if not ok:
        FAILURES.append(what)


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def linear_read(path):
    """Every record with CRC validation; returns (chunks, message indexes)."""
    chunks = indexes = 0
    with open(path, "rb") as f:
        for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
            chunks += isinstance(record, Chunk)
            indexes += isinstance(record, MessageIndex)
            if isinstance(record, DataEnd):
                check(record.data_section_crc != 0, "DataEnd has no CRC")
    return chunks, indexes


EXPECTED_FIELDS = [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4),
                   ("time", 18, 7), ("return", 22, 4), ("instance", 24, 6), ("class", 28, 6)]


def check_cloud(msg, log_time, expected):
    fields = [(f.name, f.offset, f.datatype) for f in msg.fields]
    check(fields == EXPECTED_FIELDS, f"PointCloud2 fields {fields}")
    check(all(f.count == 1 for f in msg.fields), "PointCloud2 field counts")
    check(msg.height == 1 and msg.point_step == 32 and msg.row_step == 32 * msg.width, "PointCloud2 sizes")
    check(msg.is_dense and not msg.is_bigendian, "PointCloud2 flags")
    check(len(msg.data) == msg.width * msg.point_step, "PointCloud2 data size")
    check(msg.width > 0, "a lidar frame without points")
    check(msg.header.frame_id == "lidar", f"lidar frame id {msg.header.frame_id}")
    window = expected["lidar_window"]
    check(abs((log_time - stamp_ns(msg.header)) - round(window * 1e9)) <= 1, "lidar log time - stamp != window")
    data = bytes(msg.data)
    for i in range(msg.width):
        x, y, z, intensity, ring, t, ret, inst, cls = struct.unpack_from("<ffffHfHII", data, 32 * i)
        if not (0 <= t <= window + 1e-6 and ring < 16 and math.isfinite(x) and ret == 0):
            check(False, f"point {i}: time {t}, ring {ring}, x {x}, return {ret}")
            break


def main(directory):
    directory = Path(directory)
    path = directory / "run.mcap"
    expected = json.loads((directory / "expected.json").read_text())
    with open(directory / "counts.csv") as f:
        want_counts = {row["topic"]: int(row["messages"]) for row in csv.DictReader(f)}

    chunks, indexes = linear_read(path)
    check(chunks > 0 and indexes >= chunks, f"{chunks} chunks, {indexes} message indexes")

    counts = Counter()
    schemas = {}
    tf_parent = {}
    static_messages = 0
    images = defaultdict(list)
    infos = {}
    seen = 0
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        check(header.profile == "ros2", f"profile {header.profile}")
        summary = reader.get_summary()
        check(summary is not None and len(summary.chunk_indexes) == chunks, "summary chunk indexes")
        stats = summary.statistics
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            seen += 1
            topic = channel.topic
            counts[topic] += 1
            schemas[topic] = schema.name
            check(schema.encoding == "ros2msg" and channel.message_encoding == "cdr", f"{topic} encodings")
            check(message.publish_time == message.log_time, f"{topic} publish time")
            if topic in ("/tf", "/tf_static"):
                static_messages += topic == "/tf_static"
                for t in decoded.transforms:
                    tf_parent[t.child_frame_id] = t.header.frame_id
                    q = t.transform.rotation
                    check(abs(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2 - 1) < 1e-9, f"{topic} quaternion norm")
                continue
            check(stamp_ns(decoded.header) <= message.log_time, f"{topic}: stamp after log time")
            if topic == "/lidar":
                check_cloud(decoded, message.log_time, expected)
            elif schema.name == "sensor_msgs/msg/Image":
                images[topic].append(decoded)
            elif schema.name == "sensor_msgs/msg/CameraInfo":
                infos[topic] = decoded
                check(len(decoded.k) == 9 and len(decoded.r) == 9 and len(decoded.p) == 12, "CameraInfo K R P")
                check(decoded.header.frame_id.endswith("_optical"), f"{topic} frame {decoded.header.frame_id}")
            elif topic == "/imu":
                check(decoded.orientation_covariance[0] == -1, "Imu orientation covariance[0] != -1")
                a = decoded.linear_acceleration
                check(8 < math.sqrt(a.x ** 2 + a.y ** 2 + a.z ** 2) < 12, "Imu specific force not ~g")
                check(decoded.linear_acceleration_covariance[0] > 0, "Imu accel covariance")
            elif topic == "/gps":
                check(abs(decoded.latitude - 42.283) < 0.01 and abs(decoded.longitude + 71.35) < 0.01, "NavSatFix")
                check(decoded.position_covariance_type == 2 and decoded.position_covariance[0] == 0.25,
                      "NavSatFix covariance")
            elif topic == "/mag":
                b = decoded.magnetic_field
                check(abs(math.sqrt(b.x ** 2 + b.y ** 2 + b.z ** 2) - 5.094e-5) < 1e-6, "MagneticField |B|")

    # Counts: the file, the recorder's own numbers, the Statistics record.
    nonzero = {t: n for t, n in want_counts.items() if n}
    check(dict(counts) == nonzero, f"counts {dict(counts)} != counts.csv {nonzero}")
    check(stats.message_count == seen, "Statistics message count")
    by_channel = {summary.channels[c].topic: n for c, n in stats.channel_message_counts.items()}
    check({t: n for t, n in by_channel.items() if n} == nonzero, "Statistics channel counts")
    check(static_messages == 1, f"{static_messages} /tf_static messages")
    for topic in ("/lidar", "/front", "/front/depth", "/depth", "/gps", "/imu", "/mag", "/tf"):
        check(counts[topic] > 0, f"no messages on {topic}")
    check(counts["/imu"] > counts["/lidar"], "IMU at 100 Hz has more messages than the 10 Hz lidar")
    check(counts["/front"] == counts["/front/camera_info"], "one CameraInfo per image")

    # Images against their CameraInfo and the expected sizes and encodings.
    for topic, (width, height, encoding) in expected["images"].items():
        for img in images[topic]:
            check((img.width, img.height, img.encoding) == (width, height, encoding), f"{topic} image")
            check(len(img.data) == img.step * img.height, f"{topic} data size")
            check(img.header.frame_id.endswith("_optical"), f"{topic} frame id")
    for topic, (width, height) in expected["camera_info"].items():
        check(topic in infos and (infos[topic].width, infos[topic].height) == (width, height), f"{topic} size")

    # The TF tree: every sensor and optical frame reaches the world.
    world = expected["world_frame"]
    for frame in expected["sensor_frames"] + expected["optical_frames"]:
        at, hops = frame, 0
        while at != world and at in tf_parent and hops < 10:
            at, hops = tf_parent[at], hops + 1
        check(at == world, f"TF frame {frame} does not reach {world} (stops at {at})")

    # Indexed reading of one topic finds the same messages.
    with open(path, "rb") as f:
        reader = make_reader(f)
        n = sum(1 for _ in reader.iter_messages(topics=["/lidar"]))
        check(n == counts["/lidar"], "indexed /lidar read")

    if FAILURES:
        for failure in FAILURES:
            print(f"mcap_read_test: FAIL: {failure}")
        return 1
    print(f"mcap_read_test: {seen} messages on {len(counts)} topics decoded and checked ({path})")
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
