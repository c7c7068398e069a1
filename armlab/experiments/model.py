"""Experiments on the model itself: its description, the three-way verification
(Sec. 2.2.1) and its terms M, C, G of (2.5) at one state.

Each takes a frozen config and returns a result with ``to_json()``; nothing here
parses arguments or prints. ``armlab model [verify|terms]`` is a thin shell over it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from armlab.experiments.result import Result
from armlab.io import write_result_json, finite_or_none
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import make_arm_plant
from armlab.models.regressor_check import check_arm
from armlab.models.urdf_checks import UNLIMITED
from armlab.validation import positive_int
from armlab.verification.dh import dh_report
from armlab.verification.dynamics_check import verify_dynamics
from armlab.verification.seed_tables import compare_seed_tables

#: The manufacturer's joint damping, N m s/rad: the time constants it would give are
#: reported as evidence for leaving damping off by default.
MANUFACTURER_DAMPING = 0.7
#: Three libraries agree when their largest relative difference is below this.
AGREEMENT_TOLERANCE = 1e-9


@dataclass(frozen=True)
class ModelConfig:
    """Which model: a Baxter preset (``arm``) or any serial arm (``options.urdf``).

    Attributes:
        arm: ``"right"``, ``"left"`` or ``"both"`` (Baxter; ignored for other arms).
        options: modelling switches and the URDF/base/tip (:class:`ModelOptions`).
    """

    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)


@dataclass
class ModelDescription(Result):
    """Joints, limits, masses and switches of a model.

    Attributes:
        record: the JSON record of ``armlab model --json``: joints (limits in rad,
            velocity limits in rad/s, effort limits in N m, damping in N m s/rad),
            links (mass in kg, centre of mass in m), the switches, the S1 spring's
            constants (2.3)-(2.4), gravity in m/s^2 and the damping time constants in
            s.
    """

    record: dict

    @property
    def joints(self) -> list[dict]:
        """One dict per joint: name, limits (rad), velocity (rad/s) and effort (N m)
        limits, damping (N m s/rad)."""
        return self.record["joints"]

    @property
    def total_mass_kg(self) -> float:
        """The moving links' total mass, kg."""
        return self.record["total_mass_kg"]



def _limit_or_none(x: float):
    """A speed or effort limit, or None where the URDF sets none (or 0, unspecified:
    :mod:`armlab.models.urdf_checks`)."""
    return float(x) if np.isfinite(x) and x < UNLIMITED else None


def describe_model(config: ModelConfig = ModelConfig()) -> ModelDescription:
    """Joints (limits, damping), link masses, switches and damping time constants.

    The time constants (s) are those of M(q) qdd = -B qd at mid-range (q = 0 for
    Baxter) with the manufacturer's 0.7 N m s/rad on every joint, M of (2.2): the
    evidence for leaving damping off by default.
    """
    options = config.options
    dyn = ArmDynamics(config.arm, options)
    plant = make_arm_plant(config.arm, options)
    joints = [{"name": name,
               "lower_rad": finite_or_none(dyn.lower[k]),
               "upper_rad": finite_or_none(dyn.upper[k]),
               "velocity_limit_rad_s": _limit_or_none(dyn.velocity_limits[k]),
               "effort_limit_nm": _limit_or_none(dyn.effort_limits[k]),
               "damping_nms_rad": float(dyn.damping[k])}
              for k, name in enumerate(dyn.joint_names)]
    chain = dyn.chain
    names = []
    if chain.is_baxter:  # per arm: its 7 links, then its hand (Tables 2.3-2.4 order)
        for a, hand in zip(chain.arms, chain.hands):
            names += [x for x in chain.link_names if x.startswith(f"{a}_")] + [hand]
    else:
        names = list(chain.link_names)
    links = [{"name": name, "mass_kg": plant.GetBodyByName(name).default_mass(),
              "com_m": np.asarray(plant.GetBodyByName(name).default_com()).tolist()}
             for name in names]
    # Evidence for the damping default: time constants of M qdd = -B qd at mid-range
    # (q = 0 for Baxter) with the manufacturer's 0.7 N m s/rad on every joint.
    lo, hi = dyn.sampling_bounds()
    q_mid = np.zeros(dyn.n) if chain.is_baxter else 0.5 * (lo + hi)
    M = dyn.mass_matrix(q_mid)
    rates = np.linalg.eigvals(np.linalg.solve(M, MANUFACTURER_DAMPING * np.eye(dyn.n))).real
    return ModelDescription({
        "arm": config.arm if chain.is_baxter else chain.label,
        "chain": chain.describe(),
        "joints": joints,
        "links": links,
        "num_actuators": plant.num_actuators(),
        "total_mass_kg": dyn.total_mass(),
        "damping": options.damping,
        "gravity_m_s2": options.gravity,
        "damping_time_constants_s": sorted((1.0 / rates).tolist()),
        # Baxter's switches: another arm has no hand switch and no S1 spring
        **({"hand": options.hand, "spring": dyn.spring is not None,
            "spring_params": None if dyn.spring is None else dyn.spring.as_dict()}
           if chain.is_baxter else {}),
    })


@dataclass(frozen=True)
class VerifyConfig:
    """The three-way check (Drake, Euler-Lagrange oracle, Pinocchio) over random
    states; for a Baxter also Table 2.1 (DH) and the seed's Tables 2.1-2.4.

    Attributes:
        arm, options: the model (:class:`ModelConfig`); one arm at a time.
        samples: random states (q in the ranges, qd in the speed limits, tau in
            the effort limits).
        seed: random seed.
    """

    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)
    samples: int = 200
    seed: int = 0

    def __post_init__(self):
        positive_int("samples", self.samples)


@dataclass
class VerifyResult(Result):
    """Agreement figures; :attr:`passed` when the three agree to 1e-9.

    Attributes:
        record: the JSON record: largest relative errors between Drake, the
            Euler-Lagrange oracle and Pinocchio over M (2.2), C qd and C (2.7)-(2.8),
            G (2.6); skew-symmetry of Mdot - 2C; min eigenvalue of M (kg m^2); the DH
            check of Table 2.1 (hand position error, m) and the seed-table
            discrepancies.
        wall_s: wall time of the check, s.
    """

    record: dict
    wall_s: float

    @property
    def worst_disagreement(self) -> float:
        """The largest relative error between any two of the three (dimensionless)."""
        r = self.record
        return max(r["max_rel_err_drake_vs_lagrange"], r["max_rel_err_drake_vs_pinocchio"],
                   r["max_rel_err_lagrange_vs_pinocchio"])

    @property
    def passed(self) -> bool:
        """Whether :attr:`worst_disagreement` is at most 1e-9."""
        return self.worst_disagreement <= AGREEMENT_TOLERANCE

    def to_json(self) -> dict:
        """The record with the wall time (what ``armlab model verify --json`` prints)."""
        return {**self.record, "wall_s": self.wall_s}

    def write(self, out: str | Path) -> list[str]:
        """``verify.json`` (results only; the wall time goes to verify.timing.json)."""
        write_result_json(Path(out) / "verify.json", self.to_json())
        return ["verify.json"]


def verify_model(config: VerifyConfig = VerifyConfig()) -> VerifyResult:
    """Run the verification of ``config`` (see :class:`VerifyConfig`): M (2.2),
    C (2.7)-(2.8) and G (2.6) from three independent sources; for the shipped Baxter
    also the DH parameters of Table 2.1 and Tables 2.1-2.4."""

    start = time.perf_counter()
    result = verify_dynamics(config.arm, config.options, samples=config.samples,
                             seed=config.seed)
    chain = ArmDynamics(config.arm, config.options).chain
    # Table 2.1 and the seed's tables describe the manufacturer's Baxter only
    if chain.is_baxter and config.options.urdf is None:
        dh = dh_report(config.arm, samples=config.samples, seed=config.seed)
        result.update(dh)
        result["seed_table_discrepancies"] = compare_seed_tables(config.arm, dh)
    else:
        result.update({"dh_joint_offsets_rad": None, "dh_max_position_err_m": None,
                       "seed_table_discrepancies": None,
                       "seed_checks": "skipped: Table 2.1 and Tables 2.1-2.4 describe the "
                                      "shipped Baxter model"})
    result["chain"] = chain.describe()
    result["arm"] = config.arm if chain.is_baxter else chain.label
    result["model_options"] = chain.options_record(config.options)
    return VerifyResult(result, time.perf_counter() - start)


@dataclass(frozen=True)
class TermsConfig:
    """M, C, G and the holding torque at one state.

    Attributes:
        arm, options: the model.
        q: joint angles, rad (n values).
        v: joint velocities, rad/s (default zeros).
    """

    q: tuple
    v: tuple | None = None
    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)


@dataclass
class TermsResult:
    """The terms of (2.5) at one state (arrays).

    Attributes:
        q: joint angles, rad.
        v: joint velocities, rad/s.
        mass_matrix: M(q) of (2.2), kg m^2.
        coriolis_matrix: C(q, qd) of (2.7)-(2.8), Christoffel form, kg m^2/s.
        gravity: G(q) of (2.6) with the S1 spring term, N m.
        gravity_links: the links' share of G, N m.
        spring_term: the S1 spring's share (2.3)-(2.4), N m.
        holding_torque: tau of (2.5) for qdd = 0, N m.
    """

    q: np.ndarray
    v: np.ndarray
    mass_matrix: np.ndarray
    coriolis_matrix: np.ndarray
    gravity: np.ndarray
    gravity_links: np.ndarray
    spring_term: np.ndarray
    holding_torque: np.ndarray

    def to_json(self) -> dict:
        """The arrays as lists (what ``armlab model terms --json`` prints)."""
        return {k: getattr(self, k).tolist() for k in (
            "q", "v", "mass_matrix", "coriolis_matrix", "gravity", "gravity_links",
            "spring_term", "holding_torque")}


def model_terms(config: TermsConfig) -> TermsResult:
    """M(q) (2.2), C(q, qd) (2.7)-(2.8), G(q) (2.6) and tau of (2.5) for qdd = 0.

    Raises:
        ArmlabInputError: q or v of the wrong length or not finite.
    """
    dyn = ArmDynamics(config.arm, config.options)
    q = dyn.check_q(config.q, "--q")
    v = dyn.check_q(np.zeros(dyn.n) if config.v is None else config.v, "--v")
    return TermsResult(q, v, dyn.mass_matrix(q), dyn.coriolis_matrix(q, v), dyn.gravity(q),
                       dyn.gravity_links(q), dyn.spring_term(q),
                       dyn.inverse_dynamics(q, v, np.zeros(dyn.n)))


@dataclass(frozen=True)
class RegressorConfig:
    """The URDF's regressor (momentum form, linear in the links'
    inertial parameters) checked against the model's own dynamics.

    Attributes:
        arm, options: the model (any serial arm the loader reads).
        samples: random states of the check (>= 200 for the documented figure).
        seed: random seed of the check's states.
        friction: also identify ``"viscous"`` and/or ``"coulomb"`` per joint.
    """

    arm: str = "right"
    options: ModelOptions = field(default_factory=ModelOptions)
    samples: int = 200
    seed: int = 1
    friction: tuple = ()

    def __post_init__(self):
        positive_int("samples", self.samples)


@dataclass
class RegressorReport(Result):
    """The regressor check's record.

    Attributes:
        record: ``samples``; ``parameters``, how many (10 per link: mass in kg, first
            moment in kg m, inertia in kg m^2; plus friction); ``base_parameters``,
            how many identifiable combinations (pivoted QR) and their names;
            ``max_abs_residual`` and the residual of each form (``residuals``);
            ``wall_s``.
    """

    record: dict

    @property
    def max_abs_residual(self) -> float:
        """The largest |regressor x parameters - model| over the states and forms, in
        the form's units (N m for torques, kg m^2/s for momenta)."""
        return self.record["max_abs_residual"]



def regressor_report(config: RegressorConfig = RegressorConfig()) -> RegressorReport:
    """Regressors x true parameters vs the model's M qd, C^T qd, G and inverse dynamics
    over random states, and the base (identifiable) set by pivoted QR."""

    record = check_arm(config.arm, config.samples, config.seed, tuple(config.friction),
                       config.options)
    chain = ArmDynamics(config.arm, config.options).chain
    record["chain"] = chain.describe()
    record["arm"] = config.arm if chain.is_baxter else chain.label
    return RegressorReport(record)
