"""Scoring from Python gives `terrabench score`'s figures; bad predictions are refused."""

import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import terrabench as tb


def _predict(task):
    """Nearest class mean on each fold's training moments: probabilities per fold."""
    out = {}
    for fold in task.folds:
        tr, te = fold.train, fold.test
        means = np.stack([tr.x[tr.y == k].mean(axis=0) for k in range(len(task.classes))])
        d = ((te.x[:, None, :] - means[None]) ** 2).sum(axis=2)
        p = np.exp(-(d - d.min(axis=1, keepdims=True)) / (d.std() + 1e-9))
        out[fold.index] = (te.window_ids, p / p.sum(axis=1, keepdims=True))
    return out


def _table(task, preds):
    ids = np.concatenate([ids for ids, _ in preds.values()])
    folds = np.concatenate([np.full(len(ids), f, np.uint32) for f, (ids, _) in preds.items()])
    probs = np.vstack([p for _, p in preds.values()])
    cols = {"window_id": pa.array(ids), "fold": pa.array(folds)}
    for i, c in enumerate(task.classes):
        cols[f"p_{c}"] = pa.array(probs[:, i])
    return pa.table(cols)


@pytest.fixture(scope="module")
def scored(task_path):
    task = tb.Task(task_path, features="moments")
    preds = _predict(task)
    return task, preds, _table(task, preds)


def _scores_text(run_dir):
    results = json.loads((run_dir / "results.json").read_text())
    return json.dumps(results["entries"][0]["scores"])


def test_save_writes_the_scores_of_terrabench_score(scored, task_path, cli, tmp_path):
    task, preds, table = scored
    file = tmp_path / "preds.parquet"
    pq.write_table(table, file)
    done = cli("score", task_path, "--predictions", file, "--out", tmp_path / "cli", "--name", "ncm")
    assert done.returncode == 0, done.stderr
    for predictions in (table, table.to_pandas(), preds):
        results = task.score(predictions, name="ncm")
        run = tmp_path / f"py-{type(predictions).__name__}"
        saved = results.save(run)
        assert _scores_text(run) == _scores_text(tmp_path / "cli")
        assert saved["entries"][0]["scores"] == results.scores
        assert 0 < results.accuracy <= 1 and 0 < results.macro_f1 <= 1
    # The saved run re-scores to the same figures through the CLI's own reader.
    again = cli("score", task_path, "--predictions", run / "predictions" / "ncm.parquet", "--out", tmp_path / "again")
    assert again.returncode == 0, again.stderr
    assert _scores_text(tmp_path / "again") == _scores_text(tmp_path / "cli")


def test_a_saved_run_goes_on_a_board(scored, task_path, tmp_path):
    task, preds, _ = scored
    task.score(preds, name="ncm").save(tmp_path / "run")
    tb.init_board(tmp_path / "board", task_path)
    printed = tb.submit(tmp_path / "run", tmp_path / "board")
    assert "accepted (re-scored): ncm" in printed
    board = json.loads((tmp_path / "board" / "board.json").read_text())
    assert [e["name"] for e in board["entries"]] == ["ncm"]


def _refused(task, table, cli, task_path, tmp_path):
    """The PredictionError's message for `table`, checked equal to the CLI's for the
    same table written as a file (the file's path in place of "predictions table")."""
    with pytest.raises(tb.PredictionError) as refused:
        task.score(table)
    tmp_path.mkdir()
    file = tmp_path / "bad.parquet"
    pq.write_table(table, file)
    done = cli("score", task_path, "--predictions", file, "--out", tmp_path / "run")
    assert done.returncode != 0
    message = str(refused.value)
    assert done.stderr.strip() == "error: " + message.replace("predictions table", str(file))
    return message


def test_bad_predictions_are_refused_naming_the_window(scored, cli, task_path, tmp_path):
    task, _, table = scored
    first = table.column("window_id")[0].as_py()
    missing = _refused(task, table.slice(1), cli, task_path, tmp_path / "missing")
    assert f"test windows missing, first: ids {first}" in missing, missing
    twice = pa.concat_tables([table, table.slice(0, 1)])
    duplicated = _refused(task, twice, cli, task_path, tmp_path / "twice")
    assert f"(window {first}): window given twice" in duplicated, duplicated
    p = table.column(f"p_{task.classes[0]}").to_numpy().copy()
    p[0] = np.nan
    nan = table.set_column(2, f"p_{task.classes[0]}", pa.array(p))
    with_nan = _refused(task, nan, cli, task_path, tmp_path / "nan")
    assert f"row 0 (window {first})" in with_nan and "NaN" in with_nan, with_nan
    other = table.rename_columns([*table.column_names[:-1], "p_lava"])
    wrong_class = _refused(task, other, cli, task_path, tmp_path / "classes")
    assert "lava" in wrong_class, wrong_class


def test_the_torch_adapter_imports_without_torch(scored):
    import terrabench.torch as tt

    task = scored[0]
    try:
        import torch  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match="pip install torch"):
            tt.dataset(task.folds[0].train)
        return
    ds = tt.dataset(task.folds[0].train)
    x, y = ds[0]
    assert x.shape == task.folds[0].train.x.shape[1:] and int(y) == task.folds[0].train.y[0]
