"""scikit-learn on a task's moments features, scored and put on a board.

    python3 python/examples/sklearn_moments.py benchmarks/tasks/vulpi-partition.toml out/python-sklearn

Trains a random forest per fold on the training and validation windows (the forest
selects nothing, so validation is training data here), predicts each fold's test
windows, scores them exactly as `terrabench score` does, writes the run directory
OUT/run and submits it to a fresh board OUT/board.
"""

import sys
import time
from pathlib import Path

import numpy as np
from sklearn.ensemble import RandomForestClassifier

import terrabench as tb


def main(task_path: str, out: str) -> None:
    started = time.perf_counter()
    task = tb.Task(task_path, features="moments")
    loaded = time.perf_counter() - started
    predictions = {}
    for fold in task.folds:
        x = np.vstack([fold.train.x, fold.validation.x])
        y = np.concatenate([fold.train.y, fold.validation.y])
        model = RandomForestClassifier(n_estimators=100, random_state=0, n_jobs=1).fit(x, y)
        p = np.zeros((len(fold.test), len(task.classes)))
        p[:, model.classes_] = model.predict_proba(fold.test.x)
        predictions[fold.index] = (fold.test.window_ids, p)
    results = task.score(predictions, name="sklearn-rf-moments")
    print(tb.publish(results, Path(out) / "run", Path(out) / "board", task_path), end="")
    print(f"{results} (task loaded in {loaded:.1f} s, {time.perf_counter() - started:.1f} s in all)")


if __name__ == "__main__":
    main(*sys.argv[1:3])
