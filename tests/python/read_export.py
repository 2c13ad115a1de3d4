"""Reads a `terrabench export` with pyarrow and prints, per fold, the test windows' ids
and labels and the train / validation row counts, as JSON (tests/testsuite/run/external.rs compares
them with the built-in runner's prediction file)."""
import json
import sys

import pyarrow.parquet as pq

export_dir = sys.argv[1]
task = json.load(open(f"{export_dir}/task.json"))
out = []
for fold in task["folds"]:
    test = pq.read_table(f"{export_dir}/{fold['test'][0]}")
    out.append({
        "fold": fold["fold"],
        "test_ids": test.column("window_id").to_pylist(),
        "test_labels": test.column("label").to_pylist(),
        "train": pq.read_metadata(f"{export_dir}/{fold['train'][0]}").num_rows,
        "validation": pq.read_metadata(f"{export_dir}/{fold['validation'][0]}").num_rows,
        "columns": test.schema.names,
    })
print(json.dumps(out))
