"""The actuators' rotor inertia in the models (robot side and the remote's view of the
arm behind it): the models' joint-space inertia is the plant's (Drake's, with its
JointActuator rotor inertia) at every pose, the link-mass error leaves the actuators
alone, bad settings cost one line, and the friction floor it removes."""

from __future__ import annotations

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay import simulate_delay
from armlab.scoring.delay import metrics
from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses, with_rotor_inertia
from armlab.models.realistic_plant import reflected_inertia_rule

ROBUST = dict(design="robust", saturate=True)


def _drake_mass_matrix(built, q):
    plant = built.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return plant.CalcMassMatrix(ctx)


@pytest.mark.parametrize("rotor", ["auto", 0.02, (0.1, 0.1, 0.05, 0.05, 0.02, 0.02, 0.01)])
def test_the_models_inertia_is_the_plants_with_the_same_rotor_figure(rotor):
    built = make_delay_diagram(DelayConfig.of(1.0, rotor_inertia=rotor,
                                              model_rotor_inertia=rotor, **ROBUST))
    h = built.handles
    for s in (0.0, 0.5, 1.0):
        q = np.asarray(h.path.q(s * h.path.duration), float)
        M = _drake_mass_matrix(built, q)
        np.testing.assert_allclose(h.robot_model.mass_matrix(q), M, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(h.model.mass_matrix(q), M, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_a_link_mass_error_scales_the_links_not_the_actuators(factor):
    dyn = ArmDynamics("right")
    J = reflected_inertia_rule(dyn.effort_limits)
    q = np.linspace(-0.3, 0.6, dyn.n)
    with_j = scale_link_masses(with_rotor_inertia(dyn, J), factor)
    np.testing.assert_allclose(with_j.mass_matrix(q),
                               factor * dyn.mass_matrix(q) + np.diag(J), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("flat, needle", [
    (dict(model_rotor_inertia=-0.1, **ROBUST), "--model-rotor-inertia"),
    (dict(model_rotor_inertia="big", **ROBUST), "--model-rotor-inertia"),
    (dict(model_rotor_inertia="auto"), "--model-rotor-inertia"),  # the seed design
    (dict(model_rotor_inertia="auto", design="impedance"), "--model-rotor-inertia"),
    (dict(model_rotor_inertia="auto", adaptive="balsi", **ROBUST), "--adaptive"),
])
def test_bad_model_rotor_settings_are_refused_in_one_line(flat, needle):
    with pytest.raises(ArmlabInputError) as info:
        DelayConfig.of(1.0, **flat)
    assert needle in str(info.value) and "\n" not in str(info.value)


def _tail_and_whole(**flat):
    built = make_delay_diagram(DelayConfig.of(1.0, friction=(0.5, 0.3), rotor_inertia="auto",
                                              start_hold=1.0, **ROBUST, **flat))
    m = metrics(simulate_delay(built, 7.0), built)
    return m["max_abs_error_rad"], m["max_abs_error_whole_run_rad"]


@pytest.mark.slow
def test_the_models_rotor_inertia_lifts_the_friction_floor():
    """With friction 0.5 N m s/rad + 0.3 N m and the plant's rotor inertia, the robot's
    observer rejects friction on the wrist only when its model carries the rotor
    inertia (docs/robot_conditions.md, "Friction on the light wrist")."""
    tail_links, whole_links = _tail_and_whole()
    tail_rotor, whole_rotor = _tail_and_whole(model_rotor_inertia="auto")
    assert tail_links > 0.1 and whole_links > 0.15
    assert tail_rotor <= 0.05 and whole_rotor <= 0.15
