"""The 7-DOF BaLSI's Baxter-sized defaults follow the arm (armlab.diagrams.balsi_scale)."""

from pathlib import Path

import numpy as np
import pytest

from armlab.diagrams.balsi_arm import arm_model, make_arm_balsi_diagram
from armlab.experiments.balsi_arm import run_arm_case
from armlab.diagrams.balsi_arm_cases import (
    BOX_PAYLOAD_KG,
    DEFAULT_PAYLOAD_KG,
    make_arm_case,
    payload_box,
)
from armlab.diagrams.balsi_scale import ArmScale, arm_scale
from armlab.errors import ArmlabInputError
from armlab.models.options import ModelOptions
from armlab.models.payload import Payload

ROOT = Path(__file__).resolve().parents[2]
SMALL = ModelOptions(urdf=ROOT / "tests/data/six_dof_arm.urdf")


def _drake_arm_mass(built) -> float:
    """The arm's moving mass from the run's own MultibodyPlant (not the regressor):
    every body not welded to the world, less the payload."""
    plant = built.plant
    fixed = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    return sum(plant.get_body(i).default_mass() for i in map(type(plant.world_body().index()),
                                                             range(plant.num_bodies()))
               if i not in fixed and plant.get_body(i).name() != "payload")


def test_baxter_is_its_own_scale_and_keeps_its_payload():
    model, _ = arm_model()
    assert arm_scale(model) == ArmScale(1.0, 1.0)
    case = make_arm_case("pick-place")
    assert case.payload == Payload(DEFAULT_PAYLOAD_KG)
    assert payload_box(case.scale)[0] == BOX_PAYLOAD_KG


def test_default_payload_is_the_same_fraction_of_any_arms_mass():
    """On another arm the default payload is 1 kg times its moving mass over Baxter's,
    both read from the Drake plants the runs build."""
    case = make_arm_case("pick-place", duration=0.01)
    small = make_arm_balsi_diagram(case, "exact", SMALL)
    baxter = make_arm_balsi_diagram(case, "exact")
    ratio = _drake_arm_mass(small) / _drake_arm_mass(baxter)
    assert 0.0 < ratio < 1.0
    mass = small.plant.GetBodyByName("payload").default_mass()
    assert mass == pytest.approx(DEFAULT_PAYLOAD_KG * ratio, rel=1e-9)
    assert baxter.plant.GetBodyByName("payload").default_mass() == DEFAULT_PAYLOAD_KG


def test_payload_beyond_the_arms_box_is_one_line():
    from armlab.experiments.balsi_arm import BalsiArmConfig

    model, _ = arm_model(SMALL)
    kg = payload_box(arm_scale(model))[0]
    assert kg < BOX_PAYLOAD_KG
    with pytest.raises(ArmlabInputError, match="outside the identifier's box") as info:
        BalsiArmConfig(payload_kg=float(np.nextafter(kg, 10.0)) * 1.01, options=SMALL)
    assert "\n" not in str(info.value)


def _gallery_names():
    from armlab.models.gallery import ARMS

    return [a.name for a in ARMS]


@pytest.mark.slow
@pytest.mark.parametrize("name", _gallery_names())
def test_gallery_arm_never_diverges_and_its_first_gated_estimate_predicts_the_torque(name):
    """``balsi run --urdf`` on the generic path of every gallery arm, its default
    payload: no divergence, and the first estimate the gate lets through predicts the
    plant's torque within 1 % of the identified part (the SO-100/101, iCub and Romeo
    arms diverged with Baxter's 1 kg). Tracking is not asserted: the iCub's ends
    'poor' with the exact model too (docs/balsi.md)."""
    from armlab.models.gallery import gallery_arm, gallery_root

    opts = gallery_arm(name).options(gallery_root())
    model, _ = arm_model(opts)
    case = make_arm_case("pick-place", scale=arm_scale(model))
    s = run_arm_case(case, "balsi", opts).summary
    assert s["status"] != "diverged", s["stop_reason"]
    used = [k for k, d in enumerate(s["determined_parameters"]) if d is None or d > 0]
    assert s["torque_prediction_rel_after_event"][used[0]] <= 0.01
    assert s["torque_prediction_rel"] <= 1e-3 * s["torque_prediction_rel_initial"]
