"""The regressor check: regressors times the model's parameters against its own dynamics.

Backs ``armlab model regressor [--urdf FILE --base LINK --tip LINK] [--samples N] --json``:
:func:`check_arm` (any arm the loader reads) and :func:`check_urdf` (URDF text) return
JSON-ready dicts with
``samples``, ``parameters``, ``base_parameters``, ``max_abs_residual`` and ``wall_s``.
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin

from armlab.models.regressor import (
    ArmRegressor,
    BaseParameters,
    arm_regressor,
    base_parameters,
    serial_chain_model,
)
from armlab.validation import positive_int


def regressor_check(regressor: ArmRegressor, samples: int = 200, seed: int = 1,
                    base: BaseParameters | None = None, theta=None) -> dict:
    """Regressors times the model's parameters against the model's own dynamics.

    Over ``samples`` random states (seeded, distinct from the base-set states):
    ``Phi theta`` vs ``M qd`` (CRBA), ``Psi theta`` vs ``C^T qd`` (Pinocchio's Coriolis
    matrix), ``Gamma theta`` vs ``G``, ``Y theta`` vs RNEA (+ URDF damping and Coulomb
    friction when the regressor has them), and the same with the base columns and
    ``beta = K theta``. Returns a JSON-ready dict (``samples``, ``parameters``,
    ``base_parameters``, ``max_abs_residual``, ``wall_s`` and details).
    """
    samples = positive_int("samples", samples)
    start = time.perf_counter()
    model, data = regressor.model, regressor.data
    if base is None:
        base = base_parameters(regressor)
    theta = regressor.parameters_of() if theta is None else np.asarray(theta, float)
    beta = base.of(theta)
    S = base.columns
    worst = {"momentum": 0.0, "coriolis_transpose": 0.0, "gravity": 0.0,
             "inverse_dynamics": 0.0, "base_momentum": 0.0, "base_momentum_rate": 0.0,
             "base_inverse_dynamics": 0.0}
    scale = 0.0
    for q, v, a in zip(*regressor.random_states(samples, seed)):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(model, data, q, v)
        g = pin.computeGeneralizedGravity(model, data, q).copy()
        tau = pin.rnea(model, data, q, v, a).copy()
        if "viscous" in regressor.friction:
            tau += np.asarray(model.damping) * v
        if "coulomb" in regressor.friction:
            tau += np.asarray(model.friction) * np.sign(v)
        fric = tau - pin.rnea(model, data, q, v, a)
        Phi, D = regressor.momentum_rows(q, v)
        Gam = regressor.gravity(q)
        Psi = D + Gam
        Psi[:, regressor.n_inertial:] = 0.0
        Y = regressor.torque(q, v, a)
        pdot_rate = C.T @ v - g - fric     # pdot - tau
        checks = {
            "momentum": Phi @ theta - M @ v,
            "coriolis_transpose": Psi @ theta - C.T @ v,
            "gravity": Gam @ theta - g,
            "inverse_dynamics": Y @ theta - tau,
            "base_momentum": Phi[:, S] @ beta - M @ v,
            "base_momentum_rate": D[:, S] @ beta - pdot_rate,
            "base_inverse_dynamics": Y[:, S] @ beta - tau,
        }
        for key, r in checks.items():
            worst[key] = max(worst[key], float(np.abs(r).max()))
        scale = max(scale, float(np.abs(tau).max()), float(np.abs(M @ v).max()))
    return {
        "samples": samples,
        "parameters": regressor.n_params,
        "base_parameters": base.size,
        "max_abs_residual": max(worst.values()),
        "wall_s": time.perf_counter() - start,
        "residuals": worst,
        "largest_term": scale,
        "joints": regressor.joint_names,
        "friction": list(regressor.friction),
        "base_parameter_names": list(base.names),
        "rank_rtol": base.rank_rtol,
        "seed": seed,
    }


def check_urdf(urdf_text: str, base: str | None = None, tip: str | None = None,
               samples: int = 200, seed: int = 1, friction=(), gravity: float = 9.81) -> dict:
    """:func:`regressor_check` of the chain ``base``-``tip`` of a URDF (the CLI's
    ``armlab model regressor --urdf``)."""
    start = time.perf_counter()
    reg = ArmRegressor(serial_chain_model(urdf_text, base, tip, gravity), friction)
    out = regressor_check(reg, samples, seed)
    out["wall_s"] = time.perf_counter() - start
    return out


def check_arm(arm: str = "right", samples: int = 200, seed: int = 1, friction=(),
              options=None) -> dict:
    """:func:`regressor_check` of an arm as the model loader reads it (a Baxter preset,
    or any serial arm through ``options``): ``armlab model regressor``."""
    start = time.perf_counter()
    reg, _ = arm_regressor(arm, options, friction)
    out = regressor_check(reg, samples, seed)
    out["wall_s"] = time.perf_counter() - start
    out["arm"] = arm
    return out
