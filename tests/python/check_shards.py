"""Independent check of a csv-runs dataset with pyarrow: every shard readable, checksums
as in dataset.json, schema (recording: string, t_ns: int64, channels: float32), rows
sorted by (recording, t_ns), and every value equal to the source CSV's to float32
precision, timestamps to the nanosecond (decimal arithmetic, no float detour). Format v2:
each recording's rows read alone through the manifest's index (`read_row_groups` of its
row groups) hold only that recording, are the rows the index names, and no row group
holds two recordings.

usage: check_shards.py DATASET SRC  -> prints a JSON report on stdout
"""

import csv
import hashlib
import json
import sys
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

PREFIX = {"imu": "imu_", "wheel": "pro_"}


def seconds_to_ns(text: str) -> int:
    return int((Decimal(text) * 1_000_000_000).quantize(Decimal(1), rounding=ROUND_HALF_UP))


def main() -> None:
    dataset, src = Path(sys.argv[1]), Path(sys.argv[2])
    manifest = json.loads((dataset / "dataset.json").read_text())
    report = {"shards": {}, "values_compared": 0, "values_exact": 0, "max_ulp": 0, "timestamps_compared": 0}
    for shard in manifest["shards"]:
        path = dataset / shard["path"]
        digest = "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
        assert digest == shard["sha256"], f"{path}: sha256 {digest} != manifest {shard['sha256']}"
        table = pq.read_table(path)
        meta = pq.ParquetFile(path).metadata
        sensor = next(s for s in manifest["sensors"] if s["kind"] == shard["sensor"])
        channels = [c["name"] for c in sensor["channels"]]
        assert table.schema.names == ["recording", "t_ns"] + channels, table.schema.names
        assert table.schema.field("recording").type == pa.string()
        assert table.schema.field("t_ns").type == pa.int64()
        for c in channels:
            assert table.schema.field(c).type == pa.float32(), c
        assert table.num_rows == shard["rows"]
        rec = table.column("recording").to_pylist()
        t = table.column("t_ns").to_numpy()
        keys = list(zip(rec, t.tolist()))
        assert keys == sorted(keys), f"{path}: rows not sorted by (recording, t_ns)"
        compression = meta.row_group(0).column(0).compression
        report["shards"][shard["sensor"]] = {"rows": table.num_rows, "compression": compression}

        # The v2 index, read back by pyarrow: one recording's row groups are its rows.
        parquet = pq.ParquetFile(path)
        covered = 0
        for entry in shard["index"]:
            g0, g1 = entry["row_groups"]
            r0, r1 = entry["rows"]
            assert g0 == covered, f"{path}: index skips row groups at {entry}"
            part = parquet.read_row_groups(list(range(g0, g1)))
            assert set(part.column("recording").to_pylist()) == {entry["recording"]}, entry
            assert part.num_rows == r1 - r0, entry
            assert part.column("t_ns").to_pylist() == t[r0:r1].tolist(), entry
            covered = g1
        assert covered == meta.num_row_groups, f"{path}: {meta.num_row_groups} row groups, index covers {covered}"
        report["indexed_recordings"] = report.get("indexed_recordings", 0) + len(shard["index"])

        for recording in manifest["recordings"]:
            rid = recording["id"]
            source = next(f["path"] for f in recording["sources"] if Path(f["path"]).name.startswith(PREFIX[shard["sensor"]]))
            with open(src / source, newline="") as f:
                rows = list(csv.DictReader(f))
            idx = [i for i, r in enumerate(rec) if r == rid]
            assert len(idx) == len(rows), f"{rid} {shard['sensor']}: {len(idx)} rows vs CSV {len(rows)}"
            lo, hi = idx[0], idx[-1] + 1
            want_t = np.array([seconds_to_ns(r["time"]) for r in rows], dtype=np.int64)
            assert np.array_equal(t[lo:hi], want_t), f"{rid}: timestamps differ"
            report["timestamps_compared"] += len(rows)
            for c in channels:
                got = table.column(c).to_numpy()[lo:hi]
                want = np.array([np.float32(float(r[c])) for r in rows], dtype=np.float32)
                ulp = np.abs(got.view(np.int32).astype(np.int64) - want.view(np.int32).astype(np.int64))
                report["values_compared"] += len(rows)
                report["values_exact"] += int((ulp == 0).sum())
                report["max_ulp"] = max(report["max_ulp"], int(ulp.max()))
    print(json.dumps(report))


if __name__ == "__main__":
    main()
