"""Independent check that polars reads every shard of a dataset (format v2) as pyarrow
does: for each shard of dataset.json, `polars.read_parquet` gives the same column names,
row count and values as `pyarrow.parquet.read_table` (scalars, list columns of spectra,
binary images), and each recording's rows read by polars through the manifest's index
(`pl.scan_parquet(...).slice(r0, r1 - r0)`) are that recording's rows only.

usage: read_shards_polars.py DATASET  -> prints a JSON report on stdout
"""

import json
import sys
from pathlib import Path

import polars as pl
import pyarrow.parquet as pq


def main() -> None:
    dataset = Path(sys.argv[1])
    manifest = json.loads((dataset / "dataset.json").read_text())
    report = {"polars": pl.__version__, "shards": {}, "recordings_sliced": 0}
    for shard in manifest["shards"]:
        path = dataset / shard["path"]
        frame = pl.read_parquet(path)
        table = pq.read_table(path)
        assert frame.columns == table.schema.names, (path, frame.columns, table.schema.names)
        assert frame.height == table.num_rows == shard["rows"], path
        for name in frame.columns:
            assert frame[name].to_list() == table.column(name).to_pylist(), (path, name)
        for entry in shard["index"]:
            r0, r1 = entry["rows"]
            part = pl.scan_parquet(path).slice(r0, r1 - r0).collect()
            assert part["recording"].unique().to_list() == [entry["recording"]], entry
            assert part["t_ns"].to_list() == frame["t_ns"][r0:r1].to_list(), entry
            report["recordings_sliced"] += 1
        report["shards"][shard["sensor"]] = {
            "rows": frame.height,
            "columns": frame.columns,
            "dtypes": [str(t) for t in frame.dtypes],
        }
    print(json.dumps(report))


if __name__ == "__main__":
    main()
