"""The designs of the delayed loop as preset parts, and the flat spelling of a config.

A design is a preset of the robot side and the remote side
(:data:`DESIGN_PARTS`); the flat spelling (:data:`FLAT`: one name per setting, the
flags of ``armlab delay run`` and the sweep parameters) maps each name to the part
and field it sets. :func:`parts_from_flat` builds the parts of a flat dict (the
design's preset, then every given value; a switch left None keeps the preset's),
:func:`flat_view` gives the flat dict of a config back.
"""

from __future__ import annotations

from armlab.diagrams.delay_parts import (
    DESIGNS,
    Adaptation,
    Correction,
    ImpedanceRemote,
    PredictorRemote,
    Rollout,
    Sensor,
    Start,
    Timing,
    _choice,
)
from armlab.diagrams.delay_robot_side import RobotSide
from armlab.diagrams.delay_settings import FLAT
from armlab.errors import ArmlabInputError
from armlab.validation import finite_float
from armlab.models.options import ModelOptions
from armlab.models.realistic_plant import PlantConfig

#: The seed's design: everything through the delay, the seed's predictor.
SEED = dict(local_gravity=False, local_damping=0.0, local_observer=0.0, correction="seed",
            predictor_substeps=1, local_reference="off",
            alpha=5.0, beta=5.0, initial_record="line")
#: The recommended design (the box study, README): local gravity compensation from
#: the robot's model; the robot's momentum observer at K_I = 200 1/s subtracting what
#: that model does not explain (payload, its own gravity error, friction); per-joint
#: local damping at 20 1/s on the inertia each joint feels; remotely the roll-out of
#: that local loop corrected by the extended-state observer (state poles 15 1/s, a slow
#: disturbance pole 0.3 1/s: with the robot's observer in place the remote one mostly
#: filters the noise, and a fast disturbance channel costs robustness to D^), kappa
#: rates 3 1/s, 4 heun2 sub-steps a period (the damped wrist modes, up to 63 1/s, need
#: them for the exact-model error to stay at the delay-free one).
ROBUST = dict(local_gravity=True, local_damping=20.0, local_observer=200.0,
              correction="observer", alpha=3.0, beta=3.0, observer_rate=15.0,
              disturbance_rate=0.3, disturbance_order=1, predictor_substeps=4,
              initial_record="line", local_reference="auto")
#: The baseline: a joint impedance at rate 20 1/s (damping ratio 1), path feed-forward.
IMPEDANCE = dict(local_gravity=True, local_damping=0.0, local_observer=0.0,
                 correction="none", impedance_rate=20.0, initial_record="line",
                 local_reference="off")
PRESETS = {"seed": SEED, "robust": ROBUST, "impedance": IMPEDANCE}
#: Values of the switches no preset sets.
COMMON = dict(observer_rate=15.0, disturbance_rate=2.0, disturbance_order=1,
              integral_gain=0.5, impedance_rate=20.0, alpha=5.0, beta=5.0)
#: The switches a design's preset fills (values left None); the ``switches`` record.
SWITCHES = ("local_gravity", "local_damping", "local_observer", "correction", "alpha",
            "beta", "observer_rate", "disturbance_rate", "disturbance_order",
            "integral_gain", "impedance_rate", "initial_record", "local_reference")


def _filled(flat: dict) -> dict:
    unknown = sorted(set(flat) - set(FLAT))
    if unknown:
        raise ArmlabInputError(f"unknown delay-loop setting {unknown[0]!r}")
    design = flat.get("design") or "seed"
    _choice("design", design, DESIGNS)
    v = {k: default for k, (default, _) in FLAT.items()}
    v.update({k: x for k, x in flat.items() if x is not None})
    preset = dict(COMMON, **PRESETS[design])
    v.update({k: x for k, x in preset.items() if flat.get(k) is None})
    v["design"] = design
    return v


def _plant(v: dict) -> PlantConfig:
    fr = v["friction"]
    if not isinstance(fr, (tuple, list)) or len(fr) != 2:
        raise ArmlabInputError(f"friction must be (viscous, Coulomb), got {fr!r}")
    finite_float("viscous friction", fr[0], 0.0, unit="N m s/rad")
    finite_float("Coulomb friction", fr[1], 0.0, unit="N m")
    finite_float("payload", v["payload_kg"], 0.0, unit="kg")
    finite_float("plant time step", v["plant_time_step"], 0.0, unit="s")
    return PlantConfig(viscous=fr[0], coulomb=fr[1], damping=bool(v["plant_damping"]),
                       saturate=bool(v["saturate"]), payload_kg=v["payload_kg"],
                       time_step=v["plant_time_step"], rotor_inertia=v["rotor_inertia"])


def _remote(v: dict):
    rollout = Rollout(v["predictor"], v["predictor_method"], v["predictor_substeps"],
                      v["predictor_resync"], v["predictor_backend"])
    correction = Correction(v["correction"], v["observer_rate"], v["disturbance_rate"],
                            v["disturbance_order"], v["integral_gain"])
    if v["design"] == "impedance":
        return ImpedanceRemote(rate=v["impedance_rate"], model_error=v["model_error"])
    return PredictorRemote(v["model_error"], v["alpha"], v["beta"], rollout, correction,
                           v["initial_record"])


def parts_from_flat(flat: dict) -> dict:
    """The :class:`~armlab.diagrams.delay_config.DelayConfig` fields of a flat dict."""
    v = _filled(flat)
    finite_float("model error", v["model_error"], -1.0, lo_open=True)
    finite_float("robot model error", v["robot_model_error"], -1.0, lo_open=True)
    timing = Timing(v["delay"], v["period"], v["assumed_delay"], v["output_delay"],
                    v["preview"], start_hold=v["start_hold"])
    sensor = Sensor(v["noise"], v["quantize"], v["seed"])
    robot = RobotSide(v["robot_model_error"], v["local_gravity"], v["local_damping"],
                      v["local_observer"], v["local_reference"],
                      rotor_inertia=v["model_rotor_inertia"])
    adaptive = None
    _choice("adaptation", v["adaptive"], ("none", "balsi", "exact"))
    finite_float("adaptive period", v["adaptive_period"], 0.0, lo_open=True, unit="s")
    if v["adaptive"] != "none":
        adaptive = Adaptation(v["adaptive"], v["adaptive_period"])
    return dict(timing=timing, plant=_plant(v), sensor=sensor, robot=robot,
                remote=_remote(v), adaptive=adaptive, start=Start(v["q0"], v["initial_input"]),
                arm=v["arm"], options=v["options"] or ModelOptions(), design=v["design"])


def _remote_flat(remote) -> dict:
    if remote.kind == "impedance":
        preset = dict(COMMON, **IMPEDANCE)
        return {"predictor": "none", "model_error": remote.model_error,
                "impedance_rate": remote.rate, "predictor_method": None,
                "predictor_substeps": None, "predictor_resync": 0,
                "predictor_backend": "compiled",
                **{k: preset[k] for k in ("alpha", "beta", "correction", "observer_rate",
                                          "disturbance_rate", "disturbance_order",
                                          "integral_gain", "initial_record")}}
    r, c = remote.rollout, remote.correction
    return {"predictor": r.scheme, "model_error": remote.model_error, "alpha": remote.alpha,
            "beta": remote.beta, "predictor_method": r.method, "predictor_substeps": r.substeps,
            "predictor_resync": r.resync, "predictor_backend": r.backend,
            "correction": c.kind, "observer_rate": c.observer_rate,
            "disturbance_rate": c.disturbance_rate, "disturbance_order": c.disturbance_order,
            "integral_gain": c.integral_gain, "impedance_rate": COMMON["impedance_rate"],
            "initial_record": remote.initial_record}


def flat_view(cfg) -> dict:
    """The flat dict of a :class:`~armlab.diagrams.delay_config.DelayConfig`."""
    t, p, s, rb, ad = cfg.timing, cfg.plant, cfg.sensor, cfg.robot, cfg.adaptive
    return {
        "delay": t.delay, "period": t.period, "assumed_delay": t.assumed_delay,
        "output_delay": t.output_delay, "preview": t.preview, "start_hold": t.start_hold,
        "friction": (p.viscous, p.coulomb), "plant_damping": p.damping,
        "saturate": p.saturate, "payload_kg": p.payload_kg, "plant_time_step": p.time_step,
        "rotor_inertia": p.rotor_inertia,
        "noise": s.noise, "quantize": s.quantize, "seed": s.seed,
        "robot_model_error": rb.model_error, "local_gravity": rb.gravity,
        "local_damping": rb.damping, "local_observer": rb.observer,
        "local_reference": rb.reference, "model_rotor_inertia": rb.rotor_inertia,
        **_remote_flat(cfg.remote),
        "adaptive": "none" if ad is None else ad.kind,
        "adaptive_period": 0.25 if ad is None else ad.period,
        "initial_input": cfg.start.input, "q0": cfg.start.q0,
        "arm": cfg.arm, "options": cfg.options, "design": cfg.design,
    }


#: The preset robot and remote parts of each design.
DESIGN_PARTS = {d: {k: parts_from_flat({"delay": 1.0, "design": d})[k]
                    for k in ("robot", "remote")} for d in DESIGNS}
