"""Atomic result files."""

import pytest

from armlab.io import atomic_write_bytes, atomic_write_json


def test_atomic_write_replaces_whole_file(tmp_path):
    path = tmp_path / "sub" / "r.json"
    atomic_write_json(path, {"b": 1, "a": [1, 2]})
    assert path.read_text() == '{\n  "a": [\n    1,\n    2\n  ],\n  "b": 1\n}\n'


def test_failed_write_leaves_old_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "r.bin"
    atomic_write_bytes(path, b"old")

    import armlab.io as io_mod

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(io_mod.os, "replace", boom)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(path, b"new")
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["r.bin"]


@pytest.mark.parametrize("interrupted", [True, False])
def test_result_set_removes_only_what_an_interrupted_command_created(tmp_path, interrupted):
    from armlab.io import atomic_write_text, result_set

    old = atomic_write_text(tmp_path / "old.json", "before")

    def body():
        with result_set():
            atomic_write_text(tmp_path / "a.json", "1")
            atomic_write_text(tmp_path / "sub" / "b.png", "2")
            atomic_write_text(old, "after")
            if interrupted:
                raise KeyboardInterrupt

    if interrupted:
        with pytest.raises(KeyboardInterrupt):
            body()
    else:
        body()
    assert (tmp_path / "a.json").exists() is not interrupted
    assert (tmp_path / "sub" / "b.png").exists() is not interrupted
    assert old.read_text() == "after"   # replaced whole, never removed
