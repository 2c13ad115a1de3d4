"""Reference log-likelihoods for tests/testsuite/golden/mixture.rs.

Usage: ref_mixture.py IN.json OUT.json
IN: {"x": [[...], ...], "lengths": [...], "weights": [...], "means": [[...]], "covs": [[[...]]],
     "start": [...], "trans": [[...]]}
OUT: {"gmm_score_samples": [...], "hmm_score": float}
"""
import json
import sys

import numpy as np
from hmmlearn.hmm import GaussianHMM
from sklearn.mixture import GaussianMixture
from sklearn.mixture._gaussian_mixture import _compute_precision_cholesky


def main():
    with open(sys.argv[1]) as f:
        p = json.load(f)
    x = np.asarray(p["x"], dtype=np.float64)
    means = np.asarray(p["means"], dtype=np.float64)
    covs = np.asarray(p["covs"], dtype=np.float64)
    k = len(p["weights"])
    gmm = GaussianMixture(n_components=k, covariance_type="full")
    gmm.weights_ = np.asarray(p["weights"], dtype=np.float64)
    gmm.means_ = means
    gmm.covariances_ = covs
    gmm.precisions_cholesky_ = _compute_precision_cholesky(covs, "full")
    hmm = GaussianHMM(n_components=k, covariance_type="full", init_params="", params="")
    hmm.startprob_ = np.asarray(p["start"], dtype=np.float64)
    hmm.transmat_ = np.asarray(p["trans"], dtype=np.float64)
    hmm.means_ = means
    hmm.covars_ = covs
    out = {
        "gmm_score_samples": gmm.score_samples(x).tolist(),
        "hmm_score": float(hmm.score(x, lengths=p["lengths"])),
    }
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
