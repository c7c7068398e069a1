"""What the robot's own firmware does next to the arm, without the network's delay.

Real arms do not receive bare torques: their joint firmware adds its own gravity
compensation (Baxter's torque mode adds it unless it is suppressed) and can add
joint damping. Here that loop sits at the robot side of the DiscreteTimeDelay:

    tau_actuator(t) = u(t - D) + G_r(q(t)) - b * qd(t)

with G_r the gravity (links + S1 spring) of the *robot's* model, which may be wrong
by its own factor (``robot_model_error``, the link masses scaled as
:func:`armlab.models.perturb.scale_link_masses` does; independent of the remote
model's error), and b a per-joint damping (N m s/rad). The remote controller knows
b (a firmware setting) and sees the arm as the local loop makes it: a gravity-free,
spring-free arm with joint damping b, which :func:`local_loop_model` builds as an
ArmDynamics that the predictor kernels read like any other (gravity 0, no spring,
damping on, damping vector b).

Why the damping is scaled per joint (:func:`inertia_scaled_damping`). The explicit
roll-out takes one step per two 10 ms periods; a damping B adds the rates
eig(M^-1 B), and an explicit step is only stable (and accurate) if each rate times
the 20 ms step is well below 2. Baxter's inertias span four decades along the path
(S0 ~3 kg m^2 down to W2 ~3e-4 kg m^2), so a uniform 1 N m s/rad gives W2 a 0.3 ms
time constant against a 20 ms step: the roll-out explodes on its first step. The
scaling must use the inertia a joint *feels*, 1 / (M^-1)_ii (the others free to
move), not M_ii: at the path's start b_i = 20 M_ii gives rates up to 157 1/s (231 at
mid-path, through the wrist's coupling), unstable for the roll-out's step, while
b_i = 20 / (M^-1)_ii gives 2.5 ... 44 1/s (63 at mid-path), every diagonal entry of
M^-1 B equal to the design rate c. c is a design choice of
:mod:`armlab.controllers.predictor_analysis`.

The local loop reads the true joint state (a fast firmware loop with its own
filtered encoders), continuously: it is evaluated at every step of the plant's
integrator, like the S1 spring.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.perturb import scale_link_masses
from armlab.validation import nonnegative_float, positive_float


def check_model_error(name: str, value) -> float:
    """A relative model error, a finite fraction > -1, or a one-line error."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= -1.0:
        raise ArmlabInputError(f"{name} must be a finite fraction > -1 (-100 %), got {value!r}")
    return float(value)


def robot_model(dyn, robot_model_error: float = 0.0):
    """The robot's own model: ``dyn`` with link masses scaled by 1 + error."""
    err = check_model_error("robot model error", robot_model_error)
    return dyn if err == 0.0 else scale_link_masses(dyn, 1.0 + err)


def inertia_scaled_damping(dyn, q_ref, rate: float) -> np.ndarray:
    """b_i = rate / (M^-1(q_ref))_ii, N m s/rad: each joint damped at ``rate`` (1/s) on
    the inertia it feels when the other joints are free (module docstring)."""
    nonnegative_float("local damping rate", rate, "1/s")
    minv = np.linalg.inv(dyn.mass_matrix(np.asarray(q_ref, float)))
    return float(rate) / np.diag(minv)


def slowest_local_rate(dyn, damping, q) -> float:
    """The smallest eigenvalue of M^-1(q) B, B = diag(``damping``), 1/s: the slowest
    direction of motion the local damping leaves the arm (M^-1 B is similar to
    B^1/2 M^-1 B^1/2, real and non-negative)."""
    root = np.sqrt(np.asarray(damping, dtype=float))
    minv = np.linalg.inv(dyn.mass_matrix(np.asarray(q, float)))
    return float(np.linalg.eigvalsh(root[:, None] * minv * root[None, :]).min())


def horizon_damping(dyn, q_ref, damping, horizon: float, rate: float,
                    poses=None) -> np.ndarray:
    """The local damping raised, where it must be, so that every direction of motion
    settles within the prediction horizon D^ (``horizon``, s): with the floor
    f = min(1 / D^, c / n) (c = ``rate``, the per-joint design rate, 1/s),
    b_i = max(b_i, s n f M_ii(q_ref)) with the least s for which the slowest mode of
    M^-1(q) B (:func:`slowest_local_rate`) reaches f at q_ref and at every pose of
    ``poses`` (the desired path's, which the remote side knows); bisection, since that
    mode grows with B. ``damping`` unchanged where it already meets f; s at most
    c / (n f), so b_i at most c M_ii(q_ref), which is used where even that falls short.

    Why. The remote roll-out predicts the arm over D^ with its model; an inertia error
    in that model drives each mode of the local loop (rate lambda, an eigenvalue of
    M^-1 B) off the prediction by ~ error x D^ / lambda if lambda D^ >= 1, but by
    ~ error x D^2 / 2 in a mode slower than 1 / D^, which over the horizon is a free
    mass. The per-joint rule b_i = c / (M^-1)_ii (:func:`inertia_scaled_damping`)
    leaves such modes where the inertia a joint feels with the others free is far below
    the one it moves with them locked (M_ii (M^-1)_ii up to ~400 at the start pose of
    a generated arm with four parallel axes in a row, <= 11 on the gallery's real
    arms): the common motion of the coupled joints is then almost undamped (slowest
    mode 0.03-0.5 1/s). The bound: with B >= beta diag(M), the eigenvalues of M^-1 B
    are >= beta / lambda_max(diag(M)^-1/2 M diag(M)^-1/2) >= beta / n (that matrix has
    a unit diagonal, so its largest eigenvalue is at most its trace n): s = 1
    guarantees f at q_ref; elsewhere on the path M differs and s may need more. The
    least s raises no more than the floor needs: damping beyond it cost the exact-model
    loop and the real arms at D^ = 0.5 s where the whole bound was tried
    (docs/design.md, the arm gallery). The cap c / n binds only below D^ = n / c
    (0.35 s for seven joints at 20 1/s): a shorter horizon would ask for modes the
    roll-out pays for in sub-steps (at D^ = 10 ms, 100 1/s on every mode), while the
    error they avoid, ~ error x D^2 / 2, is already small there. Baxter, 2.5 1/s at
    the start of its pick-and-place path, meets f there down to D^ = 0.40 s."""
    b = np.asarray(damping, dtype=float)
    positive_float("prediction horizon", horizon)
    positive_float("local damping rate", rate)
    floor = min(1.0 / float(horizon), float(rate) / dyn.n)
    poses = [np.asarray(q_ref, float)] + [np.asarray(q, float) for q in (poses or ())]
    minvs = [np.linalg.inv(dyn.mass_matrix(q)) for q in poses]

    def slowest(d):
        root = np.sqrt(d)
        return min(float(np.linalg.eigvalsh(root[:, None] * m * root[None, :]).min())
                   for m in minvs)

    if not np.any(b > 0) or slowest(b) >= floor:
        return b.copy()
    bound = dyn.n * floor * np.diag(dyn.mass_matrix(poses[0]))
    top = float(rate) / (dyn.n * floor)  # the cap: b_i at most c M_ii(q_ref)
    if slowest(np.maximum(b, top * bound)) < floor:
        return np.maximum(b, top * bound)
    lo, hi = 0.0, top
    for _ in range(RAISE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if slowest(np.maximum(b, mid * bound)) >= floor:
            hi = mid
        else:
            lo = mid
    return np.maximum(b, hi * bound)


#: Bisection steps of :func:`horizon_damping`'s fraction s: 2^-30 of the bound, far
#: below any figure's resolution, and each step one n x n eigenvalue problem.
RAISE_BISECTIONS = 30


#: Real-axis stability limits |lambda h| of the explicit schemes the predictors use:
#: Heun (the roll-out's heun2 takes Heun steps of two sub-periods) and RK4 (the
#: observer's one-period prior).
STABILITY_LIMIT = {"heun": 2.0, "rk4": 2.785}
#: The fraction of that limit a step may use on the fastest damped mode: half keeps the
#: mode's per-step amplification below 1 with room for the model's error and for the
#: arm's excursion off the path the rate is measured on (Heun at lambda h = 1: factor
#: 0.5 against exp(-1) = 0.37, a decaying mode decaying).
STABILITY_FRACTION = 0.5


def fastest_local_rate(dyn, damping, path, samples: int = 61) -> float:
    """max over the desired path of the largest eigenvalue of M^-1(q) B, 1/s: the
    fastest mode the local damping B = diag(``damping``) gives the arm as the remote
    model ``dyn`` knows it. B is sized at one pose (:func:`inertia_scaled_damping`),
    but M^-1 and its coupling change along the path: Baxter's reaches 63 1/s for a
    design rate of 20, an arm with a light distal link several hundred."""
    b = np.asarray(damping, dtype=float)
    if not np.any(b > 0):
        return 0.0
    times = np.linspace(0.0, float(path.duration), int(samples))
    # M^-1 B is similar to B^1/2 M^-1 B^1/2: real, non-negative eigenvalues
    root = np.sqrt(b)
    worst = 0.0
    for t in times:
        M = dyn.mass_matrix(np.asarray(path.q(t), float))
        worst = max(worst, float(np.linalg.eigvalsh(
            root[:, None] * np.linalg.inv(M) * root[None, :]).max()))
    return worst


def substeps_for(rate: float, step: float, scheme: str, minimum: int = 1) -> int:
    """The fewest sub-steps (>= ``minimum``) that cut a step of ``step`` s so that
    ``rate`` (1/s) times each sub-step stays within :data:`STABILITY_FRACTION` of
    ``scheme``'s real-axis limit (:data:`STABILITY_LIMIT`)."""
    bound = STABILITY_FRACTION * STABILITY_LIMIT[scheme]
    need = math.ceil(float(rate) * float(step) / bound - 1e-12) if rate > 0 else 1
    return max(int(minimum), need, 1)


def local_loop_model(dyn, damping, gravity_compensated: bool = True) -> object:
    """The arm as the remote side sees it behind the local loop: a new ArmDynamics with
    ``dyn``'s inertias (exact or perturbed), joint damping ``damping`` (n values, >= 0)
    and, when the loop compensates gravity, gravity 0 and no S1 spring (otherwise
    ``dyn``'s gravity and spring). KappaLaw, the predictors and their compiled kernels
    read the damping from ``dyn.damping`` when ``dyn.options.damping`` is on."""
    b = np.asarray(damping, dtype=float)
    if b.shape != (dyn.n,) or not np.all(np.isfinite(b)) or np.any(b < 0):
        raise ArmlabInputError(f"local damping must be {dyn.n} finite values >= 0, got "
                               f"{damping!r}")
    opts = dyn.options.with_(damping=True)
    if gravity_compensated:
        opts = opts.with_(gravity=0.0, spring=None)
    out = ArmDynamics(dyn.arm, opts)
    for i in range(1, out.model.njoints):  # copy the (possibly perturbed) inertias
        out.model.inertias[i] = dyn.model.inertias[i].copy()
    out.model.armature = dyn.model.armature.copy()  # and the actuators' rotor inertia
    out.data = out.model.createData()
    out.damping = b.copy()
    return out


def critical_stiffness(damping, rate: float) -> np.ndarray:
    """k_i = b_i c / 4, N m/rad: the stiffness that makes each joint's local loop
    critically damped with the damping it already has.

    A joint of felt inertia m_i = 1 / (M^-1)_ii damped at rate c (b_i = c m_i,
    :func:`inertia_scaled_damping`) and held by k_i has the poles of
    m_i s^2 + b_i s + k_i; damping ratio 1 puts both at c / 2, i.e. k_i = m_i c^2 / 4 =
    b_i c / 4. No new rate: the stiffness follows the arm's inertia and the loop's
    damping. Why a stiffness at all (:class:`LocalJointLoop`, ``reference``): b alone
    damps the coupled directions of motion far slower than c (the slowest mode of
    M^-1 B along the generic path is 0.5-2.7 1/s on the gallery's arms against c =
    20 1/s), so along them the arm answers a torque error like a free inertia over the
    path's time scale; a stiffness turns that drift into a bounded offset (the torque
    error over k)."""
    b = np.asarray(damping, dtype=float)
    nonnegative_float("local damping rate", rate, "1/s")
    return b * float(rate) / 4.0


class LocalJointLoop(LeafSystem):
    """tau = u + G_r(q) - b qd [+ k (q_ref - q)] [- r]: local gravity compensation,
    damping and (optionally) a stiffness to the remote side's predicted motion.

    The remote side computes u for the state it predicts the arm will be in when u
    arrives, P(t - D); with ``stiffness`` that prediction travels with u (``reference``)
    and the loop holds the arm on it at the robot's own rate, with no delay in the
    way. In the remote model's world the arm is where it predicts (q = q_ref), so the
    term is zero there and the remote's roll-out of this loop is unchanged; it acts
    only on what the remote model got wrong (its inertia, the loads it does not know).

    Ports:
        state (input, 2n): the arm's true [q; qd].
        torque (input, n): the remote torque as it arrives (after the delay line).
        compensation (input, n; with ``compensated=True``): r, the residual of the
            robot's momentum observer
            (:class:`armlab.controllers.local_observer.LocalMomentumObserver`).
        actuator_torque (output, n): what the joint drives are asked for.

    Args:
        dyn: the robot's own model (:func:`robot_model`), whose G (links + spring) is
            compensated; None for no gravity compensation.
        damping: per-joint b, N m s/rad (zeros: none).
        n: number of joints (when ``dyn`` is None).
        compensated: declare the ``compensation`` input.
        stiffness: per-joint k, N m/rad (None: no ``reference`` input;
            :func:`critical_stiffness`). ``reference`` (input, 2n): the predicted
            [q; qd] as it arrives with the torque, held over the period from t_k
            (:meth:`reference_q`).
        period: Ts, s: the reference's hold period.
    """

    def __init__(self, dyn, damping, n: int = 7, compensated: bool = False,
                 stiffness=None, period: float = 0.01):
        super().__init__()
        self._dyn = dyn
        self._n = n if dyn is None else dyn.n
        b = np.zeros(self._n) if damping is None else np.asarray(damping, dtype=float)
        if b.shape != (self._n,) or not np.all(np.isfinite(b)) or np.any(b < 0):
            raise ArmlabInputError(f"local damping must be {self._n} finite values >= 0, got "
                                   f"{damping!r}")
        self._b = b
        self._state = self.DeclareVectorInputPort("state", 2 * self._n)
        self._torque = self.DeclareVectorInputPort("torque", self._n)
        self._comp = (self.DeclareVectorInputPort("compensation", self._n) if compensated
                      else None)
        self._k = None
        self._ref = None
        if stiffness is not None:
            k = np.asarray(stiffness, dtype=float)
            if k.shape != (self._n,) or not np.all(np.isfinite(k)) or np.any(k < 0):
                raise ArmlabInputError(f"local stiffness must be {self._n} finite values "
                                       f">= 0, got {stiffness!r}")
            self._k = k
            self._period = float(period)
            self._ref = self.DeclareVectorInputPort("reference", 2 * self._n)
        self.DeclareVectorOutputPort("actuator_torque", BasicVector(self._n), self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    @property
    def damping(self) -> np.ndarray:
        return self._b.copy()

    def reference_q(self, context) -> np.ndarray:
        """q_ref(t) = q_P + qd_P (t - t_k): the predicted state P is the arm's at the
        start t_k of the period its torque is held over; carried forward with its own
        velocity, so the reference does not lag the motion by up to a period (by
        qd Ts / 2 on average: 3e-3 rad at 0.6 rad/s, Ts = 10 ms, the exact-model
        loop's whole error)."""
        r = self._ref.Eval(context)
        n = self._n
        t = context.get_time()
        since = t - math.floor(t / self._period + 1e-9) * self._period
        return r[:n] + r[n:2 * n] * since

    def local_torque(self, x) -> np.ndarray:
        """G_r(q) - b qd for the state x."""
        n = self._n
        out = -self._b * x[n:]
        if self._dyn is not None:
            out = out + self._dyn.gravity(x[:n])
        return out

    def _calc(self, context, output):
        x = self._state.Eval(context)
        tau = self._torque.Eval(context) + self.local_torque(x)
        if self._ref is not None:
            tau = tau + self._k * (self.reference_q(context) - x[:self._n])
        if self._comp is not None:
            tau = tau - self._comp.Eval(context)
        output.SetFromVector(tau)


class LocalImpedance(LeafSystem):
    """The roboticist's baseline: a joint impedance at the robot around a reference.

        tau = G_r(q) + K (q_ref - q) + B (qd_ref - qd) [+ M_r(q) qdd_ref]

    The reference is the known path, sent one delay ahead over the network, so it
    arrives when it is due; no torque crosses the delay. K = w^2 m, B = 2 zeta w m
    with m = diag M_r(q_ref0): every joint has the same error dynamics (rate w,
    damping ratio zeta) as far as the robot's model knows.

    Ports:
        state (input, 2n): the arm's true [q; qd].
        reference (input, 3n): [q_ref; qd_ref; qdd_ref] as it arrives.
        actuator_torque (output, n).
    """

    def __init__(self, dyn, stiffness, damping, feedforward: bool = True):
        super().__init__()
        self._dyn = dyn
        n = dyn.n
        self._n = n
        self._k = np.asarray(stiffness, float)
        self._b = np.asarray(damping, float)
        for name, v in (("impedance stiffness", self._k), ("impedance damping", self._b)):
            if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ArmlabInputError(f"{name} must be {n} finite values >= 0, got {v!r}")
        self._ff = bool(feedforward)
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._ref = self.DeclareVectorInputPort("reference", 3 * n)
        self.DeclareVectorOutputPort("actuator_torque", BasicVector(n), self._calc,
                                     prerequisites_of_calc={self.all_input_ports_ticket()})

    def torque(self, x, r) -> np.ndarray:
        n = self._n
        q, v = x[:n], x[n:]
        tau = self._k * (r[:n] - q) + self._b * (r[n:2 * n] - v) + self._dyn.gravity(q)
        if self._ff:
            tau = tau + self._dyn.mass_matrix(q) @ r[2 * n:]
        return tau

    def _calc(self, context, output):
        output.SetFromVector(self.torque(self._state.Eval(context), self._ref.Eval(context)))
