"""Three-way check of the arm's dynamics: Drake vs Euler-Lagrange oracle vs Pinocchio.

For each random state (q uniform in the joint ranges, qd uniform in the velocity
limits, tau uniform in the effort limits) it compares M (2.2), C qd and C (2.7)-(2.8),
and G (2.6) with the spring. Drake's Coriolis matrix is 1/2 d(C qd)/d qd of its bias
term, and its Mdot a directional derivative of its mass matrix, both by AutoDiffXd,
so no finite difference enters any comparison. Also checked: M symmetric positive
definite, Mdot - 2C skew-symmetric, and inverse(forward(tau)) = tau in Drake (with
the S1 spring wired in a diagram) and in Pinocchio.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.framework import DiagramBuilder

from armlab.errors import ArmlabInputError
from armlab.models.arm import load_arm
from armlab.models.dynamics import ArmDynamics
from armlab.models.options import ModelOptions
from armlab.models.plant import add_arm, add_s1_springs, arm_indices
from armlab.validation import positive_int
from armlab.verification.lagrange import LagrangeArm

#: Caps of the random draws where the URDF gives no finite limit (rad/s, N m).
RANDOM_SPEED_CAP = 10.0
RANDOM_EFFORT_CAP = 1000.0


#: A term that is zero by structure (C of a one-joint arm, G of an arm whose joints
#: all turn about the vertical) is compared against this fraction of the state's
#: torque scale, not against its own round-off.
ZERO_TERM_FLOOR = 1e-6


def _rel(a: np.ndarray, b: np.ndarray, floor: float = 0.0) -> float:
    """||a - b|| over the larger norm, or over ``floor`` (N m) when both are smaller."""
    scale = max(np.linalg.norm(b), np.linalg.norm(a), floor)
    return 0.0 if scale == 0.0 else float(np.linalg.norm(a - b) / scale)


class DrakeArm:
    """Drake's terms of (2.5) for one arm, spring wired through a diagram."""

    def __init__(self, arm: str, options: ModelOptions):
        builder = DiagramBuilder()
        plant = builder.AddNamedSystem("plant", MultibodyPlant(0.0))
        chain = load_arm(arm, options)
        add_arm(plant, arm, options, chain=chain)
        plant.Finalize()
        self.spring = add_s1_springs(builder, plant, chain, options)
        if self.spring is None:
            builder.ExportInput(plant.get_applied_generalized_force_input_port(),
                                "applied_generalized_force")
        builder.ExportInput(plant.get_actuation_input_port(), "actuation")
        self.diagram = builder.Build()
        self.plant = plant
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        if self.spring is None:
            self.diagram.get_input_port(0).FixValue(self.context, np.zeros(plant.num_velocities()))
        self.idx = arm_indices(plant, chain)
        self.ad = plant.ToAutoDiffXd()
        self.ad_context = self.ad.CreateDefaultContext()

    def set_state(self, q, v):
        self.plant.SetPositions(self.plant_context, q)
        self.plant.SetVelocities(self.plant_context, v)

    def mass_matrix(self):
        return self.plant.CalcMassMatrix(self.plant_context)

    def bias(self):
        return self.plant.CalcBiasTerm(self.plant_context)

    def gravity(self):
        """G = -(gravity generalized force) - (spring generalized force)."""
        g = -self.plant.CalcGravityGeneralizedForces(self.plant_context)
        if self.spring is not None:
            g = g - self.spring.get_output_port().Eval(
                self.spring.GetMyContextFromRoot(self.context))
        return g

    def coriolis_matrix(self, q, v):
        """1/2 d(C qd)/d qd, by AutoDiff of Drake's bias term."""
        self.ad.SetPositions(self.ad_context, np.array([AutoDiffXd(x) for x in q]))
        self.ad.SetVelocities(self.ad_context, InitializeAutoDiff(v).ravel())
        return 0.5 * ExtractGradient(self.ad.CalcBiasTerm(self.ad_context))

    def mass_matrix_dot(self, q, v):
        """Mdot = d M(q + s qd)/ds at s = 0, by AutoDiff of Drake's mass matrix."""
        qs = np.array([AutoDiffXd(x, [xd]) for x, xd in zip(q, v)])
        self.ad.SetPositions(self.ad_context, qs)
        self.ad.SetVelocities(self.ad_context, np.array([AutoDiffXd(0.0) for _ in v]))
        M = self.ad.CalcMassMatrix(self.ad_context)
        return np.array([[m.derivatives()[0] if m.derivatives().size else 0.0 for m in row]
                         for row in M])

    def forward_dynamics(self, tau):
        """qdd of the diagram (plant + spring) under actuation ``tau``."""
        port = self.diagram.GetInputPort("actuation")
        port.FixValue(self.context, tau)
        xdot = self.diagram.EvalTimeDerivatives(self.context).get_vector().CopyToVector()
        return xdot[self.plant.num_positions():]

    def inverse_dynamics(self, a):
        """tau for acceleration ``a``, with gravity, spring and joint damping."""
        forces = MultibodyForces(self.plant)
        # Joint damping and gravity are both in the plant's force-element contribution.
        self.plant.CalcForceElementsContribution(self.plant_context, forces)
        tau = self.plant.CalcInverseDynamics(self.plant_context, a, forces)
        if self.spring is not None:
            tau = tau - self.spring.get_output_port().Eval(
                self.spring.GetMyContextFromRoot(self.context))
        return tau


class ThreeWayCheck:
    """Drake, the Euler-Lagrange oracle and Pinocchio on one arm, state by state."""

    def __init__(self, arm: str = "right", options: ModelOptions | None = None):
        self.options = options or ModelOptions()
        self.pin = ArmDynamics(arm, self.options)
        if self.pin.chain.preset == "both":  # the oracle is a serial chain
            raise ArmlabInputError("the three-way check takes one arm at a time, got 'both'")
        self.drake = DrakeArm(arm, self.options)
        spring = None
        if self.pin.spring is not None:
            s = self.pin.spring
            spring = (s.k_eq, s.x0, s.a, s.b, s.psi_sign, self.pin.spring_indices[0])
        self.oracle = LagrangeArm(self.pin.chain.text, self.pin.joint_names,
                                  self.options.gravity, spring)
        if not self.drake.idx.native_order:
            raise RuntimeError("Drake's coordinates are not in the chain's order")

    def random_state(self, rng: np.random.Generator):
        """q uniform in the joint ranges, qd in the velocity limits, tau in the efforts."""
        p = self.pin
        lo, hi = p.sampling_bounds()
        # a continuous joint may declare no speed or effort limit: cap the draw
        v_max = np.minimum(p.velocity_limits, RANDOM_SPEED_CAP)
        tau_max = np.minimum(p.effort_limits, RANDOM_EFFORT_CAP)
        return (rng.uniform(lo, hi), rng.uniform(-v_max, v_max),
                rng.uniform(-tau_max, tau_max))

    def errors(self, q, v, tau) -> dict:
        """Relative disagreements and invariant residuals at one state."""
        drake, pin_arm, oracle = self.drake, self.pin, self.oracle
        drake.set_state(q, v)
        d = {"mass_matrix": drake.mass_matrix(), "bias": drake.bias(),
             "coriolis_matrix": drake.coriolis_matrix(q, v), "gravity": drake.gravity()}
        p = {"mass_matrix": pin_arm.mass_matrix(q), "bias": pin_arm.bias(q, v),
             "coriolis_matrix": pin_arm.coriolis_matrix(q, v), "gravity": pin_arm.gravity(q)}
        Cl = oracle.coriolis_matrix(q, v)
        lg = {"mass_matrix": oracle.mass_matrix(q), "bias": Cl @ v,
              "coriolis_matrix": Cl, "gravity": oracle.gravity(q)}
        # the state's torque scale: inertial, velocity-product and gravity torques
        floor = ZERO_TERM_FLOOR * (np.linalg.norm(d["mass_matrix"]) * (1.0 + float(v @ v))
                                   + np.linalg.norm(d["gravity"]))

        def rel(x, y):
            return _rel(x, y, floor)

        out = {"terms": {k: max(rel(d[k], lg[k]), rel(d[k], p[k]), rel(lg[k], p[k]))
                         for k in d}}
        out["drake_vs_lagrange"] = max(rel(d[k], lg[k]) for k in d)
        out["drake_vs_pinocchio"] = max(rel(d[k], p[k]) for k in d)
        out["lagrange_vs_pinocchio"] = max(rel(lg[k], p[k]) for k in d)
        M = d["mass_matrix"]
        out["asymmetry"] = float(np.abs(M - M.T).max())
        out["min_eig"] = float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())
        N = drake.mass_matrix_dot(q, v) - 2.0 * p["coriolis_matrix"]
        out["skew"] = float(np.abs(N + N.T).max())
        out["skew_rel"] = float(out["skew"] / max(np.abs(N).max(), 1e-300))
        N_oracle = oracle.mass_matrix_dot(q, v) - 2.0 * Cl
        out["skew_oracle"] = float(np.abs(N_oracle + N_oracle.T).max())
        a_drake = drake.forward_dynamics(tau)
        out["inv_fwd_drake"] = _rel(drake.inverse_dynamics(a_drake), tau)
        a_pin = pin_arm.forward_dynamics(q, v, tau)
        out["inv_fwd_pin"] = _rel(pin_arm.inverse_dynamics(q, v, a_pin), tau)
        out["fwd_drake_vs_pin"] = _rel(a_drake, a_pin)
        return out


def verify_dynamics(arm: str = "right", options: ModelOptions | None = None,
                    samples: int = 200, seed: int = 0) -> dict:
    """Run the three-way comparison over ``samples`` random states.

    Returns the maximum relative errors (Frobenius norm of the difference over the
    larger norm, worst over states and over M, C qd, C and G) and the invariants.
    """
    samples = positive_int("samples", samples)
    check = ThreeWayCheck(arm, options)
    rng = np.random.default_rng(seed)
    rows = [check.errors(*check.random_state(rng)) for _ in range(samples)]

    def worst(key):
        return max(r[key] for r in rows)

    return {
        "arm": arm,
        "samples": samples,
        "seed": seed,
        "max_rel_err_drake_vs_lagrange": worst("drake_vs_lagrange"),
        "max_rel_err_drake_vs_pinocchio": worst("drake_vs_pinocchio"),
        "max_rel_err_lagrange_vs_pinocchio": worst("lagrange_vs_pinocchio"),
        "max_rel_err_by_term": {k: max(r["terms"][k] for r in rows) for k in rows[0]["terms"]},
        "max_mass_matrix_asymmetry": worst("asymmetry"),
        "min_mass_matrix_eigenvalue": min(r["min_eig"] for r in rows),
        "max_skew_residual": worst("skew"),
        "max_skew_residual_rel": worst("skew_rel"),
        "max_skew_residual_oracle": worst("skew_oracle"),
        "max_rel_err_inverse_forward_drake": worst("inv_fwd_drake"),
        "max_rel_err_inverse_forward_pinocchio": worst("inv_fwd_pin"),
        "max_rel_err_forward_drake_vs_pinocchio": worst("fwd_drake_vs_pin"),
    }
