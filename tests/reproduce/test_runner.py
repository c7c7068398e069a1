"""armlab reproduce's runner on small fake steps: manifest, reuse, --force, interrupt,
budget. (The real steps take minutes; these take milliseconds.)"""

import json
import subprocess
import sys
from dataclasses import dataclass, field

import pytest

import armlab
from armlab.errors import ArmlabInputError
from armlab.reproduce import Row, StepResult, _PROGRESS, discover_steps
from armlab.reproduce import manifest as mf
from armlab.reproduce.runner import run_reproduce


@dataclass
class FakeStep:
    """A step that writes one figure-like file and one row; can be told to be
    interrupted after writing its file, and counts its runs."""

    name: str
    order: int = 0
    title: str = ""
    estimate_s: tuple = (None, None)
    interrupt: bool = False
    tag: str = "v1"
    clock: list | None = None       # when given, a run advances it by its cost
    cost_s: float = 0.0
    runs: list = field(default_factory=list)

    def estimate(self, fast):
        return self.estimate_s[0 if fast else 1]

    def run(self, out_dir, fast):
        from armlab.io import atomic_write_text

        self.runs.append((fast, _PROGRESS["sweeps"]))
        atomic_write_text(out_dir / "fig.png", self.tag)
        (out_dir / "sub").mkdir()
        atomic_write_text(out_dir / "sub" / "data.json", "{}")
        if self.clock is not None:
            self.clock[0] += self.cost_s
        if self.interrupt:
            raise KeyboardInterrupt
        return StepResult(self.title or self.name, [Row(f"{self.name} item", "-", self.tag,
                                                        f"armlab {self.name}")], ["fig.png"])


def _steps(*names, **kw):
    return [FakeStep(n, order=i, **kw) for i, n in enumerate(names)]


def _listing(out):
    return sorted(p.relative_to(out).as_posix() for p in out.rglob("*"))


def _status(outcomes):
    return [o.status for o in outcomes]


@pytest.mark.parametrize("fast", [True, False])
def test_each_step_writes_its_folder_and_a_rerun_reuses_it(tmp_path, fast):
    steps = _steps("a", "b")
    first = run_reproduce(tmp_path, steps, fast, progress=False)
    assert _status(first) == ["ran", "ran"]
    for s in steps:
        folder = tmp_path / s.name
        record = json.loads((folder / "manifest.json").read_text())
        assert record["finished"] is True and record["armlab_version"] == armlab.__version__
        assert record["config"] == {"step": s.name, "fast": fast,
                                    "code_sha256": mf.code_sha256()}
        assert json.loads((folder / f"{s.name}.json").read_text())["rows"][0]["ours"] == "v1"
        assert "![fig.png](fig.png)" in (folder / "section.md").read_text()
    report = (tmp_path / "report.md").read_text()
    assert "![fig.png](a/fig.png)" in report and "![fig.png](b/fig.png)" in report
    again = run_reproduce(tmp_path, steps, fast, progress=False)
    assert _status(again) == ["reused", "reused"]
    assert [len(s.runs) for s in steps] == [1, 1]
    assert (tmp_path / "report.md").read_text().count("| a item |") == 1


@pytest.mark.parametrize("change", ["fast", "code", "version", "force"])
def test_a_changed_config_or_force_redoes_the_step(tmp_path, monkeypatch, change):
    steps = _steps("a", "b")
    run_reproduce(tmp_path, steps, True, progress=False)
    fast, force = change != "fast", change == "force"
    if change == "code":
        monkeypatch.setattr(mf, "code_sha256", lambda: "0" * 64)
    if change == "version":
        monkeypatch.setattr(armlab, "__version__", "99.0")
    outcomes = run_reproduce(tmp_path, steps, fast, force=force, progress=False)
    assert _status(outcomes) == ["ran", "ran"]
    assert [len(s.runs) for s in steps] == [2, 2]


def test_only_with_force_redoes_only_that_step(tmp_path):
    steps = _steps("a", "b", "c")
    run_reproduce(tmp_path, steps[:2], True, progress=False)
    outcomes = run_reproduce(tmp_path, steps, True, only=["b"], force=True, progress=False)
    assert _status(outcomes) == ["reused", "ran", "not-selected"]
    assert "not run (--only)" in (tmp_path / "report.md").read_text()


def test_an_interrupted_step_leaves_no_files_and_a_rerun_finishes(tmp_path):
    steps = _steps("a", "b", "c")
    steps[1].interrupt = True
    with pytest.raises(KeyboardInterrupt):
        run_reproduce(tmp_path, steps, True, progress=False)
    assert _listing(tmp_path) == ["a", "a/a.json", "a/fig.png", "a/manifest.json",
                                  "a/section.md", "a/sub", "a/sub/data.json", "report.md"]
    report = (tmp_path / "report.md").read_text()
    assert "| a item |" in report and report.count("not run yet") == 2
    steps[1].interrupt = False
    outcomes = run_reproduce(tmp_path, steps, True, progress=False)
    assert _status(outcomes) == ["reused", "ran", "ran"]


def test_an_interrupted_redo_puts_the_previous_finished_step_back(tmp_path):
    steps = _steps("a")
    run_reproduce(tmp_path, steps, True, progress=False)
    before = _listing(tmp_path)
    steps[0].interrupt, steps[0].tag = True, "v2"
    with pytest.raises(KeyboardInterrupt):
        run_reproduce(tmp_path, steps, True, force=True, progress=False)
    assert _listing(tmp_path) == before
    assert (tmp_path / "a" / "fig.png").read_text() == "v1"


def test_a_failing_step_leaves_no_files(tmp_path):
    steps = _steps("a")
    steps[0].run = lambda out_dir, fast: (out_dir / "x").write_text("half") and 1 / 0
    with pytest.raises(ZeroDivisionError):
        run_reproduce(tmp_path, steps, True, progress=False)
    assert _listing(tmp_path) == ["report.md"]


@pytest.mark.parametrize("finished_new", [True, False])
def test_leftovers_of_a_hard_kill_are_cleaned_up(tmp_path, finished_new):
    steps = _steps("a")
    run_reproduce(tmp_path, steps, True, progress=False)
    # killed while redoing "a": the previous run set aside, the new one half written
    # (or finished, killed just before the previous one was removed)
    (tmp_path / "a").rename(tmp_path / ".a.old")
    (tmp_path / "a").mkdir()
    mf.write_manifest(tmp_path / "a", mf.manifest("a", True, finished=finished_new))
    for half_done in (".a.new", ".a.trash"):   # killed while creating / removing a folder
        (tmp_path / half_done / "sub").mkdir(parents=True)
    outcomes = run_reproduce(tmp_path, steps, True, progress=False)
    assert not [p.name for p in tmp_path.iterdir() if p.name.startswith(".")]
    # a finished manifest without its result file is not reused
    assert _status(outcomes) == ["ran" if finished_new else "reused"]


@pytest.mark.parametrize("what", ["foreign folder", "file"])
def test_an_out_it_did_not_write_is_refused_before_anything_runs(tmp_path, what):
    steps = _steps("a")
    out = tmp_path / "out"
    if what == "file":
        out.write_text("x")
    else:
        (out / "a").mkdir(parents=True)
        (out / "a" / "mine.txt").write_text("keep")
    with pytest.raises(ArmlabInputError, match="'a'" if what != "file" else "existing file"):
        run_reproduce(out, steps, True, progress=False)
    assert steps[0].runs == []
    assert what == "file" or _listing(out) == ["a", "a/mine.txt"]


def test_the_budget_starts_only_the_steps_that_fit(tmp_path):
    clock = [0.0]
    costs = {"a": (10.0, 12.0), "b": (100.0, 100.0), "c": (20.0, 20.0), "d": (None, 1.0)}
    steps = [FakeStep(n, i, estimate_s=(est, None), clock=clock, cost_s=cost)
             for i, (n, (est, cost)) in enumerate(costs.items())]
    outcomes = run_reproduce(tmp_path, steps, True, budget_s=40.0, progress=False,
                             clock=lambda: clock[0])
    # a: 10 <= 40 (takes 12); b: 100 > 28; c: 20 <= 28 (takes 20); d: no estimate, 8 s left
    assert _status(outcomes) == ["ran", "over-budget", "ran", "ran"]
    assert "over the --budget" in (tmp_path / "report.md").read_text()
    outcomes = run_reproduce(tmp_path, steps, True, budget_s=1.0, progress=False,
                             clock=lambda: clock[0])
    assert _status(outcomes) == ["reused", "over-budget", "reused", "reused"]
    outcomes = run_reproduce(tmp_path, steps, True, progress=False, clock=lambda: clock[0])
    assert _status(outcomes) == ["reused", "ran", "reused", "reused"]
    # --force with too small a budget for any (their estimates are now their real wall
    # times) keeps the matching runs and their sections
    outcomes = run_reproduce(tmp_path, steps, True, force=True, budget_s=1e-9, progress=False,
                             clock=lambda: clock[0])
    assert _status(outcomes) == ["reused"] * 4 and [len(s.runs) for s in steps] == [1, 1, 1, 1]
    assert (tmp_path / "report.md").read_text().count("| v1 | `armlab ") == 4


def test_a_step_estimate_is_its_last_wall_time_here(tmp_path):
    from armlab.reproduce.runner import estimate

    step = FakeStep("a", estimate_s=(5.0, 50.0))
    assert (estimate(tmp_path, step, True), estimate(tmp_path, step, False)) == (5.0, 50.0)
    run_reproduce(tmp_path, [step], True, progress=False)
    wall = json.loads((tmp_path / "a" / "manifest.json").read_text())["wall_s"]
    assert estimate(tmp_path, step, True) == pytest.approx(wall, rel=0, abs=0)
    assert estimate(tmp_path, step, False) == 50.0


def test_progress_bar_over_steps_and_sweep_bars_on(tmp_path, capsys):
    steps = _steps("a", "b", estimate_s=(3.0, 3.0))
    run_reproduce(tmp_path, steps, True, progress=True)
    err = capsys.readouterr().err
    assert "armlab reproduce" in err and "step 2/2 b" in err and "100%" in err
    assert [s.runs[0][1] for s in steps] == [True, True] and _PROGRESS["sweeps"] is False


def test_shipped_steps_are_found_without_importing_them():
    steps = discover_steps()
    names = [s.name for s in steps]
    assert names[0] == "foundation" and {"energy", "delay", "balsi", "sweeps",
                                         "robust_delay", "adaptive_delay"} <= set(names)
    assert [s.order for s in steps] == sorted(s.order for s in steps)
    assert all(len(s.estimate_s) == 2 and s.title for s in steps)
    assert all(s.estimate(True) > 0 for s in steps)  # --fast measured for each


def test_a_rerun_with_every_step_finished_loads_no_drake(tmp_path):
    # every shipped step marked finished with this code: the rerun must only read files
    for step in discover_steps():
        (tmp_path / step.name).mkdir()
        (tmp_path / step.name / f"{step.name}.json").write_text(json.dumps(
            {"step": step.name, "title": step.title, "rows": [], "figures": [], "text": "",
             "data": {}}))
        mf.write_manifest(tmp_path / step.name, mf.manifest(step.name, True, True, 1.0))
    code = ("import sys, json; from armlab.cli import main; "
            f"rc = main(['reproduce', '--fast', '--out', {str(tmp_path)!r}, '--json']); "
            "print(rc, 'pydrake' in sys.modules, file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    summary = json.loads(proc.stdout)
    assert proc.stderr.split()[-2:] == ["0", "False"]
    assert summary["reused"] == len(discover_steps()) and summary["ran"] == 0


@pytest.mark.parametrize("on", [True, False])
def test_the_robust_step_passes_the_progress_switch_to_its_box_sweeps(tmp_path, monkeypatch,
                                                                      on):
    from armlab.reproduce import robust_delay, sweep_progress

    seen = []

    class Stop(Exception):
        pass

    def study(config, out, progress=False, executor=None):
        seen.append(progress)
        raise Stop

    monkeypatch.setattr(robust_delay, "run_robust_study", study)
    with sweep_progress(on), pytest.raises(Stop):
        robust_delay.run(tmp_path, True)
    assert seen == [on]


def test_a_full_step_without_its_own_estimate_costs_the_measured_ratio_of_its_fast_one(
        tmp_path):
    from armlab.reproduce.runner import FULL_OVER_FAST, estimate

    step = FakeStep("a", 0, estimate_s=(30.0, None))
    assert estimate(tmp_path, step, True) == 30.0
    assert estimate(tmp_path, step, False) == FULL_OVER_FAST * 30.0
    assert estimate(tmp_path, FakeStep("b", 0, estimate_s=(30.0, 70.0)), False) == 70.0


def test_one_sitting_is_bounded_by_default_and_zero_lifts_it():
    from armlab.commands.reproduce import DEFAULT_BUDGET_MIN
    from armlab.cli import build_parser

    args = build_parser().parse_args(["reproduce"])
    assert args.budget == DEFAULT_BUDGET_MIN == 10.0
    assert build_parser().parse_args(["reproduce", "--budget", "0"]).budget == 0
