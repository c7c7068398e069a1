"""``--out`` and ``--html`` are checked before any work: a file where a folder is
wanted, a folder that cannot be written, a page path that is a folder — one line
naming the flag and the value, exit 2, nothing created."""

from __future__ import annotations

import pytest

from armlab.cli import main

COMMANDS = [
    ["model", "verify", "--samples", "2"],
    ["delay", "run", "--delay", "1.0", "--duration", "60"],
    ["energy", "nominal"],
    ["balsi", "run", "--case", "tracking", "--duration", "60"],
]


def _one_line_error(capsys, argv, *needles):
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armlab: error:"), err
    for needle in needles:
        assert needle in lines[0], err
    return lines[0]


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_out_that_is_a_file_fails_before_the_run(tmp_path, capsys, argv):
    target = tmp_path / "results.txt"
    target.write_text("keep me")
    _one_line_error(capsys, argv + ["--out", str(target)], "--out", str(target))
    assert target.read_text() == "keep me"


@pytest.mark.parametrize("argv", COMMANDS, ids=lambda a: " ".join(a[:2]))
def test_out_in_an_unwritable_place_fails_before_the_run(capsys, argv):
    # /proc admits no new files, even for root (permission bits do not bind root)
    _one_line_error(capsys, argv + ["--out", "/proc/armlab-results"], "--out",
                    "/proc/armlab-results")


@pytest.mark.parametrize("page", ["{tmp}", "/proc/no/such/x.html"])
def test_html_that_cannot_be_written_fails_before_the_run(tmp_path, capsys, page):
    page = page.format(tmp=tmp_path)
    _one_line_error(capsys, ["delay", "run", "--delay", "1.0", "--duration", "60",
                             "--out", str(tmp_path / "o"), "--html", page], "--html", page)
    assert not (tmp_path / "o").exists()


def _verify(capsys, out, *extra):
    code = main(["model", "verify", "--out", str(out), *extra])
    _, err = capsys.readouterr()
    return code, err


def test_a_different_run_does_not_overwrite_another_without_asking(tmp_path, capsys):
    out = tmp_path / "o"
    assert _verify(capsys, out, "--samples", "3")[0] == 0
    first = (out / "verify.json").read_bytes()
    # the same run again (flags in another order) replaces its own files
    assert _verify(capsys, out, "--seed", "0", "--samples", "3")[0] == 0
    code, err = _verify(capsys, out, "--samples", "4")
    assert code == 2 and "--overwrite" in err and "samples 3" in err
    assert (out / "verify.json").read_bytes() == first
    assert _verify(capsys, out, "--samples", "4", "--overwrite")[0] == 0
    assert (out / "verify.json").read_bytes() != first


def test_other_commands_share_a_folder(tmp_path, capsys):
    out = tmp_path / "o"
    assert _verify(capsys, out, "--samples", "3")[0] == 0
    assert main(["workspace", "--samples", "2000", "--resolution", "0.2", "--out", str(out)]) == 0
    assert sorted(p.name for p in (out / ".armlab").iterdir()) == ["model-verify.json",
                                                                    "workspace.json"]
