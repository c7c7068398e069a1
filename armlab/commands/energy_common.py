"""What the ``armlab energy`` subcommands share: the model and sampling flags, the
realistic plant's flags and their config, the ES settings, a progress bar and the
run-write-replay of an optimization."""

from __future__ import annotations

from armlab.commands.options import (
    add_model_options,
    check_html,
    float_list,
    model_options_from,
    positive_float,
    positive_int,
    replay_record,
)


def add_energy_options(p) -> None:
    add_model_options(p, arms=("right", "left"))
    p.add_argument("--no-hand", action="store_true",
                   help="leave the hand link's mass out (the default; overrides --hand)")
    p.add_argument("--N", type=positive_int, default=800, metavar="N",
                   help="samples k = 0..N-1 (default 800)")
    p.add_argument("--dt", type=positive_float, default=0.01, metavar="DT",
                   help="sample time, s (default 0.01)")


def add_plant_options(p) -> None:
    p.add_argument("--friction", type=float_list, default=None, metavar="VISCOUS,COULOMB",
                   help="plant friction on every joint: viscous N m s/rad, Coulomb N m "
                        "(default 0,0; with --on-plant)")
    p.add_argument("--payload", type=float, default=0.0, metavar="KG",
                   help="a payload at the gripper unknown to the model, kg (default 0)")
    p.add_argument("--noise", type=float, default=0.0, metavar="SIGMA",
                   help="noise on the measured joint velocities, rad/s (default 0)")
    p.add_argument("--no-plant-damping", action="store_true",
                   help="the plant without the URDF's joint damping (0.7 N m s/rad)")
    p.add_argument("--no-saturation", action="store_true",
                   help="the plant's actuators without effort limits")
    p.add_argument("--tracking-rate", type=positive_float, default=None, metavar="A",
                   help="poles of the tracking law at -A, 1/s (default 80)")


def plant_of(args):
    """(PlantConfig, TrackingConfig) of the plant options, checked (one line if bad)."""
    from armlab.diagrams.executed_motion import TrackingConfig
    from armlab.errors import ArmlabInputError
    from armlab.models.realistic_plant import PlantConfig

    friction = (0.0, 0.0) if args.friction is None else tuple(args.friction)
    if len(friction) != 2:
        raise ArmlabInputError(f"--friction takes VISCOUS,COULOMB (2 numbers), got "
                               f"{len(friction)}: {args.friction!r}")
    plant = PlantConfig(viscous=friction[0], coulomb=friction[1], payload_kg=args.payload,
                        noise=args.noise, damping=not args.no_plant_damping,
                        saturate=not args.no_saturation, seed=getattr(args, "seed", 0))
    tracking = TrackingConfig() if args.tracking_rate is None else \
        TrackingConfig(rate=args.tracking_rate)
    return plant, tracking


def setup_of(args):
    from armlab.experiments.energy_setup import EnergySetup

    options = model_options_from(args)
    if getattr(args, "no_hand", False):
        options = options.with_(hand=False)
    return EnergySetup(args.arm, options, args.N, args.dt)


def progress(total, desc):
    """A tqdm bar on stderr when it is a terminal (silent in batch runs and tests)."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, disable=None, leave=False)

    def update(k):
        bar.update(k - bar.n)

    return bar, update


def es_settings_of(args):
    from armlab.experiments.energy_optimize import ESSettings

    return ESSettings(args.es_scheme, args.es_amplitude, args.es_gain, args.es_sigma,
                      args.es_h, None if args.es_phases is None else tuple(args.es_phases),
                      args.es_max_iterations)


def optimized(args, run, config, label: str, total: int | None = None) -> dict:
    """Run an experiment with a progress bar (``total`` steps, None: open-ended), write
    it under --out (and the replay page of --html, where the command has one); its
    record."""
    html = check_html(args)
    bar, update = progress(total, label)
    r = run(config, update)
    bar.close()
    if args.out is not None:
        r.write(args.out)
    result = r.to_json()
    if html is not None:
        result["replay"] = replay_record(r.write_replay(html))
    return result
