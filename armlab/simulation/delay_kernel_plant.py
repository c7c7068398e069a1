"""The robot side of the compiled delayed loop (:mod:`armlab.simulation.delay_kernel`):
the plant's and the robot model's constants as the kernel of
:mod:`armlab.models.kernels.delay_plant` takes them, and its fixed step.

The plant is :class:`armlab.models.realistic_plant.PlantModel`: the arm of the same
URDF as the diagram's MultibodyPlant, read through Pinocchio, with the payload in the
gripper link's constants, the reflected rotor inertia as armature, the S1 spring and
the friction of :class:`~armlab.models.plant_effects.JointFriction`.

The step (``KernelPlant.substeps`` a period). RK4 on a smooth plant: the fastest
rates of the robot side are the momentum observer's K_I (200 1/s in the robust design)
and the local damping's modes (up to 63 1/s on Baxter,
:func:`~armlab.controllers.local_loop.fastest_local_rate`); a step of
:data:`RK4_STEP_S` keeps lambda h <= 0.2 there, where RK4's error per step
(~(lambda h)^5 / 120) is ~3e-6 of the mode's amplitude, a mode that decays (measured
on the robust design, E = +20 %, 1 kg: 3.5e-10 rad from the run at a tenth of the
step). On a stiff plant (friction, URDF damping) the linearly implicit Euler step is first order (5.7e-5 rad at 0.1 ms on the
box's friction corner, E = +20 %, 1 kg, 2 s); extrapolated (:data:`STIFF_SCHEME`,
2 X_{h/2,h/2} - X_h) it converges faster for fewer evaluations: 8.6e-6 rad at a fixed
0.5 ms there, three implicit steps each. A fixed step is not enough where the first
torque arrives on an arm held by Coulomb friction and saturates (the seed design's
break-away: 3e-4 rad at 0.5 ms, as large as the diagram's own error), so the step is
controlled: the two Euler results' difference estimates the step's error, and a step
whose estimate exceeds :data:`STEP_TOLERANCE` is halved (from :data:`IMPLICIT_STEP_S`).
The tolerance is a rule on the outcome: the kernel's error against the diagram at
1e-8 must stay an order below the diagram's own error at its default accuracy (2e-4
to 3e-4 rad on the box's friction points): 1e-7 rad gives 3e-6 rad on both the seed's
break-away and the robust design's friction corner (1e-6: 1.2e-5; 1e-8: 1.8e-6 at
twice the cost). The controlled error does not depend on the starting step (0.5, 1
or 2 ms: the same 3e-6 rad); 1 ms wastes fewest rejected steps.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from armlab.controllers.local_loop import fastest_local_rate
from armlab.models.kernels.chain import ChainConstants
from armlab.models.kernels.delay_plant import (
    EXTRAPOLATED_EULER,
    IMPEDANCE,
    IMPEDANCE_FF,
    IMPLICIT_EULER,
    LOCAL_LOOP,
    RK4,
    advance_period,
    impedance_into,
    new_workspace,
)
from armlab.models.kernels.delay_ticks import advance_ticks
from armlab.models.kernels.spring import spring_site
from armlab.models.realistic_plant import PlantModel

#: RK4's largest step on a smooth plant, s (module docstring).
RK4_STEP_S = 1e-3
#: RK4's largest lambda h on the robot side's fastest rate (module docstring).
RK4_LAMBDA_H = 0.2
#: The stiff plant's scheme and step, s (module docstring).
STIFF_SCHEME = EXTRAPOLATED_EULER
IMPLICIT_STEP_S = 1e-3
#: The stiff scheme's error estimate per step above which it halves its step, rad
#: (a velocity's error weighted by 10 ms).
STEP_TOLERANCE = 1e-7
_NAMES = {RK4: "rk4", IMPLICIT_EULER: "linearly implicit Euler",
          EXTRAPOLATED_EULER: "extrapolated linearly implicit Euler"}
_JOINT_KINDS = ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned")


class KernelPlant:
    """The plant and the robot side's constants of one loop, and its period step.

    Args:
        cfg: the loop (:class:`~armlab.diagrams.delay_config.DelayConfig`).
        arm: the resolved arm (:class:`~armlab.diagrams.delay_stages.Arm`).
    """

    def __init__(self, cfg, arm):
        part = cfg.plant
        part = replace(part, damping=bool(cfg.options.damping or part.damping))
        self.model = PlantModel(cfg.arm, cfg.options, part)
        dyn = self.model.dyn
        self.n = n = dyn.n
        self.holding_torque = self.model.holding_torque(arm.q0)
        self.limits = (dyn.lower.copy(), dyn.upper.copy(), dyn.effort_limits.copy())
        self.stiff = bool(part.has_friction or part.damping)
        self.scheme = STIFF_SCHEME if self.stiff else RK4
        step = IMPLICIT_STEP_S if self.stiff else RK4_STEP_S
        self.period = float(cfg.period)
        self.substeps = max(1, math.ceil(self.period / step - 1e-9))
        self._ws, self._st = new_workspace(n)
        self.side = None
        self.gain = np.ones(n)
        #: the robot's encoders' held [q_k; v_k] (read where its part senses)
        self.held = np.zeros((2, n))

    @staticmethod
    def unsupported_arm(cfg) -> str | None:
        """A joint the kernels do not model (they take revolute joints only), or None."""
        from armlab.models.dynamics import ArmDynamics

        model = ArmDynamics(cfg.arm, cfg.options).model
        for i in range(1, model.njoints):
            if model.joints[i].shortname() not in _JOINT_KINDS or model.parents[i] != i - 1:
                return f"joint {model.names[i]!r} ({model.joints[i].shortname()})"
        return None

    def set_robot(self, cfg, robot) -> None:
        """The robot side's constants (:class:`~armlab.diagrams.delay_stages.Robot`):
        its model's chain (and the same without gravity, for M_r qd), gravity
        compensation, observer, stiffness, saturation, and whether it reads its
        encoders (:attr:`held`) rather than the plant's state."""
        n, rs = self.n, cfg.robot
        chain = ChainConstants.from_model(robot.model.model, "the robot's model").packed
        chain0 = chain[:-1] + (np.zeros(3),)
        spring, site = spring_site(robot.model)
        looped = rs.looped
        self.gain = np.ascontiguousarray(np.broadcast_to(
            np.asarray(robot.observer_gain, float), (n,)), dtype=float)
        if not robot.observer:
            self.gain = np.ones(n)  # unused: xi stays at its initial value
        stiff = robot.stiffness is not None and looped
        self.side = (chain, chain0, spring, int(site), bool(looped and rs.gravity),
                     bool(robot.observer and looped), bool(stiff),
                     bool(cfg.plant.saturate),
                     np.ascontiguousarray(robot.b_loc if looped else np.zeros(n), dtype=float),
                     np.ascontiguousarray(robot.stiffness if stiff else np.zeros(n),
                                          dtype=float),
                     self.gain, np.ascontiguousarray(self.limits[2], dtype=float),
                     self.actuation_limits(), LOCAL_LOOP, rs.sensing is not None,
                     self.held)

    def set_impedance(self, cfg, robot, stiffness, damping, path,
                      feedforward: bool = True) -> None:
        """The impedance baseline's robot side: its model's chain (gravity, and M_r
        qdd_d through the same RNEA), the impedance's K = ``stiffness`` and B =
        ``damping`` (N m/rad, N m s/rad), saturation; no local loop, no observer.

        Its damping is the robot side's fastest rate: B = 2 w diag(M_r(q0)) gives
        the plant the rates eig(M^-1 B), up to 470 1/s along Baxter's path (w = 20
        1/s: the coupled joints feel far less inertia than M_ii), so RK4's step is cut
        to keep lambda h <= :data:`RK4_LAMBDA_H` on the plant's fastest one along
        ``path`` (:func:`~armlab.controllers.local_loop.fastest_local_rate`), the rule
        the 1 ms step follows elsewhere (module docstring). The stiff scheme's step is
        error-controlled already."""
        n = self.n
        if self.scheme == RK4:
            rate = fastest_local_rate(self.model.dyn, damping, path)
            self.substeps = max(self.substeps,
                                math.ceil(self.period * rate / RK4_LAMBDA_H - 1e-9))
        chain = ChainConstants.from_model(robot.model.model, "the robot's model").packed
        spring, site = spring_site(robot.model)
        self.gain = np.ones(n)  # no observer: xi stays at its initial value
        self.side = (chain, chain[:-1] + (np.zeros(3),), spring, int(site), True, False,
                     False, bool(cfg.plant.saturate),
                     np.ascontiguousarray(damping, dtype=float),
                     np.ascontiguousarray(stiffness, dtype=float), self.gain,
                     np.ascontiguousarray(self.limits[2], dtype=float),
                     self.actuation_limits(), IMPEDANCE_FF if feedforward else IMPEDANCE,
                     cfg.robot.sensing is not None, self.held)

    def actuation_limits(self) -> np.ndarray:
        """The effort limits the plant clamps its actuation at, N m (as the
        MultibodyPlant does with its JointActuators'; inf where the URDF gives none)."""
        lim = np.asarray(self.limits[2], dtype=float)
        return np.ascontiguousarray(np.where(np.isfinite(lim) & (lim > 0), lim, np.inf))

    def describe_scheme(self) -> str:
        return f"kernel {_NAMES[self.scheme]}, {self.substeps} steps a period"

    def advance_ticks(self, x, xi, ticks) -> tuple[bool, np.ndarray]:
        """As :meth:`advance`, over the robot's ticks of one period: ``ticks``
        (:class:`~armlab.simulation.delay_kernel_network.PeriodTicks`) the held torque and
        reference per tick and the encoders' reads
        (:func:`armlab.models.kernels.delay_ticks.advance_ticks`)."""
        n = self.n
        q, v = x[:n].copy(), x[n:].copy()
        applied = np.empty(n)
        ok = advance_ticks(self.scheme, self.model.chain, self.model.extra, self.side, q, v,
                           xi, ticks.u, ticks.ref, ticks.reads, ticks.noise,
                           ticks.resolution, ticks.lam, ticks.enc_tick, ticks.h,
                           self.tick_substeps(ticks.h), STEP_TOLERANCE, self._ws, self._st,
                           applied)
        x[:n], x[n:] = q, v
        return bool(ok) and bool(np.all(np.isfinite(x))), applied

    def tick_substeps(self, h: float) -> int:
        """Steps of the scheme over a tick of h s (its step's bound, as a period's)."""
        step = IMPLICIT_STEP_S if self.stiff else RK4_STEP_S
        return max(1, math.ceil(h / step - 1e-9))

    def advance(self, x, xi, u, ref) -> tuple[bool, np.ndarray]:
        """x = [q; qd] and xi (in place) one period on under the held torque u and
        reference; (step ok, the actuator torque at the period's end)."""
        n = self.n
        q, v = x[:n].copy(), x[n:].copy()
        applied = np.empty(n)
        ok = advance_period(self.scheme, self.model.chain, self.model.extra, self.side, q, v,
                            xi, np.ascontiguousarray(u, dtype=float),
                            np.ascontiguousarray(ref, dtype=float), self.period,
                            self.substeps, STEP_TOLERANCE, self._ws, self._st, applied)
        x[:n], x[n:] = q, v
        return bool(ok) and bool(np.all(np.isfinite(x))), applied

    def impedance_torque(self, x, ref) -> np.ndarray:
        """The impedance's torque at x = [q; qd] around ``ref`` before saturation
        (:func:`~armlab.models.kernels.delay_plant.impedance_into`; what the diagram
        logs as its commanded torque)."""
        n, tau = self.n, np.empty(self.n)
        impedance_into(self.side, np.ascontiguousarray(x[:n], dtype=float),
                       np.ascontiguousarray(x[n:], dtype=float),
                       np.ascontiguousarray(ref, dtype=float), tau, self._ws)
        return tau
