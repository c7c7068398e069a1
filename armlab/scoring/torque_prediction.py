"""How well an estimate predicts the torque: one metric for the 7-DOF BaLSI loop and the
adaptive delay loop.

The identifier estimates the base parameters ``beta`` of ``Y(q, qd, qdd) beta`` only;
the rest of the torque, ``known(q, qd)`` (the S1 spring, a modelled damping such as the
local loop's ``b qd``), the robot already knows and every model predicts exactly. The
error of an estimate ``beta_hat`` on held-out states is

    e = Y beta_hat + known - tau_true,

with ``tau_true`` the plant's own torque from Drake's inverse dynamics of the
MultibodyPlant *with its payload body* (an independent route: not the regressor, not
the estimate). Its size is reported twice:

* ``torque_prediction_rms_Nm``: ``rms(e)``, and ``torque_rms_Nm``: ``rms(tau_true)``;
* ``torque_prediction_rel``: ``rms(e) / rms(tau_true - known)``, relative to the part
  of the torque the identifier has to find (``identified_torque_rms_Nm``). This is
  the headline: a known term as large as the local loop's damping would otherwise
  dilute a 20 % error of the identified part to 3 %.

Both for the final estimate, the initial one (``*_initial``) and after each event
(``*_after_event``).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import MultibodyForces

#: Held-out states for the torque prediction: this many path samples at random times.
HELD_OUT_SAMPLES = 400


class TorqueTruth:
    """The plant's inverse dynamics (Drake, payload included) on given states.

    Args:
        plant: the finalized MultibodyPlant of the run (arm + payload body).
        model: the BaseRegressor whose ``known_torque`` is added (the spring applied
            outside the plant, a modelled damping).
        gravity: include the plant's force elements (gravity, its joint damping);
            False gives ``M(q) qdd + C(q, qd) qd`` only: the arm behind a local loop
            that cancels gravity (:mod:`armlab.diagrams.delay_adaptive`).
    """

    def __init__(self, plant, model, gravity: bool = True):
        self.plant = plant
        self.ctx = plant.CreateDefaultContext()
        self.model = model
        self.gravity = bool(gravity)

    def __call__(self, q, v, a) -> np.ndarray:
        p, ctx = self.plant, self.ctx
        p.SetPositions(ctx, q)
        p.SetVelocities(ctx, v)
        forces = MultibodyForces(p)
        if self.gravity:
            p.CalcForceElementsContribution(ctx, forces)
        return p.CalcInverseDynamics(ctx, a, forces) + self.model.known_torque(q, v)


def held_out_states(path, model, seed: int, samples: int = HELD_OUT_SAMPLES):
    """``(path_states, random_states)``: the desired path at random times (seeded) and
    random states of the joint box (as the base-set states, other seed)."""
    rng = np.random.default_rng([seed, 12])
    times = np.sort(rng.uniform(0.0, path.duration, samples))
    Q, V, A = path.sample_many(times)
    return (Q, V, A), model.full.random_states(samples, seed=1000 + seed)


def path_grid(path, samples: int = HELD_OUT_SAMPLES):
    """The desired path at the midpoints of ``samples`` equal intervals of its duration
    (deterministic): the samples the identifier bounds its own prediction on
    (armlab.controllers.balsi_chain), as many as the held-out states but not the
    same ones, so the bound is checked on states it was not computed at."""
    times = (np.arange(samples) + 0.5) * (path.duration / samples)
    return path.sample_many(times)


def prediction_rms(model, truth_tau, states, beta) -> float:
    """``rms(Y beta + known - tau_true)`` over ``states`` (N m)."""
    Q, V, A = states
    err = [model.inverse_dynamics(beta, q, v, a) - tau
           for q, v, a, tau in zip(Q, V, A, truth_tau)]
    return float(np.sqrt(np.mean(np.square(err))))


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def prediction_metrics(model, truth, states, final, initial, after=(), suffix: str = ""
                       ) -> dict:
    """The module's keys for estimates ``final``, ``initial`` and ``after`` (one per
    event) on ``states``, against ``truth`` (a :class:`TorqueTruth` or any
    ``(q, v, a) -> tau``); ``suffix`` is appended to every key."""
    Q, V, A = states
    tau = [truth(q, v, a) for q, v, a in zip(Q, V, A)]
    part = [t - model.known_torque(q, v) for t, q, v in zip(tau, Q, V)]
    scale = _rms(part)

    def err(beta):
        return prediction_rms(model, tau, states, beta)

    def rel(e):
        return e / scale if scale > 0 else None

    e_final, e_init = err(final), err(initial)
    e_after = [err(b) for b in after]
    out = {"torque_rms_Nm": _rms(tau), "identified_torque_rms_Nm": scale,
           "torque_prediction_rms_Nm": e_final,
           "torque_prediction_rms_initial_Nm": e_init,
           "torque_prediction_rms_after_event_Nm": e_after,
           "torque_prediction_rel": rel(e_final),
           "torque_prediction_rel_initial": rel(e_init),
           "torque_prediction_rel_after_event": [rel(e) for e in e_after]}
    return {k + suffix: v for k, v in out.items()}
