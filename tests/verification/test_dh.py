"""Table 2.1 against the plant's forward kinematics."""

import math

import numpy as np
import pytest

from armlab.verification.dh import dh_report


@pytest.fixture(scope="module", params=["right", "left"])
def report(request):
    return dh_report(request.param, samples=120, seed=2)


def test_printed_table_needs_a_quarter_turn_at_s1(report):
    np.testing.assert_allclose(report["dh_joint_offsets_rad"],
                               [0, math.pi / 2, 0, 0, 0, 0, 0], rtol=0, atol=1e-12)


def test_printed_table_is_right_to_its_rounding(report):
    # d3, d5, d7 are printed to 0.1 mm: the hand is off by tens of micrometres, no more
    assert 1e-6 < report["dh_max_position_err_m"] < 1e-4
    assert report["dh_max_rotation_err"] < 1e-9


def test_model_dh_parameters_reproduce_the_plant(report):
    assert report["dh_model_max_position_err_m"] < 1e-9
    np.testing.assert_allclose(report["dh_model_d_m"],
                               [0.27035, 0, 0.36442, 0, 0.37429, 0, 0.229525], rtol=0, atol=1e-9)
    np.testing.assert_allclose(report["dh_model_a_m"], [0.069, 0, 0.069, 0, 0.01, 0, 0],
                               rtol=0, atol=1e-9)
