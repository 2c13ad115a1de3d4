"""scikit-learn side of models/examples/svm_fit_timing.rs (benchmarks/scripts/svm_vs_sklearn.sh
runs both; docs/performance.md, "SVM fit time against scikit-learn").

Usage: svm_fit_timing.py FOLDS.json
Fits StandardScaler + SVC(poly, degree 4, coef0 1, gamma 'scale', C 100, one-vs-one) on the
folds written by the Rust example and prints fit times, accuracies and the Rust/sklearn ratio.
"""
import json
import sys
import time

import numpy as np
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC


def main():
    with open(sys.argv[1]) as f:
        doc = json.load(f)
    fits, accs = [], []
    for i, fold in enumerate(doc["folds"]):
        tx, ty = np.asarray(fold["train_x"]), np.asarray(fold["train_y"])
        vx, vy = np.asarray(fold["test_x"]), np.asarray(fold["test_y"])
        t0 = time.perf_counter()
        sc = StandardScaler().fit(tx)
        clf = SVC(kernel="poly", degree=4, coef0=1.0, gamma="scale", C=100.0, cache_size=256,
                  decision_function_shape="ovo").fit(sc.transform(tx), ty)
        fit_s = time.perf_counter() - t0
        acc = float((clf.predict(sc.transform(vx)) == vy).mean())
        fits.append(fit_s)
        accs.append(acc)
        print(f"fold {i}: sklearn fit {fit_s * 1e3:.1f} ms ({clf.n_support_.sum()} SV), accuracy {acc * 100:.2f} %, "
              f"rust fit {doc['rust_fit_s'][i] * 1e3:.1f} ms, accuracy {doc['rust_accuracy'][i] * 100:.2f} %")
    rust = sum(doc["rust_fit_s"])
    print(f"fit time summed over folds: sklearn {sum(fits):.3f} s, rust {rust:.3f} s, "
          f"ratio rust/sklearn {rust / sum(fits):.3f}; mean accuracy sklearn {100 * np.mean(accs):.2f} %, "
          f"rust {100 * np.mean(doc['rust_accuracy']):.2f} %")


if __name__ == "__main__":
    main()
