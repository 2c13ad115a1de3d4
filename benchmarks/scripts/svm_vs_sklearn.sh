#!/usr/bin/env bash
# SVM fit time and accuracy against scikit-learn's SVC on identical feature matrices:
# the Rust example writes 5 folds of Vulpi-sized moment features (seeded), fits them with
# the scikit-learn-equivalent svm-paper001 configuration and exports the matrices; the
# Python side fits StandardScaler + SVC(poly 4, coef0 1, gamma 'scale', C 100, OvO) on the
# same matrices and prints both fit times, their ratio and per-fold accuracies.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-target/svm_fit_timing}
cargo run --release -q -p terrabench-models --example svm_fit_timing -- "$OUT"
python3 tests/python/svm_fit_timing.py "$OUT/folds.json"
