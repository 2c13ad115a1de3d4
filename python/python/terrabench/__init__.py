"""terrabench from Python: a task's audited folds as NumPy arrays, scored like the CLI.

Everything here is a thin layer over the Rust crates the ``terrabench`` command runs
(``terrabench._native``): the windows, features, audit, scoring and run directories are
theirs, so ``Task(path).folds[k].train.x`` holds exactly what ``terrabench export``
writes, and ``task.score(predictions).save(run_dir)`` writes what ``terrabench score``
writes. Catalogue datasets come by name (:func:`fetch`, :func:`datasets`). Errors are
:class:`Error` (the CLI's message), :class:`AuditError` for a task refused for a leak
between the sides of a fold (by the audit or the split reader), :class:`PredictionError` for predictions that cannot be scored.

    import terrabench as tb
    task = tb.Task("benchmarks/tasks/vulpi-partition.toml", features="moments")
    preds = {}
    for fold in task.folds:
        model = fit(fold.train.x, fold.train.y)          # any classifier
        preds[fold.index] = (fold.test.window_ids, model.predict_proba(fold.test.x))
    results = task.score(preds, name="my-model")
    results.save("out/runs/my-model")
    tb.submit("out/runs/my-model", "out/boards/vulpi-partition")
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import AuditError, Error, PredictionError

__all__ = [
    "AuditError",
    "Dataset",
    "Error",
    "Fold",
    "PredictionError",
    "Results",
    "Task",
    "Windows",
    "datasets",
    "fetch",
    "init_board",
    "publish",
    "submit",
]
__version__: str = _native.__version__

SIDES = ("train", "validation", "test")


def _forward(name: str, doc: str) -> property:
    """A read-only property returning the native object's attribute ``name``."""
    return property(lambda self: getattr(self._native, name), doc=doc)


class Dataset:
    """A dataset folder (``dataset.json`` and its shards), manifest verified on open."""

    def __init__(self, path: str) -> None:
        self._native = _native.Dataset(str(path))

    path = _forward("path", "The dataset folder.")
    name = _forward("name", "Dataset name.")
    version = _forward("version", "Dataset version.")
    content_hash = _forward("content_hash", "Content hash.")
    classes = _forward("classes", "Class names, in order.")
    sensors = _forward("sensors", "Sensor names.")

    @cached_property
    def recordings(self) -> List[Dict[str, Any]]:
        """Recordings: ``id``, ``start_ns``, ``end_ns``, ``sensors`` and ``labels``
        (``(start_ns, end_ns, class)`` intervals)."""
        return self._native.recordings

    def sensor(self, name: str) -> Dict[str, Any]:
        """A sensor's nominal rate, channels ``(name, unit)``, lists ``(name, width,
        unit)`` and whether it holds images."""
        return self._native.sensor(name)

    def table(self, sensor: str) -> "Any":
        """The sensor's whole table as a ``pyarrow.Table`` (``recording``, ``t_ns``,
        one float32 column per channel, fixed-size lists for spectra), its buffers
        handed over from Rust through the Arrow C data interface without a copy."""
        import pyarrow as pa

        return pa.table(self._native.table_stream(sensor))

    def __repr__(self) -> str:
        return f"Dataset({self.name!r} v{self.version}, {len(self.recordings)} recordings, sensors {self.sensors})"


def fetch(
    name: str,
    mirror: Optional[str] = None,
    out: Optional[str] = None,
    force: bool = False,
    jobs: int = 4,
) -> Dataset:
    """Downloads, verifies, caches and converts the catalogue dataset ``name`` and opens
    it: ``terrabench fetch NAME`` run in this process, so the same cache
    (``TERRABENCH_HOME``), checksums, conversion and messages.

    The dataset goes into the cache (where task files naming it by catalogue name find
    it) unless ``out`` names a folder (refused if it exists, unless ``force``). ``mirror``
    reads the files from a URL or a folder laid out like the source's tree instead of the
    source (default: ``TERRABENCH_MIRROR`` when set). A second fetch of a cached dataset
    transfers nothing. A file whose size or checksum is not the catalogue's raises
    :class:`Error` naming the file, and nothing is written. The download bar draws on
    stderr when it is a terminal; notebooks show none."""
    args = ["fetch", str(name), "--json", "--jobs", str(jobs)]
    if mirror is not None:
        args += ["--mirror", str(mirror)]
    if out is not None:
        args += ["--out", str(out)]
    if force:
        args.append("--force")
    summary = json.loads(_native.cli(args))
    return Dataset(summary["out"])


def datasets() -> List[Dict[str, Any]]:
    """The catalogue (``terrabench datasets --json``): one dict per dataset with its
    ``name``, ``version``, ``description``, ``modalities``, ``licence``, ``citation``,
    ``source``, ``files``, ``bytes`` and ``cached`` (the cached folder, or None)."""
    return json.loads(_native.cli(["datasets", "--json"]))


@dataclass(frozen=True)
class Column:
    """One data column of a task's windows (an export's ``task.json`` entry)."""

    name: str
    length: int
    sensor: Optional[str] = None
    rate_hz: Optional[float] = None
    unit: str = ""
    samples: Optional[int] = None
    width: Optional[int] = None
    blocks: Optional[List[List[int]]] = None


class Windows:
    """The windows of one side of one fold: one contiguous float32 block, no Python
    object per window.

    ``data`` is ``(n, Σ column length)``; ``x`` is ``(n, features)`` for feature rows and
    ``(n, channels, samples)`` for raw windows whose channels share one length (see
    :meth:`sensor` and :meth:`column` otherwise)."""

    def __init__(self, task: "Task", data: np.ndarray, y: np.ndarray, window_ids: np.ndarray, recordings: np.ndarray) -> None:
        self._task = task
        self.data = data
        self.y = y
        self.window_ids = window_ids
        self.recordings = recordings

    def __len__(self) -> int:
        return len(self.y)

    @property
    def x(self) -> np.ndarray:
        """``(n, features)`` feature rows, or ``(n, channels, samples)`` raw windows."""
        cols = self._task.columns
        if self._task.features is not None:
            return self.data
        lengths = {(c.samples, c.width) for c in cols}
        if len(lengths) != 1 or next(iter(lengths))[1] != 1:
            shapes = ", ".join(f"{c.name} {c.samples}x{c.width}" for c in cols)
            raise Error(
                f"raw channels differ in length ({shapes}): take them per sensor with "
                ".sensor(name) or per column with .column(name)"
            )
        return self.data.reshape(len(self), len(cols), cols[0].samples)

    def column(self, name: str) -> np.ndarray:
        """One data column: ``(n, samples)``, ``(n, samples, width)`` for lists, or
        ``(n, features)`` — a view into :attr:`data`."""
        start = 0
        for c in self._task.columns:
            if c.name == name:
                block = self.data[:, start : start + c.length]
                if c.width is not None and c.width > 1:
                    return block.reshape(len(self), c.samples, c.width)
                return block
            start += c.length
        raise Error(f"no column {name!r}: the task's columns are {[c.name for c in self._task.columns]}")

    def sensor(self, name: str) -> np.ndarray:
        """A sensor's scalar channels as ``(n, channels, samples)`` (a view)."""
        chosen = [c for c in self._task.columns if c.sensor == name and c.width == 1]
        if not chosen:
            raise Error(f"no scalar raw channels of sensor {name!r} in these windows")
        start = 0
        for c in self._task.columns:
            if c is chosen[0]:
                break
            start += c.length
        block = self.data[:, start : start + sum(c.length for c in chosen)]
        return block.reshape(len(self), len(chosen), chosen[0].samples)

    def recording_ids(self) -> np.ndarray:
        """The recording id of each window (a fixed-width string array)."""
        return np.asarray(self._task.recording_ids)[self.recordings]

    def __repr__(self) -> str:
        return f"Windows({len(self)} windows, data {self.data.shape})"


class Fold:
    """One fold of the task's split: ``train``, ``validation`` and ``test`` windows,
    cut lazily on first access."""

    def __init__(self, task: "Task", position: int, index: int) -> None:
        self._task = task
        self._position = position
        self.index = index

    def _part(self, side: str) -> Windows:
        data, y, ids, recs = self._task._native.part(self._position, side)
        return Windows(self._task, data, y, ids, recs)

    @cached_property
    def train(self) -> Windows:
        """Training windows (fit on these)."""
        return self._task._normalized(self, self._part("train"))

    @cached_property
    def validation(self) -> Windows:
        """Validation windows (selection / early stopping only)."""
        return self._task._normalized(self, self._part("validation"))

    @cached_property
    def test(self) -> Windows:
        """Test windows: predict these."""
        return self._task._normalized(self, self._part("test"))

    def __repr__(self) -> str:
        return f"Fold({self.index})"


def _statistics(task: "Task", train: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation of training data ``(n, Σ length)``: per feature for
    feature rows, per column (a channel, over windows and samples) for raw windows;
    broadcast to one value per data position."""
    train = train.astype(np.float64)
    if task.features is not None:
        mean, std = train.mean(axis=0), train.std(axis=0)
    else:
        mean, std, start = [], [], 0
        for c in task.columns:
            block = train[:, start : start + c.length]
            mean.append(np.full(c.length, block.mean() if block.size else 0.0))
            std.append(np.full(c.length, block.std() if block.size else 1.0))
            start += c.length
        mean, std = np.concatenate(mean), np.concatenate(std)
    std[std == 0] = 1.0
    return mean.astype(np.float32)[None, :], std.astype(np.float32)[None, :]


class Task:
    """A task file, opened and audited like ``terrabench export`` does.

    ``features=None`` gives raw windows; ``features="moments"`` (or any extractor
    ``export --features`` offers) gives feature rows. ``normalize=True`` standardizes
    every fold's windows with statistics of that fold's training windows only (the
    arrays are otherwise unnormalized, as the export is). Raises :class:`AuditError`
    when the split leaks (found by the audit, or by the split reader: overlapping or
    shared segments of two sides), :class:`Error` for any other refusal, with the CLI's
    message.
    """

    def __init__(self, path: str, features: Optional[str] = None, window_s: Optional[float] = None, normalize: bool = False) -> None:
        self._native = _native.Task(str(path), features, window_s)
        self.path = str(path)
        self.normalize = normalize

    name = _forward("name", "Task name.")
    benchmark_id = _forward("benchmark_id", "Benchmark id.")
    classes = _forward("classes", "Class names in order.")
    window_s = _forward("window_s", "Window length (s).")
    features = _forward("features", "Extractor name, or None (raw).")
    skipped = _forward("skipped", "Sensors not in raw windows, with why.")
    recording_ids = _forward("recording_ids", "Recording ids, dataset order.")

    @cached_property
    def columns(self) -> List[Column]:
        """The data columns, as an export's ``task.json`` lists them."""
        return [Column(**c) for c in json.loads(self._native.columns_json)]

    @cached_property
    def folds(self) -> List[Fold]:
        """The split's folds, in order."""
        return [Fold(self, pos, idx) for pos, idx in enumerate(self._native.fold_indices)]

    def dataset(self) -> Dataset:
        """The task's dataset."""
        return Dataset(self._native.dataset_path)

    def _normalized(self, fold: Fold, w: Windows) -> Windows:
        """``w`` standardized with ``fold``'s training statistics when :attr:`normalize`."""
        if not self.normalize:
            return w
        stats = fold.__dict__.get("_stats")
        if stats is None:
            stats = fold.__dict__["_stats"] = _statistics(self, fold._part("train").data)
        mean, std = stats
        data = (w.data - mean) / std
        return Windows(self, data, w.y, w.window_ids, w.recordings)

    def score(self, predictions: Any, name: Optional[str] = None) -> "Results":
        """Scores predictions as ``terrabench score`` does.

        ``predictions`` is a table in the prediction-file format (``window_id``,
        ``fold``, ``p_<class>`` columns and/or ``predicted``) as a ``pyarrow.Table``,
        a pandas ``DataFrame`` or anything with ``__arrow_c_stream__``; or a dict
        ``{fold_index: (window_ids, probabilities)}`` of NumPy arrays (probabilities
        ``(n, classes)`` in :attr:`classes` order). Raises :class:`PredictionError`
        naming the row or window for predictions that cannot be scored."""
        table = _as_table(predictions, self.classes)
        return Results(self._native.score_table(table, name))

    def __repr__(self) -> str:
        return f"Task({self.name!r}, {len(self.folds)} folds, features={self.features!r})"


def _as_table(predictions: Any, classes: Sequence[str]) -> Any:
    """A prediction table from a dict of arrays, a pandas frame or an Arrow table."""
    import pyarrow as pa

    if isinstance(predictions, Mapping):
        ids, folds, probs = [], [], []
        for fold, (window_ids, p) in predictions.items():
            window_ids = np.asarray(window_ids)
            p = np.asarray(p, dtype=np.float64)
            if p.ndim != 2 or p.shape != (len(window_ids), len(classes)):
                raise PredictionError(
                    f"fold {fold}: probabilities have shape {p.shape}, expected "
                    f"({len(window_ids)}, {len(classes)}) (windows x classes {list(classes)})"
                )
            ids.append(window_ids.astype(np.int64))
            folds.append(np.full(len(window_ids), int(fold), dtype=np.int64))
            probs.append(p)
        cols = {
            "window_id": pa.array(np.concatenate(ids) if ids else np.array([], np.int64)),
            "fold": pa.array(np.concatenate(folds) if folds else np.array([], np.int64)),
        }
        p = np.vstack(probs) if probs else np.zeros((0, len(classes)))
        for i, c in enumerate(classes):
            cols[f"p_{c}"] = pa.array(p[:, i])
        return pa.table(cols)
    if hasattr(predictions, "__arrow_c_stream__"):
        return predictions
    if type(predictions).__module__.startswith("pandas"):
        return pa.Table.from_pandas(predictions, preserve_index=False)
    raise Error(
        "predictions must be a pyarrow table, a pandas DataFrame or a dict "
        "{fold_index: (window_ids, probabilities)}"
    )


class Results:
    """Predictions scored against a task: the figures ``terrabench score`` gives."""

    def __init__(self, native: Any) -> None:
        self._native = native

    name = _forward("name", "Entry name.")

    @cached_property
    def scores(self) -> Dict[str, Any]:
        """The scores exactly as ``results.json`` holds them."""
        return json.loads(self._native.scores_json)

    @property
    def accuracy(self) -> float:
        """Pooled accuracy over every fold's test windows."""
        return self.scores["pooled"]["accuracy"]

    @property
    def macro_f1(self) -> float:
        """Pooled macro-averaged F1."""
        return self.scores["pooled"]["macro_f1"]

    @property
    def balanced_accuracy(self) -> float:
        """Pooled balanced accuracy (mean per-class recall)."""
        return self.scores["pooled"]["balanced_accuracy"]

    @property
    def intervals(self) -> Dict[str, Any]:
        """95 % bootstrap intervals over recordings, by metric."""
        return self.scores["ci"]

    @property
    def per_class(self) -> Any:
        """Per-class figures of the pooled predictions."""
        return self.scores["pooled"].get("per_class")

    @property
    def folds(self) -> List[Dict[str, Any]]:
        """Metrics of each fold's test windows."""
        return self.scores["folds"]

    def save(self, run_dir: str, force: bool = False) -> Dict[str, Any]:
        """Writes the run directory ``terrabench score --out`` writes (``results.json``,
        the predictions, ``run.json``); returns the ``results.json`` written."""
        return json.loads(self._native.save(str(run_dir), force))

    def __repr__(self) -> str:
        return f"Results({self.name!r}, accuracy {self.accuracy:.4f}, macro-F1 {self.macro_f1:.4f})"


def submit(run_dir: str, board: str, replace: bool = False) -> str:
    """Submits a run directory to a board (``terrabench leaderboard submit``): its
    predictions are re-scored before the board shows them. Returns what the CLI prints."""
    args = ["leaderboard", "submit", str(run_dir), "--board", str(board)]
    return _native.cli(args + (["--replace"] if replace else []))


def init_board(board: str, task: str) -> str:
    """Creates an empty board for a task (``terrabench leaderboard init``)."""
    return _native.cli(["leaderboard", "init", str(board), "--task", str(task)])


def publish(results: Results, run_dir: str, board: str, task: str) -> str:
    """Saves ``results`` as ``run_dir`` (replacing an earlier run there), creates the
    board for ``task`` unless it exists, and submits the run to it (replacing an entry
    of the same name). Returns what ``leaderboard submit`` prints."""
    from pathlib import Path

    results.save(run_dir, force=True)
    if not (Path(board) / "board.json").exists():
        init_board(board, task)
    return submit(run_dir, board, replace=True)
