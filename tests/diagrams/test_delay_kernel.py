"""The compiled delayed loop (:mod:`armlab.diagrams.delay_kernel`) against the Drake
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
torque arrives, :func:`armlab.diagrams.delay_run.delay_watches`), with the same
tolerances; past that the instability amplifies any difference, round-off included.
Its stop times are reported (the kernel watches at period ends, the diagram at its
integrator's steps).
"""

from __future__ import annotations

import numpy as np
import pytest

from armlab.diagrams.delay import make_delay_diagram
from armlab.diagrams.delay_config import DelayConfig
from armlab.diagrams.delay_kernel import prepare, run_kernel, unsupported
from armlab.diagrams.delay_run import ERROR_BOUND_RAD, simulate_delay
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


@pytest.mark.slow
@pytest.mark.parametrize("design", ["robust", "seed", "impedance"])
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


@pytest.mark.parametrize("flat, word", [(dict(adaptive="exact"), "adaptation"),
                                        (dict(plant_time_step=0.001), "discrete")])
def test_kernel_refuses_what_it_does_not_cover_in_one_line(flat, word):
    case = DelayConfig.of(0.1, **flat)
    assert word in unsupported(case)
    with pytest.raises(ArmlabInputError) as info:
        run_delay(DelayRunConfig(case, 0.3, backend="kernel"))
    assert word in str(info.value) and "\n" not in str(info.value)


def test_unknown_backend_is_refused_naming_it():
    with pytest.raises(ArmlabInputError, match="'fast'"):
        DelayRunConfig(DelayConfig.of(0.1), backend="fast")
