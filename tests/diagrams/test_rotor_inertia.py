"""The actuators' reflected rotor inertia in the delayed loop's plant: Drake's mass
matrix gains exactly rho^2 J on its diagonal, the rule follows the effort limits, and
the compiled delayed loop's plant carries it too, and the executed-motion kernels
refuse what they do not model."""

from __future__ import annotations

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.errors import ArmlabInputError
from armlab.models.realistic_plant import (
    ROTOR_PEAK_ACCELERATION,
    PlantConfig,
    PlantModel,
    rotor_inertias,
)


def _mass_matrix(rotor, q=None):
    built = make_delay_diagram(DelayConfig.of(0.5, rotor_inertia=rotor))
    plant = built.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, built.handles.q0 if q is None else q)
    return plant.CalcMassMatrix(ctx), plant


@pytest.mark.parametrize("rotor", [0.05, (0.1, 0.1, 0.05, 0.05, 0.02, 0.02, 0.01), "auto"])
def test_the_mass_matrix_gains_the_reflected_inertia_on_its_diagonal(rotor):
    M0, plant = _mass_matrix(0.0)
    M1, _ = _mass_matrix(rotor)
    effort = [plant.get_joint_actuator(i).effort_limit()
              for i in plant.GetJointActuatorIndices()]
    J = rotor_inertias(PlantConfig(rotor_inertia=rotor), effort)
    np.testing.assert_allclose(M1 - M0, np.diag(J), rtol=0, atol=1e-12)


def test_the_rule_is_effort_over_the_peak_acceleration():
    J = rotor_inertias(PlantConfig(rotor_inertia="auto"), [50.0, 15.0])
    np.testing.assert_allclose(J, np.array([50.0, 15.0]) / ROTOR_PEAK_ACCELERATION)


@pytest.mark.parametrize("bad", [-0.1, float("nan"), "big", (0.1, -1.0)])
def test_bad_rotor_inertia_is_refused_naming_it(bad):
    with pytest.raises(ArmlabInputError) as info:
        PlantConfig(rotor_inertia=bad)
    assert "rotor" in str(info.value) and "\n" not in str(info.value)


def test_the_executed_motion_kernels_refuse_a_rotor_inertia_they_do_not_model():
    from armlab.diagrams.executed_motion import ExecutedMotion

    with pytest.raises(ArmlabInputError, match="rotor inertia"):
        ExecutedMotion(PlantConfig(rotor_inertia=0.1))


@pytest.mark.parametrize("rotor", [0.05, "auto"])
def test_the_kernel_plant_carries_the_same_reflected_inertia_as_drake(rotor):
    """PlantModel (the compiled delayed loop's plant) adds rho^2 J as Pinocchio's
    armature: its mass matrix equals Drake's to round-off."""
    q = np.array([0.1, -0.4, 0.2, 0.9, -0.3, 0.5, 0.1])
    M, _ = _mass_matrix(rotor, q)
    pm = PlantModel(config=PlantConfig(damping=False, saturate=False, rotor_inertia=rotor))
    np.testing.assert_allclose(pm.dyn.mass_matrix(q), M, rtol=0, atol=1e-10)
