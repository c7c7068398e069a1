"""The compiled articulated-body algorithm against pinocchio.aba and Drake's forward dynamics."""

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.multibody.plant import MultibodyPlant

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels.aba import CompiledABA
from armlab.models.kernels.chain import ChainConstants
from armlab.models.options import ModelOptions
from armlab.models.perturb import scale_link_masses
from armlab.models.plant import add_arm as add_baxter

#: relative agreement with pinocchio.aba, ||diff||_inf <= REL ||qdd||_inf (same algorithm,
#: different order of operations; cond(M) ~ 1e4 on this arm)
REL = 1e-12
unit = st.floats(0.0, 1.0)
fractions = st.lists(unit, min_size=21, max_size=21)

_MODELS = {}


def _model(arm="right", hand=False):
    if (arm, hand) not in _MODELS:
        dyn = ArmDynamics(arm, ModelOptions(hand=hand))
        _MODELS[arm, hand] = (dyn, CompiledABA(dyn.model))
    return _MODELS[arm, hand]


def _state(dyn, f, speed=1.0):
    """q over the joint range widened by 1 rad each side, qd and tau over (speed x) the
    velocity and effort limits."""
    f = np.asarray(f).reshape(3, 7)
    lo, hi = dyn.lower - 1.0, dyn.upper + 1.0
    q = lo + f[0] * (hi - lo)
    v = speed * (2 * f[1] - 1) * dyn.velocity_limits
    tau = (2 * f[2] - 1) * dyn.effort_limits
    return q, v, tau


def _rel(a, ref):
    return np.abs(a - ref).max() / np.abs(ref).max()


@settings(max_examples=300)
@given(f=fractions)
def test_matches_pinocchio_aba_over_random_states(f):
    dyn, aba = _model()
    q, v, tau = _state(dyn, f)
    ref = pin.aba(dyn.model, dyn.data, q, v, tau)
    assert _rel(aba(q, v, tau), ref) <= REL


@pytest.mark.parametrize("arm,hand", [("left", False), ("right", True)])
@settings(max_examples=40)
@given(f=fractions)
def test_matches_pinocchio_on_other_models(arm, hand, f):
    dyn, aba = _model(arm, hand)
    q, v, tau = _state(dyn, f, speed=3.0)
    ref = pin.aba(dyn.model, dyn.data, q, v, tau)
    assert _rel(aba(q, v, tau), ref) <= REL


def test_reads_the_model_it_is_given():
    """Perturbed masses, armature, another gravity: every constant comes from the model."""
    dyn = scale_link_masses(ArmDynamics("right"), 1.3)
    dyn.model.armature = np.linspace(0.01, 0.07, 7)
    dyn.model.gravity.linear = np.array([0.5, -0.2, -3.7])
    dyn.data = dyn.model.createData()
    aba = CompiledABA(dyn.model)
    rng = np.random.default_rng(4)
    for _ in range(50):
        q, v, tau = _state(dyn, rng.uniform(size=21))
        ref = pin.aba(dyn.model, dyn.data, q, v, tau)
        assert _rel(aba(q, v, tau), ref) <= REL
    # and the unperturbed model gives something else
    q, v, tau = _state(dyn, rng.uniform(size=21))
    assert _rel(_model()[1](q, v, tau), aba(q, v, tau)) > 1e-3


def test_batched_equals_one_by_one_bit_for_bit():
    dyn, aba = _model()
    rng = np.random.default_rng(0)
    q, v, tau = (np.array(x) for x in zip(*(_state(dyn, rng.uniform(size=21))
                                            for _ in range(30))))
    full = aba(q, v, tau)
    for k in (0, 7, 29):
        assert np.array_equal(full[k], aba(q[k], v[k], tau[k]))


def test_matches_drake_forward_dynamics():
    """qdd = M^-1 (tau - C qd + tau_g) from Drake's MultibodyPlant on the same URDF
    (observed: 4e-15 relative over 2000 states)."""
    dyn, aba = _model()
    plant = MultibodyPlant(0.0)
    add_baxter(plant, "right", ModelOptions())
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(100):
        q, v, tau = _state(dyn, rng.uniform(size=21))
        plant.SetPositions(ctx, q)
        plant.SetVelocities(ctx, v)
        rhs = tau - plant.CalcBiasTerm(ctx) + plant.CalcGravityGeneralizedForces(ctx)
        ref = np.linalg.solve(plant.CalcMassMatrix(ctx), rhs)
        worst = max(worst, _rel(aba(q, v, tau), ref))
    assert worst <= REL, worst


def test_rejects_a_tree_and_bad_chains():
    with pytest.raises(ArmlabInputError, match="serial chain"):
        CompiledABA(ArmDynamics("both").model)
    with pytest.raises(ArmlabInputError, match="serial chain"):
        ChainConstants.from_model(pin.buildSampleModelHumanoidRandom())
