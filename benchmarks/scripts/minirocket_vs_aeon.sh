#!/usr/bin/env bash
# MiniRocket in Rust (`minirocket` preset) against aeon 1.6's MiniRocket + StandardScaler +
# RidgeClassifierCV on the same windows, same run, same machine: the Vulpi partition task
# (its committed split, MW 1.7 s) with IMU only and with IMU + wheel (wheel channels
# interpolated onto the IMU clock). Per variant: a task file in $OUT with that sensor list,
# `terrabench export --features imu-clock-sequence` (the Rust preset's own input rows),
# aeon per fold on the export (benchmarks/scripts/minirocket_aeon.py), its predictions
# scored by `terrabench score`, then `terrabench bench` of the Rust preset. Prints both
# pooled accuracies and both 5-fold fit + predict times (sum over folds).
# SEEDS="22 23": also both accuracies at those seeds (the two draw channel combinations and
# bias series with different generators, so one seed's difference is partly the draw);
# SEEDS_ONLY=1 skips the seed-21 comparison.
# PRESET=multirocket-hydra: the `multirocket-hydra` preset against aeon's
# MultiRocketHydraClassifier (needs torch) instead; VARIANTS="imu-wheel" runs one variant.
set -euo pipefail
cd "$(dirname "$0")/../.."
PRESET=${PRESET:-minirocket}
OUT=${OUT:-target/$PRESET-vs-aeon}
cargo build --release -q --workspace --bins
tb=${CARGO_TARGET_DIR:-target}/release/terrabench
mkdir -p "$OUT"
root=$(pwd)
[ -f out/vulpi/dataset.json ] || $tb fetch vulpi --out out/vulpi >/dev/null
for variant in ${VARIANTS:-imu imu-wheel}; do
  sensors='["imu"]'
  [ "$variant" = imu-wheel ] && sensors='["imu", "wheel"]'
  task="$OUT/vulpi-partition-$variant.toml"
  cat > "$task" <<TOML
name = "vulpi-partition-$variant"
description = 'Vulpi partition task (benchmarks/tasks/vulpi-partition.toml), sensors $sensors'

[dataset]
path = "$root/out/vulpi"

[split]
path = "$root/benchmarks/tasks/splits/vulpi-partition.json"

[windows]
length_s = [1.7]
stride_s = 0.1
balancing = "per-class"
sensors = $sensors
alignment = "native-interval"
normalization = "training-only"

[[models]]
preset = "$PRESET"
TOML
  $tb export "$task" --out "$OUT/export-$variant" --features imu-clock-sequence --force >/dev/null
  for seed in ${SEEDS:-}; do
    python3 benchmarks/scripts/minirocket_aeon.py "$OUT/export-$variant" "$OUT/aeon-$variant-s$seed.parquet" \
      "$seed" "$PRESET" > /dev/null
    aeon=$($tb score "$task" --predictions "$OUT/aeon-$variant-s$seed.parquet" \
      --out "$OUT/run-aeon-$variant-s$seed" --name "aeon-$PRESET" --force --json |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["entries"][0]["scores"]["pooled"]["accuracy"])')
    rust=$($tb bench "$task" --out "$OUT/run-rust-$variant-s$seed" --seed "$seed" --force >/dev/null &&
      python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["entries"][0]["scores"]["pooled"]["accuracy"])' \
        "$OUT/run-rust-$variant-s$seed/results.json")
    echo "$variant seed $seed: aeon $aeon, Rust $rust"
  done
  [ -n "${SEEDS_ONLY:-}" ] && continue
  python3 benchmarks/scripts/minirocket_aeon.py "$OUT/export-$variant" "$OUT/aeon-$variant.parquet" \
    21 "$PRESET" > "$OUT/aeon-$variant.json"
  $tb score "$task" --predictions "$OUT/aeon-$variant.parquet" --out "$OUT/run-aeon-$variant" \
    --name "aeon-$PRESET" --force >/dev/null
  $tb bench "$task" --out "$OUT/run-rust-$variant" --force >/dev/null
  python3 - "$OUT" "$variant" "$PRESET" <<'PY'
import json, sys
out, v, preset = sys.argv[1], sys.argv[2], sys.argv[3]
aeon = json.load(open(f"{out}/aeon-{v}.json"))
scored = json.load(open(f"{out}/run-aeon-{v}/results.json"))["entries"][0]["scores"]["pooled"]
rust = json.load(open(f"{out}/run-rust-{v}/results.json"))
e = rust["entries"][0]
t = e["timing"]
rust_s = sum(t["fit_s"]) + sum(t["predict_s"])
print(f"{v}: windows {aeon['windows']}, rows [T, C] = {aeon['shape']}")
print(f"  aeon {preset} + ridge: pooled accuracy {100 * scored['accuracy']:.2f} % "
      f"(its own count {100 * aeon['accuracy']:.2f} %), alphas {['%.3g' % a for a in aeon['alphas']]}, "
      f"5-fold fit + predict {aeon['fit_predict_total_s']:.1f} s "
      f"(fit {sum(aeon['fit_s']):.1f} s, predict {sum(aeon['predict_s']):.1f} s)")
print(f"  Rust {preset}: pooled accuracy {100 * e['scores']['pooled']['accuracy']:.2f} %, "
      f"5-fold fit + predict {rust_s:.1f} s (fit {sum(t['fit_s']):.1f} s, predict {sum(t['predict_s']):.1f} s; "
      f"folds in parallel, whole run {rust['timing']['total_s']:.1f} s)")
print(f"  difference {100 * (e['scores']['pooled']['accuracy'] - scored['accuracy']):+.2f} points, "
      f"speed ratio aeon / Rust {aeon['fit_predict_total_s'] / rust_s:.2f}")
for n in e.get("notes", [])[:5]:
    print(f"  rust note: {n}")
PY
done
