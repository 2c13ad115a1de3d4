"""Makes tests/fixtures/hydra.json: aeon 1.6's HydraTransformer and _SparseScaler on a few
small problems, for tests/testsuite/golden/mr_hydra.rs.

Usage: make_hydra_fixtures.py OUT.json

aeon's Hydra needs torch (several GB from PyPI with its CUDA wheels), so the test reads
this committed file instead of running aeon; torch is needed only to remake it. Per case:
the series (n x C x T, float32), the drawn kernels (`W`, flattened in aeon's order
[dilation][representation][group * k + kernel][9]), the channels of every group (`idx`,
concatenated over dilations: [dilation][representation][group][channels]), aeon's
features of the series, and the _SparseScaler fitted on them and applied to them.
"""
import json
import sys

import aeon
import numpy as np
import torch
from aeon.classification.convolution_based._hydra import _SparseScaler
from aeon.transformations.collection.convolution_based._hydra import HydraTransformer

# (channels, timepoints, n_kernels, n_groups, series, seed, integer-valued)
CASES = [
    (1, 30, 8, 64, 4, 1, False),
    (3, 40, 4, 8, 5, 2, True),
    (10, 85, 8, 64, 3, 3, False),  # the Vulpi window: 85 samples x 10 channels
]


def short(a):
    """float32 values as their shortest decimals (they read back as the same float32)."""
    return [float(str(v)) for v in np.asarray(a, dtype=np.float32).reshape(-1)]


def rows(a):
    return [short(r) for r in np.asarray(a)]


def case(c, t, k, g, n, seed, integer):
    rng = np.random.default_rng(seed)
    if integer:
        x = rng.integers(-9, 10, size=(n, c, t)).astype(np.float32)
    else:
        x = rng.standard_normal((n, c, t)).astype(np.float32)
    tr = HydraTransformer(n_kernels=k, n_groups=g, random_state=seed)
    tr.fit(x)
    h = tr._hydra
    features = tr.transform(x)
    scaler = _SparseScaler()
    scaled = scaler.fit_transform(features)
    idx = torch.stack(h.idx)  # [dilation][representation][group][channels]
    return {
        "n_channels": c,
        "n_timepoints": t,
        "n_kernels": k,
        "n_groups": g,
        "x": rows(x.reshape(n, -1)),
        "dilations": h.dilations.tolist(),
        "weights": short(h.W.numpy()),
        "channels_per_group": int(idx.shape[-1]),
        "channels": idx.reshape(-1).tolist(),
        "features": rows(features.numpy()),
        "scaled": rows(scaled.numpy()),
    }


def main():
    out = {
        "made_by": f"aeon {aeon.__version__}, torch {torch.__version__}",
        "cases": [case(*c) for c in CASES],
    }
    with open(sys.argv[1], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
