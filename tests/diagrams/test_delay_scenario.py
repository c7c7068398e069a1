"""The delayed loop's config by parts: the flat spelling, presets as parts, and the
scenario file (YAML/JSON) that reproduces a run."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest
import yaml

from armlab.cli import main
from armlab.diagrams.delay_config import DESIGN_PARTS, DelayConfig, RobotSide, Timing
from armlab.diagrams.delay_scenario import (
    config_from_dict,
    dump_scenario,
    load_scenario,
)
from armlab.errors import ArmlabInputError

CASES = [
    dict(delay=0.5),
    dict(delay=0.3, predictor="integral", predictor_resync=5, initial_input="zero"),
    dict(delay=1.0, design="robust", model_error=0.1, friction=(0.5, 0.3), saturate=True,
         payload_kg=0.5, adaptive="balsi", output_delay=0.2, noise=1e-3, seed=3),
    dict(delay=0.5, design="impedance", q0=(0.1,) * 7, impedance_rate=15.0),
    dict(delay=0.5, design="robust", alpha=(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0),
         local_observer=0.0, correction="integral"),
]


def _same(a: DelayConfig, b: DelayConfig) -> bool:
    fa, fb = a.flat(), b.flat()
    oa, ob = fa.pop("options"), fb.pop("options")
    return fa == fb and oa.describe() == ob.describe()


def test_the_config_has_at_most_ten_parts_at_its_top():
    assert len(fields(DelayConfig)) <= 10


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.get("design", "seed"))
def test_flat_spelling_round_trips(case):
    cfg = DelayConfig.of(**case)
    assert DelayConfig.of(**cfg.flat()) == cfg
    assert cfg.with_(payload_kg=0.25).plant.payload_kg == 0.25


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.get("design", "seed"))
@pytest.mark.parametrize("suffix", [".yaml", ".json"])
def test_a_dumped_scenario_loads_back_to_the_same_config(tmp_path, case, suffix):
    cfg = DelayConfig.of(**case)
    path = dump_scenario(cfg, tmp_path / f"s{suffix}")
    assert _same(load_scenario(path), cfg)


@pytest.mark.parametrize("design", ["seed", "robust", "impedance"])
def test_designs_are_preset_parts(design):
    cfg = DelayConfig.of(1.0, design=design)
    assert cfg.robot == DESIGN_PARTS[design]["robot"]
    assert cfg.remote == DESIGN_PARTS[design]["remote"]
    # a part written out in full is the same loop as the design's name
    by_parts = DelayConfig(Timing(1.0), robot=DESIGN_PARTS[design]["robot"],
                           remote=DESIGN_PARTS[design]["remote"], design=design)
    assert by_parts == cfg


def test_a_partial_scenario_takes_the_design_presets_for_what_it_leaves_out():
    cfg = config_from_dict({"design": "robust", "timing": {"delay": 1.0},
                            "remote": {"correction": {"disturbance_rate": 0.5}},
                            "robot": {"damping": 10.0}})
    preset = DelayConfig.of(1.0, design="robust")
    assert cfg.remote.correction.disturbance_rate == 0.5
    assert cfg.remote.correction.kind == preset.remote.correction.kind == "observer"
    assert cfg.robot == RobotSide(gravity=True, damping=10.0, observer=200.0, reference="auto")
    assert cfg.remote.alpha == preset.remote.alpha


@pytest.mark.parametrize("data, needle", [
    ({"timing": {"delay": 1.0}, "remot": {}}, "'remot'"),
    ({"timing": {"delay": 1.0}, "remote": {"kind": "telepathy"}}, "'telepathy'"),
    ({"timing": {"delay": 1.0}, "remote": {"rollout": {"schem": "x"}}}, "'schem'"),
    ({"timing": {"delay": 1.0}, "plant": {"viscous": -1}}, "-1"),
    ({"timing": {"delay": 0.015}}, "0.015"),
    ({"timing": {}}, "timing.delay"),
    ({"timing": {"delay": 1.0}, "robot": {"observer": 100.0}}, "local gravity"),
])
def test_bad_scenarios_fail_with_one_line_naming_the_value(data, needle):
    with pytest.raises(ArmlabInputError) as info:
        config_from_dict(data)
    assert needle in str(info.value) and "\n" not in str(info.value)


def _run(capsys, *argv):
    code = main(list(argv) + ["--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return yaml.safe_load(out)


def test_a_run_from_its_own_scenario_file_is_the_same_run(tmp_path, capsys):
    first = _run(capsys, "delay", "run", "--delay", "0.3", "--design", "robust",
                 "--model-error", "0.1", "--payload", "0.2", "--duration", "0.8",
                 "--out", str(tmp_path / "a"))
    scenario = tmp_path / "a" / "run.scenario.yaml"
    assert "run.scenario.yaml" in first["files"]
    again = _run(capsys, "delay", "run", "--scenario", str(scenario), "--duration", "0.8",
                 "--out", str(tmp_path / "b"))
    a, b = (np.load(tmp_path / d / "run.npz") for d in "ab")
    np.testing.assert_array_equal(a["x"], b["x"])
    assert again["switches"] == first["switches"]
    # a flag given beside the file overrides it
    heavier = _run(capsys, "delay", "run", "--scenario", str(scenario), "--payload", "0.4",
                   "--duration", "0.8", "--out", str(tmp_path / "c"))
    assert heavier["payload_kg"] == 0.4 and heavier["model_error"] == 0.1


def test_design_flag_cannot_silently_relabel_a_complete_scenario(tmp_path, capsys):
    path = dump_scenario(DelayConfig.of(0.5, design="robust"), tmp_path / "s.yaml")
    code = main(["delay", "run", "--scenario", str(path), "--design", "seed",
                 "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "--design seed" in err and len(err.strip().splitlines()) == 1
