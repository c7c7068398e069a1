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


def _figure(callback=False):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(6, 3))
    t = np.linspace(0.0, 1.0, 50)
    axes[0].plot(t, t ** 2, label="a")
    axes[1].semilogy(t, 1e-3 + t, label="b")
    axes[0].legend()
    fig.suptitle("x")
    fig.set_layout_engine("tight")
    if callback:
        import threading

        fig.lock = threading.Lock()  # pickle refuses a lock
    return fig


@pytest.mark.parametrize("callback", [False, True])
def test_background_figures_write_the_bytes_the_process_would(tmp_path, callback):
    """A figure handed to the writer process (or, unpicklable, drawn here) is the same
    PNG as one saved in place, and on disk when the block ends."""
    from armlab.io import atomic_savefig, background_figures

    here = atomic_savefig(_figure(callback), tmp_path / "here.png", dpi=90)
    with background_figures():
        there = atomic_savefig(_figure(callback), tmp_path / "there.png", dpi=90)
    assert there.read_bytes() == here.read_bytes()


def test_a_writer_error_reaches_the_block(tmp_path):
    from armlab.io import atomic_savefig, background_figures

    (tmp_path / "file").write_text("")
    with pytest.raises(OSError):
        with background_figures():
            atomic_savefig(_figure(), tmp_path / "file" / "x.png")  # its folder is a file
