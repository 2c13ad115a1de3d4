"""Independent references for paper 002's pipeline (tests/testsuite/scenes.rs): colour-science's
L*a*b*, scikit-image's SLIC, scikit-learn's adjusted Rand index, scipy's Spearman rho.

Usage: ref_scenes.py IN.json OUT.json
IN: {"rgb": [[r, g, b], ...] (sRGB in [0, 1]),
     "slic": [{"width": W, "height": H, "channels": C, "pixels": [...] (row-major, C per pixel),
               "k": K, "p": P, "iterations": I}, ...],
     "ari": [[labels_a, labels_b], ...], "spearman": [[x, y], ...]}
OUT: {"lab": [[L, a, b], ...] (0-100 scale), "slic": [[label, ...], ...],
      "ari": [float, ...], "spearman": [float or null, ...]}
"""
import json
import math
import sys
import warnings

import numpy as np
from scipy import stats
from sklearn.metrics import adjusted_rand_score


def slic_labels(job):
    from skimage.segmentation import slic

    h, w, c = job["height"], job["width"], job["channels"]
    img = np.asarray(job["pixels"], dtype=np.float64).reshape(h, w, c)
    # skimage rescales the image to [0, 1] by its global range R before dividing colour
    # by `compactness`; D_sk^2 = dE^2 / (R c)^2 + (ds / S)^2, which is paper 002's eq. 5
    # (dE^2 + (ds / S)^2 p^2, up to a factor) for c = p / R.
    span = float(img.max() - img.min()) or 1.0
    labels = slic(
        img,
        n_segments=int(round(h * w / job["k"])),
        compactness=job["p"] / span,
        max_num_iter=job["iterations"],
        sigma=0,
        convert2lab=False,
        enforce_connectivity=True,
        channel_axis=-1,
        start_label=0,
    )
    return labels.ravel().tolist()


def main():
    src, dst = sys.argv[1], sys.argv[2]
    with open(src) as f:
        inp = json.load(f)
    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import colour

        rgb = np.asarray(inp["rgb"], dtype=np.float64)
        # colour.convert works on the [0, 1] scale: L*a*b* / 100.
        out["lab"] = (colour.convert(rgb, "sRGB", "CIE Lab") * 100).tolist()
        out["slic"] = [slic_labels(job) for job in inp["slic"]]
        out["ari"] = [float(adjusted_rand_score(a, b)) for a, b in inp["ari"]]
        rho = []
        for x, y in inp["spearman"]:
            r = stats.spearmanr(x, y).statistic
            rho.append(None if math.isnan(r) else float(r))
        out["spearman"] = rho
    with open(dst, "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
