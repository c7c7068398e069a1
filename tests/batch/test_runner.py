"""Sweeps: same bytes for any executor, resume after interruption, Dask, bad input."""

import signal
import subprocess
import sys
import time

import pytest

from armlab.batch.runner import run_sweep, shared_pool, sweep_folders
from armlab.batch.spec import sweep_from_dict
from armlab.cli import main

SPEC = {"name": "t", "kind": "workspace", "params": {"samples": 3000},
        "grid": {"resolution": [0.1, 0.2], "seed": [0, 1, 2]}}


def _files(root):
    return {p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*")) if p.is_file() and p.parts[-2] != "timing"}


@pytest.fixture(scope="module")
def inline(tmp_path_factory):
    out = tmp_path_factory.mktemp("inline")
    report = run_sweep(sweep_from_dict(SPEC), out, workers=1, progress=False)
    assert report.ran == 6 and report.errors == 0
    return out


def test_two_local_workers_give_identical_bytes(inline, tmp_path):
    run_sweep(sweep_from_dict(SPEC), tmp_path, workers=2, progress=False)
    assert _files(tmp_path) == _files(inline)


def test_rerun_skips_completed_and_keeps_bytes(inline):
    before = _files(inline)
    report = run_sweep(sweep_from_dict(SPEC), inline, workers=1, progress=False)
    assert report.ran == 0 and report.skipped == 6
    assert _files(inline) == before


def test_a_scenario_another_sweep_stored_is_copied_not_run(inline, tmp_path):
    """An overlapping sweep (resolution 0.2 is in both) copies the shared scenarios
    from the other sweep's folder, byte for byte, and runs only the new ones."""
    other = dict(SPEC, name="overlap", grid={"resolution": [0.2, 0.3], "seed": [0, 1, 2]})
    sweep = sweep_from_dict(other)
    report = run_sweep(sweep, tmp_path / "b", workers=1, progress=False,
                       reuse=sweep_folders(inline.parent))
    assert inline in sweep_folders(inline.parent)
    assert (report.reused, report.ran, report.skipped) == (3, 3, 0)
    assert report.as_dict()["reused_from_other_sweeps"] == 3
    fresh = tmp_path / "fresh"
    run_sweep(sweep, fresh, workers=1, progress=False)
    assert _files(tmp_path / "b") == _files(fresh)


def test_sweeps_on_one_shared_pool_give_identical_bytes(inline, tmp_path):
    with shared_pool(2) as pool:
        for name in ("a", "b"):
            report = run_sweep(sweep_from_dict(SPEC), tmp_path / name, progress=False,
                               executor=pool)
            assert report.ran == 6
    for name in ("a", "b"):
        assert _files(tmp_path / name) == _files(inline)


def test_dask_local_cluster_gives_identical_bytes(inline, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_sweep(sweep_from_dict(SPEC), tmp_path, scheduler=cluster.scheduler_address,
                  progress=False)
    assert _files(tmp_path) == _files(inline)


def test_unreachable_scheduler_is_exit_2(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text("kind = 'workspace'\n[grid]\nsamples = [10]\n")
    out = tmp_path / "out"
    code = main(["sweep", str(spec), "--scheduler", "tcp://127.0.0.1:9", "--out", str(out),
                 "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "tcp://127.0.0.1:9" in err and err.count("\n") == 1
    assert not out.exists()


def test_malformed_spec_is_exit_2_and_writes_nothing(tmp_path, capsys):
    spec = tmp_path / "s.toml"
    spec.write_text("kind = 'workspace'\n[grid]\nsamples = []\n")
    out = tmp_path / "out"
    code = main(["sweep", str(spec), "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "grid.samples is empty" in err
    assert not out.exists()


def test_ctrl_c_leaves_only_complete_files_and_rerun_resumes(tmp_path):
    spec = tmp_path / "slow.toml"
    spec.write_text("name = 'slow'\nkind = 'workspace'\n[params]\nsamples = 400000\n"
                    "resolution = 0.1\n[grid]\nseed = [0, 1, 2, 3, 4, 5]\n")
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "armlab", "sweep", str(spec), "--out", str(out),
           "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline:
        done = list((out / "scenarios").glob("*.json")) if (out / "scenarios").exists() else []
        if done:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "rerun" in err
    finished = sorted((out / "scenarios").glob("*.json"))
    assert 1 <= len(finished) < 6
    assert not [p for p in out.rglob("*") if p.name.startswith(".")]  # no temp files
    rerun = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=300)
    assert rerun.returncode == 0, rerun.stderr
    assert '"skipped_completed": %d' % len(finished) in rerun.stdout
    assert len(list((out / "scenarios").glob("*.json"))) == 6


def test_delay_kind_runs_and_scores(tmp_path):
    spec = {"kind": "delay", "params": {"duration": 2.0},
            "grid": {"delay": [0.05], "predictor": ["none", "rollout"]}}
    run_sweep(sweep_from_dict(spec), tmp_path, progress=False)
    from armlab.batch.store import ResultStore

    store = ResultStore(tmp_path)
    results = [store.load(s)["result"] for s in sweep_from_dict(spec).scenarios]
    # 2 s end before the tail window [D + 3 s, end]: ran their time, nothing to judge
    assert [r["status"] for r in results] == ["poor", "poor"]
    assert [r["stop_reason"]["kind"] for r in results] == ["time_limit", "time_limit"]
    assert all(r["max_abs_error_since_arrival_rad"] < 0.05 for r in results)
    assert results[1]["max_prediction_error"]["q_rad"] < 1e-3
    assert "wall_s" not in results[0]  # timings are stored apart


@pytest.mark.slow
def test_bench_sweep_gives_identical_results_with_1_and_2_dask_workers(capsys):
    import json

    code = main(["bench", "sweep", "--json"])
    r = json.loads(capsys.readouterr().out)
    assert code == 0 and r["scenarios"] == 16 and r["identical_results"] is True
