"""The two experiments of Sec. 4.3-4.4 and every tuning choice around them.

What the seed states, used as stated: the arm (armlab/models/urdf/two_link.urdf),
the initial guess ``theta_hat_0 = [2.338, 0.291, 0.72, 0.2]`` in the seed's coordinates
(4.50), ``q(0) = (0, pi/6)``, ``qd(0) = (-0.4, -0.1)``, ``T = 5 s`` and

* regulation (Sec. 4.3.2): ``V = (|e1|^2 + 2.5 |e2|^2)/2``, ``a = 0.8 (|e1|^2 + |e2|^2)``;
* tracking (Sec. 4.4.2): ``V = (|e1|^2 + 0.5 |e2|^2)/2``, ``a = 0.5 (|e1|^2 + |e2|^2)``,
  desired trajectory (4.51)-(4.56).

``e1 = q - q_des`` and ``e2 = qd - qd_des`` are read as the vectors of (4.26)-(4.27),
so V and a are positive definite in the error state as Theorem 7 requires. (Sec. 4.3's
figures and (4.47) use ``e1, e2`` for the two *joints'* angle errors; read that way V
and a would ignore the rates and not be positive definite.)

What the seed leaves open, chosen here (README "BaLSI"):

* the regulation target: "the fully extended unstable equilibrium", which under the
  sign of G in (4.44) is ``q = (-pi/2, 0)`` (armlab.models.two_link.UPRIGHT);
* the tracking run's initial state: the seed states only one, Sec. 4.3's; it is used;
* the unknowns: ``theta = [a1, a2, a3, a4]`` (inertial, as the seed's four), gravity
  coefficients known. The seed's ``[a1, a2, a3^2 - a4^2, a3 a4]`` maps one-to-one onto
  these for ``a3 > 0`` (:func:`lumped_from_seed`): its ``theta_hat_0`` becomes
  ``[2.338, 0.291, 0.87854, 0.22765]``, its true ``[3.34, 0.97, 1.44, 0]`` becomes
  ``[3.34, 0.97, 1.2, 0]``. With that guess ``M(q, theta_hat_0)`` is indefinite for
  q2 in (-0.30, 0.81) rad (and within 0.8 rad of q2 = +-pi), which holds q2(0) = pi/6
  and the target q2 = 0: the reason the no-identifier runs cannot converge;
* controller gains ``alpha = beta = I``: error dynamics ``e'' + 2 e' + 2 e = 0``
  (natural frequency sqrt(2) rad/s, damping ratio 1/sqrt(2)), "small" as Sec. 4.3
  recommends;
* the box ``Theta``: about an order of magnitude either side of ``theta_hat_0`` for
  the positive inertias ``a1, a2`` and for ``a3 >= 0`` (centre of mass beyond the
  elbow), ``|a4| <= max a3``;
* ``gamma`` of (4.22) and the law (see :data:`DEFAULT_GAMMA`);
* Slotine-Li gains: ``Lambda = alpha`` (so ``s`` is the backstepping ``z``),
  ``K_D = beta diag(a1, a2)`` of ``theta_hat_0`` (rate ``beta`` for the guessed
  inertia), ``Gamma = I``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from armlab.controllers.backstepping import gain_matrix
from armlab.controllers.balsi import error_form
from armlab.controllers.balsi_update import LAWS, check_box, check_in_box
from armlab.errors import ArmlabInputError
from armlab.models.two_link import UPRIGHT
from armlab.validation import as_vector

CASES = ("regulation", "tracking")
SEED_THETA0 = (2.338, 0.291, 0.72, 0.2)          # (4.50) coordinates, Sec. 4.3
SEED_FIRST_TRIGGER_S = {"regulation": 1.44, "tracking": 4.12}
SEED_EVENTS_TEXT = {
    "regulation": "first event at 1.44 s (Lyapunov), second 5 s later; estimates converge "
                  "to the true values after two updates",
    "tracking": "first event at 4.12 s (Lyapunov), then every 5 s; estimates need not "
                "converge to the true values",
}
DEFAULT_LOWER = (0.2, 0.03, 0.0, -9.0)
DEFAULT_UPPER = (25.0, 3.0, 9.0, 9.0)
#: Weight of (4.22). G grows like W^2 (units (kg m^2 rad/s)^2 s^2 ... of the data),
#: so gamma sets which eigen-directions count as seen: 1 / sqrt(gamma) = 1e-3.
DEFAULT_GAMMA = 1e6
DEFAULT_LAW = "auto"
#: Simulator: error-controlled RK3 at this accuracy. The integrals of BaLSI come out of
#: the same integrator, so it sets how exactly Z = G theta holds: about
#: 3e-8 lambda_max(G) |theta| at 1e-6 (tests/diagrams/test_balsi.py).
DEFAULT_ACCURACY = 1e-6
DEFAULT_INTEGRATOR = "runge_kutta3"
#: (4.20) resolves eigen-directions of G with lambda > RANK_RTOL lambda_max. Along the
#: weakest one kept, that integration error costs at most about 2 * 3e-8 / RANK_RTOL
#: = 6e-4 of |theta|.
DEFAULT_RANK_RTOL = 1e-4


def lumped_from_seed(seed_theta) -> np.ndarray:
    """``[a1, a2, a3, a4]`` from the seed's ``[a1, a2, a3^2 - a4^2, a3 a4]``, ``a3 > 0``.

    ``a3^2 = (t3 + sqrt(t3^2 + 4 t4^2)) / 2`` and ``a4 = t4 / a3``.
    """
    t1, t2, t3, t4 = as_vector("seed theta", seed_theta, 4)
    a3 = math.sqrt(0.5 * (t3 + math.sqrt(t3 * t3 + 4.0 * t4 * t4)))
    if a3 == 0.0:
        raise ArmlabInputError(f"seed theta {list(seed_theta)} has a3 = 0: no unique lumped form")
    return np.array([t1, t2, a3, t4 / a3])


@dataclass(frozen=True)
class BalsiCase:
    """One experiment: plant initial state, reference, trigger, identifier and gains."""

    name: str
    q0: tuple = (0.0, math.pi / 6.0)
    v0: tuple = (-0.4, -0.1)
    period: float = 5.0
    V: tuple = (1.0, 2.5)           # V = (w1 |e1|^2 + w2 |e2|^2) / 2, or E^T P E / 2 (16 entries)
    a: tuple = (0.8, 0.8)           # a = c1 |e1|^2 + c2 |e2|^2, or E^T P E (16 entries)
    theta0: tuple = tuple(lumped_from_seed(SEED_THETA0).tolist())
    lower: tuple = DEFAULT_LOWER
    upper: tuple = DEFAULT_UPPER
    gamma: float = DEFAULT_GAMMA
    law: str = DEFAULT_LAW
    rank_rtol: float = DEFAULT_RANK_RTOL
    alpha: float = 1.0
    beta: float = 1.0
    sl_gamma: float = 1.0
    duration: float = 20.0
    accuracy: float = DEFAULT_ACCURACY
    integrator: str = DEFAULT_INTEGRATOR
    q_target: tuple = UPRIGHT

    @property
    def P_V(self) -> np.ndarray:
        return error_form("V", self.V, half=True)

    @property
    def P_a(self) -> np.ndarray:
        return error_form("a", self.a, half=False)

    @property
    def sl_lambda(self) -> np.ndarray:
        return gain_matrix("alpha", self.alpha)

    @property
    def sl_kd(self) -> np.ndarray:
        return gain_matrix("beta", self.beta) @ np.diag(self.theta0[:2])

    def with_(self, **changes) -> "BalsiCase":
        return validate_case(replace(self, **changes))

    def describe(self) -> dict:
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}
        d["theta0_seed_coordinates"] = list(SEED_THETA0) \
            if np.allclose(self.theta0, lumped_from_seed(SEED_THETA0)) else None
        return d


def validate_case(case: BalsiCase) -> BalsiCase:
    """Every check with a one-line error naming the bad value; returns ``case``."""
    if case.name not in CASES:
        raise ArmlabInputError(f"unknown case {case.name!r}; choose from {', '.join(CASES)}")
    as_vector("q0", case.q0, 2)
    as_vector("v0", case.v0, 2)
    as_vector("q_target", case.q_target, 2)
    for name in ("period", "duration", "gamma", "rank_rtol", "accuracy", "sl_gamma"):
        value = getattr(case, name)
        label = "T" if name == "period" else name
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or value <= 0:
            raise ArmlabInputError(f"{label} must be a positive finite number, got {value!r}")
    lower, upper = check_box(case.lower, case.upper, 4)
    check_in_box("theta0", case.theta0, lower, upper)
    case.P_V
    case.P_a
    gain_matrix("alpha", case.alpha)
    gain_matrix("beta", case.beta)
    if case.law not in LAWS:
        raise ArmlabInputError(f"unknown update law {case.law!r}; choose from {', '.join(LAWS)}")
    return case


def make_case(name: str, **overrides) -> BalsiCase:
    """The seed's case ``name`` (``"regulation"`` or ``"tracking"``) with ``overrides``."""
    if name not in CASES:
        raise ArmlabInputError(f"unknown case {name!r}; choose from {', '.join(CASES)}")
    base = BalsiCase(name=name)
    if name == "tracking":
        base = replace(base, V=(1.0, 0.5), a=(0.5, 0.5))
    return validate_case(replace(base, **{k: v for k, v in overrides.items() if v is not None}))
