#!/usr/bin/env python3
"""Bag -> Parquet: `terrabench convert --format mcap` (or `--format ros1-bag` for ROS 1
`.bag` files) against the Python `rosbags` reader + pyarrow writer doing the same
conversion, on the same bags, in the same run.

The Python side reads every bag with `rosbags.highlevel.AnyReader` (its own CDR
deserializer), keeps Imu (angular velocity, linear acceleration), JointState (velocity,
effort per joint), Odometry (twist linear x, angular z), Spectrum (values, dark, light as
fixed-size lists) and CompressedImage (encoded bytes) messages with their header stamps,
builds one table per sensor sorted by (recording, t_ns) and writes ZSTD-1 Parquet: the
work `convert` does, minus validation, hashing and reading image sizes. Median of R repeats
(with the quartiles of each side's times); speed-up = median rosbags time / median
terrabench time, with the quartiles of the per-repeat ratios beside it (`interleaved.py`).
`--bin` may be given more than once (a build before and after a change): the repeats
interleave every binary and the Python side, so load that comes and goes on a shared
machine falls on all of them alike.

usage: benchmarks/scripts/mcap_import_throughput.py [--format mcap|ros1-bag] [--src DIR ...]
       [--bin target/release/terrabench ...] [--repeats 5]
"""

import argparse
import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from rosbags.highlevel import AnyReader

from interleaved import interleaved_times, quartiles, ratio_spread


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
            # One output per side: each replaces its own copy of the repeat before (a
            # binary replacing another's copy written a moment earlier waits longer on
            # the file system, which would favour whichever binary comes first).
            out_py = tmp / "py"
            out_rs = {b: tmp / f"rs{i}" for i, b in enumerate(bins)}
            rust = lambda binary: subprocess.run([binary, "convert", str(src), "--format", args.format, "--out", str(out_rs[binary]), "--force", "--json"],
                                                 check=True, capture_output=True)
            def py():
                shutil.rmtree(out_py, ignore_errors=True)
                python_convert(src, out_py)
            for b in bins:
                rust(b)
            fns = [lambda b=b: rust(b) for b in bins] + [py]
            *ts_rs, ts_py = interleaved_times(fns, args.repeats)
            q_py = quartiles(ts_py)
            for b, ts in zip(bins, ts_rs):
                q = quartiles(ts)
                r = ratio_spread(ts_py, ts)
                rows.append({"input": str(src), "bin": b, "bags": len(bags(src)), "mb": round(mb, 1), "repeats": args.repeats,
                             "terrabench_s": round(q[1], 4), "terrabench_q1_q3_s": [round(q[0], 4), round(q[2], 4)],
                             "rosbags_pyarrow_s": round(q_py[1], 3), "rosbags_pyarrow_q1_q3_s": [round(q_py[0], 3), round(q_py[2], 3)],
                             "speedup": round(q_py[1] / q[1], 1), "speedup_per_repeat_q1_q3": [round(r[0], 1), round(r[2], 1)]})
    print(json.dumps(rows, indent=2))
    print("\n| input | binary | bags | MB | terrabench (q1-q3) | rosbags + pyarrow (q1-q3) | speed-up (per-repeat q1-q3) |\n|---|---|---|---|---|---|---|")
    for r in rows:
        tq, pq_ = r["terrabench_q1_q3_s"], r["rosbags_pyarrow_q1_q3_s"]
        sq = r["speedup_per_repeat_q1_q3"]
        print(f"| {r['input']} | {r['bin']} | {r['bags']} | {r['mb']} | {r['terrabench_s']} s ({tq[0]}-{tq[1]}) | "
              f"{r['rosbags_pyarrow_s']} s ({pq_[0]}-{pq_[1]}) | {r['speedup']}x ({sq[0]}-{sq[1]}) |")


if __name__ == "__main__":
    main()
