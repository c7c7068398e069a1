"""The 7-DOF BaLSI experiments: paths, the unknowns, the box Theta and every tuning choice.

The plant is Baxter's right arm from the URDF (MultibodyPlant) with the S1 spring and
a payload at the gripper (armlab.models.payload). The controller's and identifier's
initial model is the URDF with every link's mass (and inertia) scaled by
``1 + model_error`` and no payload: the unknowns are the base parameters
(armlab.models.regressor), which absorb the link-mass errors and the payload's mass,
centre of mass and inertia exactly. The spring is known.

Choices where the seed is silent (its Ch. 4 is a two-link study), made on control
grounds and documented here:

* the paths: the pick-and-place path of Ch. 3 (6 s; armlab.paths.pick_place)
  and the energy-optimal S-curve of Ch. 2 (8 s, (2.9) with the NLP optimum of ``B``);
  the run starts at rest on the path and lasts the path's duration;
* a 100 Hz zero-order-hold controller (Baxter's period) and identifier samples at the
  same instants;
* gains ``alpha = beta = 5`` 1/s (the Ch. 3 default): error dynamics of (4.41)
  ``e'' + 10 e' + 26 e = 0``;
* the trigger: ``T = 0.5 s`` (:data:`DEFAULT_T`); ``V`` the design's own CLF (4.36),
  ``|e1|^2/2 + |e2 + alpha e1|^2/2`` (Theorem 7 asks for the CLF of the nominal loop;
  the seed's two-link weights were ad hoc), ``a = V`` (an event when V has doubled),
  no floor (``floor_rad`` > 0 adds the V of that angle error on one joint to the
  threshold; armlab.controllers.balsi_chain);
* Simpson quadrature on the hold intervals and the numerical rank of G
  (:data:`DEFAULT_RANK_RTOL`, :func:`rank_rtol`); the identifier's coordinates
  ``metric="prior"``: the least increment in the metric of the prior covariance of
  Theta (armlab.diagrams.balsi_prior), so that the directions a batch leaves open keep
  the prior *given* what it resolved. The earlier ``"joint"`` (each base parameter
  weighed by its effect on every joint's torque relative to that joint's own,
  armlab.models.physical.joint_metric) kept the torque-orthogonal complement at the
  prior, which breaks the correlations of the initial model's errors: first
  estimates of 0.7-30 % of the identified torque where every resolved direction was
  right to 1e-5. (In ``scale * beta``, ``"diagonal"``, a wrist inertia was cheap to
  move: a first estimate from one hold interval made ``M_hat(q0)`` indefinite and the
  loop left the 1 rad bound at 0.11 s, -35 % links, 0.5 kg, S-curve);
* Theta: every base parameter of any arm whose link masses are within
  :data:`LINK_FACTOR_RANGE` of the URDF's carrying a payload of at most
  :data:`BOX_PAYLOAD_KG` with its centre of mass within :data:`BOX_PAYLOAD_COM_M` of the
  gripper and radius of gyration at most :data:`BOX_PAYLOAD_GYRATION_M` (interval
  bound through ``K``, :func:`parameter_box`); where an idealized URDF makes a base
  parameter 0 for every such arm, a margin of a 1 cm centre-of-mass and 5 % inertia
  uncertainty per link in that direction;
* Slotine-Li: ``Lambda = alpha``, ``K_D = beta diag(M_hat(q0))`` (rate beta for the
  guessed inertia at the start, the two-link study's choice; the full ``beta M_hat(q0)``
  did worse), so that its linear error dynamics are about those of (4.41);
  ``gamma`` of :data:`DEFAULT_SL_GAMMA` (the best of 0.1, 1, 10, 100 on pick-and-place).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from armlab.controllers.balsi_chain import backstepping_form, quadratic_form
from armlab.controllers.momentum_gram import QUADRATURES
from armlab.diagrams.balsi_scale import ArmScale
from armlab.paths.pick_place import PickPlacePath, default_path
from armlab.paths.scurve import SCurvePath
from armlab.errors import ArmlabInputError
from armlab.models.payload import DEFAULT_RADIUS_M, Payload
from armlab.optimization.energy import EnergyCost
from armlab.optimization.nlp import solve_nlp
from armlab.optimization.trajectory import (
    DEFAULT_DT,
    DEFAULT_N,
    check_B,
    seed_trajectory,
)
from armlab.validation import positive_float, positive_int

CASES = ("pick-place", "energy-optimal")
#: The unknown payload of a case that names none, kg, on Baxter; on another arm it is
#: this times the arm's mass ratio (armlab.diagrams.balsi_scale), a solid sphere of
#: the payload module's radius times its length ratio. The lengths and masses below
#: scale the same way.
DEFAULT_PAYLOAD_KG = 1.0
LINK_FACTOR_RANGE = (0.5, 1.5)
BOX_PAYLOAD_KG = 2.5
BOX_PAYLOAD_COM_M = 0.15
BOX_PAYLOAD_GYRATION_M = 0.1
#: Theta's margin along base parameters an idealized URDF makes identically zero
#: (:func:`parameter_box`): each link's centre of mass within this, m ...
LINK_COM_SPREAD_M = 0.01
#: ... and its inertia entries within this fraction of its largest principal one.
LINK_INERTIA_SPREAD = 0.05
DEFAULT_PERIOD = 0.01
#: Longest time between events, s. It bounds how long an estimate made from the first
#: few samples (while a light model lets the arm fall) can act: at 2 s a -30 % model
#: with 0.5 kg on the S-curve left the 1 rad bound at 1.39 s, before the first period
#: event; at 0.5 s every point of +-30 % x 0.5-2 kg tried holds, tracking as the exact
#: model (tests/diagrams/test_balsi_arm.py, slow).
DEFAULT_T = 0.5
#: a_floor is V of an angle error of this size on one joint (zero rate error), rad;
#: 0 is (4.10) as printed.
DEFAULT_FLOOR_RAD = 0.0
#: (4.20) resolves eigen-directions of G with lambda > this x lambda_max; None: the
#: numerical rank of G, ``p`` machine epsilons (:func:`rank_rtol`). The data are
#: noise-free up to the quadrature, so every direction above the numerical rank is
#: determined by them and the identifier's gate, which bounds the error along each from
#: the batch's own residual (armlab.controllers.balsi_ldp), judges which are
#: determined well enough. A coarser relative threshold (1e-9 was used) declares
#: directions the batch does determine unresolved: on the first hold interval it
#: resolved 7-11 of the 14 directions its 14 equations fix, and that batch, which has
#: no residual left to judge it by once all 14 are counted, gave an estimate the gate
#: could not refuse (0.2-16 % of the identified torque at seeded random points).
DEFAULT_RANK_RTOL = None
DEFAULT_SL_GAMMA = 1.0
DEFAULT_ACCURACY = 1e-6
DEFAULT_INTEGRATOR = "runge_kutta3"


_NLP_B = {}


def energy_optimal_B(seed: int = 0, starts: int = 8) -> np.ndarray:
    """The NLP optimum of B (``armlab energy optimize --method nlp``, key ``"B"``)."""
    key = (seed, starts)
    if key not in _NLP_B:

        _NLP_B[key] = np.asarray(solve_nlp(EnergyCost(), seed=seed, starts=starts)["B"])
    return _NLP_B[key].copy()


@dataclass(frozen=True)
class ArmBalsiCase:
    """One 7-DOF experiment (see the module docstring for the defaults)."""

    name: str = "pick-place"
    #: the payload's mass, kg (None: :data:`DEFAULT_PAYLOAD_KG` times the arm's mass
    #: ratio) and centre of mass in the end effector's frame, m
    payload_kg: float | None = None
    payload_com: tuple = (0.0, 0.0, 0.0)
    model_error: float = 0.3
    duration: float | None = None
    period: float = DEFAULT_PERIOD
    quadrature: str = "simpson"
    metric: str = "prior"
    alpha: float = 5.0
    beta: float = 5.0
    T: float = DEFAULT_T
    V: tuple | str = "clf"
    a_scale: float = 1.0
    floor_rad: float = DEFAULT_FLOOR_RAD
    gamma: float = 1e6
    law: str = "auto"
    rank_rtol: float | None = DEFAULT_RANK_RTOL
    sl_gamma: float = DEFAULT_SL_GAMMA
    B: tuple | None = None
    accuracy: float = DEFAULT_ACCURACY
    integrator: str = DEFAULT_INTEGRATOR
    seed: int = 0
    #: joints of the arm: V's and a's forms are (2 dof) x (2 dof); the diagram sets it
    #: from the model it loads
    dof: int = 7
    #: the arm's size against Baxter's (armlab.diagrams.balsi_scale); the diagram
    #: sets it from the model it loads
    scale: ArmScale = field(default_factory=ArmScale)

    @property
    def payload(self) -> Payload:
        """The plant's payload: the given one, or the arm's default (module docstring)."""
        s = self.scale
        m = DEFAULT_PAYLOAD_KG * s.mass if self.payload_kg is None else self.payload_kg
        inertia = None if s.length == 1.0 \
            else (0.4 * m * (DEFAULT_RADIUS_M * s.length) ** 2 * np.eye(3)).tolist()
        return Payload(m, tuple(self.payload_com), inertia)

    @property
    def payload_box(self) -> tuple[float, float, float]:
        """Theta's payload on this arm (:func:`payload_box`)."""
        return payload_box(self.scale)

    def path(self, dyn=None):
        """The desired path on the arm ``dyn`` (default Baxter's right arm): pick-place
        is the Ch. 3 path on Baxter's right arm and the generic joint-space path
        (:func:`armlab.paths.pick_place.joint_space_path`) on any other;
        energy-optimal needs the seed's S-curve, which exists for Baxter only."""
        if self.name == "pick-place":
            return default_path(dyn) if dyn is not None else PickPlacePath()
        if dyn is not None and dyn.chain.preset != "right":
            raise ArmlabInputError(
                f"the energy-optimal case uses the seed's S-curve of Tables 2.5-2.6, "
                f"defined for Baxter's right arm; {dyn.chain.label!r} is another arm "
                f"(use --case pick-place)")
        B = energy_optimal_B() if self.B is None else np.asarray(self.B, float)
        return SCurvePath(seed_trajectory().with_B(B), DEFAULT_N * DEFAULT_DT)

    @property
    def P_V(self) -> np.ndarray:
        """``V`` as a 14x14 form: the CLF (4.36) of the design, or given weights."""

        if isinstance(self.V, str):
            return backstepping_form(self.alpha, self.dof)
        return quadratic_form("V", self.V, self.dof)

    @property
    def P_a(self) -> np.ndarray:
        """``a = a_scale V``."""
        return self.a_scale * self.P_V

    @property
    def a_floor(self) -> float:
        E = np.zeros(2 * self.dof)
        E[0] = self.floor_rad
        return float(E @ self.P_V @ E)

    def run_duration(self, path) -> float:
        return path.duration if self.duration is None else self.duration

    def with_(self, **changes) -> "ArmBalsiCase":
        return validate_case(replace(self, **changes))

    def describe(self) -> dict:
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}
        d["payload"] = self.payload.describe()
        d["scale"] = self.scale.describe()
        return d


def validate_case(case: ArmBalsiCase) -> ArmBalsiCase:
    """One-line errors naming the bad value; returns ``case``."""
    if case.name not in CASES:
        raise ArmlabInputError(f"unknown case {case.name!r}; choose from {', '.join(CASES)}")
    if not isinstance(case.scale, ArmScale):
        raise ArmlabInputError(f"scale must be an ArmScale, got {case.scale!r}")
    payload = case.payload
    kg, com, _ = case.payload_box
    me = case.model_error
    if isinstance(me, bool) or not isinstance(me, (int, float)) or not math.isfinite(me) \
            or not LINK_FACTOR_RANGE[0] <= 1 + me <= LINK_FACTOR_RANGE[1]:
        raise ArmlabInputError(
            f"model error must be a fraction in [{LINK_FACTOR_RANGE[0] - 1:g}, "
            f"{LINK_FACTOR_RANGE[1] - 1:g}] (the box Theta), got {me!r}")
    if payload.mass > kg or max(abs(c) for c in payload.com) > com:
        raise ArmlabInputError(
            f"payload {payload.mass:g} kg at {list(payload.com)} m is outside the "
            f"identifier's box Theta (<= {kg:.3g} kg within {com:.3g} m for this arm)")
    for name in ("period", "alpha", "beta", "T", "gamma", "sl_gamma", "accuracy"):
        positive_float(name, getattr(case, name))
    if case.rank_rtol is not None:
        positive_float("rank_rtol", case.rank_rtol)
    positive_int("dof", case.dof)

    if case.quadrature not in QUADRATURES:
        raise ArmlabInputError(f"unknown quadrature {case.quadrature!r}; choose from "
                               f"{', '.join(QUADRATURES)}")
    if case.duration is not None:
        positive_float("duration", case.duration)
    if isinstance(case.V, str) and case.V != "clf":
        raise ArmlabInputError(f"V must be 'clf' (4.36) or weights, got {case.V!r}")
    case.P_V
    positive_float("a_scale", case.a_scale)
    if isinstance(case.floor_rad, bool) or not isinstance(case.floor_rad, (int, float)) \
            or not math.isfinite(case.floor_rad) or case.floor_rad < 0:
        raise ArmlabInputError(f"floor_rad must be a finite angle >= 0 rad, got {case.floor_rad!r}")
    if case.B is not None:

        check_B(case.B)
    return case


def rank_rtol(case: ArmBalsiCase, p: int) -> float:
    """The case's relative rank threshold for ``p`` base parameters: its own, or the
    numerical rank's ``p`` machine epsilons (:data:`DEFAULT_RANK_RTOL`)."""
    return case.rank_rtol if case.rank_rtol is not None else p * float(np.finfo(float).eps)


def make_arm_case(name: str = "pick-place", payload_kg: float | None = None,
                  payload_com=None, model_error: float | None = None,
                  **overrides) -> ArmBalsiCase:
    """A case with the defaults above and the given changes."""
    base = ArmBalsiCase(name=name)
    if payload_kg is not None:
        base = replace(base, payload_kg=payload_kg)
    if payload_com is not None:
        base = replace(base, payload_com=tuple(payload_com))
    if model_error is not None:
        base = replace(base, model_error=model_error)
    return validate_case(replace(base, **{k: v for k, v in overrides.items() if v is not None}))


def payload_box(scale: ArmScale | None = None) -> tuple[float, float, float]:
    """Theta's payload: largest mass (kg), centre-of-mass offset and radius of gyration
    (m), Baxter's (:data:`BOX_PAYLOAD_KG`, ...) scaled to the arm (None: Baxter)."""
    scale = scale or ArmScale()
    return (BOX_PAYLOAD_KG * scale.mass, BOX_PAYLOAD_COM_M * scale.length,
            BOX_PAYLOAD_GYRATION_M * scale.length)


def payload_map(model, frame: str = "right_gripper", scale: ArmScale | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """``(Kj, bound)``: the linear map from a payload's 10 inertial parameters about
    ``frame`` (Pinocchio order) to the base parameters, and the box's bound on each of
    them: ``|m| <= m_max``, ``|m c_k| <= m_max c_max``, inertia entries about the
    frame's origin ``<= m_max (r^2 + 2 c_max^2)`` (diagonal), ``m_max c_max^2``
    (off-diagonal)."""
    import pinocchio as pin

    pmodel = model.full.model
    f = pmodel.frames[pmodel.getFrameId(frame, pin.FrameType.BODY)]
    j = int(f.parentJoint)
    m, cm, r = payload_box(scale)
    i_diag = m * (r * r + 2 * cm * cm)
    i_off = m * cm * cm
    bound = np.array([m, m * cm, m * cm, m * cm, i_diag, i_off, i_diag, i_off, i_off, i_diag])
    # the frame change is linear in the 10 parameters; differences about a unit mass at
    # the origin avoid FromDynamicParameters' division by a zero mass
    ref = np.eye(10)[0]

    def act(pi):
        return f.placement.act(pin.Inertia.FromDynamicParameters(pi)).toDynamicParameters()

    T = np.column_stack([act(ref + e) - act(ref) for e in np.eye(10)])
    return model.base.K[:, 10 * (j - 1):10 * j] @ T, bound


def link_spread(pi: np.ndarray, scale: ArmScale | None = None) -> np.ndarray:
    """A link's own spread beyond its mass factor, per inertial parameter (Pinocchio
    order): its centre of mass within :data:`LINK_COM_SPREAD_M` and its inertia entries
    within :data:`LINK_INERTIA_SPREAD` of its largest principal one, at the largest mass
    factor."""
    m = LINK_FACTOR_RANGE[1] * pi[0]
    c = LINK_COM_SPREAD_M * (scale or ArmScale()).length
    d_i = LINK_INERTIA_SPREAD * LINK_FACTOR_RANGE[1] * max(pi[4], pi[6], pi[9]) + m * c ** 2
    return np.array([0.0] + [m * c] * 3 + [d_i] * 6)


def parameter_box(model, frame: str = "right_gripper", scale: ArmScale | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` of Theta for a BaseRegressor ``model`` of the URDF arm.

    ``beta = K (sum_i f_i theta_i + pi)``: the link factors ``f_i`` enter linearly, so
    their extremes are exact; the payload ``pi`` (carried to the last joint's frame, a
    linear map) is bounded entry by entry, ``|m| <= m_max``, ``|m c_k| <= m_max c_max``,
    inertia entries about the gripper origin ``<= m_max (r^2 + 2 c_max^2)``
    (:func:`payload_map`).
    """
    pmodel = model.full.model
    K = model.base.K
    lo_f, hi_f = LINK_FACTOR_RANGE
    lower = np.zeros(model.p)
    upper = np.zeros(model.p)
    for j in range(1, pmodel.njoints):
        theta_j = np.zeros(model.full.n_params)
        theta_j[10 * (j - 1):10 * j] = pmodel.inertias[j].toDynamicParameters()
        c = K @ theta_j
        lower += np.minimum(lo_f * c, hi_f * c)
        upper += np.maximum(lo_f * c, hi_f * c)
    Kj, bound = payload_map(model, frame, scale)
    spread = np.abs(Kj) @ bound
    lower, upper = lower - spread, upper + spread
    flat = upper - lower <= 1e-9 * np.max(upper - lower)
    if np.any(flat):
        # An idealized URDF (diagonal inertias, centres of mass on the axes) makes some
        # base parameters 0 for every link scaling; a real link is never that exact.
        # Those directions only get each link's own spread: its centre of mass within
        # LINK_COM_SPREAD_M and its inertia entries within LINK_INERTIA_SPREAD of its
        # largest (the Baxter's box has no such direction and stays as it was).
        margin = np.zeros(model.p)
        for jj in range(1, pmodel.njoints):
            b = link_spread(pmodel.inertias[jj].toDynamicParameters(), scale)
            margin += np.abs(K[:, 10 * (jj - 1):10 * jj]) @ b
        # a direction only massless (virtual) links reach stays exactly 0 on the
        # plant too: a box of 1e-6 of the widest keeps the solver's interior non-empty
        margin = np.maximum(margin, 1e-6 * np.max(upper - lower))
        lower = np.where(flat, lower - margin, lower)
        upper = np.where(flat, upper + margin, upper)
    return lower, upper
