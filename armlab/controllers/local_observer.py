"""The robot's own disturbance observer: the generalized-momentum residual.

Torque-controlled arms run it in their firmware (De Luca and Mattone, ICRA 2005;
Haddadin, De Luca, Albu-Schaeffer, IEEE T-RO 2017, "Robot collisions"): with the
robot's model M_r, C_r, G_r and the actuator torque it applies,

    r(t) = K_I ( M_r(q) qd - xi ),   xi' = tau_act + C_r(q, qd)^T qd - G_r(q) + r,

so that r' = K_I (d - r): r is the torque the model does not explain (an unknown
payload, the model's gravity error, joint friction), low-passed at K_I, with no
delay and no acceleration measurement. Here it is used the other way round from
collision detection: the local loop subtracts r (:class:`LocalJointLoop`'s
``compensation`` input), which makes the arm follow the robot's *model* up to K_I:
the remote predictor then faces a nominal plant instead of one with an unknown
payload and friction, and the only thing left across the delay is what the model
does not say about inertia.

How far it reaches is set by K_I times the model's inertia m_i = 1 / (M_r^-1)_ii: a
viscous friction b_i is removed with the observer's lag, leaving the joint an apparent
inertia m_i + b_i / K_I, and a stuck joint's residual integrates the commanded torque
(r = -K_I int u) until it meets the Coulomb friction c_i, a momentum c_i / K_I, i.e. a
speed deficit c_i / (K_I m_i). On Baxter's wrist roll with the URDF's links only
(m = 3e-4 kg m^2) b / (K_I m) = 8 and c / (K_I m) = 5 rad/s at K_I = 200 1/s: out of
reach; with its actuator's reflected inertia in the robot's model (0.03 kg m^2), 0.08
and 0.05 rad/s (docs/robot_conditions.md, "Friction on the light wrist").

Ports:
    state (input, 2n): the arm's [q; qd] (as the firmware reads it).
    actuator_torque (input, n): the torque the drives apply (after saturation).
    residual (output, n): r, N m (depends on the state only: no algebraic loop).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from pydrake.systems.framework import BasicVector, LeafSystem

from armlab.errors import ArmlabInputError
from armlab.validation import positive_float


def initial_xi(initial_residual, gain, n: int) -> np.ndarray:
    """xi(0) of an observer converged at rest on r(0) = ``initial_residual`` (None:
    zeros): at rest p = M qd = 0, so xi(0) = -r(0) / K_I."""
    r0 = np.zeros(n) if initial_residual is None else np.asarray(initial_residual, float)
    return -r0 / gain


class LocalMomentumObserver(LeafSystem):
    """r of the generalized-momentum observer on the robot's model (module docstring).

    Args:
        dyn: the robot's model (ArmDynamics, gravity and spring as the robot knows them).
        gain: K_I, 1/s: one value, or one per joint (a diagonal gain).
        initial_residual: r(0), N m (the observer converged on the arm at rest).
        q0: the configuration at t = 0 (at rest), to place xi(0).
    """

    def __init__(self, dyn, gain: float, initial_residual=None, q0=None):
        super().__init__()
        self._dyn = dyn
        n = dyn.n
        self._n = n
        if np.ndim(gain) == 0:
            self._k = positive_float("local observer gain", gain)
        else:
            k = np.asarray(gain, dtype=float)
            if k.shape != (n,) or not np.all(np.isfinite(k)) or np.any(k <= 0):
                raise ArmlabInputError(f"local observer gain must be {n} finite values > 0, "
                                       f"got {gain!r}")
            self._k = k
        self._xi0 = initial_xi(initial_residual, self._k, n)
        self._state = self.DeclareVectorInputPort("state", 2 * n)
        self._tau = self.DeclareVectorInputPort("actuator_torque", n)
        self._xc = self.DeclareContinuousState(n)
        self._residual = self.DeclareVectorOutputPort(
            "residual", BasicVector(n), self._calc_residual,
            prerequisites_of_calc={self.xc_ticket(), self.input_port_ticket(
                self._state.get_index())})
        self._model, self._data = dyn.model, dyn.model.createData()

    @property
    def initial_xi(self) -> np.ndarray:
        return self._xi0.copy()

    def residual(self, x, xi) -> np.ndarray:
        n = self._n
        return self._k * (self._dyn.mass_matrix(x[:n]) @ x[n:] - xi)

    def _calc_residual(self, context, output):
        x = self._state.Eval(context)
        xi = context.get_continuous_state_vector().CopyToVector()
        output.SetFromVector(self.residual(x, xi))

    def DoCalcTimeDerivatives(self, context, derivatives):
        n = self._n
        x = self._state.Eval(context)
        q, v = x[:n], x[n:]
        # the cached output, which the local loop reads too: once per state, and
        # consistent with the plant state it saw even on the first stage after a
        # rejected step, where Drake leaves xc-dependent caches stale
        # (tests/diagrams/test_integrator_cache.py)
        r = self._residual.Eval(context)
        C = pin.computeCoriolisMatrix(self._model, self._data, q, v)
        dxi = self._tau.Eval(context) + C.T @ v - self._dyn.gravity(q) + r
        derivatives.get_mutable_vector().SetFromVector(dxi)
