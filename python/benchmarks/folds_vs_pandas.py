#!/usr/bin/env python3
"""Every fold's windows of a task into NumPy: `terrabench.Task` against the pandas +
NumPy code a user writes today, in the same run.

The baselines read every imu_/pro_ CSV of the Vulpi run folders with `pandas.read_csv`,
keep one frame and one NumPy array per recording and sensor, and cut each fold side's
windows into one (windows, channels, samples) float32 array per sensor, the same arrays
`Task(path).folds[k].<side>.sensor(name)` gives: `pandas-mask` selects each window's
rows by time with a boolean mask (the pandas idiom), `pandas-searchsorted` finds them by
binary search on the sorted stamps (what a careful NumPy user writes). It is handed the windows'
recordings and spans (read, untimed, from `terrabench export`'s id columns), so it does
not re-implement the runner's cutting and per-class balancing: only the reading and
slicing are timed. terrabench additionally verifies the dataset's checksums and audits
the split before handing out a window.

Each side runs in its own process (time from start to the last array, peak RSS from
getrusage), alternating, `--repeats` times; medians are reported, with the share of the
baseline's windows equal to terrabench's bit for bit and the 1-minute load average
before and after the run. Documented in docs/performance.md.

usage: python/benchmarks/folds_vs_pandas.py --task benchmarks/tasks/vulpi-partition.toml
       --csv VULPI --export out/export-raw [--repeats 5]
(VULPI: the folder of the Vulpi CSV runs, `CLASS/imu_N.csv` + `pro_N.csv`, as the
catalogue entry `vulpi` lists them: `terrabench datasets`.)
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

SIDES = ("train", "validation", "test")


def run_terrabench(task_path: str) -> dict:
    import terrabench as tb

    started = time.perf_counter()
    task = tb.Task(task_path)
    sensors = sorted({c.sensor for c in task.columns})
    arrays = {}
    for fold in task.folds:
        for side in SIDES:
            w = getattr(fold, side)
            for s in sensors:
                arrays[(fold.index, side, s)] = w.sensor(s)
    seconds = time.perf_counter() - started
    return {"seconds": seconds, "arrays": arrays}


def run_pandas(csv_root: str, export: str, mask: bool) -> dict:
    import numpy as np
    import pandas as pd
    import pyarrow.parquet as pq

    meta = json.loads((Path(export) / "task.json").read_text())
    samples = {c["sensor"]: c["samples"] for c in meta["columns"]}
    spans = {}
    for f in meta["folds"]:
        for side in SIDES:
            t = pq.read_table(Path(export) / f[side][0], columns=["recording", "start_ns"])
            spans[(f["fold"], side)] = (t.column("recording").to_pylist(), t.column("start_ns").to_numpy())
    started = time.perf_counter()  # untimed above: the window list a user would get from export
    prefixes = {"imu": "imu", "wheel": "pro"}
    data = {}
    for cls in sorted(p for p in Path(csv_root).iterdir() if p.is_dir()):
        for imu in sorted(cls.glob("imu_*.csv")):
            run = imu.stem.split("_", 1)[1]
            rec = f"{cls.name}/{run}"
            for sensor, prefix in prefixes.items():
                df = pd.read_csv(cls / f"{prefix}_{run}.csv")
                t = np.round(df["time"].to_numpy() * 1e9).astype(np.int64)
                values = df.drop(columns="time").to_numpy(dtype=np.float32).T.copy()
                df["t_ns"] = t
                data[(rec, sensor)] = (t, values, df)
    arrays = {}
    for (fold, side), (recs, starts) in spans.items():
        for sensor, n in samples.items():
            out = np.empty((len(recs), data[(recs[0], sensor)][1].shape[0], n), np.float32) if recs else np.empty((0, 0, n), np.float32)
            for i, (rec, start) in enumerate(zip(recs, starts)):
                t, values, df = data[(rec, sensor)]
                if mask:  # the pandas idiom: select the window's rows by time
                    rows = df[df["t_ns"] >= start].drop(columns=["time", "t_ns"])
                    out[i] = rows.to_numpy(dtype=np.float32)[:n].T
                else:  # sorted stamps: binary search
                    lo = np.searchsorted(t, start, side="left")
                    out[i] = values[:, lo : lo + n]
            arrays[(fold, side, sensor)] = out
    seconds = time.perf_counter() - started
    return {"seconds": seconds, "arrays": arrays}


def child(args) -> None:
    """One side in this process: prints its time, peak RSS and a digest of its arrays."""
    import numpy as np

    if args.side == "terrabench":
        r = run_terrabench(args.task)
    else:
        r = run_pandas(args.csv, args.export, mask=args.side == "pandas-mask")
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    if args.dump:
        np.savez(args.dump, **{"|".join(map(str, k)): v for k, v in r["arrays"].items()})
    windows = sum(len(v) for k, v in r["arrays"].items() if k[2] == "imu")
    print(json.dumps({"seconds": r["seconds"], "peak_rss_mb": rss_mb, "windows": windows}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--task", default="benchmarks/tasks/vulpi-partition.toml")
    ap.add_argument("--csv", required=True, help="folder of the Vulpi CSV runs (VULPI)")
    ap.add_argument("--export", default="out/export-raw")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--side", help=argparse.SUPPRESS)
    ap.add_argument("--dump", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.side:
        return child(args)
    import numpy as np

    load_before = os.getloadavg()[0]
    base = [sys.executable, __file__, "--task", args.task, "--csv", args.csv, "--export", args.export]
    results = {"terrabench": [], "pandas-searchsorted": [], "pandas-mask": []}
    dumps = {s: Path(args.export).parent / f"folds-{s}.npz" for s in results}
    for r in range(args.repeats):
        for side in results:
            extra = ["--dump", str(dumps[side])] if r == 0 else []
            out = subprocess.run(base + ["--side", side] + extra, capture_output=True, text=True, check=True)
            results[side].append(json.loads(out.stdout))
    a = np.load(dumps["terrabench"])
    keys = sorted(a.files)
    med = {s: {m: statistics.median(x[m] for x in v) for m in ("seconds", "peak_rss_mb")} for s, v in results.items()}
    report = {
        "windows_all_folds": results["terrabench"][0]["windows"],
        "repeats": args.repeats,
        "load_average_1min": [load_before, os.getloadavg()[0]],
        "terrabench": med["terrabench"],
    }
    for side in ("pandas-searchsorted", "pandas-mask"):
        b = np.load(dumps[side])
        assert keys == sorted(b.files), "the two sides cut different fold sides"
        equal = sum(int((a[k] == b[k]).all(axis=(1, 2)).sum()) for k in keys if a[k].shape == b[k].shape)
        report[side] = dict(med[side])
        report[side]["speedup"] = med[side]["seconds"] / med["terrabench"]["seconds"]
        report[side]["peak_rss_ratio"] = med[side]["peak_rss_mb"] / med["terrabench"]["peak_rss_mb"]
        report[side]["windows_equal_bit_for_bit"] = f"{equal}/{sum(len(a[k]) for k in keys)}"
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
