#!/usr/bin/env bash
# Runs every shipped task (benchmarks/tasks/) and publishes its board in leaderboards/:
# fetches the Vulpi recordings of paper 001 (`terrabench fetch vulpi`, or from a mirror:
# TERRABENCH_MIRROR), converts earthlib (EARTHLIB=the earthlib 1.1.0 library folder), runs the Vulpi
# partition, grouped and MW-sweep tasks, the earthlib spectra, the synthetic demo and paper
# 000's visual track on the demo's data, and submits each run to a
# fresh board (--force: the published board is replaced whole; re-scored from the
# prediction files, then rendered), then reproduces entries of each board from their
# recipes (`leaderboard reproduce`: byte-identical prediction files, docs/trust.md),
# signing each attempt with SIGN=path/to/maintainer.key when given (its public key in
# leaderboards/keys/; unsigned attempts are kept but leave the entries re-scored).
# Runs land in out/runs/ (override with OUT=...). BOARDS="vulpi-partition ..." publishes
# only those. About 45 minutes on 2 cores. Build on a committed tree: the boards record
# the binary's code version (`-dirty` otherwise).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${OUT:-out}
if [ -z "${EARTHLIB:-}" ] || [ ! -d "$EARTHLIB" ]; then
  echo "error: set EARTHLIB to the earthlib 1.1.0 library folder (spectra.sli, spectra.csv): the earthlib task needs it" >&2
  exit 1
fi
BOARDS=${BOARDS:-vulpi-partition vulpi-grouped vulpi-mw-sweep earthlib-spectra synth-default synth-visual}
# TB=path/to/terrabench uses that binary; otherwise it is built (--workspace: the feature
# set the tests build with, so nothing is rebuilt twice).
if [ -z "${TB:-}" ]; then
  cargo build --release --workspace --bins
fi
tb=${TB:-target/release/terrabench}
mkdir -p "$OUT/runs"
# The Vulpi tasks name their dataset by catalogue name: fetched into the cache (a
# deterministic conversion: the content hash the committed split files name).
$tb fetch vulpi
$tb convert "$EARTHLIB" --format envi-sli --exclude LEVEL_4=simulated \
    --out out/earthlib --name earthlib --force
$tb split out/earthlib --protocol grouped --folds 5 --seed 21 --out out/earthlib-grouped.json --force
# Entries re-run from their recipes on each board: the cheap ones, and paper 001's CNN.
declare -A REPRODUCE=(
  [vulpi-partition]="svm-paper001 cnn-paper001-s21 cnn-ensemble-s21 cnn-deep-s21 pnn-paper003 minirocket multirocket-hydra-s21 cnn-multirocket-hydra-s21"
  [vulpi-grouped]="svm-paper001 minirocket"
  [vulpi-mw-sweep]="svm-paper001@1s"
  [earthlib-spectra]="mlp-spectral-s21"
  [synth-default]="svm-paper001 fusion-product"
  [synth-visual]="fmm-paper000 svm-paper000"
)
for task in $BOARDS; do
  if [ "$task" = synth-default ]; then
    $tb demo --out out/demo
    run=out/demo/run
  elif [ "$task" = synth-visual ] && [ ! -d out/demo/dataset ]; then
    echo "error: synth-visual runs on the demo's dataset: publish synth-default first (or run terrabench demo)" >&2
    exit 1
  else
    run="$OUT/runs/$task"
    $tb bench "benchmarks/tasks/$task.toml" --out "$run" --force
  fi
  $tb leaderboard init "leaderboards/$task" --task "benchmarks/tasks/$task.toml" --force
  $tb leaderboard submit "$run" --board "leaderboards/$task"
  for entry in ${REPRODUCE[$task]}; do
    $tb leaderboard reproduce "leaderboards/$task" --entry "$entry" ${SIGN:+--sign "$SIGN"}
  done
  $tb leaderboard verify "leaderboards/$task"
done
echo "boards: leaderboards/{$(echo $BOARDS | tr ' ' ',')}/index.html"
