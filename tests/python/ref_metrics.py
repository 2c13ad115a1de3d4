"""scikit-learn reference of the classification metrics, for tests/testsuite/golden/metrics.rs.

Usage: ref_metrics.py IN.json OUT.json
IN:  {"cases": [{"k": K, "truth": [t, ...], "pred": [p or null, ...]}, ...]}
     classes are 0..K-1; null is a window the model declined to classify.
OUT: {"cases": [{"accuracy": a, "macro_f1": f, "balanced_accuracy": b,
                 "precision": [...], "recall": [...],
                 "f1": [...], "support": [...], "specificity": [...],
                 "confusion": [[...] K rows of K + 1 columns]}, ...]}

A declined window becomes the extra label K, which no window truly has:
- accuracy_score counts it wrong (K never equals the truth);
- precision_recall_fscore_support(labels=range(K)) keeps it in the support and recall of
  its true class (a false negative) and out of every class's precision (it predicts none
  of them), which is terrabench's rule;
- confusion_matrix is asked for labels=range(K + 1): with labels=range(K) scikit-learn
  would drop the declined windows altogether. Row K (true label K) is all zeros and is
  dropped; column K is terrabench's "declined" column.
Specificity TN / (TN + FP) per class is computed here from that confusion matrix over
all windows: negatives are the windows of other classes, FP those of them predicted as
the class.

Balanced accuracy is balanced_accuracy_score(y_true, y_pred): the mean recall over the
labels with a true sample, so the declined label K (never true) and a class that is only
predicted are left out, while a declined window stays a miss of its true class.

Macro-F1 (terrabench's one definition, pooled, per fold and in the bootstrap) is
f1_score(labels=sorted(set(y_true) | set(p for p in y_pred if p is not declined)),
average="macro", zero_division=0): the classes present among the windows' true labels or
non-declined predictions. The optional inputs check it and the clustered McNemar test:

IN  "folded": [{"k": K, "truth": [...], "pred": [...], "fold": [f, ...], "subset": [i, ...]}]
OUT "folded": [{"pooled": f, "folds": [f of fold 0, 1, ...], "subset": f of the windows
                 `subset` (indices, repeats allowed: a bootstrap resample),
                 "fixed": f of `subset` over the fixed label set L = the classes of the
                 whole truth (terrabench's bootstrap resamples):
                 f1_score(labels=L, average="macro", zero_division=0),
                 "balanced": {"pooled": b, "folds": [...], "subset": b}}]
IN  "paired": [{"truth": [...], "a": [p or null, ...], "b": [...], "groups": [g, ...]}]
OUT "paired": [{"recordings": K, "only_a": b, "only_b": c, "statistic": X2, "p": p}]

The clustered McNemar test of Durkalski et al. (2003) over the recordings (groups):
X2 = (sum_k (b_k - c_k))^2 / sum_k (b_k - c_k)^2 with b_k / c_k the windows of recording k
that only a / only b gets right, p = scipy.stats.chi2.sf(X2, 1); by definition X2 = 0,
p = 1 when there are fewer than two recordings or every b_k = c_k.
"""
import json
import sys
import warnings

import numpy as np
from scipy.stats import chi2
from sklearn.metrics import (
    accuracy_score,
    balanced_accuracy_score,
    confusion_matrix,
    f1_score,
    precision_recall_fscore_support,
)


def encode(k, pred):
    """Decisions with a declined window (null) as the label k, which no window truly has."""
    return np.asarray([k if p is None else p for p in pred], dtype=int)


def macro_f1(k, y_true, y_pred):
    """Mean F1 over the classes among the true labels or the non-declined predictions."""
    present = sorted(set(y_true.tolist()) | set(p for p in y_pred.tolist() if p != k))
    if not present:
        return 0.0
    return float(f1_score(y_true, y_pred, labels=present, average="macro", zero_division=0))


def balanced(y_true, y_pred):
    """balanced_accuracy_score, without its warning about predicted labels that are never
    true (the declined label, a class only predicted): leaving them out is the definition."""
    if len(y_true) == 0:
        return 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return float(balanced_accuracy_score(y_true, y_pred))


def one(case):
    k = case["k"]
    y_true = np.asarray(case["truth"], dtype=int)
    y_pred = encode(k, case["pred"])
    labels = list(range(k))
    precision, recall, f1, support = precision_recall_fscore_support(
        y_true, y_pred, labels=labels, average=None, zero_division=0
    )
    macro = macro_f1(k, y_true, y_pred)
    cm = confusion_matrix(y_true, y_pred, labels=list(range(k + 1)))
    assert cm[k].sum() == 0
    n = len(y_true)
    specificity = []
    for c in range(k):
        negatives = n - cm[c].sum()
        fp = cm[:, c].sum() - cm[c, c]
        specificity.append(0.0 if negatives == 0 else float((negatives - fp) / negatives))
    return {
        "accuracy": float(accuracy_score(y_true, y_pred)),
        "macro_f1": float(macro),
        "balanced_accuracy": balanced(y_true, y_pred),
        "precision": [float(v) for v in precision],
        "recall": [float(v) for v in recall],
        "f1": [float(v) for v in f1],
        "support": [int(v) for v in support],
        "specificity": specificity,
        "confusion": cm[:k].astype(int).tolist(),
    }


def folded(case):
    k = case["k"]
    y_true = np.asarray(case["truth"], dtype=int)
    y_pred = encode(k, case["pred"])
    fold = np.asarray(case["fold"], dtype=int)
    subset = np.asarray(case["subset"], dtype=int)
    def each(metric):
        return {
            "pooled": metric(y_true, y_pred),
            "folds": [metric(y_true[fold == f], y_pred[fold == f]) for f in range(fold.max() + 1)],
            "subset": metric(y_true[subset], y_pred[subset]),
        }

    out = each(lambda t, p: macro_f1(k, t, p))
    fixed = sorted(set(y_true.tolist()))
    out["fixed"] = float(
        f1_score(y_true[subset], y_pred[subset], labels=fixed, average="macro", zero_division=0)
    )
    out["balanced"] = each(balanced)
    return out


def paired(case):
    y_true = np.asarray(case["truth"], dtype=float)
    # A declined window (null, NaN here) equals no class: it is never right.
    right_a = np.asarray([np.nan if p is None else p for p in case["a"]], dtype=float) == y_true
    right_b = np.asarray([np.nan if p is None else p for p in case["b"]], dtype=float) == y_true
    groups = np.asarray(case["groups"])
    recordings = np.unique(groups)
    b = np.array([np.sum(right_a[groups == g] & ~right_b[groups == g]) for g in recordings])
    c = np.array([np.sum(~right_a[groups == g] & right_b[groups == g]) for g in recordings])
    d = (b - c).astype(float)
    if len(recordings) < 2 or np.sum(d**2) == 0:
        statistic, p = 0.0, 1.0
    else:
        statistic = float(np.sum(d) ** 2 / np.sum(d**2))
        p = float(chi2.sf(statistic, 1))
    return {
        "recordings": int(len(recordings)),
        "only_a": int(b.sum()),
        "only_b": int(c.sum()),
        "statistic": statistic,
        "p": p,
    }


def main():
    with open(sys.argv[1]) as f:
        p = json.load(f)
    out = {"cases": [one(c) for c in p["cases"]]}
    out["folded"] = [folded(c) for c in p.get("folded", [])]
    out["paired"] = [paired(c) for c in p.get("paired", [])]
    with open(sys.argv[2], "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main()
