"""Delay margin of the feedback-linearized loop (3.72) under a pure input delay.

Linearize the arm (2.5) under tau(t) = kappa(x(t - D)) about a rest configuration q*
tracked with q_des = q*, so that e1 = -dq. The controller (3.72) is, identically,

    kappa = M(q) (qdd_des + (alpha + beta) de1 + alpha beta e1) + C(q, qd) qd + G(q),

so Kd = alpha + beta and Kp = alpha beta (diagonal alpha, beta). At rest C qd is of
second order; what the delay leaves is the mismatch between the gravity the controller
cancels, G(q(t - D)), and the gravity that acts, G(q(t)). With Lambda = M(q*)^-1 dG/dq(q*),

    ddq(t) = -Lambda dq(t) + (Lambda - Kp) dq(t - D) - Kd ddq'(t - D).

Lambda is similar to the symmetric M^-1/2 dG/dq M^-1/2, so it has real eigenvalues
lambda_i and, for scalar gains, the loop splits into seven scalar modes

    y'' = -lambda y(t) + (lambda - Kp) y(t - D) - Kd y'(t - D),

a double integrator (lambda = 0) when gravity is negligible. Two ways to get the
largest D that keeps a mode stable:

* :func:`continuous_delay_margin`: continuous-time control, exactly (the crossing of
  the imaginary axis); for lambda = 0, D* = atan(Kd wc / Kp) / wc with
  wc^2 = (Kd^2 + sqrt(Kd^4 + 4 Kp^2)) / 2.
* :func:`sampled_delay_steps`: what armlab simulates, the controller sampled every Ts
  with a zero-order hold and the delay a whole number N of periods: the exact
  discretization of the mode over one period and its spectral radius for each N.
  The hold costs about Ts / 2 of margin.

These are frozen-time results at rest; along a moving path the Coriolis terms add a
velocity-dependent part, which is why the delay study checks them against simulation.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from armlab.errors import ArmlabInputError
from armlab.validation import positive_float


def continuous_delay_margin(kp: float, kd: float, lam: float = 0.0) -> float:
    """Smallest delay D > 0 at which y'' = -lam y + (lam - kp) y(t-D) - kd y'(t-D)
    has a root on the imaginary axis (inf if none), continuous-time control.

    At D = 0 the mode is s^2 + kd s + kp, stable for kp, kd > 0.
    """
    kp, kd = positive_float("kp", kp), positive_float("kd", kd)
    # |j kd w + kp - lam| = |w^2 - lam| gives a quadratic in w^2
    b = -(2.0 * lam + kd * kd)
    c = lam * lam - (kp - lam) ** 2
    disc = b * b - 4.0 * c
    if disc < 0:
        return math.inf
    best = math.inf
    for w2 in ((-b + math.sqrt(disc)) / 2.0, (-b - math.sqrt(disc)) / 2.0):
        if w2 <= 0:
            continue
        w = math.sqrt(w2)
        # e^{-j w D} (j kd w + kp - lam) = w^2 - lam
        phase = math.atan2(kd * w, kp - lam) - math.atan2(0.0, w2 - lam)
        d = (phase % (2.0 * math.pi)) / w
        if d > 0:
            best = min(best, d)
    return best


def _mode_matrices(kp: float, kd: float, lam: float, ts: float):
    A = np.array([[0.0, 1.0], [-lam, 0.0]])
    # exact zero-order-hold discretization via the augmented exponential
    aug = np.zeros((3, 3))
    aug[:2, :2] = A
    aug[1, 2] = 1.0
    E = expm(aug * ts)
    phi, gamma = E[:2, :2], E[:2, 2:3]
    K = np.array([[lam - kp, -kd]])
    return phi, gamma, K


def sampled_spectral_radius(kp: float, kd: float, lam: float, ts: float, steps: int) -> float:
    """Spectral radius of the sampled mode with a delay of ``steps`` periods.

    State [z_k, u_{k-1}, ..., u_{k-N}], z = (y, y'), u_k = K z_k applied on
    [t_{k+N}, t_{k+N+1}); stable iff the radius is < 1.
    """
    phi, gamma, K = _mode_matrices(kp, kd, lam, ts)
    n = int(steps)
    if n == 0:
        return float(max(abs(np.linalg.eigvals(phi + gamma @ K))))
    size = 2 + n
    F = np.zeros((size, size))
    F[:2, :2] = phi
    F[:2, 2 + n - 1:2 + n] = gamma  # u_{k-N} acts now
    F[2, :2] = K[0]                # u_k enters the line
    for i in range(1, n):
        F[2 + i, 2 + i - 1] = 1.0
    return float(max(abs(np.linalg.eigvals(F))))


def sampled_delay_steps(kp: float, kd: float, lam: float, ts: float, max_steps: int = 400) -> int:
    """Largest N such that delays of 0..N periods are all stable (-1 if N = 0 is not)."""
    ts = positive_float("ts", ts)
    last = -1
    for n in range(max_steps + 1):
        if sampled_spectral_radius(kp, kd, lam, ts, n) >= 1.0:
            return last
        last = n
    return last


def gravity_stiffness_eigenvalues(dyn, q, h: float = 1e-6) -> np.ndarray:
    """Real eigenvalues of M(q)^-1 dG/dq (links + S1 spring), central differences."""
    q = dyn.check_q(q)
    n = dyn.n
    dG = np.empty((n, n))
    for j in range(n):
        dq = np.zeros(n)
        dq[j] = h
        dG[:, j] = (dyn.gravity(q + dq) - dyn.gravity(q - dq)) / (2 * h)
    dG = 0.5 * (dG + dG.T)  # a Hessian of the potential: symmetric up to round-off
    L = np.linalg.cholesky(dyn.mass_matrix(q))
    Linv = np.linalg.inv(L)
    return np.sort(np.linalg.eigvalsh(Linv @ dG @ Linv.T))  # similar to M^-1 dG/dq


def delay_margin_report(alpha: float, beta: float, ts: float, lams) -> dict:
    """Margins (continuous and sampled) for scalar gains over a set of mode stiffnesses."""
    alpha, beta = positive_float("alpha", alpha), positive_float("beta", beta)
    kp, kd = alpha * beta, alpha + beta
    lams = np.atleast_1d(np.asarray(lams, float))
    if lams.size == 0:
        raise ArmlabInputError("delay_margin_report needs at least one mode stiffness")
    cont = [continuous_delay_margin(kp, kd, lam) for lam in lams]
    steps = [sampled_delay_steps(kp, kd, lam, ts) for lam in lams]
    k = int(np.argmin(steps))
    return {
        "alpha": alpha, "beta": beta, "kp": kp, "kd": kd, "ts_s": ts,
        "continuous_margin_s": float(min(cont)),
        "continuous_margin_double_integrator_s": continuous_delay_margin(kp, kd, 0.0),
        "sampled_max_stable_steps": int(steps[k]),
        "sampled_margin_s": float(steps[k] * ts),
        "first_unstable_delay_s": float((steps[k] + 1) * ts),
        "worst_mode_stiffness_1_s2": float(lams[k]),
        "mode_stiffness_range_1_s2": [float(lams.min()), float(lams.max())],
    }


def predictor_loop_radius(kp: float, kd: float, ts: float, steps: int, assumed_steps: int,
                          lam: float = 0.0, lam_model: float | None = None,
                          input_gain: float = 1.0) -> float:
    """Spectral radius of one linearized mode under predictor feedback with mismatch.

    Plant mode y'' = -lam y + g u(t - N Ts) (g = ``input_gain``: the plant's response
    to torque relative to the model's), sampled with a ZOH; the predictor rolls the
    *model* mode (lam_model, g = 1) out over the last N^ = ``assumed_steps`` commands,
    and u_k = K P_k with K the linearized kappa of the model. N^ = N, g = 1 and
    lam_model = lam give the delay-free loop's poles (plus zeros): perfect prediction.
    """
    lam_model = lam if lam_model is None else lam_model
    phi_m, gam_m, K = _mode_matrices(kp, kd, lam_model, ts)
    phi_p, gam_p, _ = _mode_matrices(kp, kd, lam, ts)
    gam_p = gam_p * input_gain
    N, Nh = int(steps), int(assumed_steps)
    M = max(N, Nh, 1)
    size = 2 + M
    F = np.zeros((size, size))
    row = np.zeros(size)
    row[:2] = (K @ np.linalg.matrix_power(phi_m, Nh))[0]
    power = np.eye(2)
    for i in range(1, Nh + 1):  # P_k = phi^Nh z_k + sum_i phi^(i-1) gam u_{k-i}
        row[2 + i - 1] += float((K @ power @ gam_m)[0, 0])
        power = power @ phi_m
    F[:2, :2] = phi_p
    if N == 0:
        F[:2, :] += gam_p @ row[None, :]
    else:
        F[:2, 2 + N - 1] += gam_p[:, 0]
    F[2, :] = row
    for i in range(1, M):
        F[2 + i, 2 + i - 1] = 1.0
    return float(max(abs(np.linalg.eigvals(F))))
