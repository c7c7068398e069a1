"""The robot-conditions report step's rows: the box's worst figures against its
targets, per robot-side model, and the gain map's rows per bound and noise."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from armlab.reproduce.robot_conditions import _box_rows, _gain_rows


def _point(rotor, tail, whole, status="ok", share=0.4, **params):
    s = SimpleNamespace(params={"model_rotor_inertia": rotor, **params})
    return s, {"status": status, "max_abs_error_rad": tail,
               "max_abs_error_whole_run_rad": whole, "peak_torque_share": share,
               "network": {"underrun_slots": 3}}


@pytest.mark.parametrize("tail, whole, verdict", [(0.03, 0.10, "met"), (0.06, 0.10, "not met"),
                                                  (0.03, 0.20, "not met")])
def test_a_box_row_states_its_worst_point_against_both_targets(tail, whole, verdict):
    pairs = [_point("auto", 0.01, 0.02), _point("auto", tail, whole)]
    (row,) = _box_rows(pairs, "cmd")
    assert row.ours.endswith(": " + verdict) and f"{tail:.4f}" in row.ours
    assert "links + rotors, 2 points" in row.item


def test_each_robot_model_gets_its_row_and_a_failed_point_is_said():
    pairs = [_point(0.0, 0.1, 0.3), _point("auto", 0.01, 0.02, status="diverged")]
    rows = {r.item.split(", ")[2]: r for r in _box_rows(pairs, "cmd")}
    assert set(rows) == {"robot model: links only", "robot model: links + rotors"}
    assert "1 of 1 points did not run" in rows["robot model: links + rotors"].ours


def test_the_gain_rows_list_every_gain_per_bound_and_noise():
    pairs = [_point(0.0, 0.01 * k, 0.02, local_observer=k, encoder_noise=n, observer_bound=b)
             for k in (20.0, 200.0) for n in (1e-4, 1e-3) for b in (True, False)]
    rows = _gain_rows(pairs, "cmd")
    assert len(rows) == 4 and "bounded by the noise" in rows[0].item
    assert all("K_I 20: tail 0.200" in r.ours and "K_I 200: tail 2.000" in r.ours for r in rows)


@pytest.mark.parametrize("tail, verdict", [(0.08, "met"), (0.12, "not met")])
def test_a_payload_row_is_its_own_and_has_the_payload_target(tail, verdict):
    pairs = [_point("auto", 0.01, 0.02), _point("auto", tail, 0.1, payload_kg=1.0)]
    rows = _box_rows(pairs, "cmd")
    assert len(rows) == 2
    (row,) = [r for r in rows if "1 kg payload" in r.item]
    assert row.seed.startswith("tail <= 0.1,") and row.ours.endswith(": " + verdict)
