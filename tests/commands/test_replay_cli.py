"""``--html`` on delay run, balsi run and energy optimize: a replay page beside the
results, its path checked before any work."""

import json

import pytest

from armlab.cli import main

CASES = [
    ["delay", "run", "--delay", "0.2", "--duration", "0.6"],
    ["balsi", "run", "--case", "regulation", "--duration", "1", "--no-figures"],
    ["energy", "optimize", "--method", "es", "--es-max-iterations", "40"],
]


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(a[:2]) for a in CASES])
def test_html_replay_is_written_and_reported(tmp_path, capsys, argv):
    page = tmp_path / "pages" / "replay.html"
    code = main(argv + ["--out", str(tmp_path / "out"), "--html", str(page), "--json"])
    out = capsys.readouterr().out
    assert code == 0
    replay = json.loads(out)["replay"]
    assert replay[0]["path"] == str(page) and page.stat().st_size == replay[0]["size_bytes"]
    assert replay[0]["frames"] > 1
    text = page.read_text()
    assert text.lstrip().lower().startswith("<!doctype html") or "<html" in text[:2000]


@pytest.mark.parametrize("argv", CASES, ids=[" ".join(a[:2]) for a in CASES])
def test_unwritable_html_path_is_one_line_and_nothing_is_written(tmp_path, capsys, argv):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(argv + ["--out", str(tmp_path / "out"), "--html", str(blocker / "r.html")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "r.html" in err[0]
    assert not (tmp_path / "out").exists()
