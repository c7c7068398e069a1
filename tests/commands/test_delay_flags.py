"""The ``armlab delay run`` flags come from the settings table: each one lands in the
config's setting of the same name, and the table and the config's flat names agree."""

import argparse

import pytest

from armlab.commands import delay as cmd
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_presets import FLAT
from armlab.diagrams.delay_settings import GROUPS, PART_SETTINGS, SETTINGS

#: A value each kind can take that differs from every default, and what it becomes.
SAMPLE = {"float": ("0.07", 0.07), "count": ("3", 3), "on_off": ("on", True),
          "pair": ("0.2,0.1", (0.2, 0.1)), "hold": ("0.5", 0.5), "rotor": ("0.01", 0.01)}
FLAGGED = [s for s in SETTINGS if s.option is not None]
#: The flags a setting needs beside it to take effect (it belongs to that part).
CONTEXT = {"local_damping": ["--design", "robust"], "local_observer": ["--design", "robust"],
           "impedance_rate": ["--design", "impedance"],
           "adaptive_period": ["--adaptive", "balsi"],
           "model_rotor_inertia": ["--design", "robust"]}


def _parser():
    p = argparse.ArgumentParser()
    cmd._add_case_options(p)
    p.add_argument("--scenario", default=None)
    p.set_defaults(**dict.fromkeys(list(cmd.MODEL_FLAGS) + ["arm", "damping"], None))
    return p


def test_the_table_is_the_config_s_flat_names():
    assert [s.name for s in SETTINGS] == list(FLAT)
    assert all(s.group in (None, *GROUPS) for s in SETTINGS)
    assert all(s.kind != "choice" or s.choices for s in SETTINGS)


@pytest.mark.parametrize("setting", [s for s in FLAGGED if s.kind in SAMPLE],
                         ids=lambda s: s.name)
def test_each_flag_sets_its_setting(setting):
    text, value = SAMPLE[setting.kind]
    argv = ["--delay", "1.0", setting.option, text]
    if setting.name == "delay":
        argv = ["--delay", "0.5"]
        value = 0.5
    argv += CONTEXT.get(setting.name, [])
    cfg = cmd.case_from_args(_parser().parse_args(argv))
    got = cfg.flat()[setting.name]
    assert got == pytest.approx(value)


@pytest.mark.parametrize("setting", [s for s in FLAGGED if s.kind == "choice"],
                         ids=lambda s: s.name)
def test_each_choice_flag_takes_every_listed_value_and_refuses_others(setting, capsys):
    p = _parser()
    for choice in setting.choices:
        assert getattr(p.parse_args([setting.option, choice]), setting.name) == choice
    with pytest.raises(SystemExit):
        p.parse_args([setting.option, "no-such-value"])
    assert "invalid choice" in capsys.readouterr().err


def test_a_flag_not_given_leaves_the_design_s_value():
    cfg = cmd.case_from_args(_parser().parse_args(["--delay", "1", "--design", "robust"]))
    assert cfg == DelayConfig.of(1.0, design="robust")


PART_SAMPLE = {"float": ("0.05", 0.05), "count": ("3", 3), "on_off": ("off", False),
               "pair": ("0.1,0.4", (0.1, 0.4))}


def _at(data: dict, dotted: str):
    for key in dotted.split("."):
        data = data[key]
    return data


@pytest.mark.parametrize("setting", PART_SETTINGS, ids=lambda s: s.name)
def test_each_part_flag_lands_at_its_places(setting):
    from armlab.diagrams.delay_scenario import config_to_dict

    argv = ["--delay", "1.0", "--design", "robust", setting.option]
    if setting.kind == "choice":
        value = setting.choices[-1]
        argv.append(value)
    elif setting.kind == "off":
        value = False
    else:
        text, value = PART_SAMPLE[setting.kind]
        argv.append(text)
    if setting.name == "robot_tick":  # a tick must divide the 10 ms period
        argv[-1], value = "0.005", 0.005
    data = config_to_dict(cmd.case_from_args(_parser().parse_args(argv)))
    paths = setting.path if isinstance(setting.path, tuple) else (setting.path,)
    if setting.kind == "pair":
        half = len(paths) // 2
        expected = [value[k // half] for k in range(len(paths))]
    else:
        expected = [value] * len(paths)
    assert [_at(data, p) for p in paths] == pytest.approx(expected)


def test_the_part_settings_choices_are_the_parts():
    from armlab.models import network

    choices = {s.name: s.choices for s in PART_SETTINGS}
    assert choices["jitter"] == network.JITTERS
