#!/usr/bin/env python3
"""Bag -> Parquet: `terrabench convert --format mcap` (or `--format ros1-bag` for ROS 1
`.bag` files) against the Python `rosbags` reader + pyarrow writer doing the same
conversion, on the same bags, in the same run.

The Python side reads every bag with `rosbags.highlevel.AnyReader` (its own CDR
deserializer), keeps Imu (angular velocity, linear acceleration), JointState (velocity,
effort per joint), Odometry (twist linear x, angular z), Spectrum (values, dark, light as
fixed-size lists) and CompressedImage (encoded bytes) messages with their header stamps,
builds one table per sensor sorted by (recording, t_ns) and writes ZSTD-1 Parquet: the
work `convert` does, minus validation, hashing and reading image sizes. Median of R repeats; ratio = rosbags time / terrabench time.
`--bin` may be given more than once (a build before and after a change): the repeats
interleave every binary and the Python side, so load that comes and goes on a shared
machine falls on all of them alike.

usage: benchmarks/scripts/mcap_import_throughput.py [--format mcap|ros1-bag] [--src DIR ...]
       [--bin target/release/terrabench ...] [--repeats 5]
"""

import argparse
import json
import shutil
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from rosbags.highlevel import AnyReader


EXTENSION = {"mcap": "*.mcap", "ros1-bag": "*.bag"}
FORMAT = "mcap"


def bags(src: Path):
    return sorted(p for p in src.rglob(EXTENSION[FORMAT])) if src.is_dir() else [src]


def python_convert(src: Path, out: Path) -> None:
    cols = {"imu": {}, "wheel": {}, "odometry": {}, "spectrum": {}, "image": {}}
    for bag in bags(src):
        rec = bag.stem
        rosbag2_folder = bag.suffix == ".mcap" and (bag.parent / "metadata.yaml").exists()
        with AnyReader([bag.parent if rosbag2_folder else bag]) as reader:
            for conn, _, raw in reader.messages():
                kind = {"sensor_msgs/msg/Imu": "imu", "sensor_msgs/msg/JointState": "wheel", "nav_msgs/msg/Odometry": "odometry",
                        "terrabench_msgs/msg/Spectrum": "spectrum", "sensor_msgs/msg/CompressedImage": "image"}.get(conn.msgtype)
                if kind is None:
                    continue
                m = reader.deserialize(raw, conn.msgtype)
                t = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                if kind == "imu":
                    v = [m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z,
                         m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z]
                elif kind == "wheel":
                    v = list(m.velocity) + list(m.effort)
                elif kind == "odometry":
                    v = [m.twist.twist.linear.x, m.twist.twist.angular.z]
                elif kind == "spectrum":
                    v = (np.asarray(m.values, np.float32), np.asarray(m.dark, np.float32), np.asarray(m.light, np.float32))
                else:
                    v = bytes(m.data)
                cols[kind].setdefault(rec, []).append((t, v))
    out.mkdir(parents=True, exist_ok=True)
    for kind, per_rec in cols.items():
        if not per_rec:
            continue
        recs, ts, vals = [], [], []
        for rec in sorted(per_rec):
            rows = sorted(per_rec[rec], key=lambda r: r[0])
            recs += [rec] * len(rows)
            ts += [r[0] for r in rows]
            vals += [r[1] for r in rows]
        base = {"recording": recs, "t_ns": pa.array(ts, pa.int64())}
        if kind == "spectrum":
            width = len(vals[0][0])
            lists = {name: pa.FixedSizeListArray.from_arrays(pa.array(np.concatenate([x[i] for x in vals]), pa.float32()), width)
                     for i, name in enumerate(["values", "dark", "light"])}
            table = pa.table({**base, **lists})
        elif kind == "image":
            table = pa.table({**base, "data": pa.array(vals, pa.binary())})
        else:
            v = np.asarray(vals, dtype=np.float32)
            table = pa.table({**base, **{f"c{i}": v[:, i] for i in range(v.shape[1])}})
        pq.write_table(table, out / f"{kind}.parquet", compression="zstd", compression_level=1)


def interleaved_medians(fns, repeats):
    """Median wall time of each of `fns`, run one after the other in every repeat."""
    times = [[] for _ in fns]
    for _ in range(repeats):
        for fn, ts in zip(fns, times):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
    return [statistics.median(ts) for ts in times]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--src", action="append", default=None)
    ap.add_argument("--bin", action="append", default=None)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--format", choices=sorted(EXTENSION), default="mcap")
    args = ap.parse_args()
    global FORMAT
    FORMAT = args.format
    bins = args.bin or ["target/release/terrabench"]
    if not args.src:
        ap.error("--src BAGS: a folder of ROS 2 bags (e.g. the Vulpi runs as MCAP bags)")
    sources = [Path(s) for s in args.src]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for src in sources:
            mb = sum(b.stat().st_size for b in bags(src)) / 1e6
            out_rs, out_py = tmp / "rs", tmp / "py"
            rust = lambda binary: subprocess.run([binary, "convert", str(src), "--format", args.format, "--out", str(out_rs), "--force", "--json"],
                                                 check=True, capture_output=True)
            def py():
                shutil.rmtree(out_py, ignore_errors=True)
                python_convert(src, out_py)
            for b in bins:
                rust(b)
            fns = [lambda b=b: rust(b) for b in bins] + [py]
            *t_rs, t_py = interleaved_medians(fns, args.repeats)
            for b, t in zip(bins, t_rs):
                rows.append({"input": str(src), "bin": b, "bags": len(bags(src)), "mb": round(mb, 1), "terrabench_s": round(t, 3),
                             "rosbags_pyarrow_s": round(t_py, 3), "speedup": round(t_py / t, 1)})
    print(json.dumps(rows, indent=2))
    print("\n| input | binary | bags | MB | terrabench | rosbags + pyarrow | speed-up |\n|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['input']} | {r['bin']} | {r['bags']} | {r['mb']} | {r['terrabench_s']} s | {r['rosbags_pyarrow_s']} s | {r['speedup']}x |")


if __name__ == "__main__":
    main()
