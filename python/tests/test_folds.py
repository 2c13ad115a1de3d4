"""A task's folds from Python hold exactly what `terrabench export` writes."""

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import terrabench as tb


def _column(table, name, length):
    """A fixed-size list column of an export file as an (n, length) float32 array."""
    values = table.column(name).combine_chunks().flatten().to_numpy()
    return values.reshape(len(table), length)


@pytest.mark.parametrize("features", [None, "moments"])
def test_folds_equal_the_export_bit_for_bit(task_path, exports, features):
    task = tb.Task(task_path, features=features)
    export = exports[features]
    meta = json.loads((export / "task.json").read_text())
    assert task.classes == meta["classes"]
    assert task.benchmark_id == meta["benchmark_id"]
    assert [c.name for c in task.columns] == [c["name"] for c in meta["columns"]]
    assert [f.index for f in task.folds] == [f["fold"] for f in meta["folds"]]
    for fold, files in zip(task.folds, meta["folds"]):
        for side in tb.SIDES:
            w = getattr(fold, side)
            t = pq.read_table(export / files[side][0])
            assert len(w) == files[side][1] == len(t)
            ids = t.column("window_id").to_numpy()
            assert w.window_ids.dtype == np.uint32
            assert w.window_ids.tobytes() == ids.tobytes(), (fold, side)
            labels = [task.classes[i] for i in w.y]
            assert labels == t.column("label").to_pylist()
            assert list(w.recording_ids()) == t.column("recording").to_pylist()
            for c in task.columns:
                want = _column(t, c.name, c.length)
                got = w.column(c.name).reshape(len(w), c.length)
                assert got.dtype == np.float32
                assert got.tobytes() == want.tobytes(), (fold.index, side, c.name)
            if features is not None:
                assert w.x.shape == (len(w), task.columns[0].length)
                assert w.x.tobytes() == _column(t, "features", w.x.shape[1]).tobytes()


def test_a_fold_side_is_one_contiguous_array(task_path):
    task = tb.Task(task_path)
    w = task.folds[0].train
    assert w.data.flags["C_CONTIGUOUS"] and w.data.dtype == np.float32
    assert w.data.shape == (len(w), sum(c.length for c in task.columns))
    imu = [c for c in task.columns if c.sensor == "imu"]
    x = w.sensor("imu")
    assert x.shape == (len(w), len(imu), imu[0].samples)
    assert np.shares_memory(x, w.data)


def test_normalize_fits_on_train_only(task_path):
    plain = tb.Task(task_path, features="moments")
    scaled = tb.Task(task_path, features="moments", normalize=True)
    for a, b in zip(plain.folds, scaled.folds):
        train = a.train.x.astype(np.float64)
        mean, std = train.mean(axis=0), train.std(axis=0)
        std[std == 0] = 1.0
        assert np.allclose(b.train.x.mean(axis=0), 0, atol=1e-4)
        want = ((a.test.x - mean.astype(np.float32)) / std.astype(np.float32)).astype(np.float32)
        assert np.allclose(b.test.x, want, atol=1e-5)


def _refusals(task_path, cli, out):
    """The package's exception and the CLI's stderr for the same task."""
    with pytest.raises(tb.Error) as refused:
        tb.Task(task_path)
    done = cli("export", task_path, "--out", out)
    assert done.returncode != 0 and not out.exists()
    assert done.stderr.strip() == f"error: {refused.value}"
    return refused.value


def test_a_leaking_split_is_refused_as_an_audit_error_with_the_cli_message(leaky_task_path, cli, tmp_path):
    # Its training segment overlaps a test segment of the same fold: the split reader
    # refuses it before the audit runs, and a leak is an AuditError whoever finds it.
    refused = _refusals(leaky_task_path, cli, tmp_path / "export")
    assert isinstance(refused, tb.AuditError), repr(refused)
    assert "overlap" in str(refused), refused


def test_a_malformed_split_is_a_plain_error(leaky_task_path, cli, tmp_path):
    # The same split with its hash broken: refused as not intact, which is no leak.
    src = Path(leaky_task_path)
    split = json.loads((src.parent / "split.json").read_text())
    split["split_hash"] = "sha256:" + "0" * 64
    (tmp_path / "split.json").write_text(json.dumps(split))
    text = src.read_text().replace('"../ds"', json.dumps(str(src.parent.parent / "ds")))
    (tmp_path / "task.toml").write_text(text)
    refused = _refusals(tmp_path / "task.toml", cli, tmp_path / "export")
    assert type(refused) is tb.Error and "split hash mismatch" in str(refused), repr(refused)


def test_an_unknown_feature_kind_is_refused():
    with pytest.raises(tb.Error, match="moments"):
        tb.Task("nowhere.toml", features="no-such-features")


def test_dataset_classes_recordings_and_tables(task_path):
    task = tb.Task(task_path)
    ds = task.dataset()
    assert ds.classes == task.classes
    assert [r["id"] for r in ds.recordings] == task.recording_ids
    assert all(r["labels"] for r in ds.recordings)
    imu = ds.table("imu")
    spec = ds.sensor("imu")
    assert imu.column_names[:2] == ["recording", "t_ns"]
    assert imu.column_names[2:] == [name for name, _ in spec["channels"]]
    assert str(imu.schema.field("t_ns").type) == "int64"
    assert imu.num_rows == sum(len(c) for c in imu.column("t_ns").chunks) > 0
    with pytest.raises(tb.Error, match="has no sensor"):
        ds.table("sonar")
