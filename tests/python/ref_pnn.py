"""Independent numpy PNN of paper 003 for tests/testsuite/golden/pnn.rs.

Paper 003 (DuPont et al., eq. 6-8): rows (optionally z-scored on the training rows first,
sample std, constant columns dropped) are normalised to unit length; the activation of
pattern j for query t is exp(-(1 - t.t_j) / sigma^2); a class's density is the mean
activation over its patterns; equal priors, the first class wins ties. sigma is chosen on
a grid by leave-one-group-out (a query never sees the patterns of its own group): the
largest sigma among those with the most correct held-out decisions. The "unclassifiable"
threshold is the floor(n * q)-th smallest held-out winning log density at that sigma; a
test row whose winning log density is below it is declined (-1).

Usage: ref_pnn.py IN.json OUT.json

IN: {"x": [[...], ...] (every row once), "y": [...], "groups": [...], "n_classes": K,
     "problems": [{"fit_rows": [...], "test_rows": [...], "sigma_grid": [...],
                   "reject_quantile": q, "standardize": bool}, ...]}
OUT: {"results": [{"sigma_index": i, "held_out_correct": [per sigma], "decisions": [...],
                   "margins": [...]}, ...]}
    decisions: per test row, the class or -1 (declined). margins: per test row, the smaller
    of the gap between the two best log densities and the gap between the winning log
    density and the threshold (how near the decision was to changing).
"""
import json
import sys

import numpy as np


def unit(z):
    n = np.linalg.norm(z, axis=1, keepdims=True)
    return np.where(n > 0, z / np.where(n > 0, n, 1.0), 0.0)


def log_class_densities(dist, labels, include, k, sigma):
    """Per query row, per class: log of the mean of exp(-dist / sigma^2) over the
    included patterns of that class (-inf for none). Terms are shifted by the row's
    largest included one, so the winning classes never underflow."""
    a = np.where(include, -dist / sigma**2, -np.inf)
    m = a.max(axis=1, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    onehot = (labels[:, None] == np.arange(k)[None, :]).astype(np.float64)
    sums = np.exp(a - m) @ onehot
    counts = include.astype(np.float64) @ onehot
    with np.errstate(divide="ignore"):
        out = np.log(sums) + m - np.log(counts)
    return np.where(counts > 0, out, -np.inf)


def pnn(train_x, train_y, groups, test_x, k, grid, q, standardize):
    train_x = np.asarray(train_x, dtype=np.float64)
    test_x = np.asarray(test_x, dtype=np.float64)
    y = np.asarray(train_y, dtype=np.int64)
    g = np.asarray(groups, dtype=np.int64)
    if standardize:
        mu = train_x.mean(axis=0)
        sd = train_x.std(axis=0, ddof=1)
        keep = sd > 1e-12 * (1.0 + np.abs(mu))
        f = lambda x: (x[:, keep] - mu[keep]) / sd[keep]
    else:
        f = lambda x: x
    p = unit(f(train_x))
    t = unit(f(test_x))
    d_train = 1.0 - p @ p.T
    include = g[:, None] != g[None, :]
    correct, wins = [], []
    for s in grid:
        ld = log_class_densities(d_train, y, include, k, s)
        w = ld.argmax(axis=1)
        best = ld[np.arange(len(y)), w]
        correct.append(int(((w == y) & np.isfinite(best)).sum()))
        wins.append(best)
    correct_arr = np.asarray(correct)
    best_i = int(np.flatnonzero(correct_arr == correct_arr.max())[-1])
    won = np.sort(wins[best_i][np.isfinite(wins[best_i])])
    thr = won[min(int(len(won) * q), len(won) - 1)] if q > 0 and len(won) else -np.inf
    ld = log_class_densities(1.0 - t @ p.T, y, np.ones((len(t), len(y)), bool), k, grid[best_i])
    order = np.sort(ld, axis=1)
    w = ld.argmax(axis=1)
    top = ld[np.arange(len(t)), w]
    decisions = np.where(np.isfinite(top) & (top >= thr), w, -1)
    margins = np.minimum(order[:, -1] - order[:, -2], np.abs(top - thr))
    return {
        "sigma_index": best_i,
        "held_out_correct": correct,
        "decisions": decisions.tolist(),
        "margins": margins.tolist(),
    }


def main():
    with open(sys.argv[1]) as f:
        inp = json.load(f)
    x = np.asarray(inp["x"], dtype=np.float64)
    y = np.asarray(inp["y"], dtype=np.int64)
    g = np.asarray(inp["groups"], dtype=np.int64)
    results = []
    for p in inp["problems"]:
        fit, test = np.asarray(p["fit_rows"]), np.asarray(p["test_rows"])
        results.append(pnn(x[fit], y[fit], g[fit], x[test], inp["n_classes"],
                           p["sigma_grid"], p["reject_quantile"], p["standardize"]))
    with open(sys.argv[2], "w") as f:
        json.dump({"results": results}, f)


if __name__ == "__main__":
    main()
