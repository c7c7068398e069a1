"""How the default S1 spring constants were chosen (see :mod:`armlab.models.spring`).

The S1 axis stays horizontal whatever S0 does, and gravity's torque about it from
the links beyond S1 is ``G2 = A(r) cos q2 + B(r) sin q2`` exactly, where ``r`` is the
configuration of E0...W2 (the distal centre of mass rotates rigidly with q2). Averaged
over E0...W2 drawn uniformly from their ranges, ``G2_mean(q2) = A cos q2 + B sin q2``.
For a spring of (2.3)-(2.4) with fixed a, b, x0 the spring's share of G2 is linear in
k_eq; the default k_eq is the least-squares value making the S1 holding torque
G2_mean + G2_spring smallest over a uniform grid of S1's range. With a and b fixed
but k_eq and x0 free, the spring's share is linear in (k_eq, k_eq x0): that
unconstrained fit (:func:`unconstrained_offset_spring`) shows which sign of psi
admits a physical (k_eq > 0) balancing spring.

Run ``python tools/fit_s1_spring.py`` to print the constants and the residual.
"""

from __future__ import annotations

import numpy as np

from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.spring import S1SpringParams, spring_gravity_term, spring_length

#: Geometry of the default spring (physical choice, see armlab.models.spring).
DEFAULT_LEVER_A = 0.06
DEFAULT_ANCHOR_B = 0.1361
DEFAULT_FREE_LENGTH = 0.2722
FIT_SAMPLES = 20000
FIT_SEED = 0
FIT_GRID = 401


def mean_s1_gravity_coefficients(samples: int = FIT_SAMPLES, seed: int = FIT_SEED,
                                 options: ModelOptions | None = None) -> tuple[float, float]:
    """(A, B) of the mean S1 gravity torque A cos q2 + B sin q2, N m (right arm).

    Monte Carlo over uniform E0...W2 (S0 does not change gravity about S1); with
    the default 20 000 samples the standard error is about 0.07 N m.
    """
    options = (options or ModelOptions()).with_(spring=None)
    dyn = ArmDynamics("right", options)
    rng = np.random.default_rng(seed)
    qs = rng.uniform(dyn.lower, dyn.upper, size=(samples, dyn.n))
    a_sum = b_sum = 0.0
    for q in qs:
        q[1] = 0.0
        a_sum += dyn.gravity_links(q)[1]
        q[1] = 0.5 * np.pi
        b_sum += dyn.gravity_links(q)[1]
    return float(a_sum / samples), float(b_sum / samples)


def _grid_and_gravity(samples, seed, options):
    dyn = ArmDynamics("right", (options or ModelOptions()).with_(spring=None))
    coef_a, coef_b = mean_s1_gravity_coefficients(samples, seed, options)
    q2 = np.linspace(dyn.lower[1], dyn.upper[1], FIT_GRID)
    return q2, coef_a * np.cos(q2) + coef_b * np.sin(q2), (coef_a, coef_b)


def fit_s1_spring(a: float = DEFAULT_LEVER_A, b: float = DEFAULT_ANCHOR_B,
                  x0: float = DEFAULT_FREE_LENGTH, psi_sign: int = -1,
                  samples: int = FIT_SAMPLES, seed: int = FIT_SEED,
                  options: ModelOptions | None = None) -> tuple[S1SpringParams, dict]:
    """Least-squares k_eq for fixed (a, b, x0); returns the spring and a report."""
    q2, gravity, coefs = _grid_and_gravity(samples, seed, options)
    unit = S1SpringParams(k_eq=1.0, x0=x0, a=a, b=b, psi_sign=psi_sign)
    per_k = spring_gravity_term(q2, unit)
    k_eq = max(0.0, -float(per_k @ gravity) / float(per_k @ per_k))
    spring = S1SpringParams(k_eq=k_eq, x0=x0, a=a, b=b, psi_sign=psi_sign)
    residual = gravity + k_eq * per_k
    compression = x0 - spring_length(q2, spring)
    report = {
        "mean_gravity_coefficients_nm": [float(coefs[0]), float(coefs[1])],
        "rms_s1_gravity_torque_nm": float(np.sqrt(np.mean(gravity**2))),
        "rms_s1_torque_with_spring_nm": float(np.sqrt(np.mean(residual**2))),
        "compression_range_m": [float(compression.min()), float(compression.max())],
    }
    return spring, report


def unconstrained_offset_spring(psi_sign: int, a: float = DEFAULT_LEVER_A,
                                b: float = DEFAULT_ANCHOR_B, samples: int = FIT_SAMPLES,
                                seed: int = FIT_SEED) -> tuple[float, float, float]:
    """(k_eq, x0, rms residual) of the best-offsetting spring with k_eq, x0 free."""
    q2, gravity, _ = _grid_and_gravity(samples, seed, None)
    # G2_spring = k x0 * d(-L)/dq2 ... written as k x0 * u + k * w:
    zero = S1SpringParams(k_eq=1.0, x0=0.0, a=a, b=b, psi_sign=psi_sign)
    w = spring_gravity_term(q2, zero)                      # k = 1, x0 = 0
    u = spring_gravity_term(q2, S1SpringParams(1.0, 1.0, a, b, psi_sign)) - w  # per k x0
    (k_x0, k_eq), *_ = np.linalg.lstsq(np.column_stack([u, w]), -gravity, rcond=None)
    rms = float(np.sqrt(np.mean((gravity + k_x0 * u + k_eq * w) ** 2)))
    return float(k_eq), float(k_x0 / k_eq), rms
