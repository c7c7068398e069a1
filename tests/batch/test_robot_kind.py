"""The delay sweep kind carries the robot's model (rotor inertia), its observer gain
and bound, and the start hold; the shipped robot-conditions specs load."""

from __future__ import annotations

import pytest

from armlab.batch.experiments import delay_scenario
from armlab.batch.kinds import check_params
from armlab.batch.spec import load_sweep
from armlab.errors import ArmlabInputError


def _params(**kw):
    return check_params("delay", {"delay": 0.3, "duration": 1.0, "design": "robust", **kw})


@pytest.mark.parametrize("bound, gains", [(True, "bounded"), (False, "uniform")])
def test_the_observer_bound_switch_reaches_the_robot_side(bound, gains):
    out = delay_scenario(_params(encoder_resolution=4e-4, encoder_noise=1e-3,
                                 local_observer=200.0, observer_bound=bound,
                                 rotor_inertia="auto", model_rotor_inertia="auto",
                                 start_hold=0.3, saturate=True), 0)
    k = out["observer_gain_1_s"]
    if gains == "uniform":
        assert k and all(v == 200.0 for v in k)  # one gain, recorded once or per joint
    else:
        assert min(k) < 200.0
    assert 0.0 < out["peak_torque_share"] <= 1.0 + 1e-12


@pytest.mark.parametrize("bad", [{"rotor_inertia": "big"}, {"model_rotor_inertia": -1.0},
                                 {"local_observer": -1.0}, {"start_hold": -0.5},
                                 {"observer_bound": 1}])
def test_bad_robot_parameters_are_refused_by_name(bad):
    with pytest.raises(ArmlabInputError) as info:
        _params(**bad)
    assert next(iter(bad)) in str(info.value)


@pytest.mark.parametrize("name, points", [("robot-box", 12), ("robot-box-fast", 2),
                                          ("robot-payload", 12), ("robot-payload-fast", 1),
                                          ("observer-gain", 32), ("observer-gain-fast", 4)])
def test_the_shipped_robot_specs_load(name, points):
    sweep = load_sweep(name)
    assert len(sweep.scenarios) == points
    assert all(s.params["friction_coulomb"] > 0 and s.params["rotor_inertia"] == "auto"
               for s in sweep.scenarios)
