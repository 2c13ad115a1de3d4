"""PyTorch adapters for :class:`terrabench.Windows`, importable without torch: torch is
imported when an adapter is called, and a missing torch raises an ``ImportError`` saying
how to install it.

    from terrabench.torch import dataset
    loader = torch.utils.data.DataLoader(dataset(fold.train), batch_size=64, shuffle=True)
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np


def _torch() -> Any:
    try:
        import torch
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "terrabench.torch needs PyTorch: pip install torch"
        ) from e
    return torch


def dataset(windows: Any, x: Optional[np.ndarray] = None) -> Any:
    """A ``torch.utils.data.Dataset`` of ``(x[i], y[i])`` over ``windows`` (its ``.x``
    unless ``x`` is given, e.g. ``windows.sensor("imu")``), sharing the NumPy memory
    (``torch.from_numpy``: no copy)."""
    torch = _torch()
    values = windows.x if x is None else x
    if len(values) != len(windows):
        raise ValueError(f"x has {len(values)} rows, the windows are {len(windows)}")
    return torch.utils.data.TensorDataset(
        torch.from_numpy(np.ascontiguousarray(values)), torch.from_numpy(windows.y)
    )
