"""Decode every bag `terrabench synth` wrote with the independent Python readers
(`mcap` + `mcap-ros2-support`) and print, per bag, the message count and first/last header
stamp per topic, whether every log time equals its header stamp, and the probe values
that `SynthSummary` reports (same keys), as JSON on stdout.

Usage: python3 read_synth.py DIR
"""

import json
import pathlib
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def stamp_ns(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def read_bag(path):
    counts, stamps, probe = {}, {}, {}
    log_equals_stamp = True
    schemas = {}
    last = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, msg in reader.iter_decoded_messages():
            topic = channel.topic
            schemas[topic] = schema.name
            ns = stamp_ns(msg)
            log_equals_stamp &= message.log_time == ns and message.publish_time == ns
            first = topic not in counts
            counts[topic] = counts.get(topic, 0) + 1
            stamps[topic] = [stamps[topic][0] if not first else ns, ns]
            last[topic] = msg
            if not first:
                continue
            if topic == "/imu/data":
                probe["/imu/data linear_acceleration.z"] = msg.linear_acceleration.z
                probe["/imu/data angular_velocity.x"] = msg.angular_velocity.x
                probe["/imu/data orientation_covariance[0]"] = msg.orientation_covariance[0]
            elif topic == "/odom":
                probe["/odom twist.linear.x"] = msg.twist.twist.linear.x
            elif topic == "/spectrometer":
                probe["/spectrometer len(values)"] = len(msg.values)
                probe["/spectrometer values[100]"] = float(msg.values[100])
                probe["/spectrometer light[100]"] = float(msg.light[100])
                probe["/spectrometer wavelengths_nm[255]"] = float(msg.wavelengths_nm[255])
            elif topic == "/camera/macro/compressed":
                probe["/camera/macro/compressed len(data)"] = len(msg.data)
                png = bytes(msg.data)
                assert png[1:4] == b"PNG", "not a PNG"
                probe["png width"] = int.from_bytes(png[16:20], "big")
                probe["png height"] = int.from_bytes(png[20:24], "big")
    if "/wheels" in last:
        w = last["/wheels"]
        probe["/wheels velocity[0] (last)"] = w.velocity[0]
        probe["/wheels effort[1] (last)"] = w.effort[1]
        probe["wheel names"] = list(w.name)
    return {
        "messages": counts,
        "stamps_ns": stamps,
        "schemas": schemas,
        "log_equals_stamp": log_equals_stamp,
        "probe": probe,
    }


def main():
    root = pathlib.Path(sys.argv[1])
    out = {p.name: read_bag(p) for p in sorted(root.glob("*.mcap"))}
    print(json.dumps(out, indent=1, sort_keys=True))


if __name__ == "__main__":
    main()
