"""`terrabench.fetch` is `terrabench fetch`: the same dataset (content hash), the same
cache, and the CLI's message, naming the file, for a download that fails its checksum."""

import pytest

import terrabench as tb


def test_fetch_gives_the_cli_fetch_dataset(mirror, cli, tmp_path, monkeypatch):
    monkeypatch.setenv("TERRABENCH_HOME", str(tmp_path / "home"))
    ds = tb.fetch("vulpi", mirror=mirror, out=tmp_path / "py")
    assert isinstance(ds, tb.Dataset) and ds.name == "vulpi"
    assert str(ds.path) == str(tmp_path / "py")
    # The CLI, on its own empty cache: every file downloaded again, converted again.
    done = cli(
        "fetch", "vulpi", "--mirror", mirror, "--out", tmp_path / "cli", "--json",
        env={"TERRABENCH_HOME": str(tmp_path / "cli-home")},
    )
    assert done.returncode == 0, done.stderr
    import json

    summary = json.loads(done.stdout)
    assert summary["downloaded"] == summary["files"] > 0
    assert ds.content_hash == summary["content_hash"]
    assert ds.classes == tb.Dataset(tmp_path / "cli").classes
    # Into the cache from the files the first fetch cached: nothing transferred, and
    # the catalogue lists it as cached.
    cached = tb.fetch("vulpi", mirror=mirror)
    assert cached.content_hash == ds.content_hash
    listed = {d["name"]: d for d in tb.datasets()}
    assert listed["vulpi"]["cached"] == str(cached.path)
    assert tb.fetch("vulpi", mirror=mirror).path == cached.path


def test_datasets_lists_the_catalogue():
    listed = tb.datasets()
    assert [d["name"] for d in listed] == sorted(d["name"] for d in listed)
    vulpi = next(d for d in listed if d["name"] == "vulpi")
    assert vulpi["files"] > 0 and vulpi["bytes"] > 0 and vulpi["licence"]


def test_a_bad_checksum_is_refused_with_the_cli_message(bad_mirror, cli, tmp_path, monkeypatch):
    url, victim = bad_mirror
    home = tmp_path / "home"
    monkeypatch.setenv("TERRABENCH_HOME", str(home))
    out = tmp_path / "vulpi"
    with pytest.raises(tb.Error) as refused:
        tb.fetch("vulpi", mirror=url, out=out)
    assert not out.exists()
    message = str(refused.value)
    assert victim in message and "sha256" in message, message
    done = cli("fetch", "vulpi", "--mirror", url, "--out", out, env={"TERRABENCH_HOME": str(home)})
    assert done.returncode != 0 and not out.exists()
    assert done.stderr.strip().splitlines()[-1] == f"error: {message}"


def test_an_unknown_dataset_is_refused_listing_the_catalogue(cli):
    with pytest.raises(tb.Error) as refused:
        tb.fetch("no-such-dataset")
    assert "vulpi" in str(refused.value)
    done = cli("fetch", "no-such-dataset")
    assert done.stderr.strip() == f"error: {refused.value}"
