"""Fixtures of the terrabench pytest suite.

The suite runs from the end-to-end test `python::` of `cargo test --workspace`
(tests/testsuite/python.rs), which makes a small synthetic dataset, its split, a task
over them and a leaking copy of that split, then sets:

- ``TERRABENCH_BIN``: the ``terrabench`` binary of the same build, the reference the
  package is compared with;
- ``TERRABENCH_PYTEST_TASK``: the task file;
- ``TERRABENCH_PYTEST_LEAKY_TASK``: the same task over the leaking split;
- ``TERRABENCH_PYTEST_MIRROR`` and ``TERRABENCH_PYTEST_BAD_MIRROR``: loopback HTTP
  servers over the test mirror's BorealTC tree, the second flipping one byte of
  ``TERRABENCH_PYTEST_BAD_FILE`` (set only when there is a test mirror; the fetch tests
  skip otherwise).
"""

import os
import subprocess
from pathlib import Path
from typing import Dict, Optional

import pytest


def _env(name: str) -> str:
    value = os.environ.get(name)
    if not value:
        pytest.skip(
            f"{name} is not set: run the suite through "
            "`cargo test --release -p terrabench-e2e --test testsuite -- python::`"
        )
    return value


@pytest.fixture(scope="session")
def task_path() -> str:
    return _env("TERRABENCH_PYTEST_TASK")


@pytest.fixture(scope="session")
def leaky_task_path() -> str:
    return _env("TERRABENCH_PYTEST_LEAKY_TASK")


@pytest.fixture(scope="session")
def mirror() -> str:
    return _env("TERRABENCH_PYTEST_MIRROR")


@pytest.fixture(scope="session")
def bad_mirror() -> "tuple[str, str]":
    """The faulty server's URL and the file it corrupts."""
    return _env("TERRABENCH_PYTEST_BAD_MIRROR"), _env("TERRABENCH_PYTEST_BAD_FILE")


@pytest.fixture(scope="session")
def cli():
    """Runs the terrabench binary; returns the completed process (never raises)."""
    binary = _env("TERRABENCH_BIN")

    def run(*args: str, env: Optional[Dict[str, str]] = None) -> subprocess.CompletedProcess:
        full = {**os.environ, **(env or {})}
        return subprocess.run([binary, *map(str, args)], capture_output=True, text=True, env=full)

    return run


@pytest.fixture(scope="session")
def exports(tmp_path_factory, task_path, cli):
    """`terrabench export` of the task, raw and with --features moments."""
    root = tmp_path_factory.mktemp("exports")
    out = {}
    for features in (None, "moments"):
        path = root / (features or "raw")
        args = ["export", task_path, "--out", path] + (["--features", features] if features else [])
        done = cli(*args)
        assert done.returncode == 0, done.stderr
        out[features] = Path(path)
    return out
