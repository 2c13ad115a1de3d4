"""aeon 1.6's MultiRocket and scikit-learn's RidgeClassifierCV on given features (as
MultiRocketHydraClassifier fits it) for tests/testsuite/golden/mr_hydra.rs.

Usage: ref_multirocket.py IN.json OUT.json

IN: {"transforms": [{"fit_x": [[[...]]] (1 x C x T), "x": [[[...]]] (n x C x T),
                     "n_kernels": k, "seed": s}, ...],
     "ridge": [{"x": [[...]], "y": [...], "test_x": [[...]], "standardize": false}, ...]}
OUT: {"transforms": [{"base": {...}, "diff": {...}, "features": [[...]]}, ...],
      "ridge": [as ref_minirocket.py's]}
with each parameter set as {"channels_per_combination", "channel_indices", "dilations",
"features_per_dilation", "biases"} (univariate: one channel per combination, channel 0).

The transforms are fitted on one series (the bias fit then draws that series for every
kernel, so the biases do not depend on numpy's random draws) and applied to `x`.
"""
import json
import sys

import numpy as np
from aeon.transformations.collection.convolution_based import MultiRocket
from ref_minirocket import ridge


def parameters(p):
    if len(p) == 3:  # univariate: (dilations, features per dilation, biases)
        dilations, per_dilation, biases = p
        per_comb = np.ones(84 * len(dilations), dtype=np.int32)
        channels = np.zeros(84 * len(dilations), dtype=np.int32)
    else:
        per_comb, channels, dilations, per_dilation, biases = p
    return {
        "channels_per_combination": per_comb.tolist(),
        "channel_indices": channels.tolist(),
        "dilations": dilations.tolist(),
        "features_per_dilation": per_dilation.tolist(),
        "biases": [float(b) for b in biases],
    }


def transform(case):
    fit_x = np.asarray(case["fit_x"], dtype=np.float32)
    x = np.asarray(case["x"], dtype=np.float32)
    mr = MultiRocket(n_kernels=case["n_kernels"], random_state=case["seed"])
    if fit_x.shape[:2] == (1, 1):
        # aeon squeezes one univariate series to 1-D and fails; two copies of it give
        # the same biases (every draw picks the same series).
        fit_x = np.concatenate([fit_x, fit_x])
    mr.fit(fit_x)
    features = np.asarray(mr.transform(x), dtype=np.float64)
    return {
        "base": parameters(mr.parameter),
        "diff": parameters(mr.parameter1),
        "features": features.tolist(),
    }


def main():
    with open(sys.argv[1]) as f:
        inp = json.load(f)
    out = {
        "transforms": [transform(c) for c in inp["transforms"]],
        "ridge": [ridge(c) for c in inp["ridge"]],
    }
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
