"""MultibodyPlant builders: actuators, limits, mounting, switches, any working dir."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.baxter_urdf import PACKAGE_NAME
from armlab.models.options import ModelOptions
from armlab.models.plant import arm_indices
from armlab.models.plant import make_arm_plant as make_baxter_plant

EFFORT = [50.0, 100.0, 50.0, 50.0, 15.0, 15.0, 15.0]
VELOCITY = [1.5, 1.5, 1.5, 1.5, 4.0, 4.0, 4.0]


@pytest.mark.parametrize("arm", ["right", "left"])
def test_one_arm_has_seven_actuated_joints_with_manufacturer_limits(arm):
    plant = make_baxter_plant(arm)
    assert plant.num_positions() == 7 and plant.num_velocities() == 7
    assert plant.num_actuators() == 7
    idx = arm_indices(plant, load_arm(arm))
    efforts = [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    np.testing.assert_array_equal(np.array(efforts)[idx.actuator_indices], EFFORT)
    np.testing.assert_array_equal(plant.GetVelocityUpperLimits()[idx.velocity_indices], VELOCITY)
    np.testing.assert_allclose(plant.GetPositionLowerLimits()[idx.position_indices][:2],
                               [-1.70167993878, -2.147], rtol=0, atol=1e-12)


def test_dual_arm_plant():
    plant = make_baxter_plant("both")
    assert plant.num_positions() == 14 and plant.num_actuators() == 14


@pytest.mark.parametrize("arm,xyz,yaw", [
    ("right", [0.024645, -0.219645, 0.118588], -0.7854),
    ("left", [0.024645, 0.219645, 0.118588], 0.7854),
])
def test_arm_is_mounted_as_on_the_torso(arm, xyz, yaw):
    plant = make_baxter_plant(arm)
    ctx = plant.CreateDefaultContext()
    X = plant.CalcRelativeTransform(ctx, plant.world_frame(), plant.GetFrameByName(f"{arm}_arm_mount"))
    expected = RigidTransform(RollPitchYaw(0, 0, yaw), xyz)
    assert X.IsNearlyEqualTo(expected, 1e-12)


def test_plant_loads_from_any_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert make_baxter_plant("right").num_positions() == 7


def test_package_url_resolves_through_the_package_map():
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from armlab.models.baxter_urdf import PACKAGE_XML

    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.package_map().AddPackageXml(str(PACKAGE_XML))
    parser.AddModels(url=f"package://{PACKAGE_NAME}/urdf/baxter.urdf")
    assert plant.num_joints() > 14


@pytest.mark.parametrize("damping,expected", [(False, 0.0), (True, 0.7)])
def test_damping_switch(damping, expected):
    plant = make_baxter_plant("right", ModelOptions(damping=damping))
    for name in ("right_s0", "right_w2"):
        assert plant.GetJointByName(name).default_damping() == expected


def test_hand_switch_changes_mass_by_the_hand():
    b = make_baxter_plant("right")
    base = b.CalcTotalMass(b.CreateDefaultContext())
    p = make_baxter_plant("right", ModelOptions(hand=True))
    assert p.CalcTotalMass(p.CreateDefaultContext()) - base == pytest.approx(0.19125, abs=1e-12)


@pytest.mark.parametrize("g", [0.0, 9.81, 1.62])
def test_gravity_option(g):
    plant = make_baxter_plant("right", ModelOptions(gravity=g))
    np.testing.assert_array_equal(plant.gravity_field().gravity_vector(), [0, 0, -g])


@pytest.mark.parametrize("bad", [-0.01, float("nan"), float("inf"), "0.01"])
def test_bad_time_step(bad):
    with pytest.raises(ArmlabInputError, match="time_step"):
        make_baxter_plant("right", time_step=bad)


@pytest.mark.parametrize("bad", [float("nan"), -9.81, float("inf")])
def test_bad_gravity(bad):
    with pytest.raises(ArmlabInputError, match="gravity"):
        ModelOptions(gravity=bad)
