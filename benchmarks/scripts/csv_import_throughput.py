#!/usr/bin/env python3
"""CSV -> Parquet throughput: `terrabench convert --format csv-runs` against pyarrow's own
`csv.read_csv` + `parquet.write_table` on the same files, in the same run.

Both sides do the same work: read every imu_/pro_ CSV of a run-folder tree, build one table
per sensor with a `recording` column, rows in (recording, time) order, and write it as
ZSTD(level 1) Parquet. terrabench additionally validates every row (monotonic time,
finite values, rates), hashes sources and shards, and writes the manifest.

Inputs: the Vulpi data (6 MB, 36 files) and the same tree replicated N times (more runs)
so per-process start-up does not dominate. Reported: median of R repeats (with the
quartiles of each side's times), MB/s of CSV input, and the ratio of the median speeds
terrabench / pyarrow, with the quartiles of the per-repeat ratios (`interleaved.py`). `--bin` may be given more than once (e.g. a
build before and after a change): the repeats interleave every binary and pyarrow, so
load that comes and goes on a shared machine falls on all of them alike. Documented in
docs/performance.md.

usage: benchmarks/scripts/csv_import_throughput.py --src VULPI_RUNS
       [--bin target/release/terrabench ...] [--repeats 7] [--replicate 16]
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from interleaved import interleaved_times, quartiles, ratio_spread


def csv_files(src: Path):
    for class_dir in sorted(p for p in src.iterdir() if p.is_dir()):
        for f in sorted(class_dir.glob("*.csv")):
            yield class_dir.name, f


def pyarrow_convert(src: Path, out: Path) -> None:
    tables = {"imu": [], "pro": []}
    for cls, f in csv_files(src):
        prefix, run = f.stem.split("_", 1)
        t = pacsv.read_csv(f)
        rec = pa.array([f"{cls}/{run}"] * t.num_rows, pa.string())
        t_ns = pc.cast(pc.round(pc.multiply(t.column("time"), 1e9)), pa.int64())
        cols = [c for c in t.column_names if c != "time"]
        t = pa.table([rec, t_ns] + [pc.cast(t.column(c), pa.float32()) for c in cols], names=["recording", "t_ns"] + cols)
        tables[prefix].append((f"{cls}/{run}", t))
    out.mkdir(parents=True, exist_ok=True)
    for prefix, parts in tables.items():
        parts.sort(key=lambda p: p[0])
        table = pa.concat_tables([p[1] for p in parts])
        pq.write_table(table, out / f"{prefix}.parquet", compression="zstd", compression_level=1)


def replicate(src: Path, dst: Path, times: int) -> None:
    for cls, f in csv_files(src):
        prefix, run = f.stem.split("_", 1)
        (dst / cls).mkdir(parents=True, exist_ok=True)
        for k in range(times):
            shutil.copyfile(f, dst / cls / f"{prefix}_{run}r{k}.csv")


def total_bytes(src: Path) -> int:
    return sum(f.stat().st_size for _, f in csv_files(src))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--src", required=True, help="the Vulpi CSV runs (the data/vulpi folder of BorealTC)")
    ap.add_argument("--bin", action="append", default=None)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--replicate", type=int, default=16)
    args = ap.parse_args()
    bins = args.bin or ["target/release/terrabench"]
    src = Path(args.src)
    if not src.is_dir():
        sys.exit(f"{src}: source folder absent (see README, 'Data')")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        big = tmp / "replicated"
        replicate(src, big, args.replicate)
        for label, tree in [("vulpi", src), (f"vulpi x{args.replicate}", big)]:
            mb = total_bytes(tree) / 1e6
            # One output per side: each replaces its own copy of the repeat before (a
            # binary replacing another's copy written a moment earlier waits longer on
            # the file system, which would favour whichever binary comes first).
            out_py = tmp / "py"
            out_rs = {b: tmp / f"rs{i}" for i, b in enumerate(bins)}
            cli_times = {b: [] for b in bins}

            def rust(binary):
                r = subprocess.run(
                    [binary, "convert", str(tree), "--format", "csv-runs", "--out", str(out_rs[binary]), "--force", "--json"],
                    check=True, capture_output=True, text=True,
                )
                cli_times[binary].append(json.loads(r.stdout)["elapsed_s"])

            def py():
                shutil.rmtree(out_py, ignore_errors=True)
                pyarrow_convert(tree, out_py)

            for b in bins:  # warm the page cache for every side
                rust(b)
            py()
            for ts in cli_times.values():
                ts.clear()
            fns = [lambda b=b: rust(b) for b in bins] + [py]
            *ts_rs, ts_py = interleaved_times(fns, args.repeats)
            q_py = quartiles(ts_py)
            for b, ts in zip(bins, ts_rs):
                q = quartiles(ts)
                r = ratio_spread(ts_py, ts)
                rows.append({
                    "input": label, "bin": b, "mb": round(mb, 2),
                    "terrabench_s": round(q[1], 4), "terrabench_q1_q3_s": [round(q[0], 4), round(q[2], 4)],
                    "terrabench_mb_s": round(mb / q[1], 1),
                    "terrabench_in_process_s": round(statistics.median(cli_times[b]), 4),
                    "pyarrow_s": round(q_py[1], 4), "pyarrow_q1_q3_s": [round(q_py[0], 4), round(q_py[2], 4)],
                    "pyarrow_mb_s": round(mb / q_py[1], 1),
                    "speedup_vs_pyarrow": round(q_py[1] / q[1], 2),
                    "speedup_per_repeat_q1_q3": [round(r[0], 2), round(r[2], 2)],
                })
    print(json.dumps({"cores": os.cpu_count(), "pyarrow": pa.__version__, "repeats": args.repeats, "results": rows}, indent=2))
    print("\n| input | binary | MB | terrabench (whole process, q1-q3) | pyarrow read_csv + write_table (q1-q3) | "
          "terrabench / pyarrow speed (per-repeat q1-q3) |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        tq, pq_, sq = r["terrabench_q1_q3_s"], r["pyarrow_q1_q3_s"], r["speedup_per_repeat_q1_q3"]
        print(f"| {r['input']} | {r['bin']} | {r['mb']} | {r['terrabench_s']} s ({tq[0]}-{tq[1]}; {r['terrabench_mb_s']} MB/s) | "
              f"{r['pyarrow_s']} s ({pq_[0]}-{pq_[1]}; {r['pyarrow_mb_s']} MB/s) | {r['speedup_vs_pyarrow']}x ({sq[0]}-{sq[1]}) |")


if __name__ == "__main__":
    main()
