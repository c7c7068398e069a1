"""``armlab delay``: input delay and predictor feedback on the 7-DOF arm (Chapter 3).

``armlab delay run`` simulates one case and writes its figures, ``run.json`` and the
logs; ``armlab delay study`` runs the uncompensated sweep, the predictor scenarios,
the robustness cases and the numerical studies in one table. A diverged run is a
result (exit 0): it is stopped as soon as divergence is certain and still writes its
figures and JSON.
"""

from __future__ import annotations

import argparse
import math

from armlab.commands.options import (
    add_html_option,
    add_json_flag,
    add_model_options,
    add_out_option,
    check_html,
    emit,
    model_options_from,
    nonnegative_int,
    positive_float,
    replay_record,
)

PREDICTOR_CHOICES = ("none", "rollout", "integral")  # DelayConfig's; checked by a test
DESIGN_CHOICES = ("seed", "robust", "impedance")
CORRECTION_CHOICES = ("seed", "none", "observer", "integral")
ADAPTIVE_CHOICES = ("none", "balsi", "exact")


def _float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def _hold(text: str):
    """``auto`` (None) or a time >= 0 s."""
    if text == "auto":
        return None
    value = _float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be auto or a time >= 0 s, got {text!r}")
    return value


def _pair_of(names: str):
    """A parser of two comma-separated finite numbers, named ``names`` in its error."""
    def parse(text: str) -> tuple:
        parts = text.split(",")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"must be {names}, got {text!r}")
        return tuple(_float(x) for x in parts)
    parse.__name__ = names
    return parse


_pair = _pair_of("VISCOUS,COULOMB")


def _rotor(text: str):
    """``auto``, one number or one per joint (checked, by name, in the plant part)."""
    if text == "auto":
        return text
    values = tuple(_float(x) for x in text.split(","))
    return values[0] if len(values) == 1 else values


def _on_off(text: str) -> bool:
    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"must be on or off, got {text!r}")
    return text == "on"


def _add_design_options(p) -> None:
    g = p.add_argument_group(
        "design (every switch left unset takes the design's value)")
    g.add_argument("--design", default="seed", choices=DESIGN_CHOICES,
                   help="seed: everything through the delay (default); robust: local gravity "
                        "compensation + the robot's momentum observer + local damping, "
                        "observer-corrected roll-out; impedance: the path sent one delay "
                        "ahead to a local joint impedance")
    g.add_argument("--robot-model-error", type=_float, default=0.0, metavar="F",
                   help="relative link-mass error of the robot-side model (its gravity "
                        "compensation and observer), independent of --model-error")
    g.add_argument("--local-gravity", type=_on_off, default=None, metavar="on|off",
                   help="robot-side gravity compensation from the robot's model")
    g.add_argument("--local-damping", type=_float, default=None, metavar="RATE",
                   help="robot-side joint damping, 1/s on the inertia each joint feels")
    g.add_argument("--local-reference", default=None, choices=("auto", "on", "off"),
                   help="the predicted state sent with the torque and the local loop "
                        "holding the arm on it, stiffness b c / 4 (critically damped with "
                        "the local damping); robust design: auto (on, except on Baxter's "
                        "pick-and-place path and with --adaptive)")
    g.add_argument("--local-observer", type=_float, default=None, metavar="K_I",
                   help="gain of the robot's momentum observer, 1/s (0: off)")
    g.add_argument("--correction", default=None, choices=CORRECTION_CHOICES,
                   help="prediction correction: seed (the seed's predictor), none (roll-out "
                        "of the local loop), observer (extended-state observer), integral "
                        "(integral action on the prediction error)")
    g.add_argument("--observer-rate", type=_float, default=None, metavar="W",
                   help="remote observer's state poles, 1/s")
    g.add_argument("--disturbance-rate", type=_float, default=None, metavar="W",
                   help="remote observer's disturbance pole, 1/s")
    g.add_argument("--impedance-rate", type=_float, default=None, metavar="W",
                   help="the impedance baseline's joint rate, 1/s")
    g.add_argument("--adaptive", nargs="?", const="balsi", default="none",
                   choices=ADAPTIVE_CHOICES,
                   help="the remote model (predictor and kappa) from BaLSI's estimate, "
                        "updated at its events; 'exact': the base-parameter "
                        "model at the plant's true values (default none)")
    g.add_argument("--adaptive-period", type=_float, default=0.25, metavar="T",
                   help="T of the identifier's trigger (4.8), s (default 0.25)")
    r = p.add_argument_group("realistic plant (unknown to the controller; off by default)")
    r.add_argument("--friction", type=_pair, default=(0.0, 0.0), metavar="VISCOUS,COULOMB",
                   help="joint friction on every joint, N m s/rad and N m (smooth Coulomb)")
    r.add_argument("--saturate", action="store_true",
                   help="clamp actuator torques at the URDF's effort limits")
    r.add_argument("--quantize", type=_float, default=0.0, metavar="RAD",
                   help="encoder resolution, rad")
    r.add_argument("--rotor-inertia", type=_rotor, default=None, metavar="auto|J|J1,...,Jn",
                   help="the actuators' reflected rotor inertia, kg m^2 (one value, one per "
                        "joint, or auto: effort limit / 500 rad/s^2; default 0, the "
                        "URDF-only plant)")
    r.add_argument("--output-delay", type=_float, default=0.0, metavar="D_O",
                   help="sensor delay, s (a multiple of the period): the predictor spans "
                        "D_O + the assumed delay")


def _add_network_options(p) -> None:
    g = p.add_argument_group(
        "network (packets between the sides, both directions alike; off unless a flag "
        "is given): --delay is then the robot's playout delay, --output-delay the "
        "remote's")
    g.add_argument("--network-latency", type=_float, default=None, metavar="S",
                   help="the network's base one-way delay, s (default 0)")
    g.add_argument("--jitter", default=None, choices=("none", "uniform", "gamma"),
                   help="jitter on top of the latency: uniform on [0, W] or gamma with "
                        "mean W (default none)")
    g.add_argument("--jitter-width", type=_float, default=None, metavar="W",
                   help="the jitter's width (uniform) or mean (gamma), s")
    g.add_argument("--loss", type=_float, default=None, metavar="P",
                   help="Bernoulli packet loss probability, in [0, 1)")
    g.add_argument("--burst", type=_pair_of("P_GB,P_BG"), default=None, metavar="P_GB,P_BG",
                   help="Gilbert-Elliott bursts: per-packet probabilities of entering "
                        "and leaving the lossy state")
    g.add_argument("--no-reorder", action="store_true", default=None,
                   help="packets never overtake each other (default: they may)")
    g.add_argument("--clock-offset", type=_float, default=None, metavar="S",
                   help="the robot clock's offset from the remote's, s (unknown to the "
                        "remote, estimated from timestamped echoes)")
    g.add_argument("--known-clock", action="store_true", default=None,
                   help="the remote knows the clock offset (no estimation)")
    g.add_argument("--plan", type=nonnegative_int, default=None, metavar="K",
                   help="slots each command packet covers (default 1)")
    g.add_argument("--underrun", default=None, choices=("hold", "ramp"),
                   help="when the playout buffer runs dry: hold the last command "
                        "(default) or ramp it down")
    g.add_argument("--robot-tick", type=_float, default=None, metavar="S",
                   help="the robot clock's tick, s (default 0.001: a 1 kHz loop)")
    g.add_argument("--network-seed", type=nonnegative_int, default=None, metavar="N",
                   help="seed of the network's packets (default 0)")


def _add_sensing_options(p) -> None:
    g = p.add_argument_group(
        "robot-side sensing (off unless a flag is given: the robot side then reads "
        "sampled, quantized encoders, never the plant's state)")
    g.add_argument("--robot-rate", type=_float, default=None, metavar="HZ",
                   help="the robot-side loop's rate, Hz (default 1000)")
    g.add_argument("--encoder-resolution", type=_float, default=None, metavar="RAD",
                   help="the joint encoders' resolution, rad (default 2 pi / 2^14 = "
                        "3.8e-4, a 14-bit encoder: Baxter's)")
    g.add_argument("--encoder-noise", type=_float, default=None, metavar="RAD",
                   help="std of the encoders' reading noise, rad (default 0)")


#: ``delay run`` sensing flags and the field of the robot side's sensing part each sets.
SENSING_FLAGS = {"robot_rate": "rate", "encoder_resolution": "resolution",
                 "encoder_noise": "noise"}


def _sensing_changes(args) -> dict | None:
    given = {SENSING_FLAGS[k]: getattr(args, k) for k in SENSING_FLAGS
             if getattr(args, k) is not None}
    if given and args.seed is not None:
        given["seed"] = args.seed
    return given or None


#: ``delay run`` network flags and the field of the network part each sets (link
#: fields set both directions).
NETWORK_FLAGS = {"network_latency": "latency", "jitter": "jitter",
                 "jitter_width": "jitter_s", "loss": "loss", "no_reorder": "reorder",
                 "clock_offset": "clock_offset", "known_clock": "estimate", "plan": "plan",
                 "underrun": "underrun", "robot_tick": "tick", "network_seed": "seed"}
LINK_FIELDS = ("latency", "jitter", "jitter_s", "loss", "reorder")


def _network_changes(args) -> dict | None:
    """The network part's fields from the flags given (None: no network flag)."""
    given = {NETWORK_FLAGS[k]: getattr(args, k) for k in NETWORK_FLAGS
             if getattr(args, k) is not None}
    if args.burst is not None:
        given["burst_enter"], given["burst_leave"] = args.burst
    if not given:
        return None
    if "reorder" in given:
        given["reorder"] = False
    if "estimate" in given:
        given["estimate"] = False
    link = {k: given.pop(k) for k in list(given)
            if k in LINK_FIELDS or k.startswith("burst_")}
    return {**given, "up": dict(link), "down": dict(link)}


def _add_case_options(p) -> None:
    p.add_argument("--predictor", default="rollout", choices=PREDICTOR_CHOICES,
                   help="predictor scheme (default rollout)")
    p.add_argument("--duration", type=positive_float, default=None, metavar="S",
                   help="simulated seconds (default: the path's length with its start "
                        "hold: 6 on Baxter's path, hold + 6 on the generic path)")
    p.add_argument("--start-hold", type=_hold, default=None, metavar="auto|0|SECONDS",
                   help="the path holds its start pose this long before it moves, s "
                        "(default auto: the assumed delay on the generic path of any arm "
                        "but Baxter's right, so the motion begins when the first command "
                        "can act; 0 on Baxter's pick-and-place path and with --adaptive)")
    p.add_argument("--model-error", type=_float, default=0.0, metavar="F",
                   help="relative error of the controller's/predictor's link masses, e.g. "
                        "0.1 for +10 %% (must be > -1)")
    p.add_argument("--payload", type=_float, default=0.0, metavar="KG",
                   help="unmodelled payload on the plant's gripper, kg")
    p.add_argument("--assumed-delay", type=_float, default=None, metavar="D2",
                   help="the delay the predictor assumes (default: the true delay)")
    p.add_argument("--noise", type=_float, default=0.0, metavar="SIGMA",
                   help="std of joint-angle measurement noise, rad (velocity: differenced)")
    p.add_argument("--seed", type=nonnegative_int, default=0, help="noise seed (default 0)")
    p.add_argument("--alpha", type=_float, default=None, help="alpha of (3.4), 1/s (default 5)")
    p.add_argument("--beta", type=_float, default=None, help="beta of (3.72), 1/s (default 5)")
    p.add_argument("--method", default=None,
                   help="predictor integration: heun2 (roll-out default), heun, midpoint, rk4 "
                        "(integral default), euler, symplectic_euler")
    p.add_argument("--substeps", type=nonnegative_int, default=None,
                   help="predictor steps per control period (default 1)")
    p.add_argument("--resync", type=nonnegative_int, default=0, metavar="K",
                   help="integral predictor: re-anchor its window on a roll-out from the "
                        "measured state every K steps (default 0: (3.8) as printed)")
    p.add_argument("--initial-input", default="hold", choices=("hold", "zero"),
                   help="what the delay line holds for t < D (default: holding torque)")
    p.add_argument("--predictor-backend", default="compiled", choices=("compiled", "python"),
                   help="compiled kernels (default) or the NumPy/Pinocchio reference")
    add_model_options(p, arms=("right", "left"),
                      damping_help="the URDF's joint damping in the plant, unknown to the "
                                   "controller")
    _add_design_options(p)
    _add_network_options(p)
    _add_sensing_options(p)


def register(sub) -> None:
    p = sub.add_parser("delay", help="input delay and predictor feedback (seed Chapter 3)")
    dsub = p.add_subparsers(dest="delay_command", metavar="SUBCOMMAND", parser_class=type(p))
    dsub.required = True
    r = dsub.add_parser("run", help="one delayed closed loop: status, errors, torques, figures")
    r.add_argument("--delay", type=_float, default=None, metavar="D",
                   help="input delay, s (a multiple of the 0.01 s control period); "
                        "required unless --scenario gives it")
    r.add_argument("--scenario", default=None, metavar="FILE",
                   help="a scenario file (YAML or JSON: the loop's parts, as every run "
                        "writes beside its results); the flags given override it")
    _add_case_options(r)
    r.add_argument("--ok-bound", type=positive_float, default=0.1, metavar="RAD",
                   help="tail max |e| over [D + 3 s, end] above which a run that completes "
                        "is 'poor', not 'ok' (default 0.1 rad: 10 cm at the arm's reach)")
    r.add_argument("--backend", default="diagram", choices=("auto", "diagram", "kernel"),
                   help="how the loop is simulated: diagram (default: the Drake diagram, "
                        "the reference), kernel (the compiled loop, fixed sub-steps; 1.1-1.6x "
                        "faster, the remote predictor's roll-out being the floor; refuses a "
                        "network, adaptation, the impedance design or robot-side sensing), "
                        "auto (the kernel where it covers the run, "
                        "else the diagram); the JSON's 'backend' says which ran and why")
    add_out_option(r)
    add_html_option(r)
    add_json_flag(r)
    r.set_defaults(run=run_one)
    # every setting of the loop defaults to "not given": its value comes from the
    # scenario, else from the design's preset or the part's default (one place)
    r.set_defaults(**dict.fromkeys(list(FLAG_TO_FLAT) + list(MODEL_FLAGS)
                                   + list(NETWORK_FLAGS) + list(SENSING_FLAGS)
                                   + ["burst"], None))
    s = dsub.add_parser("study", help="uncompensated sweep, predictor scenarios, robustness")
    s.add_argument("--parts", default="all",
                   help="comma-separated: margin,sweep,scenarios,robustness,prediction,"
                        "equivalence,integration (default all)")
    add_out_option(s)
    add_json_flag(s)
    s.set_defaults(run=run_study)
    from armlab.commands.delay_robust import register_robust

    register_robust(dsub)


#: Each ``delay run`` flag's destination and the flat name it sets
#: (:data:`armlab.diagrams.delay_presets.FLAT`).
FLAG_TO_FLAT = {
    "delay": "delay", "predictor": "predictor", "assumed_delay": "assumed_delay",
    "alpha": "alpha", "beta": "beta", "model_error": "model_error", "payload": "payload_kg",
    "noise": "noise", "seed": "seed", "initial_input": "initial_input", "arm": "arm",
    "method": "predictor_method", "substeps": "predictor_substeps",
    "resync": "predictor_resync", "predictor_backend": "predictor_backend",
    "design": "design", "robot_model_error": "robot_model_error", "friction": "friction",
    "damping": "plant_damping", "saturate": "saturate", "quantize": "quantize",
    "output_delay": "output_delay", "rotor_inertia": "rotor_inertia",
    "local_gravity": "local_gravity",
    "local_damping": "local_damping", "local_observer": "local_observer",
    "local_reference": "local_reference", "start_hold": "start_hold",
    "correction": "correction", "observer_rate": "observer_rate",
    "disturbance_rate": "disturbance_rate", "impedance_rate": "impedance_rate",
    "adaptive": "adaptive", "adaptive_period": "adaptive_period",
}
#: The flags of the arm's model (:func:`armlab.commands.options.model_options_from`).
MODEL_FLAGS = ("hand", "no_spring", "gravity", "urdf", "base", "tip")


def _given_options(args):
    """The arm model of the flags, or None when none of them was given."""
    if all(getattr(args, k) in (None, False) for k in MODEL_FLAGS):
        return None
    ns = argparse.Namespace(**vars(args))
    for k in ("hand", "no_spring"):
        setattr(ns, k, bool(getattr(ns, k)))
    ns.damping = False  # --damping is the plant's (the controller never models it)
    return model_options_from(ns)


def case_from_args(args):
    """The DelayConfig of ``armlab delay run``'s flags and ``--scenario`` (every check
    runs here): the file's parts, then each flag given in its place."""
    from armlab.diagrams.delay_config import DelayConfig
    from armlab.diagrams.delay_scenario import (
        read_scenario,
        scenario_config,
        with_overrides,
    )
    from armlab.errors import ArmlabInputError

    flat = {FLAG_TO_FLAT[k]: getattr(args, k) for k in FLAG_TO_FLAT
            if getattr(args, k) is not None}
    options = _given_options(args)
    network = _network_changes(args)
    sensing = _sensing_changes(args)
    if args.scenario is not None:
        data = with_overrides(read_scenario(args.scenario), flat, options)
        if sensing is not None:
            robot = data.setdefault("robot", {})
            robot["sensing"] = {**(robot.get("sensing") or {}), **sensing}
        if network is not None:
            timing = data.setdefault("timing", {})
            held = timing.get("network") or {}
            for side in ("up", "down"):
                network[side] = {**(held.get(side) or {}), **network[side]}
            timing["network"] = {**held, **network}
        return scenario_config(data, args.scenario)
    if "delay" not in flat:
        raise ArmlabInputError("--delay is required (or a --scenario file that gives "
                               "timing.delay)")
    if options is None:
        options = model_options_from(argparse.Namespace(
            hand=False, no_spring=False, gravity=None, urdf=None, base=None, tip=None,
            damping=False))
    cfg = DelayConfig.of(**flat, options=options)
    if network is not None or sensing is not None:
        from armlab.diagrams.delay_scenario import config_from_dict, config_to_dict

        data = config_to_dict(cfg)
        if network is not None:
            data["timing"]["network"] = network
        if sensing is not None:
            data["robot"]["sensing"] = sensing
        cfg = config_from_dict(data)
    return cfg


def run_one(args) -> int:
    from armlab.experiments.delay_run import DelayRunConfig, run_delay

    config = DelayRunConfig(case_from_args(args), args.duration, ok_bound=args.ok_bound,
                            backend=args.backend)
    html = check_html(args)
    r = run_delay(config)
    r.write(args.out)
    result = r.to_json()
    if html is not None:
        result["replay"] = replay_record(r.write_replay(html))
    result["out"] = str(args.out)
    emit(args, result, _run_text(result))
    return 0


def _fmt(x, spec=".3e"):
    return "n/a" if x is None else format(x, spec)


def _window(w) -> str:
    return "[n/a]" if w is None else f"[{w[0]:.2f}, {w[1]:.2f}] s"


def _run_text(r: dict) -> str:
    tail = "[D + 3 s, end]" if not r["start_hold_s"] else "[hold + D + 3 s, end]"
    lines = [f"D = {r['delay_s']:g} s, design {r['design']}, predictor {r['predictor']}: "
             f"{r['status']}"
             + (f" at t = {r['diverged_at_s']:.3f} s ({r['divergence_reason']}; "
                f"{r['stop_reason']['kind']})" if r["status"] == "diverged" else "")
             + (f" ({r['status_reason']})" if r["status"] == "poor" else ""),
             f"  max |e| over {tail} = {_fmt(r['max_abs_error_rad'])} rad, "
             f"rms {_fmt(r['rms_error_rad'])} rad" if r["error_window_reached"] else
             f"  the error window {tail} was never reached",
             f"  max |e| over [D, end] = {_fmt(r['max_abs_error_since_arrival_rad'])} rad; "
             f"last above {r['settling_threshold_rad']:g} rad at "
             f"{_fmt(r['settling_time_s'], '.2f')} s",
             f"  start hold {r['start_hold_s']:g} s; max |e| after the hold "
             f"{_window(r['after_hold_window_s'])} = "
             f"{_fmt(r['max_abs_error_after_hold_rad'])} rad",
             "  peak torque (N m): " + ", ".join(f"{x:.1f}" for x in r["peak_torque_Nm"] or []),
             f"  wall {r['wall_s']:.2f} s; files under {r['out']}"]
    return "\n".join(lines)


def run_study(args) -> int:
    from armlab.experiments.delay_study import PARTS, DelayStudyConfig, run_delay_study

    parts = PARTS if args.parts == "all" else tuple(p.strip() for p in args.parts.split(","))
    r = run_delay_study(DelayStudyConfig(parts))
    r.write(args.out)
    res = r.to_json()
    res["files_under"] = str(args.out)
    emit(args, res, _study_text(res))
    return 0


def _table(rows, label_key="scenario") -> list[str]:
    lines = [f"  {'case':<44} {'status':<9} {'diverged':>8} {'max|e| late':>11} "
             f"{'max|e| D..':>10} {'rms late':>9} {'peak tau S0..W2 (N m)':<44} {'wall':>6}"]
    for r in rows:
        label = r.get(label_key) or f"D = {r['delay_s']:g} s, {r['predictor']}"
        peak = ",".join(f"{x:.0f}" for x in (r["peak_torque_Nm"] or []))
        lines.append(f"  {label:<44} {r['status']:<9} "
                     f"{_fmt(r['diverged_at_s'], '.2f'):>8} {_fmt(r['max_abs_error_rad']):>11} "
                     f"{_fmt(r.get('max_abs_error_since_arrival_rad'), '.2e'):>10} "
                     f"{_fmt(r['rms_error_rad'], '.2e'):>9} {peak:<44} "
                     f"{r['wall_s']:>6.2f}")
    return lines


def _study_text(res: dict) -> str:
    from armlab.experiments.delay_study import SEED_FINDINGS

    m = res["delay_margin"]
    lines = [f"delay margin of kappa (alpha = {m['alpha']:g}, beta = {m['beta']:g} 1/s, "
             f"Ts = {m['ts_s']:g} s), linearized over the path:",
             f"  continuous-time {m['continuous_margin_s']:.4f} s; sampled (ZOH) stable up to "
             f"{m['sampled_margin_s']:.2f} s, first unstable {m['first_unstable_delay_s']:.2f} s"]
    if "uncompensated" in res:
        lines += ["uncompensated kappa (" + SEED_FINDINGS["uncompensated"] + "):",
                  f"  simulated: largest stable {res['uncompensated_largest_stable_s']} s, "
                  f"smallest unstable {res['uncompensated_smallest_unstable_s']} s"]
        lines += _table(res["uncompensated"])
    if "scenarios" in res:
        lines += ["scenarios (" + SEED_FINDINGS["predictor"] + "):"] + _table(res["scenarios"])
        for p, t in res["target_D1"].items():
            lines.append(f"  target D = 1 s, {p}: max|e| over [4, 6] s "
                         f"{_fmt(t['max_abs_error_rad'])} vs delay-free "
                         f"{_fmt(t['delay_free_same_window_rad'])} rad over the same window "
                         f"(ratio {t['ratio']:.2f}, target <= 2); whole runs "
                         f"{_fmt(t['max_abs_error_since_arrival_rad'])} vs "
                         f"{_fmt(t['delay_free_since_arrival_rad'])} rad")
    if "robustness" in res:
        lines += ["robustness:"] + _table(res["robustness"])
    if "prediction_error_study" in res:
        lines.append("prediction error along the D = 1 s loop (P(t_k) vs X(t_k + D)):")
        for r in res["prediction_error_study"]:
            lines.append(f"  {r['predictor']:<8} {r['method']:<16} x{r['substeps']}: "
                         f"q {r['max_error_q_rad']:.2e} rad, qd {r['max_error_v_rad_s']:.2e} "
                         f"rad/s, {r['step_ms']:.2f} ms/step")
    if "equivalence" in res:
        lines.append("delayed loop (t >= D, perfect model) vs delay-free loop from X(D):")
        for r in res["equivalence"]:
            lines.append(f"  rollout {r['method']} x{r['substeps']}: gap q {r['gap_q_rad']:.2e} "
                         f"rad (prediction error q {r['prediction_error']['q_rad']:.2e} rad)")
    if "plant_integration" in res:
        lines.append("plant integration (deviation from the RK5 1e-12 reference):")
        for key, rows in res["plant_integration"].items():
            for r in rows:
                lines.append(f"  {key:<22} {r['integrator']:<24} acc {r['accuracy']} "
                             f"h {r['max_step_s']}: {r['max_state_deviation_from_reference_rad']:.2e}"
                             f" rad, {r['wall_s']:.2f} s")
    lines.append(f"files under {res['files_under']}")
    return "\n".join(lines)
