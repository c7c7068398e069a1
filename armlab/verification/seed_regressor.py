"""Is the seed's parametrization (4.47)-(4.50) exact? A numerical test.

The seed writes the error dynamics as ``xdot = f(t, x, u) + g(t, x, u) theta`` with
``theta = [a1, a2, a3^2 - a4^2, a3 a4]`` (4.50), ``f`` (4.48) and ``g`` (4.49), where
``den = a5^2 - a1 a2 + a2^2``, ``a5 = a3 cos q2 + a4 sin q2`` and
``a6 = a4 cos q2 - a3 sin q2`` all depend on the unknown parameters. Rows 3-4 of
``f + g theta`` must equal ``qdd - qdd_des``; :func:`residuals` compares them with the
true joint accelerations of the closed form (4.42)-(4.44) (verified against Drake in
tests/models/test_two_link.py).

What it finds (``armlab balsi seed-regressor``): with gravity the identity fails by
``-M^-1 G`` (no gravity term appears in (4.48)-(4.49)); with gravity switched off it
holds to round-off, but only when ``den``, ``a5`` and ``a6`` are evaluated at the
*true* parameters, so ``f`` and ``g`` cannot be computed from measured signals and
``theta`` does not enter linearly: evaluated at any other parameter value the identity
fails. The BaLSI of armlab therefore uses the momentum form of
armlab.models.two_link_regressor instead.
"""

from __future__ import annotations

import math

import numpy as np

from armlab.models import two_link as tl


def seed_f_g(q, v, tau, a, qdd_des=(0.0, 0.0)):
    """Rows 3-4 of ``f`` (4.48) and of ``g`` (4.49), as printed.

    Args:
        q, v: joint angles and rates.
        tau: joint torques.
        a: ``[a1, a2, a3, a4]`` used inside ``den``, ``a5``, ``a6``.
        qdd_des: desired accelerations.

    Returns:
        ``(f34, g34)``, shapes (2,) and (2, 4).
    """
    a1, a2, a3, a4 = a
    q2 = q[1]
    v1, v2 = v
    t1, t2 = tau
    a5 = a3 * math.cos(q2) + a4 * math.sin(q2)
    a6 = a4 * math.cos(q2) - a3 * math.sin(q2)
    den = a5**2 - a1 * a2 + a2**2
    f34 = np.array([t2 * a5 / den, (t1 - 2.0 * t2) * a5 / den]) - np.asarray(qdd_des, float)
    s2, c2 = math.sin(2.0 * q2), math.cos(2.0 * q2)
    w = (v1 + v2) ** 2 + v1**2
    g34 = np.array([
        [0.0, (t2 - t1 + a6 * (v1 + v2) ** 2) / den, -v1**2 * s2 / (2.0 * den), v1**2 * c2 / den],
        [-(t2 + a6 * v1**2) / den, (t1 - a6 * v2 * (v2 + 2.0 * v1)) / den, s2 * w / (2.0 * den),
         -c2 * w / den],
    ])
    return f34, g34


def seed_theta(a) -> np.ndarray:
    """(4.50) from ``[a1, a2, a3, a4]``."""
    a1, a2, a3, a4 = a
    return np.array([a1, a2, a3**2 - a4**2, a3 * a4])


def residuals(theta_true, b, samples: int = 200, seed: int = 0, a_inside=None) -> dict:
    """Largest ``|f + g theta - (qdd - qdd_des)|`` over random states, in three settings.

    Args:
        theta_true: true ``[a1, a2, a3, a4]`` (from the plant).
        b: true gravity coefficients ``[b1, b2]``.
        samples: random states (q in [-pi, pi]^2, qd in [-2, 2]^2, tau in [-20, 20]^2).
        seed: random seed.
        a_inside: the parameters inside den/a5/a6 for the third setting (default: the
            seed's initial guess mapped to lumped form is passed by the caller).

    Returns:
        ``with_gravity``, ``without_gravity`` (both with den at the true parameters),
        ``without_gravity_den_at_other`` (den etc. at ``a_inside``), and ``scale`` (the
        largest ``|qdd|`` seen), all in rad/s^2.
    """
    rng = np.random.default_rng(seed)
    theta_true = np.asarray(theta_true, float)
    th_seed = seed_theta(theta_true)
    worst = {"with_gravity": 0.0, "without_gravity": 0.0, "without_gravity_den_at_other": 0.0,
             "scale": 0.0}
    for _ in range(samples):
        q = rng.uniform(-math.pi, math.pi, 2)
        v = rng.uniform(-2.0, 2.0, 2)
        tau = rng.uniform(-20.0, 20.0, 2)
        for key, bb, a in (("with_gravity", b, theta_true),
                           ("without_gravity", (0.0, 0.0), theta_true),
                           ("without_gravity_den_at_other", (0.0, 0.0), a_inside)):
            if a is None:
                continue
            qdd = tl.forward_dynamics(q, v, tau, theta_true, bb)
            f34, g34 = seed_f_g(q, v, tau, a)
            r = float(np.max(np.abs(f34 + g34 @ th_seed - qdd)))
            worst[key] = max(worst[key], r)
            worst["scale"] = max(worst["scale"], float(np.max(np.abs(qdd))))
    return worst
