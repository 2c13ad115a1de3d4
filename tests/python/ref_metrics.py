"""scikit-learn reference of the classification metrics, for tests/golden_metrics.rs.

Usage: ref_metrics.py IN.json OUT.json
IN:  {"cases": [{"k": K, "truth": [t, ...], "pred": [p or null, ...]}, ...]}
     classes are 0..K-1; null is a window the model declined to classify.
OUT: {"cases": [{"accuracy": a, "macro_f1": f, "precision": [...], "recall": [...],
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
"""
import json
import sys

import numpy as np
from sklearn.metrics import accuracy_score, confusion_matrix, f1_score, precision_recall_fscore_support


def one(case):
    k = case["k"]
    y_true = np.asarray(case["truth"], dtype=int)
    y_pred = np.asarray([k if p is None else p for p in case["pred"]], dtype=int)
    labels = list(range(k))
    precision, recall, f1, support = precision_recall_fscore_support(
        y_true, y_pred, labels=labels, average=None, zero_division=0
    )
    macro = f1_score(y_true, y_pred, labels=labels, average="macro", zero_division=0)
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
        "precision": [float(v) for v in precision],
        "recall": [float(v) for v in recall],
        "f1": [float(v) for v in f1],
        "support": [int(v) for v in support],
        "specificity": specificity,
        "confusion": cm[:k].astype(int).tolist(),
    }


def main():
    with open(sys.argv[1]) as f:
        p = json.load(f)
    with open(sys.argv[2], "w") as f:
        json.dump({"cases": [one(c) for c in p["cases"]]}, f)


if __name__ == "__main__":
    main()
