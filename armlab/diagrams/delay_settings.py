"""Every setting of the delayed loop by its flat name: one table for the config, the
scenario files, the sweeps and the ``armlab delay run`` flags.

Each :class:`Setting` says where its value lives in the parts of
:class:`~armlab.diagrams.delay_config.DelayConfig` (a dotted path), its default (None:
the design's preset, or "not set"), the values it may take and what it means. The
command layer turns every setting with a ``flag`` into that flag (its type from
``kind``, its choices and help from here), so a new setting is one row and a flag
cannot drift from the config it sets. The module imports nothing heavy: building the
command's parser stays fast.
"""

from __future__ import annotations

from dataclasses import dataclass

PREDICTORS = ("none", "rollout", "integral")
INITIAL_INPUTS = ("hold", "zero")
#: Numerical schemes of the predictors (armlab.controllers.predictor.METHODS).
PREDICTOR_METHODS = ("euler", "symplectic_euler", "heun", "midpoint", "rk4", "heun2")
PREDICTOR_BACKENDS = ("compiled", "python")
DESIGNS = ("seed", "robust", "impedance")
CORRECTIONS = ("seed", "none", "observer", "integral")
INITIAL_RECORDS = ("line", "model")
ADAPTIVE = ("none", "balsi", "exact")
LOCAL_REFERENCES = ("auto", "on", "off")
#: The network's jitter laws (armlab.models.network.JITTERS) and underrun behaviours.
JITTERS = ("none", "uniform", "gamma")
UNDERRUNS = ("hold", "ramp")
PLANS = ("path", "hold")

#: Groups of flags, in the order ``--help`` lists them (None: the command's own).
GROUPS = {
    "design": "design (every switch left unset takes the design's value)",
    "plant": "realistic plant (unknown to the controller; off by default)",
    "network": "network (packets between the sides, both directions alike; off unless a "
               "flag is given): --delay is then the robot's playout delay, --output-delay "
               "the remote's",
    "sensing": "robot-side sensing (off unless a flag is given: the robot side then reads "
               "sampled, quantized encoders, never the plant's state)",
}


@dataclass(frozen=True)
class Setting:
    """One setting of the loop.

    Attributes:
        name: its flat name (:meth:`DelayConfig.of` keyword, sweep parameter).
        default: the value when not given (None: the design's preset, or not set).
        path: where it lives in the parts, dotted (None: set apart, see ``FLAT``); a part
            setting (:data:`PART_SETTINGS`) may name several places: each takes the value
            (both directions of the network), or with ``kind="pair"`` one number each.
        help: what it means, with its unit.
        kind: how a flag reads it: ``float``, ``count`` (an integer >= 0), ``choice``,
            ``on_off``, ``switch`` (given or not), ``pair`` (two numbers), ``rotor``
            (``auto``, one number or one per joint), ``hold`` (``auto`` or seconds),
            ``off`` (given: the field is False).
        choices: the values a ``choice`` takes.
        flag: the flag of ``armlab delay run`` (None: scenario files and the API only;
            ``""``: the flag spelt from the name, ``--name-with-dashes``).
        metavar: the flag's placeholder.
        group: its group in ``--help`` (a key of :data:`GROUPS`; None: the command's).
    """

    name: str
    default: object
    path: str | tuple | None
    help: str = ""
    kind: str = "float"
    choices: tuple = ()
    flag: str | None = ""
    metavar: str | None = None
    group: str | None = None

    @property
    def option(self) -> str | None:
        """The flag as typed (None: no flag)."""
        if self.flag is None:
            return None
        return self.flag or "--" + self.name.replace("_", "-")


S = Setting
SETTINGS = (
    S("delay", None, "timing.delay", "input delay, s (a multiple of the 0.01 s control "
      "period); required unless --scenario gives it", metavar="D"),
    S("period", 0.01, "timing.period", "control period Ts, s", flag=None),
    S("assumed_delay", None, "timing.assumed_delay",
      "the delay the predictor assumes (default: the true delay)", metavar="D2"),
    S("output_delay", 0.0, "timing.output_delay",
      "sensor delay, s (a multiple of the period): the predictor spans D_O + the assumed "
      "delay", metavar="D_O", group="plant"),
    S("preview", None, "timing.preview", "how far ahead the path is sent, s", flag=None),
    S("start_hold", None, "timing.start_hold",
      "the path holds its start pose this long before it moves, s (default auto: the "
      "assumed delay on the generic path of any arm but Baxter's right, so the motion "
      "begins when the first command can act; 0 on Baxter's pick-and-place path and with "
      "--adaptive)", kind="hold", metavar="auto|0|SECONDS"),
    S("friction", (0.0, 0.0), None,
      "joint friction on every joint, N m s/rad and N m (smooth Coulomb)", kind="pair",
      metavar="VISCOUS,COULOMB", group="plant"),
    S("plant_damping", False, "plant.damping",
      "the URDF's joint damping in the plant, unknown to the controller", flag=None),
    S("saturate", False, "plant.saturate",
      "clamp actuator torques at the URDF's effort limits", kind="switch", group="plant"),
    S("payload_kg", 0.0, "plant.payload_kg", "unmodelled payload on the plant's gripper, kg",
      flag="--payload", metavar="KG"),
    S("plant_time_step", 0.0, "plant.time_step",
      "the plant's discrete time step, s (0: continuous)", flag=None),
    S("rotor_inertia", 0.0, "plant.rotor_inertia",
      "the actuators' reflected rotor inertia, kg m^2 (one value, one per joint, or auto: "
      "effort limit / 500 rad/s^2; default 0, the URDF-only plant)", kind="rotor",
      metavar="auto|J|J1,...,Jn", group="plant"),
    S("noise", 0.0, "sensor.noise",
      "std of joint-angle measurement noise, rad (velocity: differenced)", metavar="SIGMA"),
    S("quantize", 0.0, "sensor.quantize", "encoder resolution, rad", metavar="RAD",
      group="plant"),
    S("seed", 0, "sensor.seed", "noise seed (default 0)", kind="count"),
    S("design", "seed", "design",
      "seed: everything through the delay (default); robust: local gravity compensation "
      "+ the robot's momentum observer + local damping, observer-corrected roll-out; "
      "impedance: the path sent one delay ahead to a local joint impedance",
      kind="choice", choices=DESIGNS, group="design"),
    S("robot_model_error", 0.0, "robot.model_error",
      "relative link-mass error of the robot-side model (its gravity compensation and "
      "observer), independent of --model-error", metavar="F", group="design"),
    S("local_gravity", None, "robot.gravity",
      "robot-side gravity compensation from the robot's model", kind="on_off",
      metavar="on|off", group="design"),
    S("local_damping", None, "robot.damping",
      "robot-side joint damping, 1/s on the inertia each joint feels", metavar="RATE",
      group="design"),
    S("local_observer", None, "robot.observer",
      "gain of the robot's momentum observer, 1/s (0: off)", metavar="K_I", group="design"),
    S("local_reference", None, "robot.reference",
      "the predicted state sent with the torque and the local loop holding the arm on it, "
      "stiffness b c / 4 (critically damped with the local damping); robust design: auto "
      "(on, except on Baxter's pick-and-place path and with --adaptive)", kind="choice",
      choices=LOCAL_REFERENCES, group="design"),
    S("model_rotor_inertia", 0.0, "robot.rotor_inertia",
      "the actuators' reflected rotor inertia in the robot-side model (the firmware's "
      "datasheet figure) and in the remote's model of the arm behind it, kg m^2 (auto: "
      "the rule of --rotor-inertia auto; default 0: the URDF's links only)", kind="rotor",
      metavar="auto|J|J1,...,Jn", group="design"),
    S("predictor", "rollout", "remote.rollout.scheme", "predictor scheme (default rollout)",
      kind="choice", choices=PREDICTORS),
    S("model_error", 0.0, "remote.model_error",
      "relative error of the controller's/predictor's link masses, e.g. 0.1 for +10 %% "
      "(must be > -1)", metavar="F"),
    S("alpha", None, "remote.alpha", "alpha of (3.4), 1/s (default 5)"),
    S("beta", None, "remote.beta", "beta of (3.72), 1/s (default 5)"),
    S("predictor_method", None, "remote.rollout.method",
      "predictor integration: heun2 (roll-out default), heun, midpoint, rk4 (integral "
      "default), euler, symplectic_euler", kind="choice", choices=PREDICTOR_METHODS,
      flag="--method"),
    S("predictor_substeps", None, "remote.rollout.substeps",
      "predictor steps per control period (default 1)", kind="count", flag="--substeps",
      metavar="N"),
    S("predictor_resync", 0, "remote.rollout.resync",
      "integral predictor: re-anchor its window on a roll-out from the measured state "
      "every K steps (default 0: (3.8) as printed)", kind="count", flag="--resync",
      metavar="K"),
    S("predictor_backend", "compiled", "remote.rollout.backend",
      "compiled kernels (default) or the NumPy/Pinocchio reference", kind="choice",
      choices=PREDICTOR_BACKENDS),
    S("correction", None, "remote.correction.kind",
      "prediction correction: seed (the seed's predictor), none (roll-out of the local "
      "loop), observer (extended-state observer), integral (integral action on the "
      "prediction error)", kind="choice", choices=CORRECTIONS, group="design"),
    S("observer_rate", None, "remote.correction.observer_rate",
      "remote observer's state poles, 1/s", metavar="W", group="design"),
    S("disturbance_rate", None, "remote.correction.disturbance_rate",
      "remote observer's disturbance pole, 1/s", metavar="W", group="design"),
    S("disturbance_order", None, "remote.correction.disturbance_order",
      "order of the remote observer's disturbance model", flag=None),
    S("integral_gain", None, "remote.correction.integral_gain",
      "gain of the integral correction", flag=None),
    S("impedance_rate", None, "remote.rate", "the impedance baseline's joint rate, 1/s",
      metavar="W", group="design"),
    S("initial_record", None, "remote.initial_record",
      "what the predictor's record of sent torques holds before t = 0", flag=None),
    S("adaptive", "none", None,
      "the remote model (predictor and kappa) from BaLSI's estimate, updated at its "
      "events; 'exact': the base-parameter model at the plant's true values (default "
      "none; the flag alone: balsi)", kind="choice", choices=ADAPTIVE, group="design"),
    S("adaptive_period", 0.25, "adaptive.period",
      "T of the identifier's trigger (4.8), s (default 0.25)", metavar="T", group="design"),
    S("initial_input", "hold", "start.input",
      "what the delay line holds for t < D (default: holding torque)", kind="choice",
      choices=INITIAL_INPUTS),
    S("q0", None, "start.q0", "the start pose, rad", flag=None),
    S("arm", "right", "arm", "the Baxter arm (the command's --arm)", flag=None),
    S("options", None, None, "the arm's model (the command's model flags)", flag=None),
)
del S

#: Every flat name: (default, dotted path in the parts; None for the three set apart:
#: ``friction`` is the plant's viscous and Coulomb pair, ``adaptive`` switches the part
#: on, ``options`` is whole).
FLAT = {s.name: (s.default, s.path) for s in SETTINGS}


def _both(field: str) -> tuple:
    return (f"timing.network.up.{field}", f"timing.network.down.{field}")


S = Setting
#: The settings of the optional parts (the network, the robot side's sensing): scenario
#: paths, not flat names; a flag given switches its part on.
PART_SETTINGS = (
    S("network_latency", None, _both("latency"),
      "the network's base one-way delay, s (default 0)", metavar="S", group="network"),
    S("jitter", None, _both("jitter"), "jitter on top of the latency: uniform on [0, W] or "
      "gamma with mean W (default none)", kind="choice", choices=JITTERS, group="network"),
    S("jitter_width", None, _both("jitter_s"),
      "the jitter's width (uniform) or mean (gamma), s", metavar="W", group="network"),
    S("loss", None, _both("loss"), "Bernoulli packet loss probability, in [0, 1)",
      metavar="P", group="network"),
    S("burst", None, _both("burst_enter") + _both("burst_leave"),
      "Gilbert-Elliott bursts: per-packet probabilities of entering and leaving the lossy "
      "state", kind="pair", metavar="P_GB,P_BG", group="network"),
    S("no_reorder", None, _both("reorder"),
      "packets never overtake each other (default: they may)", kind="off", group="network"),
    S("clock_offset", None, "timing.network.clock_offset",
      "the robot clock's offset from the remote's, s (unknown to the remote, estimated "
      "from timestamped echoes)", metavar="S", group="network"),
    S("known_clock", None, "timing.network.estimate",
      "the remote knows the clock offset (no estimation)", kind="off", group="network"),
    S("plan", None, "timing.network.plan", "slots each command packet covers (default 1)",
      kind="count", metavar="K", group="network"),
    S("plan_along", None, "timing.network.plan_along",
      "what a packet plans for the later slots it covers: kappa's feed-forward advanced "
      "along the path (default) or the command held", kind="choice", choices=PLANS,
      group="network"),
    S("underrun", None, "timing.network.underrun",
      "when the playout buffer runs dry: hold the last command (default) or ramp it down",
      kind="choice", choices=UNDERRUNS, group="network"),
    S("robot_tick", None, "timing.network.tick",
      "the robot clock's tick, s (default 0.001: a 1 kHz loop)", metavar="S",
      group="network"),
    S("network_seed", None, "timing.network.seed",
      "seed of the network's packets (default 0)", kind="count", metavar="N",
      group="network"),
    S("robot_rate", None, "robot.sensing.rate", "the robot-side loop's rate, Hz (default "
      "1000)", metavar="HZ", group="sensing"),
    S("encoder_resolution", None, "robot.sensing.resolution",
      "the joint encoders' resolution, rad (default 2 pi / 2^14 = 3.8e-4, a 14-bit "
      "encoder: Baxter's)", metavar="RAD", group="sensing"),
    S("encoder_noise", None, "robot.sensing.noise",
      "std of the encoders' reading noise, rad (default 0)", metavar="RAD",
      group="sensing"),
    S("observer_bound", None, "robot.sensing.observer_bound",
      "bound the robot's observer gain per joint by what the encoders' noise allows "
      "(default on; off: --local-observer on every joint)", kind="on_off",
      metavar="on|off", group="sensing"),
)
del S
