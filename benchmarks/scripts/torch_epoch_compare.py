#!/usr/bin/env python3
"""Seconds per training epoch: terrabench's burn networks vs the same networks in PyTorch.

Runs `cargo run --release -p terrabench --example epoch_timing` (fold 0's training and
validation windows of a split, cut and featurised as `terrabench bench` does, dumped as
.npy), then trains the same architecture in PyTorch on the same rows with the same loop:
batch size 10, AdamW (lr 1e-3, weight decay 1e-4), gradient clipping by norm 6,
class-weighted cross-entropy, per-channel standardisation fitted on the training rows,
a reshuffle every epoch and a validation pass after every epoch. Prints each run as one
JSON line and a table with the ratio burn / torch (the issue's target: <= 1.5).

    python3 benchmarks/scripts/torch_epoch_compare.py /tmp/tv/vulpi /tmp/tv/partition.json \
        --models cnn-paper001,lstm-paper001 --epochs 10 [--backends flex,ndarray]

`--backends` lists the burn CPU backends to time (TERRABENCH_BACKEND). With `ndarray` in
the list every burn run uses one binary built with `--features terrabench-models/ndarray`
in CARGO_TARGET_DIR=--ndarray-target-dir (default /work/target-ndarray), so flex and
ndarray are timed from the same executable; otherwise the default build is used.

Needs torch and numpy (`pip install torch`; not part of tests/python/requirements.txt).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]


def run_burn(args, model, backend, dump, use_ndarray_build):
    env = dict(os.environ, TERRABENCH_BACKEND=backend)
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "terrabench", "--example", "epoch_timing"]
    if use_ndarray_build:
        env["CARGO_TARGET_DIR"] = args.ndarray_target_dir
        cmd += ["--features", "terrabench-models/ndarray"]
    cmd += ["--", args.dataset, args.split, "--model", model, "--epochs", str(args.epochs),
            "--latency", str(args.latency)]
    if dump is not None:
        cmd += ["--dump", str(dump)]
    print("+", ("CARGO_TARGET_DIR=%s " % env["CARGO_TARGET_DIR"] if use_ndarray_build else "")
          + "TERRABENCH_BACKEND=%s " % backend + " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, cwd=REPO, env=env, check=True, stdout=subprocess.PIPE, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def standardizer(x, period):
    """burn's Normalizer: element j belongs to group j % period; population variance;
    a constant group is centred, not scaled."""
    g = x.astype(np.float64).reshape(x.shape[0], -1, period)
    mean = g.mean(axis=(0, 1))
    var = np.maximum((g * g).mean(axis=(0, 1)) - mean * mean, 0.0)
    inv = np.where(var > 1e-12, 1.0 / np.sqrt(np.maximum(var, 1e-300)), 1.0)
    mean, inv = mean.astype(np.float32), inv.astype(np.float32)

    def apply(rows):
        r = rows.reshape(rows.shape[0], -1, period)
        return ((r - mean) * inv).reshape(rows.shape).astype(np.float32)

    return apply


def torch_net(torch, model, shape, n_classes):
    nn = torch.nn
    if model == "cnn-paper001":
        nw, nf, nc = shape

        class Cnn(nn.Module):
            def __init__(self):
                super().__init__()
                self.norm = nn.BatchNorm2d(nc)
                self.conv = nn.Conv2d(nc, 5, 3, padding="same")
                self.fc = nn.Linear(5 * nw * nf, n_classes)

            def forward(self, x):
                # rows [B, Nwind*Nfreq*Nc] (channel fastest) -> [B, Nc, Nwind, Nfreq]
                x = x.reshape(-1, nw, nf, nc).permute(0, 3, 1, 2)
                x = torch.relu(self.conv(self.norm(x)))
                return self.fc(x.flatten(1))

        return Cnn()
    if model == "lstm-paper001":
        t, nc = shape

        class Lstm(nn.Module):
            def __init__(self):
                super().__init__()
                self.lstm = nn.LSTM(nc, 15, batch_first=True)
                self.fc = nn.Linear(15, n_classes)

            def forward(self, x):
                _, (h, _) = self.lstm(x.reshape(-1, t, nc))
                return self.fc(h[-1])

        return Lstm()
    raise SystemExit(f"unsupported model {model}")


def run_torch(args, model, dump, threads):
    import torch

    torch.set_num_threads(threads)
    torch.manual_seed(21)
    meta = json.loads((dump / "meta.json").read_text())
    shape, k = meta["input_shape"], meta["n_classes"]
    cfg = meta["train"]
    xtr, ytr = np.load(dump / "x_train.npy"), np.load(dump / "y_train.npy").astype(np.int64)
    xva, yva = np.load(dump / "x_val.npy"), np.load(dump / "y_val.npy").astype(np.int64)
    norm = standardizer(xtr, shape[-1])
    xtr_t, xva_t = torch.from_numpy(norm(xtr)), torch.from_numpy(norm(xva))
    ytr_t, yva_t = torch.from_numpy(ytr), torch.from_numpy(yva)
    counts = np.bincount(ytr, minlength=k)
    weights = torch.tensor(len(ytr) / (k * np.maximum(counts, 1)), dtype=torch.float32)

    net = torch_net(torch, model, shape, k)
    opt = torch.optim.AdamW(net.parameters(), lr=cfg["learning_rate"],
                            weight_decay=cfg["weight_decay"])
    ce = torch.nn.CrossEntropyLoss(weight=weights if cfg["class_weights"] else None)
    bs, clip = cfg["batch_size"], cfg["grad_clip_norm"]
    gen = torch.Generator().manual_seed(21)
    epoch_s, history = [], []
    started = time.perf_counter()
    for epoch in range(args.epochs):
        net.train()
        order = torch.randperm(len(ytr), generator=gen)
        loss_sum, ok, seen = 0.0, 0, 0
        for start in range(0, len(order), bs):
            idx = order[start:start + bs]
            if len(idx) < 2:  # batch norm needs two rows (as burn's loop)
                continue
            xb, yb = xtr_t[idx], ytr_t[idx]
            out = net(xb)
            ok += int((out.argmax(1) == yb).sum().item())
            loss = ce(out, yb)
            loss_sum += loss.item() * len(idx)
            seen += len(idx)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            if clip is not None:
                torch.nn.utils.clip_grad_norm_(net.parameters(), clip)
            opt.step()
        net.eval()
        with torch.no_grad():
            logits = torch.cat([net(xva_t[s:s + 512]) for s in range(0, len(yva), 512)])
            val_loss = float(torch.nn.functional.cross_entropy(logits, yva_t))
            val_acc = float((logits.argmax(1) == yva_t).float().mean())
        now = time.perf_counter()
        epoch_s.append(now - started)
        started = now
        history.append((loss_sum / max(seen, 1), ok / max(seen, 1), val_loss, val_acc))

    lat_us = []
    with torch.no_grad():
        for i in range(args.latency):
            row = xva[(i * 7919) % len(yva)][None, :]
            t0 = time.perf_counter()
            torch.softmax(net(torch.from_numpy(norm(row))), dim=1)
            lat_us.append((time.perf_counter() - t0) * 1e6)

    return {
        "framework": "torch",
        "torch_version": torch.__version__,
        "threads": torch.get_num_threads(),
        "model": model,
        "epochs": args.epochs,
        "train_windows": len(ytr),
        "validation_windows": len(yva),
        "seconds_per_epoch": sum(epoch_s) / len(epoch_s),
        "median_epoch_s": float(np.median(epoch_s)),
        "epoch_s": epoch_s,
        "validation_accuracy_last": history[-1][3],
        "validation_accuracy_best": max(h[3] for h in history),
        "latency_median_us": float(np.median(lat_us)) if lat_us else None,
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("dataset")
    p.add_argument("split")
    p.add_argument("--models", default="cnn-paper001,lstm-paper001")
    p.add_argument("--epochs", type=int, default=10)
    p.add_argument("--backends", default="flex",
                   help="burn backends to time, comma-separated: flex, ndarray")
    p.add_argument("--ndarray-target-dir", default="/work/target-ndarray")
    p.add_argument("--threads", default="2,1",
                   help="torch.set_num_threads values to time, comma-separated; the ratio is "
                        "taken to the fastest (OpenMP's spinning threads collapse when the "
                        "machine is busier than its cores)")
    p.add_argument("--latency", type=int, default=200,
                   help="single-window predictions timed per run (0 = skip)")
    p.add_argument("--no-torch", action="store_true", help="time burn backends only")
    p.add_argument("--dump-dir", help="keep the dumped windows here (default: a temp dir)")
    args = p.parse_args()
    args.dataset, args.split = str(Path(args.dataset).resolve()), str(Path(args.split).resolve())
    backends = [b.strip() for b in args.backends.split(",") if b.strip()]
    use_ndarray_build = "ndarray" in backends

    tmp = tempfile.TemporaryDirectory()
    root = Path(args.dump_dir) if args.dump_dir else Path(tmp.name)
    results = []
    for model in [m.strip() for m in args.models.split(",") if m.strip()]:
        dump = root / model
        for i, backend in enumerate(backends):
            r = run_burn(args, model, backend, dump if i == 0 else None, use_ndarray_build)
            print(json.dumps(r), flush=True)
            results.append(r)
        if not args.no_torch:
            for threads in [int(t) for t in args.threads.split(",") if t.strip()]:
                r = run_torch(args, model, dump, threads)
                print(json.dumps(r), flush=True)
                results.append(r)

    print()
    print("| model | run | train windows | s/epoch (mean) | s/epoch (median) | "
          "1-window latency (us) | ratio to fastest torch |")
    print("|---|---|---|---|---|---|---|")
    for r in results:
        torch_r = min((t for t in results
                       if t["framework"] == "torch" and t["model"] == r["model"]),
                      key=lambda t: t["seconds_per_epoch"], default=None)
        name = r["framework"] + ("/" + r["backend"] if "backend" in r
                                 else f" ({r['threads']} threads)")
        ratio = (f"{r['seconds_per_epoch'] / torch_r['seconds_per_epoch']:.2f}"
                 if torch_r else "-")
        lat = f"{r['latency_median_us']:.0f}" if r.get("latency_median_us") else "-"
        print(f"| {r['model']} | {name} | {r['train_windows']} | {r['seconds_per_epoch']:.3f} | "
              f"{r['median_epoch_s']:.3f} | {lat} | {ratio} |")


if __name__ == "__main__":
    main()
