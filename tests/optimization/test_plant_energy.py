"""The friction-aware energy (the oracle's model) and the friction fit from executed motions."""

import numpy as np
import pytest

from armlab.diagrams.executed_motion import ExecutedMotion
from armlab.models.realistic_plant import PlantConfig, PlantModel
from armlab.optimization.energy import EnergyCost
from armlab.optimization.friction_fit import fit_friction
from armlab.optimization.plant_energy import FrictionAwareEnergyCost
from armlab.optimization.trajectory import B_MAX, B_MIN, seed_trajectory

B_MID = np.sqrt(B_MIN * B_MAX)


def test_without_losses_or_payload_it_is_the_seed_energy():
    plant = PlantModel(config=PlantConfig(damping=False))
    cost = FrictionAwareEnergyCost.of_plant(plant)
    ref = EnergyCost()
    for B in (seed_trajectory().B, B_MID):
        assert cost.energy(B) == pytest.approx(ref.energy(B), rel=1e-12)


@pytest.mark.parametrize("cfg", [PlantConfig(viscous=0.5, coulomb=0.3),
                                 PlantConfig(viscous=0.1, coulomb=0.05, payload_kg=1.0)],
                         ids=["friction", "payload"])
def test_gradient_is_exact(cfg):
    cost = FrictionAwareEnergyCost.of_plant(PlantModel(config=cfg))
    for B in (seed_trajectory().B, B_MID):
        E, g = cost.gradient(B)
        assert E == pytest.approx(cost.energy(B), rel=1e-12)
        h = 1e-7
        fd = np.array([(cost.energy(B + h * e) - cost.energy(B - h * e)) / (2 * h)
                       for e in np.eye(7)])
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(g).max())


def test_losses_add_energy_and_the_payload_more():
    B = seed_trajectory().B
    E = [FrictionAwareEnergyCost.of_plant(PlantModel(config=c)).energy(B) for c in (
        PlantConfig(damping=False), PlantConfig(), PlantConfig(viscous=0.5, coulomb=0.3),
        PlantConfig(viscous=0.5, coulomb=0.3, payload_kg=1.0))]
    assert all(b > a for a, b in zip(E, E[1:])), E


@pytest.mark.parametrize("cfg", [PlantConfig(viscous=0.3, coulomb=0.2),
                                 PlantConfig(viscous=0.1, coulomb=0.4, payload_kg=0.5,
                                             damping=False)],
                         ids=["friction", "friction-payload"])
def test_fit_recovers_the_plant_friction_and_payload(cfg):
    """Least squares on the model's residual over two executed motions: b (damping +
    viscous), c and the payload's mass to 1 %."""
    motion = ExecutedMotion(cfg)
    logs = [motion.run(B, record=True).logs for B in (seed_trajectory().B, B_MID)]
    fit = fit_friction(motion.model, logs, motion.tracking.period, cfg.coulomb_velocity,
                       stride=8)
    b = (0.7 if cfg.damping else 0.0) + cfg.viscous
    np.testing.assert_allclose(fit.viscous, b, rtol=1e-2)
    np.testing.assert_allclose(fit.coulomb, cfg.coulomb, rtol=1e-2)
    assert fit.payload_mass_kg == pytest.approx(cfg.payload_kg, abs=1e-2)
    assert np.all(fit.residual_rms_Nm < 0.01 * fit.unexplained_rms_Nm)
    # the fitted model's energy is the plant's
    fitted = FrictionAwareEnergyCost(fit.fitted_dynamics(motion.model), fit.viscous,
                                     fit.coulomb, cfg.coulomb_velocity)
    oracle = FrictionAwareEnergyCost.of_plant(motion.plant)
    assert fitted.energy(B_MID) == pytest.approx(oracle.energy(B_MID), rel=1e-3)


def test_fit_on_a_frictionless_plant_finds_none():
    cfg = PlantConfig(damping=False)
    motion = ExecutedMotion(cfg)
    logs = [motion.run(seed_trajectory().B, record=True).logs]
    fit = fit_friction(motion.model, logs, motion.tracking.period, 0.01, stride=8)
    assert np.all(np.abs(fit.viscous) < 1e-2) and np.all(np.abs(fit.coulomb) < 1e-2)
