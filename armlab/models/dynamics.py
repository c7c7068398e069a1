"""Joint-space dynamics M(q) qdd + C(q, qd) qd + G(q) = tau of (2.5), for hot loops.

Pinocchio reads the very URDF text that Drake's parser reads
(:func:`armlab.models.arm.load_arm`, for Baxter or any serial arm), so both libraries
see one model;
``armlab model verify`` shows they agree to round-off with each other and with an
independent Euler-Lagrange derivation. Drake is the simulator; this class is the
fast path for controllers, predictors, identifiers and the energy cost, where a
MultibodyPlant call from Python costs tens of microseconds.

G includes the S1 spring (2.3)-(2.4) when the options have one, so that (2.6)
holds with the full potential. Joint damping, when enabled, is *not* part of G or
C: it is reported by :meth:`ArmDynamics.damping_torque` and included by
:meth:`ArmDynamics.inverse_dynamics`.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from armlab.errors import ArmlabInputError
from armlab.models.arm import ArmChain, load_arm, sampling_bounds
from armlab.models.options import ModelOptions
from armlab.models.spring import spring_term_function
from armlab.validation import as_vector


class ArmDynamics:
    """Dynamics of an arm: one Baxter arm (or both), or any serial chain.

    Joints are ordered base to tip (Baxter: S0...W2, right arm first).

    Args:
        arm: Baxter preset ``"right"``, ``"left"`` or ``"both"`` (ignored for a
            non-Baxter URDF, see :func:`armlab.models.arm.load_arm`).
        options: modelling switches (URDF, base and tip, hand, damping, spring,
            gravity).

    Attributes:
        chain: the :class:`~armlab.models.arm.ArmChain` the model was read from.
        model, data: Pinocchio's model of the chain and its workspace.
        lower, upper: position limits, rad (m for a prismatic joint); +-inf for a
            continuous joint.
        velocity_limits, effort_limits, damping: per joint, from the URDF (damping
            zero unless ``options.damping``).
        spring: the S1 spring's constants when the model has the spring, else None.
        spring_indices: the joints the spring acts on (Baxter's S1), possibly empty.
        native_order: True when Pinocchio's joint order is armlab's (one chain),
            so vectors pass to Pinocchio without reordering.
    """

    def __init__(self, arm: str = "right", options: ModelOptions | None = None):
        self.options = options or ModelOptions()
        self.arm = arm
        self.chain: ArmChain = load_arm(arm, self.options)
        self.arms = self.chain.arms
        self.model = pin.buildModelFromXML(self.chain.text)
        self.model.gravity.linear = np.array([0.0, 0.0, -self.options.gravity])
        self.data = self.model.createData()
        self.joint_names = list(self.chain.joint_names)
        self.n = len(self.joint_names)
        if self.model.nq != self.n or self.model.nv != self.n:
            raise ArmlabInputError(
                f"URDF {self.chain.source!r}: the model has {self.model.nq} positions, "
                f"expected {self.n} one-degree-of-freedom joints")
        # Pinocchio orders joints depth-first; armlab orders them chain by chain.
        self._perm = np.array([self.model.joints[self.model.getJointId(n)].idx_q
                               for n in self.joint_names])
        self.native_order = bool(np.all(self._perm == np.arange(self.n)))
        self.lower = self._from_pin(self.model.lowerPositionLimit)
        self.upper = self._from_pin(self.model.upperPositionLimit)
        cont = np.asarray(self.chain.continuous, bool)
        self.lower[cont], self.upper[cont] = -math.inf, math.inf
        self.velocity_limits = self._from_pin(self.model.velocityLimit)
        self.effort_limits = self._from_pin(self.model.effortLimit)
        self.damping = (self._from_pin(self.model.damping) if self.options.damping
                        else np.zeros(self.n))
        rows, cols = np.tril_indices(self.n, -1)
        self._lower_flat = rows * self.n + cols
        self._upper_flat = cols * self.n + rows
        self.spring_indices = tuple(self.joint_names.index(j)
                                    for j in self.chain.spring_joints)
        self.spring = self.options.spring if self.spring_indices else None
        self._spring_term = spring_term_function(self.spring)
        self._check_mass_matrix()

    def copy(self) -> ArmDynamics:
        """A copy with its own Pinocchio model and data (the same numbers, bit for bit):
        what a perturbed model (:mod:`armlab.models.perturb`) starts from, without
        parsing the URDF again. The chain, names and limits are shared (read-only)."""
        import copy

        out = copy.copy(self)
        out.model = self.model.copy()
        out.data = out.model.createData()
        out.damping = self.damping.copy()
        return out

    def _check_mass_matrix(self) -> None:
        """A link beyond a joint with no inertia about its axis makes M singular: the
        forward dynamics would be inf. Say so at load time, naming the file."""
        lo, hi = self.sampling_bounds()
        M = self.mass_matrix(0.5 * (lo + hi))
        eig = np.linalg.eigvalsh(M)
        if not np.all(np.isfinite(eig)) or eig[0] <= 1e-12 * max(1.0, eig[-1]):
            k = int(np.argmin(np.abs(np.diag(M))))
            raise ArmlabInputError(
                f"URDF {self.chain.source!r}: the mass matrix is singular (smallest "
                f"eigenvalue {eig[0]:.3g}); joint {self.joint_names[k]!r} moves no mass")

    def sampling_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint ranges to sample from: the limits, [-pi, pi] for a continuous joint."""
        return sampling_bounds(self.lower, self.upper, self.chain.continuous)

    # -- ordering -------------------------------------------------------------
    def _to_pin(self, x):
        if self.native_order:
            return x
        out = np.empty_like(x)
        out[self._perm] = x
        return out

    def _from_pin(self, x):
        # Pinocchio returns views into its data buffers: copy before handing out.
        return np.array(x) if self.native_order else np.asarray(x)[self._perm]

    def _from_pin_matrix(self, m):
        m = np.asarray(m)
        return m.copy() if self.native_order else m[np.ix_(self._perm, self._perm)]

    def check_q(self, q, name: str = "q") -> np.ndarray:
        """``q`` as a finite vector of length n, or a one-line error naming it."""
        if type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (self.n,):
            s = float(q @ q)  # NaN or inf anywhere makes this non-finite (fast path)
            if math.isfinite(s):
                return q
        return as_vector(name, q, self.n)

    # -- terms of (2.5) -------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of (2.2), symmetric positive definite."""
        q = self.check_q(q)
        M = np.array(pin.crba(self.model, self.data, self._to_pin(q)))
        flat = M.reshape(-1)
        flat[self._lower_flat] = flat[self._upper_flat]  # crba fills the upper triangle only
        return M if self.native_order else M[np.ix_(self._perm, self._perm)]

    def bias(self, q, v) -> np.ndarray:
        """C(q, qd) qd: Coriolis and centrifugal torques, without gravity."""
        q, v = self.check_q(q), self.check_q(v, "v")
        tau = pin.nonLinearEffects(self.model, self.data, self._to_pin(q), self._to_pin(v))
        g = pin.computeGeneralizedGravity(self.model, self.data, self._to_pin(q))
        return self._from_pin(tau - g)

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """C(q, qd) from the Christoffel symbols (2.7)-(2.8), so Mdot - 2C is skew.

        Computed by Pinocchio's ``computeCoriolisMatrix``. The verification checks it
        against the Christoffel sum of the Euler-Lagrange oracle and against
        1/2 d(C qd)/d qd from Drake's AutoDiff plant (the two are equal because c_ijk
        is symmetric in i, j).
        """
        q, v = self.check_q(q), self.check_q(v, "v")
        C = pin.computeCoriolisMatrix(self.model, self.data, self._to_pin(q), self._to_pin(v))
        return self._from_pin_matrix(C)

    def gravity_links(self, q) -> np.ndarray:
        """Links' share of G(q) = dP/dq in (2.6): the holding torque against gravity."""
        q = self.check_q(q)
        return self._from_pin(pin.computeGeneralizedGravity(self.model, self.data,
                                                            self._to_pin(q)))

    def _spring(self, q) -> np.ndarray:
        out = np.zeros(self.n)
        for i in self.spring_indices:
            out[i] = self._spring_term(float(q[i]))
        return out

    def spring_term(self, q) -> np.ndarray:
        """The S1 spring's share of G(q) (zero when the options have no spring)."""
        return self._spring(self.check_q(q))

    def gravity(self, q) -> np.ndarray:
        """G(q) of (2.6) with the full potential (2.3): links and S1 spring."""
        q = self.check_q(q)
        g = self._from_pin(pin.computeGeneralizedGravity(self.model, self.data, self._to_pin(q)))
        return g + self._spring(q)

    def damping_torque(self, v) -> np.ndarray:
        """Viscous joint torque D qd (zero unless options.damping)."""
        return self.damping * self.check_q(v, "v")

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """tau = M qdd + C qd + G (+ D qd): the torque that produces ``a``."""
        q, v, a = self.check_q(q), self.check_q(v, "v"), self.check_q(a, "a")
        tau = self._from_pin(pin.rnea(self.model, self.data, self._to_pin(q), self._to_pin(v),
                                      self._to_pin(a)))
        tau += self._spring(q)
        if self.options.damping:
            tau += self.damping * v
        return tau

    def forward_dynamics(self, q, v, tau) -> np.ndarray:
        """qdd = M^-1 (tau - C qd - G - D qd), by Pinocchio's ABA."""
        q, v, tau = self.check_q(q), self.check_q(v, "v"), self.check_q(tau, "tau")
        net = tau - self._spring(q)
        if self.options.damping:
            net -= self.damping * v
        return self._from_pin(pin.aba(self.model, self.data, self._to_pin(q),
                                      self._to_pin(v), self._to_pin(net)))

    def total_mass(self) -> float:
        """Mass of the moving links, kg (the welded torso excluded)."""
        return float(sum(self.model.inertias[i].mass for i in range(1, self.model.njoints)))
