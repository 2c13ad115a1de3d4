"""A PyTorch 1-D CNN on a task's raw windows, trained per fold, scored and put on a board.

    python3 python/examples/torch_cnn.py benchmarks/tasks/vulpi-partition.toml out/python-torch

Each sensor's channels (``windows.sensor(name)``: IMU and wheels come at different
rates) go through their own small convolution stack; the pooled features are joined and
classified. Inputs are standardized with the training windows' statistics only
(``normalize=True``). The epoch with the best validation accuracy is kept (selection on
``.validation`` only, never on test). Writes OUT/run and submits it to OUT/board.
"""

import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

import terrabench as tb

EPOCHS = 30
SEED = 21


class Branch(nn.Module):
    """Two convolutions over one sensor's channels, then global average pooling."""

    def __init__(self, channels: int, width: int = 32) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv1d(channels, width, 5, padding=2), nn.BatchNorm1d(width), nn.ReLU(),
            nn.Conv1d(width, width, 5, padding=2), nn.BatchNorm1d(width), nn.ReLU(),
            nn.AdaptiveAvgPool1d(1), nn.Flatten(),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class Net(nn.Module):
    """One branch per sensor, joined by a linear classifier."""

    def __init__(self, channels: list, classes: int) -> None:
        super().__init__()
        self.branches = nn.ModuleList(Branch(c) for c in channels)
        self.head = nn.Linear(32 * len(channels), classes)

    def forward(self, xs: list) -> torch.Tensor:
        return self.head(torch.cat([b(x) for b, x in zip(self.branches, xs)], dim=1))


def inputs(w: tb.Windows, sensors: list) -> list:
    return [torch.from_numpy(np.ascontiguousarray(w.sensor(s))) for s in sensors]


def predict(net: Net, xs: list) -> np.ndarray:
    net.eval()
    with torch.no_grad():
        return torch.softmax(net(xs), dim=1).numpy().astype(np.float64)


def train_fold(fold: tb.Fold, sensors: list, classes: int) -> np.ndarray:
    torch.manual_seed(SEED + fold.index)
    xs, y = inputs(fold.train, sensors), torch.from_numpy(fold.train.y)
    val = inputs(fold.validation, sensors)
    net = Net([x.shape[1] for x in xs], classes)
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    best, best_state = -1.0, None
    for _ in range(EPOCHS):
        net.train()
        for idx in torch.randperm(len(y)).split(64):
            opt.zero_grad()
            loss = nn.functional.cross_entropy(net([x[idx] for x in xs]), y[idx])
            loss.backward()
            opt.step()
        acc = (predict(net, val).argmax(axis=1) == fold.validation.y).mean()
        if acc > best:
            best, best_state = acc, {k: v.clone() for k, v in net.state_dict().items()}
    net.load_state_dict(best_state)
    return predict(net, inputs(fold.test, sensors))


def main(task_path: str, out: str) -> None:
    started = time.perf_counter()
    torch.set_num_threads(2)
    task = tb.Task(task_path, normalize=True)
    sensors = sorted({c.sensor for c in task.columns if c.width == 1})
    predictions = {}
    for fold in task.folds:
        predictions[fold.index] = (fold.test.window_ids, train_fold(fold, sensors, len(task.classes)))
    results = task.score(predictions, name="torch-cnn1d")
    print(tb.publish(results, Path(out) / "run", Path(out) / "board", task_path), end="")
    print(f"{results} ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main(*sys.argv[1:3])
