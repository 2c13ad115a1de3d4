"""Bring your own classifier, in Python (docs/external.md): read a `terrabench export`
with pyarrow, train a scikit-learn classifier per fold on the training + validation
windows, predict each fold's test windows and write a prediction file that `terrabench
score` reads. Prints {"accuracy": ..., "windows": ...}: scikit-learn's own accuracy_score
over every test window of every fold, for the test that checks `score` agrees.

usage: external_sklearn.py EXPORT_DIR PREDICTIONS.parquet
"""
import json
import sys

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from sklearn.ensemble import RandomForestClassifier
from sklearn.metrics import accuracy_score

export_dir, out_path = sys.argv[1], sys.argv[2]
task = json.load(open(f"{export_dir}/task.json"))
classes = task["classes"]


def load(rel):
    t = pq.read_table(f"{export_dir}/{rel}")
    x = np.stack(t.column("features").to_numpy(zero_copy_only=False))
    return t, x, np.array([classes.index(c) for c in t.column("label").to_pylist()])


rows = {"window_id": [], "fold": [], "predicted": []}
probs = []
truth, decided = [], []
for fold in task["folds"]:
    _, x_tr, y_tr = load(fold["train"][0])
    _, x_va, y_va = load(fold["validation"][0])
    test, x_te, y_te = load(fold["test"][0])
    # This model selects nothing on validation data: train on the whole training side.
    model = RandomForestClassifier(n_estimators=100, random_state=0, n_jobs=1)
    model.fit(np.vstack([x_tr, x_va]), np.concatenate([y_tr, y_va]))
    p = np.zeros((len(x_te), len(classes)), dtype=np.float64)
    p[:, model.classes_] = model.predict_proba(x_te)
    pred = p.argmax(axis=1)
    rows["window_id"] += test.column("window_id").to_pylist()
    rows["fold"] += [fold["fold"]] * len(x_te)
    rows["predicted"] += [classes[i] for i in pred]
    probs.append(p)
    truth += list(y_te)
    decided += list(pred)

p = np.vstack(probs)
columns = {
    "window_id": pa.array(rows["window_id"], pa.uint32()),
    "fold": pa.array(rows["fold"], pa.uint32()),
    "predicted": pa.array(rows["predicted"]),
}
for i, c in enumerate(classes):
    columns[f"p_{c}"] = pa.array(p[:, i], pa.float64())
pq.write_table(pa.table(columns), out_path)
print(json.dumps({"accuracy": accuracy_score(truth, decided), "windows": len(truth)}))
