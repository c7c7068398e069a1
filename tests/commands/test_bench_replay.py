"""``armlab bench replay`` measures a real page and reports the 10 MB target."""

import json

import pytest

from armlab.cli import main


@pytest.mark.parametrize("extra,ghost,frames", [([], True, 31), (["--no-ghost"], False, 31),
                                                 (["--fps", "10"], True, 11)])
def test_bench_replay_reports_size_and_time(capsys, extra, ghost, frames):
    assert main(["bench", "replay", "--duration", "1", "--repeat", "1", *extra, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["benchmark"] == "replay" and out["ghost"] is ghost
    assert out["frames"] == frames and out["log_samples"] == 101
    assert 2.0 < out["page_MB"] < out["target_page_MB"]
    assert out["build_s"] > 0
