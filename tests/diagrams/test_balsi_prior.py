"""The prior of the 7-DOF BaLSI's first estimates (armlab.diagrams.balsi_prior) and the
first gated estimate it gives."""

import numpy as np
import pytest

from armlab.controllers.balsi_chain import prior_metric
from armlab.diagrams.balsi_arm import arm_model, true_and_initial
from armlab.experiments.balsi_arm import run_arm_case
from armlab.diagrams.balsi_arm_cases import make_arm_case, parameter_box
from armlab.diagrams.balsi_prior import prior_covariance
from armlab.errors import ArmlabInputError


def _prior():
    model, _ = arm_model()
    lo, hi = parameter_box(model)
    return model, lo, hi, prior_covariance(model, lo, hi)


def test_prior_is_positive_definite_and_whitened_by_the_identifiers_metric():
    model, _, _, P0 = _prior()
    assert P0.shape == (model.p, model.p)
    np.testing.assert_allclose(P0, P0.T, rtol=0, atol=1e-15 * np.abs(P0).max())
    assert np.linalg.eigvalsh(P0).min() > 0
    L = prior_metric(P0, model.p)
    np.testing.assert_allclose(L @ P0 @ L.T, np.eye(model.p), rtol=0, atol=1e-8)


@pytest.mark.parametrize("error,kg,com", [(0.3, 1.0, (0.0, 0.0, 0.0)),
                                          (-0.35, 2.0, (0.1, -0.1, 0.1)),
                                          (0.0, 0.0, (0.0, 0.0, 0.0))])
def test_initial_error_is_a_plausible_draw_of_the_prior(error, kg, com):
    """The plant's deviation from the initial model lies where the prior puts its
    mass: its Mahalanobis length is at most that of the box's generators all at
    their extremes, sqrt(3) standard deviations each (armlab.diagrams.balsi_prior),
    far below what the floor alone would give."""
    model, _, _, P0 = _prior()
    case = make_arm_case("pick-place", payload_kg=kg, payload_com=com, model_error=error)
    beta_true, beta0 = true_and_initial(case, model)
    d = beta_true - beta0
    m2 = float(d @ np.linalg.solve(P0, d))
    # 7 link factors + 10 payload parameters, each within sqrt(3) sd
    assert m2 <= 3.0 * 17


@pytest.mark.parametrize("bad,match", [(None, "needs the prior"), (np.eye(3), "43x43"),
                                       (-np.eye(43), "positive definite")])
def test_bad_prior_is_one_line(bad, match):
    with pytest.raises(ArmlabInputError, match=match):
        prior_metric(bad, 43)


@pytest.mark.parametrize("error,kg,com", [(-0.27, 1.62, (0.07, -0.04, 0.09)),
                                          (0.21, 0.35, (-0.08, 0.06, -0.02))])
def test_first_gated_estimate_predicts_the_plants_torque_within_one_percent(error, kg, com):
    """Pick-and-place, short run: the first hold interval gives no estimate (its
    equations fix as many directions as they count, no residual to judge them), the
    first gated one predicts the plant's true torque (Drake, payload included) within
    1 % of the identified part along the path."""
    case = make_arm_case("pick-place", payload_kg=kg, payload_com=com, model_error=error,
                         duration=0.06)
    s = run_arm_case(case, "balsi").summary
    used = [k for k, d in enumerate(s["determined_parameters"]) if d is None or d > 0]
    assert used, s["update_statuses"]
    assert s["torque_prediction_rel_initial"] > 0.05
    assert s["torque_prediction_rel_after_event"][used[0]] <= 0.01
