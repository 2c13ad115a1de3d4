#!/usr/bin/env bash
# The README's main job (for now): build terrabench, convert the real Vulpi recordings of
# paper 001 into a dataset, inspect it, write the partition and grouped split files, and
# run paper 001's SVM baseline over the fixed folds.
# Outputs land in out/ (override with OUT=...). Needs ../shared/data/vulpi.
set -euo pipefail
cd "$(dirname "$0")/.."
SRC=${SRC:-../shared/data/vulpi}
OUT=${OUT:-out}
if [ ! -d "$SRC" ]; then
  echo "error: $SRC is absent: the main job needs the Vulpi recordings (see README, 'Data')" >&2
  exit 1
fi
cargo build --release -p terrabench
tb=target/release/terrabench
mkdir -p "$OUT"
$tb convert "$SRC" --format csv-runs --out "$OUT/vulpi" --name vulpi --force
$tb inspect "$OUT/vulpi"
$tb split "$OUT/vulpi" --protocol partition --partition-s 5 --folds 5 --seed 21 --out "$OUT/vulpi-partition.json" --force
$tb split "$OUT/vulpi" --protocol grouped --folds 5 --seed 21 --out "$OUT/vulpi-grouped.json" --force
$tb bench "$OUT/vulpi" --split "$OUT/vulpi-partition.json" --model svm-paper001
echo "dataset: $OUT/vulpi   splits: $OUT/vulpi-partition.json, $OUT/vulpi-grouped.json"
