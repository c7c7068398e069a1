"""Linear parametrizations of any serial arm's dynamics, read from its Pinocchio model.

The dynamics (2.5) ``M(q) qdd + C(q, qd) qd + G(q) (+ friction) = tau`` are linear in the
per-link inertial parameters ``pi_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz,
I_yz, I_zz]`` (Pinocchio's dynamic-parameter order; ``I`` about the joint frame's
origin, in its axes), optionally plus a viscous and a Coulomb coefficient per joint.
The 10 x links (+ 2 n) parameters ``theta`` enter four regressors, each an identity:

* momentum, ``p = M(q) qd = Phi(q, qd) theta``;
* ``C(q, qd)^T qd = dT/dq = Psi(q, qd) theta``;
* gravity, ``G(q) = Gamma(q) theta``;
* inverse dynamics, ``tau = Y(q, qd, qdd) theta`` (Pinocchio's joint-torque regressor).

``Phi`` and ``Psi`` come from the body twists: with ``V_i = J_i(q) qd`` the twist of
body ``i`` in its own frame and ``I_i V_i = Xi(V_i) pi_i``, the kinetic energy is
``T = sum_i V_i^T I_i V_i / 2``, so ``M qd = dT/dqd = sum_i J_i^T Xi(V_i) pi_i`` and
``dT/dq = sum_i (dV_i/dq)^T Xi(V_i) pi_i``; ``J_i = dV_i/dqd`` and ``dV_i/dq`` are
Pinocchio's joint-velocity derivatives, ``Xi`` its body regressor at zero velocity.
Because ``Mdot = C + C^T``, ``p`` obeys ``pdot = tau + C^T qd - G - friction``: the
momentum form of the BaLSI identity (armlab.controllers.balsi_chain), free of joint
accelerations.

Not every parameter is identifiable: some never act (the first link's ``m c_x`` about a
vertical axis), others act only in fixed combinations. :func:`base_parameters` finds
a base set by a column-pivoted QR of the stacked regressors over random states
(seeded): ``p`` columns ``S`` of the full regressor such that every full regressor is
``R_full = R_full[:, S] K`` for one ``p x P`` matrix ``K``; the base parameters are
``beta = K theta`` and ``R_full theta = R_full[:, S] beta`` for every state. The S1
spring of Baxter's model is not linear in these parameters: it is a known torque,
kept on the torque side by the user of the regressor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import qr

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.urdf_chain import extract_chains
from armlab.models.urdf_xml import parse_urdf_text
from armlab.validation import positive_int

PARAM_LABELS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
FRICTION_KINDS = ("viscous", "coulomb")
#: Relative threshold on the diagonal of R in the rank decision (columns scaled to
#: unit norm first). Dependent columns come out at ~1e-15 of the largest, the weakest
#: independent ones of Baxter and of the test arm at ~1e-4: any value in between
#: gives the same base set.
DEFAULT_RANK_RTOL = 1e-9
DEFAULT_BASE_SAMPLES = 60
#: Columns with a norm below this fraction of the largest are zero (never act).
ZERO_COLUMN_RTOL = 1e-12
#: Random states: q uniform within the joint limits (within +-pi where unlimited),
#: qd and qdd uniform in +-these.
SAMPLE_SPEED = 2.0          # rad/s
SAMPLE_ACCELERATION = 5.0   # rad/s^2


def serial_chain_model(urdf_text: str, base: str | None = None, tip: str | None = None,
                       gravity: float = 9.81, label: str = "<URDF text>") -> pin.Model:
    """A Pinocchio model of the serial chain from link ``base`` to link ``tip``, cut
    out of the URDF by the model loader (:func:`armlab.models.urdf_chain.extract_chains`:
    joints off the chain locked at zero and their mass carried, the base welded; the
    same checks and one-line errors). Gravity is ``-gravity`` along the base's z."""
    chain = extract_chains(parse_urdf_text(urdf_text, label), label, base,
                           None if tip is None else (tip,))
    model = pin.buildModelFromXML(chain.text)
    model.gravity.linear = np.array([0.0, 0.0, -float(gravity)])
    return model


def inertial_parameters(model: pin.Model) -> np.ndarray:
    """The 10 x (njoints - 1) inertial parameters of a model, link by link."""
    return np.concatenate([model.inertias[j].toDynamicParameters()
                           for j in range(1, model.njoints)])


def _joint_torque_regressor(model, data, q, v, a) -> np.ndarray:
    """Pinocchio's joint-torque regressor as an owned (nv, 10 links) array: Pinocchio
    hands back a view into its data, and a 1-row matrix as a vector (a one-joint arm)."""
    Y = pin.computeJointTorqueRegressor(model, data, q, v, a)
    return np.array(Y, dtype=float).reshape(model.nv, -1)


class ArmRegressor:
    """Full regressors of a serial arm (a Pinocchio model with 1-DOF joints).

    Args:
        model: the arm; its inertias are not used, only its kinematics and gravity.
        friction: a subset of ``("viscous", "coulomb")``: per-joint parameters appended
            after the inertial ones (viscous ``d_j`` then Coulomb ``f_j``, joint order),
            torque ``d_j qd_j + f_j sign(qd_j)``.
    """

    def __init__(self, model: pin.Model, friction=()):
        friction = tuple(friction)
        for kind in friction:
            if kind not in FRICTION_KINDS:
                raise ArmlabInputError(f"unknown friction kind {kind!r}; choose from "
                                       f"{', '.join(FRICTION_KINDS)}")
        if model.nq != model.nv:
            raise ArmlabInputError("the regressor needs nq == nv (1-DOF joints)")
        self.model = model
        self.data = model.createData()
        self.n = model.nv
        self.links = model.njoints - 1
        self.friction = tuple(k for k in FRICTION_KINDS if k in friction)
        self.n_inertial = 10 * self.links
        self.n_params = self.n_inertial + self.n * len(self.friction)
        self.joint_names = [model.names[j] for j in range(1, model.njoints)]
        self.names = [f"{model.names[j]}.{lab}" for j in range(1, model.njoints)
                      for lab in PARAM_LABELS]
        for kind in self.friction:
            self.names += [f"{name}.{kind}" for name in self.joint_names]
        self._zero = np.zeros(self.n)
        self._z6 = pin.Motion.Zero()

    def parameters_of(self, model: pin.Model | None = None) -> np.ndarray:
        """``theta`` of ``model`` (default the regressor's own): its inertias, and its
        URDF ``damping``/``friction`` as the viscous/Coulomb coefficients."""
        model = self.model if model is None else model
        parts = [inertial_parameters(model)]
        if "viscous" in self.friction:
            parts.append(np.array(model.damping, float))
        if "coulomb" in self.friction:
            parts.append(np.array(model.friction, float))
        return np.concatenate(parts)

    def _friction_columns(self, v, sign: float) -> np.ndarray:
        cols = []
        if "viscous" in self.friction:
            cols.append(np.diag(sign * np.asarray(v, float)))
        if "coulomb" in self.friction:
            cols.append(np.diag(sign * np.sign(v)))
        return np.hstack(cols) if cols else np.zeros((self.n, 0))

    def momentum_rows(self, q, v) -> tuple[np.ndarray, np.ndarray]:
        """``(Phi, D)``: ``M qd = Phi theta`` and ``pdot - tau = D theta``, i.e.
        ``D = Psi - Gamma - F`` (F the friction columns). One kinematics pass."""
        model, data = self.model, self.data
        q = np.asarray(q, float)
        v = np.asarray(v, float)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, self._zero)
        P = self.n_params
        Phi = np.zeros((self.n, P))
        D = np.zeros((self.n, P))
        for j in range(1, model.njoints):
            dv_dq, dv_dv = (np.reshape(m, (6, self.n)) for m in
                            pin.getJointVelocityDerivatives(model, data, j, pin.LOCAL))
            X = pin.bodyRegressor(self._z6, data.v[j])
            cols = slice(10 * (j - 1), 10 * j)
            Phi[:, cols] = dv_dv.T @ X
            D[:, cols] = dv_dq.T @ X
        D[:, :self.n_inertial] -= _joint_torque_regressor(model, data, q, self._zero,
                                                          self._zero)
        if self.friction:
            D[:, self.n_inertial:] = self._friction_columns(v, -1.0)
        return Phi, D

    def momentum(self, q, v) -> np.ndarray:
        """``Phi`` with ``M(q) qd = Phi theta``."""
        return self.momentum_rows(q, v)[0]

    def coriolis_transpose(self, q, v) -> np.ndarray:
        """``Psi`` with ``C(q, qd)^T qd = Psi theta`` (zero friction columns)."""
        Phi, D = self.momentum_rows(q, v)
        out = D + self.gravity(q)
        out[:, self.n_inertial:] = 0.0
        return out

    def gravity(self, q) -> np.ndarray:
        """``Gamma`` with ``G(q) = Gamma theta``."""
        out = np.zeros((self.n, self.n_params))
        out[:, :self.n_inertial] = _joint_torque_regressor(
            self.model, self.data, np.asarray(q, float), self._zero, self._zero)
        return out

    def torque(self, q, v, a) -> np.ndarray:
        """``Y`` with ``M a + C(q, qd) qd + G + friction = Y theta``."""
        Y = _joint_torque_regressor(self.model, self.data, np.asarray(q, float),
                                    np.asarray(v, float), np.asarray(a, float))
        if not self.friction:
            return Y
        return np.hstack([Y, self._friction_columns(v, 1.0)])

    def slotine_li(self, q, v, w, a) -> np.ndarray:
        """``Y`` with ``M a + C(q, qd) w + G + friction(qd) = Y theta`` (C Christoffel).

        ``C(q, v) w`` is the symmetric bilinear form of the Christoffel symbols, so it
        is recovered from the quadratic one ``c(v) = C(q, v) v`` by polarization,
        ``C(q, v) w = (c(v + w) - c(v - w)) / 4``; ``c`` is the joint-torque regressor
        at zero acceleration minus gravity.
        """
        q = np.asarray(q, float)
        v = np.asarray(v, float)
        w = np.asarray(w, float)
        model, data = self.model, self.data
        ma_g = _joint_torque_regressor(model, data, q, self._zero, np.asarray(a, float))
        plus = _joint_torque_regressor(model, data, q, v + w, self._zero)
        minus = _joint_torque_regressor(model, data, q, v - w, self._zero)
        Y = ma_g + 0.25 * (plus - minus)   # the gravity parts of plus and minus cancel
        if not self.friction:
            return Y
        return np.hstack([Y, self._friction_columns(v, 1.0)])

    def random_states(self, samples: int, seed: int = 0) -> tuple[np.ndarray, ...]:
        """``(Q, V, A)``, each ``(samples, n)``: see :data:`SAMPLE_SPEED`."""
        rng = np.random.default_rng(seed)
        lo = np.array(self.model.lowerPositionLimit, float)
        hi = np.array(self.model.upperPositionLimit, float)
        unlimited = ~np.isfinite(lo) | ~np.isfinite(hi) | (hi - lo > 2 * math.pi) | (hi <= lo)
        lo = np.where(unlimited, -math.pi, lo)
        hi = np.where(unlimited, math.pi, hi)
        Q = rng.uniform(lo, hi, (samples, self.n))
        V = rng.uniform(-SAMPLE_SPEED, SAMPLE_SPEED, (samples, self.n))
        A = rng.uniform(-SAMPLE_ACCELERATION, SAMPLE_ACCELERATION, (samples, self.n))
        return Q, V, A

    def stacked(self, Q, V, A) -> np.ndarray:
        """Every regressor at every state, stacked: ``(4 n samples, P)``."""
        rows = []
        for q, v, a in zip(Q, V, A):
            Phi, D = self.momentum_rows(q, v)
            rows += [Phi, D, self.gravity(q), self.torque(q, v, a)]
        return np.vstack(rows)


@dataclass(frozen=True)
class BaseParameters:
    """A base (identifiable) parameter set: ``beta = K theta``, regressor columns ``S``.

    Attributes:
        columns: indices ``S`` (ascending) of the full parameters that stand for the base ones.
        K: ``(p, P)``; ``K[:, S] = I``.
        names: one per base parameter, the name of its column in ``S``.
        full_names: names of the ``P`` full parameters.
        rank_rtol: the relative threshold of the rank decision.
        r_diagonal: ``|R_kk| / |R_00|`` of the pivoted QR (``P`` values), for the record.
    """

    columns: np.ndarray
    K: np.ndarray
    names: tuple
    full_names: tuple
    rank_rtol: float
    r_diagonal: np.ndarray

    @property
    def size(self) -> int:
        return int(self.columns.size)

    def of(self, theta) -> np.ndarray:
        """``beta = K theta``."""
        return self.K @ np.asarray(theta, float)

    def expressions(self, atol: float = 1e-12) -> list[dict]:
        """Each base parameter as ``{full name: coefficient}`` (non-zero entries of K)."""
        return [{self.full_names[k]: float(row[k]) for k in np.flatnonzero(np.abs(row) > atol)}
                for row in self.K]


def base_parameters(regressor: ArmRegressor, samples: int = DEFAULT_BASE_SAMPLES,
                    seed: int = 0, rank_rtol: float = DEFAULT_RANK_RTOL) -> BaseParameters:
    """A base parameter set of ``regressor`` from ``samples`` random states (seeded).

    Column-pivoted QR of the stacked regressors with columns scaled to unit norm:
    ``W E = Q R``; the first ``p`` pivots with ``|R_kk| > rank_rtol |R_00|`` are the base
    columns and ``W_dep = W_base R11^-1 R12`` gives ``K``. Zero columns (parameters that
    never act, norm below :data:`ZERO_COLUMN_RTOL` of the largest) are dependent with
    coefficient 0.
    """
    samples = positive_int("samples", samples)
    W = regressor.stacked(*regressor.random_states(samples, seed))
    norms = np.linalg.norm(W, axis=0)
    # a column at round-off level is a parameter that never acts (Baxter's S1 m c_z):
    # zero it, or its unit-normalized noise would pass for an independent column
    dead = norms <= ZERO_COLUMN_RTOL * norms.max()
    W[:, dead] = 0.0
    scale = np.where(dead, 1.0, norms)
    _, R, perm = qr(W / scale, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rel = diag / diag[0]
    rank = int(np.sum(rel > rank_rtol))
    base_cols, dep_cols = perm[:rank], perm[rank:]
    # (W/scale)[:, dep] = (W/scale)[:, base] X  =>  W[:, dep] = W[:, base] diag(1/s_b) X diag(s_d)
    X = np.linalg.solve(R[:rank, :rank], R[:rank, rank:])
    X = (X / scale[base_cols][:, None]) * scale[dep_cols][None, :]
    X[np.abs(X) < 1e-12 * max(1.0, float(np.abs(X).max(initial=0.0)))] = 0.0
    order = np.argsort(base_cols)
    K = np.zeros((rank, regressor.n_params))
    K[np.arange(rank), base_cols[order]] = 1.0
    K[:, dep_cols] = X[order]
    cols = base_cols[order]
    return BaseParameters(columns=cols, K=K, names=tuple(regressor.names[k] for k in cols),
                          full_names=tuple(regressor.names), rank_rtol=float(rank_rtol),
                          r_diagonal=rel)


def arm_regressor(arm: str = "right", options=None, friction=()) -> tuple:
    """``(ArmRegressor, ArmDynamics)`` of an arm loaded as everywhere else (a Baxter
    preset, or any serial arm through ``options``); the S1 spring stays in ArmDynamics."""

    dyn = ArmDynamics(arm, options)
    if not dyn.native_order:
        raise ArmlabInputError("the regressor needs one serial chain (not both arms)")
    return ArmRegressor(dyn.model, friction), dyn
