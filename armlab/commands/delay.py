"""``armlab delay``: input delay and predictor feedback on the 7-DOF arm (Chapter 3).

``armlab delay run`` simulates one case and writes its figures, ``run.json`` and the
logs; ``armlab delay study`` runs the uncompensated sweep, the predictor scenarios,
the robustness cases and the numerical studies in one table. A diverged run is a
result (exit 0): it is stopped as soon as divergence is certain and still writes its
figures and JSON.
"""

from __future__ import annotations

import argparse

from armlab.commands.options import (
    add_html_option,
    add_json_flag,
    add_model_options,
    add_out_option,
    check_html,
    emit,
    model_options_from,
    nonnegative_int,
    finite_float,
    positive_float,
    replay_record,
)



def _hold(text: str):
    """``auto`` (None) or a time >= 0 s."""
    if text == "auto":
        return None
    value = finite_float(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be auto or a time >= 0 s, got {text!r}")
    return value


def _pair_of(names: str):
    """A parser of two comma-separated finite numbers, named ``names`` in its error."""
    def parse(text: str) -> tuple:
        parts = text.split(",")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(f"must be {names}, got {text!r}")
        return tuple(finite_float(x) for x in parts)
    parse.__name__ = names
    return parse


_pair = _pair_of("VISCOUS,COULOMB")


def _rotor(text: str):
    """``auto``, one number or one per joint (checked, by name, in the plant part)."""
    if text == "auto":
        return text
    values = tuple(finite_float(x) for x in text.split(","))
    return values[0] if len(values) == 1 else values


def _on_off(text: str) -> bool:
    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"must be on or off, got {text!r}")
    return text == "on"


#: How a flag reads each kind of setting (:class:`~armlab.diagrams.delay_settings.Setting`).
KIND_TYPES = {"float": finite_float, "count": nonnegative_int, "on_off": _on_off,
              "pair": _pair, "rotor": _rotor, "hold": _hold, "choice": None}
#: A pair's two numbers by setting (its error names them).
PAIR_TYPES = {"friction": _pair, "burst": _pair_of("P_GB,P_BG")}


def _add_setting_flags(p) -> None:
    """One flag per setting that has one, from its row of the settings table: its type,
    choices, placeholder, help and group; every default is "not given" (the value then
    comes from the scenario, else the design's preset or the part's default)."""
    from armlab.diagrams.delay_settings import GROUPS, PART_SETTINGS, SETTINGS

    groups = {key: p.add_argument_group(title) for key, title in GROUPS.items()}
    for s in SETTINGS + PART_SETTINGS:
        if s.option is None:
            continue
        where = groups[s.group] if s.group else p
        if s.kind in ("switch", "off"):
            where.add_argument(s.option, dest=s.name, action="store_true", default=None,
                               help=s.help)
            continue
        extra = {"nargs": "?", "const": "balsi"} if s.name == "adaptive" else {}
        kind = PAIR_TYPES[s.name] if s.kind == "pair" else KIND_TYPES[s.kind]
        where.add_argument(s.option, dest=s.name, type=kind, default=None,
                           choices=s.choices or None, metavar=s.metavar, help=s.help,
                           **extra)


def _part_changes(args) -> list:
    """(path, value) of every part setting given (:data:`PART_SETTINGS`): each of its
    places takes the value, a pair one number each, an ``off`` flag False; with any
    sensing flag the encoders' noise follows ``--seed``."""
    from armlab.diagrams.delay_settings import PART_SETTINGS

    out = []
    for s in PART_SETTINGS:
        value = getattr(args, s.name)
        if value is None:
            continue
        paths = s.path if isinstance(s.path, tuple) else (s.path,)
        if s.kind == "pair":
            half = len(paths) // 2
            out += [(path, value[k // half]) for k, path in enumerate(paths)]
        else:
            out += [(path, False if s.kind == "off" else value) for path in paths]
    if args.seed is not None and any(p.startswith("robot.sensing.") for p, _ in out):
        out.append(("robot.sensing.seed", args.seed))
    return out


def _add_case_options(p) -> None:
    p.add_argument("--duration", type=positive_float, default=None, metavar="S",
                   help="simulated seconds (default: the path's length with its start "
                        "hold: 6 on Baxter's path, hold + 6 on the generic path)")
    _add_setting_flags(p)
    add_model_options(p, arms=("right", "left"),
                      damping_help="the URDF's joint damping in the plant, unknown to the "
                                   "controller")


def register(sub) -> None:
    p = sub.add_parser("delay", help="input delay and predictor feedback (seed Chapter 3)")
    dsub = p.add_subparsers(dest="delay_command", metavar="SUBCOMMAND", parser_class=type(p))
    dsub.required = True
    r = dsub.add_parser("run", help="one delayed closed loop: status, errors, torques, figures")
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
    # the model, network and sensing flags too default to "not given"
    r.set_defaults(**dict.fromkeys(list(MODEL_FLAGS) + ["arm", "damping"], None))
    s = dsub.add_parser("study", help="uncompensated sweep, predictor scenarios, robustness")
    s.add_argument("--parts", default="all",
                   help="comma-separated: margin,sweep,scenarios,robustness,prediction,"
                        "equivalence,integration (default all)")
    add_out_option(s)
    add_json_flag(s)
    s.set_defaults(run=run_study)
    from armlab.commands.delay_robust import register_robust

    register_robust(dsub)


#: The shared model flags that set a setting of the loop (flag destination -> name).
MODEL_SETTINGS = {"arm": "arm", "damping": "plant_damping"}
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
        config_from_dict,
        config_to_dict,
        read_scenario,
        scenario_config,
        set_path,
        with_overrides,
    )
    from armlab.diagrams.delay_settings import SETTINGS
    from armlab.errors import ArmlabInputError

    names = [x.name for x in SETTINGS if x.option is not None]
    flat = {k: getattr(args, k) for k in names if getattr(args, k) is not None}
    flat.update({name: getattr(args, k) for k, name in MODEL_SETTINGS.items()
                 if getattr(args, k) not in (None, False)})
    options = _given_options(args)
    changes = _part_changes(args)
    if args.scenario is not None:
        data = with_overrides(read_scenario(args.scenario), flat, options)
        for path, value in changes:
            set_path(data, path, value)
        return scenario_config(data, args.scenario)
    if "delay" not in flat:
        raise ArmlabInputError("--delay is required (or a --scenario file that gives "
                               "timing.delay)")
    if options is None:
        options = model_options_from(argparse.Namespace(
            hand=False, no_spring=False, gravity=None, urdf=None, base=None, tip=None,
            damping=False))
    cfg = DelayConfig.of(**flat, options=options)
    if changes:
        data = config_to_dict(cfg)
        for path, value in changes:
            set_path(data, path, value)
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
