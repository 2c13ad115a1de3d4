"""aeon 1.6's MiniRocket + StandardScaler + RidgeClassifierCV(alphas=np.logspace(-3, 3, 10))
per fold on a `terrabench export --features imu-clock-sequence` (the rows the Rust
`minirocket` preset reads, [T, C] time-major per window), the practitioner's default
pipeline: aeon's defaults (10,000 kernels, 32 dilations per kernel, n_jobs=1), seed 21
(or SEED). With MODEL `multirocket-hydra`: aeon's MultiRocketHydraClassifier at its
defaults instead (Hydra k=8, g=64 + MultiRocket, their scalers, the same ridge; needs
torch), the rows of the Rust `multirocket-hydra` preset.
Fits on train + validation (like the preset), predicts test, times fit and predict per
fold (numba's compilation excluded by one warm-up fit on two series first), and writes a
prediction file for `terrabench score` (p_<class>: softmax of the ridge's decision values,
`predicted`: its decision).

Usage: minirocket_aeon.py EXPORT_DIR PREDICTIONS.parquet [SEED [MODEL]]   (prints a JSON summary)
"""
import json
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from aeon.transformations.collection.convolution_based import MiniRocket
from sklearn.linear_model import RidgeClassifierCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

export_dir, out_path = sys.argv[1], sys.argv[2]
seed = int(sys.argv[3]) if len(sys.argv) > 3 else 21
model_name = sys.argv[4] if len(sys.argv) > 4 else "minirocket"
task = json.load(open(f"{export_dir}/task.json"))
classes = task["classes"]
[t, c] = task["columns"][0]["blocks"][0]


def load(rel):
    table = pq.read_table(f"{export_dir}/{rel}")
    x = np.stack(table.column("features").to_numpy(zero_copy_only=False))
    x = x.reshape(len(x), t, c).transpose(0, 2, 1).astype(np.float32)  # (n, C, T)
    y = np.array([classes.index(v) for v in table.column("label").to_pylist()])
    return table, x, y


def pipeline():
    if model_name == "multirocket-hydra":
        from aeon.classification.convolution_based import MultiRocketHydraClassifier

        return MultiRocketHydraClassifier(random_state=seed)
    return make_pipeline(
        MiniRocket(random_state=seed),
        StandardScaler(),
        RidgeClassifierCV(alphas=np.logspace(-3, 3, 10)),
    )


def ridge_of(model):
    return model.classifier if model_name == "multirocket-hydra" else model[-1]


def decision(model, x):
    """The ridge's decision values (aeon's classifier only predicts: its _predict's steps)."""
    if model_name != "multirocket-hydra":
        return model.decision_function(x)
    h = model._scale_hydra.transform(model._transform_hydra.transform(x))
    m = model._scale_multirocket.transform(model._transform_multirocket.transform(x))
    return model.classifier.decision_function(np.concatenate((h, m), axis=1))


_, warm_x, warm_y = load(task["folds"][0]["test"][0])
warm = pipeline().fit(warm_x[:2], np.array([0, 1]))
decision(warm, warm_x[:2])

rows = {"window_id": [], "fold": [], "predicted": []}
probs, fits, predicts, alphas, truth, decided = [], [], [], [], [], []
for fold in task["folds"]:
    _, x_tr, y_tr = load(fold["train"][0])
    _, x_va, y_va = load(fold["validation"][0])
    test, x_te, y_te = load(fold["test"][0])
    model = pipeline()
    t0 = time.perf_counter()
    model.fit(np.concatenate([x_tr, x_va]), np.concatenate([y_tr, y_va]))
    t1 = time.perf_counter()
    d = decision(model, x_te)
    t2 = time.perf_counter()
    fits.append(t1 - t0)
    predicts.append(t2 - t1)
    alphas.append(float(ridge_of(model).alpha_))
    known = ridge_of(model).classes_
    scores = np.full((len(x_te), len(classes)), -np.inf)
    scores[:, known] = d if d.ndim == 2 else np.stack([-d, d], axis=1)
    p = np.exp(scores - scores.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    rows["window_id"] += test.column("window_id").to_pylist()
    rows["fold"] += [fold["fold"]] * len(x_te)
    rows["predicted"] += [classes[i] for i in p.argmax(axis=1)]
    probs.append(p)
    truth += list(y_te)
    decided += list(p.argmax(axis=1))

p = np.vstack(probs)
cols = {
    "window_id": pa.array(rows["window_id"], pa.uint32()),
    "fold": pa.array(rows["fold"], pa.uint32()),
    "predicted": pa.array(rows["predicted"]),
}
for i, name in enumerate(classes):
    cols[f"p_{name}"] = pa.array(p[:, i])
pq.write_table(pa.table(cols), out_path)
print(json.dumps({
    "accuracy": float(np.mean(np.array(truth) == np.array(decided))),
    "windows": len(truth),
    "shape": [t, c],
    "alphas": alphas,
    "fit_s": fits,
    "predict_s": predicts,
    "fit_predict_total_s": float(sum(fits) + sum(predicts)),
}))
