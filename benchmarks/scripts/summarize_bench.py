#!/usr/bin/env python3
"""One summary line of a `terrabench bench --json` report (used by classical_results.sh)."""
import json
import sys

r = json.load(open(sys.argv[1]))
lat = r["latency"]
if "error_unscreened" in r:
    print(f"{r['model']:14} W={r['window_samples']:.0f} windows={r['windows']} "
          f"error={100 * r['error_unscreened']:.2f}% screened={100 * r['error_screened']:.2f}% "
          f"kept={100 * r['kept_fraction']:.1f}% latency_p50={lat['total_p50_ms']:.4f}ms "
          f"p99={lat['total_p99_ms']:.4f}ms fit={r['fit_s']:.3f}s total={r['total_s']:.3f}s")
else:
    folds = " ".join(f"{100 * f['accuracy']:.2f}" for f in r["folds"])
    print(f"{r['model']:14} {r['protocol']:9} pooled={100 * r['pooled_accuracy']:.2f}% "
          f"folds={100 * r['fold_accuracy_mean']:.2f}±{100 * r['fold_accuracy_std']:.2f} [{folds}] "
          f"macroF1={r['pooled']['macro_f1']:.3f} latency_p50={lat['total_p50_ms']:.4f}ms "
          f"p99={lat['total_p99_ms']:.4f}ms (features {lat['features_p50_ms']:.4f}) "
          f"size={r['model_size_bytes']}B total={r['timing']['total_s']:.3f}s")
    for v in r.get("variants", []):
        vf = " ".join(f"{100 * a:.1f}" for a in v["fold_accuracy"])
        print(f"    {v['name']:30} pooled={100 * v['pooled_accuracy']:.2f}% "
              f"macroF1={v['macro_f1']:.3f} [{vf}]")
