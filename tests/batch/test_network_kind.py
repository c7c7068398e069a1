"""The delay sweep kind carries the network and the robot-side sensing."""

from __future__ import annotations

import pytest

from armlab.batch.experiments import delay_scenario
from armlab.batch.kinds import check_params
from armlab.batch.spec import load_sweep
from armlab.errors import ArmlabInputError


def _params(**kw):
    return check_params("delay", {"delay": 0.3, "duration": 1.0, "design": "robust", **kw})


def test_a_network_point_reports_what_its_network_did():
    out = delay_scenario(_params(network=True, network_latency=0.1, jitter_width=0.1,
                                 loss=0.2, clock_offset=1.0, encoder_resolution=4e-4), 3)
    assert out["network"]["lost_packets"] > 0
    assert out["status"] in ("ok", "poor", "diverged")


def test_without_network_or_sensing_the_point_is_the_plain_loop():
    assert "network" not in delay_scenario(_params(), 0)


@pytest.mark.parametrize("bad", [{"loss": 1.0}, {"burst_leave": 0.0}, {"jitter_width": -0.1},
                                 {"plan": 0}])
def test_bad_network_parameters_are_refused_by_name(bad):
    with pytest.raises(ArmlabInputError) as info:
        _params(**bad)
    assert next(iter(bad)) in str(info.value)


@pytest.mark.parametrize("name", ["network-jitter-loss", "network-jitter-loss-fast"])
def test_the_shipped_network_specs_load(name):
    sweep = load_sweep(name)
    assert len(sweep.scenarios) >= 4
    assert all(s.params["network"] for s in sweep.scenarios)
