"""scikit-learn SVC reference for tests/testsuite/golden/svm.rs and the fit-timing comparison.

Usage: ref_svm.py IN.json OUT.json
IN: {"folds": [{"train_x": [[...]], "train_y": [...], "test_x": [[...]]}, ...],
     "models": [{"kernel": "poly"|"rbf"|"linear", "C": c, "gamma": g, "degree": q, "coef0": c0}, ...]}
OUT: {"pred": [[[...] per fold] per model], "fit_s": [[...] per fold] per model}
"""
import json
import sys
import time

import numpy as np
from sklearn.svm import SVC


def main():
    with open(sys.argv[1]) as f:
        p = json.load(f)
    folds = [(np.asarray(f["train_x"]), np.asarray(f["train_y"]), np.asarray(f["test_x"])) for f in p["folds"]]
    preds, times = [], []
    for m in p["models"]:
        mp, mt = [], []
        for tx, ty, vx in folds:
            clf = SVC(kernel=m["kernel"], C=m["C"], gamma=m["gamma"], degree=m["degree"], coef0=m["coef0"],
                      tol=1e-3, cache_size=256, decision_function_shape="ovo")
            t0 = time.perf_counter()
            clf.fit(tx, ty)
            mt.append(time.perf_counter() - t0)
            mp.append(clf.predict(vx).astype(int).tolist())
        preds.append(mp)
        times.append(mt)
    with open(sys.argv[2], "w") as f:
        json.dump({"pred": preds, "fit_s": times}, f)


if __name__ == "__main__":
    main()
