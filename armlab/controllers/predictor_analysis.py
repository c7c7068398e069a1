"""The sampled predictor loop, linearized on the 7-DOF arm with mismatched models.

Why the seed's predictor breaks at a 2 % mass error, and which design survives 20 %:
freeze the arm at a configuration q* of the path (at rest, q_des = q*), linearize
everything about it (:mod:`armlab.controllers.rest_linearization`), and write one
control period of the whole sampled loop as a linear map z_{k+1} = F z_k. The loop is stable at q* iff the spectral radius of F is
below 1 (:func:`spectral_radius`).

    plant:   M dq'' = u(t - D) - (K - K_loc) dq - (B_loc + B_f) dq'
    model:   M_m dq'' = u - K_m dq - B_loc dq'           (what the remote side believes)
    law:     u_k = M_m (-K_p P_q - K_d P_v) + K_m P_q + B_loc (P_v + Ts/2 a_ref) - d^_k

with K = dG/dq of the true arm (links + S1 spring + payload), K_loc the robot side's
compensated stiffness ((1 + F) K_links + K_spring with local gravity compensation,
else 0), B_loc the local damping, B_f the plant's unknown viscous friction, M_m =
(1 + E) M and K_m = 0 behind a gravity-compensating local loop or (1 + E) K_links +
K_spring without one. The remote side measures q (and the differenced velocity) D_o
late; the predictor rolls the *model* out over N_o^ + N^ periods (exactly, by the ZOH
discretization; the nonlinear controller uses heun2) from either the measured state
(``correction="none"``, the seed) or the observer's estimate, and adds d^ over the
horizon (:mod:`armlab.controllers.observer_predictor`).

State z_k: plant x_k (14), the output-delay line (14 N_o), the sent torques
u_k ... u_{k-L+1} (7 L), the observer's x^ (14) and d^ (7). This is the real
7-DOF linearization: M, K_links, K_spring from :class:`ArmDynamics` (payload from a
Drake plant), not scalar modes, since M^-1 K and M^-1 K_m do not share eigenvectors
once the spring, the payload or two different mass errors enter. Its limits:
frozen time (the path's velocities, <= 0.53 rad/s, add Coriolis terms it ignores),
small signals (it cannot see the *bias* a model error creates, nor saturation,
Coulomb friction or quantization); the simulations (:mod:`armlab.experiments.robust_delay`)
check it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import expm

from armlab.controllers.observer_predictor import observer_gains
from armlab.controllers.rest_linearization import (  # re-exported (__all__)
    Linearization,
    effective_damping,
    gravity_growth_rates,
    linearize,
    payload_plant_for,
)
from armlab.errors import ArmlabInputError


@dataclass(frozen=True)
class LoopSpec:
    """A design and its mismatches, as the linear analysis takes them.

    Attributes:
        delay_steps: N, the input delay in periods.
        assumed_steps: N^, the delay the predictor assumes, periods (None: N).
        output_steps: N_o, the output delay in periods.
        model_error, robot_model_error: E, F (link-mass fractions).
        local_gravity: local gravity compensation; local_damping: (n,) b, N m s/rad.
        local_observer: K_I of the robot's momentum observer, 1/s (0: none); its
            residual r = K_I (M_r v - xi), xi' = u - B_loc v at rest, is subtracted
            locally (:mod:`armlab.controllers.local_observer`).
        friction: (n,) or scalar unknown viscous friction of the plant, N m s/rad.
        correction: ``"none"`` (measured state) or ``"observer"``.
        alpha, beta, observer_rate, disturbance_rate: 1/s.
        held_damping: the law compensates b (v + a_ref Ts / 2) (HeldKappaLaw).
        period: Ts.
    """

    delay_steps: int = 100
    assumed_steps: int | None = None
    output_steps: int = 0
    model_error: float = 0.0
    robot_model_error: float = 0.0
    local_gravity: bool = False
    local_damping: np.ndarray | None = None
    local_observer: float = 0.0
    friction: float | np.ndarray = 0.0
    correction: str = "none"
    alpha: float = 5.0
    beta: float = 5.0
    observer_rate: float = 15.0
    disturbance_rate: float | None = None
    disturbance_order: int = 1
    held_damping: bool = True
    period: float = 0.01

    def with_(self, **kw) -> "LoopSpec":
        return replace(self, **kw)


def _zoh(A, B, T):
    n, m = A.shape[0], B.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n], aug[:n, n:] = A, B
    E = expm(aug * T)
    return E[:n, :n], E[:n, n:]


def _second_order(Minv, K, B):
    n = K.shape[0]
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ K
    A[n:, n:] = -Minv @ B
    Bu = np.vstack([np.zeros((n, n)), Minv])
    return A, Bu


def loop_matrix(lin: Linearization, spec: LoopSpec) -> np.ndarray:
    """F of z_{k+1} = F z_k (module docstring) for one configuration and design."""
    return loop_affine(lin, spec)[0]


def loop_affine(lin: Linearization, spec: LoopSpec) -> tuple[np.ndarray, np.ndarray]:
    """(F, g) of z_{k+1} = F z_k + g: g collects the constant torques of the
    linearization at rest at q* (what the remote law cancels, G_m(q*), against what
    acts, G(q*) less the local compensation), i.e. the *bias* a model error, a
    robot-side model error or a payload creates; :func:`steady_offset` solves for
    the offset it leaves.

    One period in named steps: the plant's discretization (:func:`_plant_model`), the
    remote model's and the law's (:func:`_remote_model`), the state's layout
    (:func:`_layout`), then the plant's step, the delayed measurement, the estimate
    (:func:`_estimate`), the prediction and the law (:func:`_predicted_law`)."""
    n = lin.q.size
    T = spec.period
    N, Nt, No = _periods(spec)
    Ap, Bp, npl = _plant_model(lin, spec)
    Phi_p, Gam_p = _zoh(Ap, Bp, T)
    remote = _remote_model(lin, spec, Nt)
    G_m0, c_p = _constant_torques(lin, spec)
    L = max(N, Nt) + 1
    lay = _layout(n, npl, No, L)
    size = lay["size"]
    Z = np.eye(size, size + 1)  # the last column is the constant input "1"
    one = np.zeros(size + 1)
    one[-1] = 1.0
    out = np.zeros((size, size + 1))
    x = Z[lay["x"]]
    if npl > 2 * n:  # the constant torque acts on v only, not on the observer's xi
        Bc = np.vstack([np.zeros((n, n)), np.linalg.inv(lin.M), np.zeros((n, n))])
        x1 = Phi_p @ x + Gam_p @ Z[lay["u"][N]] + _zoh(Ap, Bc, T)[1] @ np.outer(c_p, one)
    else:
        x1 = Phi_p @ x + Gam_p @ (Z[lay["u"][N]] + np.outer(c_p, one))
    out[lay["x"]] = x1
    hist = [x[:2 * n]] + [Z[s] for s in lay["meas"]]  # x_k, x_{k-1}, ... (q, v)
    for j in range(No):
        out[lay["meas"][j]] = hist[j]
    y = x1[:2 * n] if No == 0 else hist[No - 1]  # x(t_{k+1 - No})
    u_next = [Z[lay["u"][j]] for j in range(L)]  # u_{k-j} becomes u_{(k+1)-(j+1)}
    held = u_next[Nt] - np.outer(G_m0, one)
    est, dh, ddt = _estimate(spec, remote, y, held, Z[lay["est"]], Z[lay["d"]],
                             Z[lay["d_rate"]])
    out[lay["u"][0]] = _predicted_law(spec, remote, Nt, est, u_next, G_m0, one, dh, ddt)
    for j in range(1, L):
        out[lay["u"][j]] = u_next[j - 1]
    observed = spec.correction == "observer"
    out[lay["est"]] = est if observed else 0.0 * est
    out[lay["d"]] = dh if observed else 0.0 * dh
    out[lay["d_rate"]] = ddt if (observed and spec.disturbance_order == 2) else 0.0 * ddt
    return out[:, :size], out[:, size]


def _periods(spec: LoopSpec) -> tuple[int, int, int]:
    """(N, N^ + N_o, N_o): the delay, the prediction horizon and the output delay in
    periods."""
    N = int(spec.delay_steps)
    Nh = N if spec.assumed_steps is None else int(spec.assumed_steps)
    No = int(spec.output_steps)
    Nt = Nh + No
    if N < 1 or Nt < 1:
        raise ArmlabInputError("the linear analysis needs a delay of at least one period")
    return N, Nt, No


def _local_damping(lin: Linearization, spec: LoopSpec) -> np.ndarray:
    n = lin.q.size
    b_loc = np.zeros(n) if spec.local_damping is None else np.asarray(spec.local_damping, float)
    return np.diag(b_loc)


def _plant_model(lin: Linearization, spec: LoopSpec):
    """(A, B, size) of the plant behind the robot-side loop, continuous time: (dq, dv),
    and the momentum observer's xi when the robot side has one (K_I > 0)."""
    n = lin.q.size
    F = spec.robot_model_error
    B_plant = _local_damping(lin, spec)
    B_f = np.diag(np.broadcast_to(np.asarray(spec.friction, float), (n,)))
    K_loc = ((1 + F) * lin.K_links + lin.K_spring) if spec.local_gravity else np.zeros((n, n))
    Ap, Bp = _second_order(np.linalg.inv(lin.M), lin.K - K_loc, B_plant + B_f)
    Ki = float(spec.local_observer)
    if Ki <= 0:
        return Ap, Bp, 2 * n
    Minv, M_r = np.linalg.inv(lin.M), (1 + F) * lin.M_nom
    A3 = np.zeros((3 * n, 3 * n))
    A3[:2 * n, :2 * n] = Ap
    A3[n:2 * n, n:2 * n] -= Minv @ (Ki * M_r)   # - r = -K_I (M_r v - xi)
    A3[n:2 * n, 2 * n:] = Ki * Minv
    A3[2 * n:, n:2 * n] = -B_plant               # xi' = u - B_loc v
    return A3, np.vstack([Bp, np.eye(n)]), 3 * n


def _remote_model(lin: Linearization, spec: LoopSpec, Nt: int) -> dict:
    """What the remote side believes, discretized: M_m, Phi_m, Gam_m, the powers
    Phi_m^i (i <= Nt) of the prediction, and the law's state gain Kx."""
    n = lin.q.size
    E, T = spec.model_error, spec.period
    B_model = _local_damping(lin, spec)
    M_m = (1 + E) * lin.M_nom
    K_m = np.zeros((n, n)) if spec.local_gravity else (1 + E) * lin.K_links + lin.K_spring
    Phi_m, Gam_m = _zoh(*_second_order(np.linalg.inv(M_m), K_m, B_model), T)
    # the prediction over Nt periods: P = Phi^Nt x^ + sum_i Phi^(i-1) Gam (u_{k-i} + d^)
    pw = [np.eye(2 * n)]
    for _ in range(Nt):
        pw.append(Phi_m @ pw[-1])
    kp, kd = spec.alpha * spec.beta, spec.alpha + spec.beta
    Kx = np.hstack([-M_m * kp + K_m, -M_m * kd + B_model])
    if spec.held_damping:
        Kx = Kx + np.hstack([B_model * (-kp), B_model * (-kd)]) * (T / 2)
    return {"M_m": M_m, "Phi_m": Phi_m, "Gam_m": Gam_m, "pw": pw, "Kx": Kx}


def _constant_torques(lin: Linearization, spec: LoopSpec) -> tuple[np.ndarray, np.ndarray]:
    """(G_m(q*), c): the gravity the remote law cancels, and the constant torque on the
    plant (local compensation less the true G(q*))."""
    n = lin.q.size
    E, F = spec.model_error, spec.robot_model_error
    G_m0 = np.zeros(n) if spec.local_gravity or lin.G is None else \
        (1 + E) * lin.G_links + lin.G_spring
    if lin.G is None:
        return G_m0, np.zeros(n)
    tau_loc0 = ((1 + F) * lin.G_links + lin.G_spring) if spec.local_gravity else 0.0
    return G_m0, tau_loc0 - lin.G


def _layout(n: int, npl: int, No: int, L: int) -> dict:
    """Where each part of z sits: the plant, the output-delay line x_{k-1-j}, the sent
    torques u_{k-j}, the observer's x^, d^ and d^'s rate (order 2)."""
    off = npl
    meas = [slice(off + 2 * n * j, off + 2 * n * (j + 1)) for j in range(No)]
    off += 2 * n * No
    u = [slice(off + n * j, off + n * (j + 1)) for j in range(L)]
    off += n * L
    return {"x": slice(0, npl), "meas": meas, "u": u, "est": slice(off, off + 2 * n),
            "d": slice(off + 2 * n, off + 3 * n), "d_rate": slice(off + 3 * n, off + 4 * n),
            "size": off + 4 * n}


def _estimate(spec: LoopSpec, remote: dict, y, held, x_hat, dh, ddt):
    """(x^, d^, d^'s rate) after this period's measurement y: the observer's update
    (:func:`observer_gains`) or, without a correction, the measured state itself.
    ``held``: u applied over the last interval less G_m(q*) (the model's own G_m0 is
    part of it and of the model: they cancel, as in the nonlinear observer)."""
    if spec.correction == "none":
        return y, dh, ddt
    if spec.correction != "observer":
        raise ArmlabInputError(f"unknown correction {spec.correction!r} for the analysis")
    T, M_m = spec.period, remote["M_m"]
    ramp = spec.disturbance_order == 2
    n = M_m.shape[0]
    lg = observer_gains(spec.observer_rate, T, spec.disturbance_rate, spec.disturbance_order)
    xb = remote["Phi_m"] @ x_hat + remote["Gam_m"] @ (held + dh + (0.5 * T * ddt if ramp
                                                                    else 0.0))
    if ramp:
        dh = dh + T * ddt
    nu = y[:n] - xb[:n]
    est = xb + np.vstack([lg[0] * nu, lg[1] * nu])
    dh = dh + M_m @ (lg[2] * nu)
    if ramp:
        ddt = ddt + M_m @ (lg[3] * nu)
    return est, dh, ddt


def _predicted_law(spec: LoopSpec, remote: dict, Nt: int, est, u_next, G_m0, one, dh, ddt):
    """u_{k+1} = Kx P - d^ + G_m(q*): the law on the model's prediction P over Nt
    periods from the estimate, with d^ (and its ramp) added over the horizon."""
    T, pw, Gam_m = spec.period, remote["pw"], remote["Gam_m"]
    ramp = spec.disturbance_order == 2
    P = pw[Nt] @ est
    for i in range(1, Nt + 1):
        d_i = dh + ((Nt - i + 0.5) * T * ddt if ramp else 0.0)
        P = P + pw[i - 1] @ Gam_m @ (u_next[i - 1] - np.outer(G_m0, one) + d_i)
    d_act = dh + ((Nt + 0.5) * T * ddt if ramp else 0.0)
    return remote["Kx"] @ P - d_act + np.outer(G_m0, one)


def steady_offset(lin: Linearization, spec: LoopSpec) -> np.ndarray:
    """The joint offset q - q* at the fixed point of z = F z + g (the loop's answer to
    the bias of its model errors; meaningful when the loop is stable)."""
    F, g = loop_affine(lin, spec)
    z = np.linalg.solve(np.eye(F.shape[0]) - F, g)
    return z[:lin.q.size]


def spectral_radius(lin: Linearization, spec: LoopSpec) -> float:
    """max |eig F|: the loop at q* is stable iff it is < 1.

    F is mostly the shift of the torque buffer (~6000 of 550000 entries non-zero and
    most eigenvalues at 0), so ARPACK finds the largest ones in ~0.05 s where a dense
    eigensolve of the 742 x 742 matrix takes ~0.5 s; dense is the fallback when ARPACK
    does not converge quickly."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, eigs

    F = loop_matrix(lin, spec)
    try:
        # a cluster of near-equal moduli can take ARPACK 10 s to separate: past ~1 s
        # of iterations the dense solve is the faster one
        # ARPACK's own start vector is random and carried from call to call, which made
        # a radius's last digits depend on what ran before it; a seeded one does not
        v0 = np.random.default_rng(0).standard_normal(F.shape[0])
        w = eigs(csr_matrix(F), k=3, which="LM", return_eigenvectors=False, tol=1e-10,
                 maxiter=1500, v0=v0)
        return float(np.abs(w).max())
    except (ArpackNoConvergence, ArpackError):
        return float(np.abs(np.linalg.eigvals(F)).max())


def tolerated_error(lins, spec: LoopSpec, field: str, sign: float, limit: float = 0.5,
                    tol: float = 0.0025) -> float:
    """Largest |error| of ``field`` (``"model_error"``, ``"robot_model_error"``), in the
    direction ``sign``, for which the loop is stable at every configuration of
    ``lins``; bisection on [0, limit] (``limit`` itself if all of it is stable)."""
    def stable(e):
        s = spec.with_(**{field: sign * e})
        return all(spectral_radius(lin, s) < 1.0 for lin in lins)

    if not stable(0.0):
        return 0.0
    if stable(limit):
        return limit
    lo, hi = 0.0, limit
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return lo


def worst_radius(lins, spec: LoopSpec) -> tuple[float, int]:
    """(largest spectral radius over ``lins``, its index)."""
    r = [spectral_radius(lin, spec) for lin in lins]
    k = int(np.argmax(r))
    return r[k], k


__all__ = ["Linearization", "LoopSpec", "linearize", "loop_matrix", "loop_affine",
           "steady_offset", "spectral_radius",
           "tolerated_error", "gravity_growth_rates", "worst_radius", "effective_damping",
           "payload_plant_for"]

