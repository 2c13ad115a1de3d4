"""aeon 1.6's MiniRocket and scikit-learn's RidgeClassifierCV for tests/testsuite/golden/minirocket.rs.

Usage: ref_minirocket.py IN.json OUT.json

IN: {"dilations": [[n_timepoints, n_features, max_dilations], ...],
     "quantiles": n,
     "transforms": [{"fit_x": [[[...]]] (1 x C x T), "x": [[[...]]] (n x C x T),
                     "n_kernels": k, "seed": s}, ...],
     "ridge": [{"x": [[...]], "y": [...], "test_x": [[...]],
                "standardize": true (default; false: the ridge on x as it is)}, ...]}
OUT: {"indices": [[a, b, c], ...] (the 84 kernels),
      "dilations": [{"dilations": [...], "features_per_dilation": [...]}, ...],
      "quantiles": [...],
      "transforms": [{"channels_per_combination", "channel_indices", "dilations",
                      "features_per_dilation", "biases", "features"}, ...],
      "ridge": [{"alpha", "loo_mse": [per alpha], "decision": [[...]], "predicted": [...]}]}

The transforms are fitted on one series (aeon's bias fit then draws that series for every
kernel, so its biases do not depend on numpy's random draws) and applied to `x`.
"""
import json
import sys

import numpy as np
from aeon.transformations.collection.convolution_based import MiniRocket
from aeon.transformations.collection.convolution_based._minirocket import (
    _fit_dilations,
    _quantiles,
)
from sklearn.linear_model import RidgeClassifierCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler


def transform(case):
    fit_x = np.asarray(case["fit_x"], dtype=np.float32)
    x = np.asarray(case["x"], dtype=np.float32)
    mr = MiniRocket(n_kernels=case["n_kernels"], random_state=case["seed"])
    mr.fit(fit_x)
    per_comb, channels, dilations, per_dilation, biases = mr.parameters
    features = np.asarray(mr.transform(x), dtype=np.float64)
    return {
        "channels_per_combination": per_comb.tolist(),
        "channel_indices": channels.tolist(),
        "dilations": dilations.tolist(),
        "features_per_dilation": per_dilation.tolist(),
        "biases": [float(b) for b in biases],
        "features": features.tolist(),
    }


def ridge(case):
    x, y = np.asarray(case["x"]), np.asarray(case["y"])
    alphas = np.logspace(-3, 3, 10)
    steps = [StandardScaler()] if case.get("standardize", True) else []
    model = make_pipeline(
        *steps, RidgeClassifierCV(alphas=alphas, store_cv_results=True)
    )
    model.fit(x, y)
    clf = model[-1]
    # cv_results_: squared LOO errors, (n, targets, alphas) or (n, alphas).
    cv = clf.cv_results_.reshape(len(x), -1, len(alphas))
    test = np.asarray(case["test_x"])
    decision = model.decision_function(test)
    if decision.ndim == 1:
        decision = np.stack([-decision, decision], axis=1)
    return {
        "alpha": float(clf.alpha_),
        "loo_mse": cv.mean(axis=(0, 1)).tolist(),
        "decision": decision.tolist(),
        "predicted": model.predict(test).tolist(),
    }


def main():
    with open(sys.argv[1]) as f:
        inp = json.load(f)
    out = {
        "indices": MiniRocket._indices.tolist(),
        "dilations": [],
        "quantiles": [float(q) for q in _quantiles(inp["quantiles"])],
        "transforms": [transform(c) for c in inp["transforms"]],
        "ridge": [ridge(c) for c in inp["ridge"]],
    }
    for t, n, m in inp["dilations"]:
        d, f = _fit_dilations(t, n, m)
        out["dilations"].append(
            {"dilations": d.tolist(), "features_per_dilation": f.tolist()}
        )
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
