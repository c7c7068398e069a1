"""The compiled delayed loop (:mod:`armlab.simulation.delay_kernel`) against the Drake
diagram, the reference.

Tolerances, and why:

* smooth plant (no friction): the diagram run at ``accuracy=1e-10`` (its error far
  below 1e-8 rad) is the reference; the kernel must agree to ``SMOOTH_ATOL`` = 1e-6 rad
  over the whole run, the target the compiled path was built for (its own error,
  RK4 at 1 ms, measured at ~4e-10 rad).
* stiff plant (friction): the reference is the diagram at 100x its default accuracy
  (1e-6 against 1e-4); the tolerance is the diagram's own integration error at its
  default accuracy (max |X_default - X_tight| over the run, measured per point): the
  kernel must be at least as close to the tight reference as the diagram's own
  default run is.
* the status (ok / poor / diverged) must be identical.

The diagram's own error is reported for every point: with the box's 1e-3 rad sensor
noise, RK5 at its default 1e-6 is up to ~1e-4 rad from RK5 at 1e-10, so the kernel is
held to a reference far tighter than the diagram's default runs.

A run that diverges (most of the seed design's box: it is fragile to model error)
is compared while its error is still that of a run that recovers, to at most 1e-6
rad or, where the blow-up has already amplified the diagram's own integration error
past that (its default run against its tight one over the same samples), to that: over the samples
before the reference's |q_des - q| first exceeds half the divergence bound (0.5 rad;
the largest error of a stable run is the ~0.25 rad the arm builds up before the first
torque arrives, :func:`armlab.simulation.delay.delay_watches`), with the same
tolerances; past that the instability amplifies any difference, round-off included.
Its stop times are reported (the kernel watches at period ends, the diagram at its
integrator's steps).
"""

from __future__ import annotations

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.simulation.delay_kernel import prepare, run_kernel, unsupported
from armlab.simulation.delay import ERROR_BOUND_RAD, simulate_delay
from armlab.scoring.delay import metrics
from armlab.errors import ArmlabInputError
from armlab.experiments.robust_delay import BOX_NOISE_RAD
from armlab.experiments.delay_run import DelayRunConfig, run_delay

SMOOTH_ATOL = 1e-6
COMPARE_BOUND_RAD = 0.5 * ERROR_BOUND_RAD
TIGHT_SMOOTH = 1e-10
DEFAULT_SMOOTH = 1e-6
TIGHT_STIFF = 1e-6
DEFAULT_STIFF = 1e-4


def box_point(i: int, design: str) -> dict:
    """The i-th seeded point of the robust box: E in [-0.2, 0.2], robot error in
    [-0.1, 0.1], D^/D in [0.9, 1.1] (whole periods), payload 0-1 kg, the box's
    measurement noise (1e-3 rad, seeded by the point), friction on every other point
    (the box's (0.5, 0.3) with saturation)."""
    rng = np.random.default_rng([2026, i])
    e, f = rng.uniform(-0.2, 0.2), rng.uniform(-0.1, 0.1)
    dh = round(rng.uniform(0.9, 1.1), 2)
    kw = dict(design=design, model_error=float(e), robot_model_error=float(f),
              assumed_delay=dh, payload_kg=float(rng.uniform(0.0, 1.0)),
              noise=BOX_NOISE_RAD, seed=i)
    if i % 2:
        kw.update(friction=(0.5, 0.3), saturate=True)
    return kw


def compare(kw: dict, duration: float, delay: float = 1.0) -> dict:
    """Kernel against diagram for one point: statuses and the state differences."""
    cfg = DelayConfig.of(delay, **kw)
    stiff = "friction" in kw
    krun, kbuilt = run_kernel(cfg, duration)
    out = {"kernel": metrics(krun, kbuilt)["status"], "stiff": stiff}
    built = make_delay_diagram(cfg)
    tight = simulate_delay(built, duration, accuracy=TIGHT_STIFF if stiff else TIGHT_SMOOTH)
    out["diagram"] = metrics(tight, built)["status"]
    n = krun.q_des.shape[1]
    k = _tracking_samples(tight, min(krun.t.size, tight.t.size))
    out["compared_until_s"] = float(tight.t[k - 1])
    if out["diagram"] == "diverged":
        out["stop_s"] = (krun.outcome.t_end, tight.outcome.t_end)
    np.testing.assert_allclose(krun.t[:k], tight.t[:k], rtol=0, atol=1e-12)
    out["kernel_error"] = float(np.abs(krun.x[:k, :n] - tight.x[:k, :n]).max())
    default = simulate_delay(make_delay_diagram(cfg), duration,
                             accuracy=DEFAULT_STIFF if stiff else DEFAULT_SMOOTH)
    k = min(k, default.t.size)
    out["diagram_error"] = float(np.abs(default.x[:k, :n] - tight.x[:k, :n]).max())
    if stiff:
        out["tolerance"] = out["diagram_error"]
    elif out["diagram"] == "diverged":  # the blow-up amplifies both alike
        out["tolerance"] = max(SMOOTH_ATOL, out["diagram_error"])
    else:
        out["tolerance"] = SMOOTH_ATOL
    return out


def _tracking_samples(run, limit: int) -> int:
    """How many leading samples (of at most ``limit``) keep the run's error within
    :data:`COMPARE_BOUND_RAD` (module docstring)."""
    n = run.q_des.shape[1]
    bad = np.abs(run.q_des[:limit] - run.x[:limit, :n]).max(axis=1) > COMPARE_BOUND_RAD
    return int(np.argmax(bad)) if bad.any() else limit


def _check(out: dict) -> None:
    assert out["kernel"] == out["diagram"], out
    assert out["kernel_error"] <= out["tolerance"], out


@pytest.mark.parametrize("design, i", [("robust", 0), ("seed", 2)])
def test_kernel_matches_the_tight_diagram_on_a_smooth_plant(design, i):
    kw = box_point(i, design)
    if design == "seed":  # the seed design tracks with exact models only
        kw = dict(design="seed", noise=1e-3, seed=4)
    out = compare(kw, 2.0)
    _check(out)
    assert out["compared_until_s"] == 2.0


def _panda():
    from armlab.models.gallery import gallery_arm

    return gallery_arm("panda").options()


#: The other parts the compiled loop covers, each on a short run (D = 0.3 s).
FEATURES = {
    "output delay, encoder": dict(design="robust", output_delay=0.2, quantize=3.8e-4,
                                  noise=1e-4, seed=3),
    "rotor inertia, saturation": dict(design="robust", rotor_inertia="auto", saturate=True,
                                      model_error=0.1),
    "rotors in the robot's model": dict(design="robust", rotor_inertia="auto",
                                        model_rotor_inertia="auto", robot_model_error=0.05),
    "model record, preview": dict(design="seed", initial_record="model", preview=0.2),
    "integral correction": dict(design="robust", correction="integral", local_observer=0.0),
    "integral predictor": dict(design="seed", predictor="integral"),
    "generic arm, local stiffness": dict(design="robust", options="panda"),
}


@pytest.mark.parametrize("name", list(FEATURES))
def test_kernel_matches_the_diagram_on_each_part_it_covers(name):
    kw = dict(FEATURES[name])
    if kw.get("options") == "panda":
        kw["options"] = _panda()
    out = compare(kw, 0.8, delay=0.3)
    _check(out)
    assert out["compared_until_s"] == pytest.approx(0.8)


@pytest.mark.parametrize("i", [0, 1, 5])
def test_the_compiled_impedance_law_is_the_diagram_s(i):
    """The kernel's impedance (one RNEA, G_r + M_r qdd_d) against the diagram's
    LocalImpedance block (Pinocchio's G and M) at random states and path samples, on
    the box point's robot model (its mass error; friction and saturation where the
    point has them: the law is before saturation in both)."""
    cfg = DelayConfig.of(1.0, **box_point(i, "impedance"))
    loop, _ = prepare(cfg)
    block = make_delay_diagram(cfg).systems["impedance"]
    rng = np.random.default_rng([7, i])
    n = loop.arm.n
    for _ in range(5):
        x = np.concatenate([loop.arm.q0 + rng.uniform(-0.5, 0.5, n), rng.uniform(-1, 1, n)])
        r = np.concatenate([loop.arm.q0 + rng.uniform(-0.5, 0.5, n), rng.uniform(-1, 1, n),
                            rng.uniform(-3, 3, n)])
        np.testing.assert_allclose(loop.plant.impedance_torque(x, r), block.torque(x, r),
                                   rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("i, duration", [(0, 1.5), (1, 1.1)])
def test_kernel_matches_the_diagram_on_the_impedance_design(i, duration):
    """A smooth and a friction point of the impedance box, the first 0.1-0.5 s after
    the path's first sample arrives (t = D = 1 s; the whole box: the slow test)."""
    out = compare(box_point(i, "impedance"), duration)
    _check(out)
    assert out["compared_until_s"] == pytest.approx(duration)


def test_the_delay_free_loop_without_predictor_matches():
    _check(compare(dict(predictor="none"), 0.5, delay=0.0))


@pytest.mark.parametrize("design", [
    pytest.param("robust", marks=pytest.mark.slow), pytest.param("seed", marks=pytest.mark.slow),
    # the impedance's stiff joint loop makes its tight diagram reference slow (over 10
    # minutes for the 20 points): on demand, with the robot box's (pytest -m agreement)
    pytest.param("impedance", marks=pytest.mark.agreement)])
def test_kernel_matches_the_diagram_over_the_box(design):
    """>= 20 seeded points per design, 6 s each; prints the agreement figures."""
    rows = [compare(box_point(i, design), 6.0) for i in range(20)]
    for r in rows:
        print(design, r)
    for kind in (False, True):
        errs = [r["kernel_error"] for r in rows if r["stiff"] is kind]
        own = [r["diagram_error"] for r in rows
               if r["stiff"] is kind and r.get("diagram_error")]
        print(f"{design} {'friction' if kind else 'smooth'}: {len(errs)} points, kernel "
              f"max {max(errs):.3e}, median {float(np.median(errs)):.3e} rad"
              + (f"; diagram's own error min {min(own):.3e}, median "
                 f"{float(np.median(own)):.3e} rad" if own else ""))
    for r in rows:
        _check(r)


def test_the_record_says_which_backend_ran_and_why():
    case = DelayConfig.of(0.1, design="robust")
    k = run_delay(DelayRunConfig(case, 0.3, backend="auto")).record
    assert k["backend"] == "kernel" and "kernel" in k["backend_reason"]
    ad = DelayConfig.of(0.1, design="robust", adaptive="exact")
    d = run_delay(DelayRunConfig(ad, 0.3, backend="auto")).record
    assert d["backend"] == "diagram" and "adaptation" in d["backend_reason"]
    from dataclasses import replace

    from armlab.diagrams.delay_robot_side import RobotSensing

    sensed = case.replace(robot=replace(case.robot, sensing=RobotSensing()))
    r = run_delay(DelayRunConfig(sensed, 0.3, backend="auto")).record
    assert r["backend"] == "kernel" and "1000 Hz: robot-side sensing" in r["backend_reason"]
    imp = sensed.replace(remote=DelayConfig.of(0.1, design="impedance").remote)
    d = run_delay(DelayRunConfig(imp, 0.3, backend="auto")).record
    assert d["backend"] == "diagram" and "impedance" in d["backend_reason"]


@pytest.mark.parametrize("flat, word", [(dict(adaptive="exact"), "adaptation"),
                                        (dict(plant_time_step=0.001), "discrete")])
def test_kernel_refuses_what_it_does_not_cover_in_one_line(flat, word):
    case = DelayConfig.of(0.1, **flat)
    assert word in unsupported(case)
    with pytest.raises(ArmlabInputError) as info:
        run_delay(DelayRunConfig(case, 0.3, backend="kernel"))
    assert word in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("rate, refused", [(1234.0, True), (1500.0, False), (100.0, False)])
def test_kernel_refuses_a_robot_rate_the_period_is_not_whole_ticks_of(rate, refused):
    from dataclasses import replace

    from armlab.diagrams.delay_robot_side import RobotSensing

    cfg = DelayConfig.of(0.1, design="robust")
    cfg = cfg.replace(robot=replace(cfg.robot, sensing=RobotSensing(rate=rate)))
    why = unsupported(cfg)
    assert (why is not None and f"{rate!r} Hz" in why) if refused else why is None, why


def test_unknown_backend_is_refused_naming_it():
    with pytest.raises(ArmlabInputError, match="'fast'"):
        DelayRunConfig(DelayConfig.of(0.1), backend="fast")


# --- the robot's ticks: robot-side sensing and the packet network ---------------------
#
# The robot box (armlab/batch/specs/robot-box.toml) has friction, so the reference is the
# diagram at TIGHT_STIFF, as above. Its 14-bit encoders add a discontinuity: a reading
# is q rounded to Delta = 3.8e-4 rad, so two runs whose states differ by far less than
# Delta still read a different count whenever q(t_i) + n_i lies within that difference
# of a rounding boundary (at rest, for as long as the arm rests there), and the robot's
# loop then acts on readings one count apart. The diagram's default run and its tight
# one flip counts so too, which is most of the diagram's own error on the box
# (1.1e-4 rad over 0.6 s; 5e-6 rad with the same loop unquantized). So:
#
# * unquantized (Delta = 1e-12 rad: a flip moves a reading by 1e-12 rad; noise, the
#   filter, the ticks and the network as on the box): the kernel must be as close to
#   the tight reference as the diagram's own default run is (the tolerance above);
# * 14-bit: within one count Delta of it. Runs that read the same counts up to one-count
#   flips differ by at most the state one count of reading error moves: the local
#   loop holds the arm where its reading meets the reference, so a reading off by
#   Delta moves that hold by Delta (its stiffness against the reading: static gain 1).
#   That is the static bound only: transients of the flips can exceed it (the diagram's
#   own default run is 6.3e-4 rad from its tight one at one of the 20 slow points).
#   The diagram's own error is reported beside it, and the flips, counted at the
#   ticks the logs sample (one a period: the state logs hold q(t_k), the noise of its
#   tick is known from its seed), kernel against tight and default against tight.

#: A resolution at which no flip matters (module comment above), rad.
UNQUANTIZED_RAD = 1e-12


def robot_box_case(i: int, **over):
    """(config, duration) of the i-th seeded point of the robot box (the robot-box
    spec's params): E in [-0.2, 0.2], robot error in [-0.1, 0.1], the robot-side
    model's rotor inertia "auto" or 0 (alternating), encoder noise in [0, 1e-3] rad, the
    network on at three points in four with jitter width in [0, 0.2] s and loss in
    [0, 0.1]; ``over`` replaces params."""
    from armlab.batch.experiments import delay_case
    from armlab.batch.spec import load_sweep, resolve_spec

    rng = np.random.default_rng([2027, i])
    params = dict(load_sweep(resolve_spec("robot-box")).scenarios[0].params)
    params.update(model_error=float(rng.uniform(-0.2, 0.2)),
                  robot_model_error=float(rng.uniform(-0.1, 0.1)),
                  model_rotor_inertia="auto" if i % 2 == 0 else 0.0,
                  encoder_noise=float(rng.uniform(0.0, 1e-3)), network=i % 4 != 3,
                  jitter_width=float(rng.uniform(0.0, 0.2)), loss=float(rng.uniform(0.0, 0.1)))
    params.update(over)
    return delay_case(params, i)[0], float(params["duration"])


def _count_flips(a, b, cfg, k: int) -> int:
    """Encoder readings (at the first tick of each of the first k periods) that differ
    between the state logs a and b."""
    from armlab.controllers.robot_encoder import noise_table

    s, n = cfg.robot.sensing, a.q_des.shape[1]
    per = int(round(cfg.period * s.rate))
    noise = np.array([noise_table(s.seed, j * per, 1, n, s.noise)[0] for j in range(k)])
    ra = np.rint((a.x[:k, :n] + noise) / s.resolution)
    rb = np.rint((b.x[:k, :n] + noise) / s.resolution)
    return int(np.count_nonzero(ra != rb))


def compare_ticks(cfg, duration: float) -> dict:
    """Kernel against the tight diagram on a loop with the robot's ticks: statuses,
    the network's and sensing's records, state differences, encoder count flips, and
    the tolerance (module comment above)."""
    krun, kbuilt = run_kernel(cfg, duration)
    built = make_delay_diagram(cfg)
    tight = simulate_delay(built, duration, accuracy=TIGHT_STIFF)
    default = simulate_delay(make_delay_diagram(cfg), duration, accuracy=DEFAULT_STIFF)
    out = {"kernel": metrics(krun, kbuilt)["status"], "diagram": metrics(tight, built)["status"],
           "network": kbuilt.config["network"] == built.config["network"],
           "record": kbuilt.config.get("robot_sensing") == built.config.get("robot_sensing")}
    n = krun.q_des.shape[1]
    k = _tracking_samples(tight, min(krun.t.size, tight.t.size, default.t.size))
    out["compared_until_s"] = float(tight.t[k - 1])
    np.testing.assert_allclose(krun.t[:k], tight.t[:k], rtol=0, atol=1e-12)
    out["kernel_error"] = float(np.abs(krun.x[:k, :n] - tight.x[:k, :n]).max())
    out["diagram_error"] = float(np.abs(default.x[:k, :n] - tight.x[:k, :n]).max())
    out["tolerance"] = out["diagram_error"]
    s = cfg.robot.sensing
    if s is not None and s.resolution > UNQUANTIZED_RAD:
        out["tolerance"] = float(s.resolution)
        out["readings"] = k * n
        out["kernel_flips"] = _count_flips(krun, tight, cfg, k)
        out["diagram_flips"] = _count_flips(default, tight, cfg, k)
    return out


def _check_ticks(out: dict) -> None:
    assert out["network"] and out["record"], out
    _check(out)


#: The fast loop: D = 0.2 s, D_o = 0.1 s over 0.1 s latency, the box's encoders, the
#: network with 0.1 s jitter and 10 % loss, viscous friction only (Coulomb's stick makes
#: the tight reference slow: the slow test has it).
FAST_TICKS = dict(delay=0.2, output_delay=0.1, network_latency=0.1, jitter_width=0.1,
                  loss=0.1, start_hold=0.2, friction_coulomb=0.0)


@pytest.mark.parametrize("resolution", [UNQUANTIZED_RAD, None])
def test_kernel_matches_the_diagram_with_encoders_and_a_network(resolution):
    over = dict(FAST_TICKS)
    if resolution is not None:
        over["encoder_resolution"] = resolution
    cfg, _ = robot_box_case(0, **over)
    out = compare_ticks(cfg, 0.4)
    _check_ticks(out)
    assert out["compared_until_s"] == pytest.approx(0.4)


@pytest.mark.agreement
@pytest.mark.parametrize("resolution", [None, UNQUANTIZED_RAD])
def test_kernel_matches_the_diagram_over_the_robot_box(resolution):
    """20 seeded points of the robot box, 7 s each; prints the agreement figures.

    Each point runs the diagram at the robot's 1 kHz twice (its default and a tight
    reference), about an hour for both on the 2-core machine, past the slow suite's
    20 minutes: on demand, ``pytest -m agreement -s tests/diagrams/test_delay_kernel.py``.
    The default suite's ``test_kernel_matches_the_diagram_with_encoders_and_a_network``
    checks the same comparison on a short run."""
    over = {} if resolution is None else {"encoder_resolution": resolution}
    rows = []
    for i in range(20):
        cfg, duration = robot_box_case(i, **over)
        rows.append(compare_ticks(cfg, duration))
        print(i, rows[-1], flush=True)
    errs = [r["kernel_error"] for r in rows]
    own = [r["diagram_error"] for r in rows]
    flips = "" if resolution is not None else (
        f"; count flips kernel {sum(r['kernel_flips'] for r in rows)}, diagram "
        f"{sum(r['diagram_flips'] for r in rows)} of {sum(r['readings'] for r in rows)}")
    print(f"robot box ({'14-bit' if resolution is None else 'unquantized'}): {len(rows)} "
          f"points, kernel max {max(errs):.3e}, median {float(np.median(errs)):.3e} rad; "
          f"diagram's own error max {max(own):.3e}, median {float(np.median(own)):.3e} rad"
          + flips)
    for r in rows:
        _check_ticks(r)
