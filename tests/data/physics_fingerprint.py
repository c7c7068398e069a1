"""Fingerprint of every physics path, for checking that a refactor changes no bit.

    PYTHONPATH=<tree A> python tests/data/physics_fingerprint.py save a.npz
    PYTHONPATH=<tree B> python tests/data/physics_fingerprint.py save b.npz
    python tests/data/physics_fingerprint.py diff a.npz b.npz

``save`` records the energy cost (values, batches with their own C, gradients,
torque sensitivities, reports; with and without spring, damping, hand), ArmDynamics
and kappa (3.72), both predictor backends on the recorded buffers
(tests/data/predictor_buffers.npz) and on random drives for every method, and three
short delayed closed loops. ``diff`` lists every array that differs, with its largest
absolute and relative gap. Used for the kernels' move to armlab/models/kernels (about
2 min on 2 cores).
"""

import sys
from pathlib import Path

import numpy as np

BUFFERS = Path(__file__).resolve().parent / "predictor_buffers.npz"


def save(path):
    from armlab.controllers.feedback_linearization import KappaLaw, TrackingGains
    from armlab.controllers.predictor import (
        METHODS,
        IntegralPredictor,
        RolloutPredictor,
        make_predictor,
    )
    from armlab.diagrams.delay import make_delay_diagram, simulate_experiment
    from armlab.models.dynamics import ArmDynamics
    from armlab.models.options import ModelOptions
    from armlab.optimization.energy import EnergyCost
    from armlab.optimization.trajectory import B_MAX, B_MIN

    out = {}

    rng = np.random.default_rng(11)
    Bs = rng.uniform(B_MIN, B_MAX, (32, 7))
    for label, opts in (("spring", ModelOptions()), ("nospring", ModelOptions(spring=None)),
                        ("damped", ModelOptions(damping=True)), ("hand", ModelOptions(hand=True))):
        cost = EnergyCost(opts)
        B0 = cost.trajectory.B
        out[f"E/{label}/nominal"] = np.array(cost.energy(B0))
        out[f"E/{label}/batch"] = cost.energy_batch(Bs)
        Cs = cost.trajectory.C + rng.uniform(-0.3, 0.3, (4, 7))
        out[f"E/{label}/batchC"] = cost.energy_batch(Bs[:4], C=Cs)
        for j, B in enumerate([B0] + list(Bs[:3])):
            E, g = cost.gradient(B)
            out[f"G/{label}/{j}/E"], out[f"G/{label}/{j}/g"] = np.array(E), g
            tau, dtau = cost.torque_sensitivity(B)
            out[f"S/{label}/{j}/tau"], out[f"S/{label}/{j}/dtau"] = tau, dtau
        rep = cost.report(Bs[5])
        out[f"R/{label}/tau"] = rep.tau
        out[f"R/{label}/per_joint"] = rep.per_joint_J
        out[f"R/{label}/E"] = np.array(rep.energy_J)

    # dynamics and kappa (the spring's scalar closure)
    for label, opts in (("spring", ModelOptions()), ("damped", ModelOptions(damping=True))):
        dyn = ArmDynamics("right", opts)
        law = KappaLaw(dyn, TrackingGains.of())
        rows = []
        for _ in range(50):
            q, v, a = rng.uniform(dyn.lower, dyn.upper), rng.normal(size=7), rng.normal(size=7)
            rows.append(np.concatenate([dyn.gravity(q), dyn.inverse_dynamics(q, v, a),
                                        dyn.forward_dynamics(q, v, a * 10),
                                        law(q, v, q + 0.01, v * 0.5, a)]))
        out[f"D/{label}"] = np.array(rows)

    # predictors: recorded buffers and random drives, both backends
    data = np.load(BUFFERS)
    labels = sorted({k.split("/")[0] for k in data.files})
    DYN = ArmDynamics("right")
    q0 = np.array([0.35, -0.24, 0.07, 0.82, -0.08, 0.99, -0.02])
    x0, u0 = np.concatenate([q0, np.zeros(7)]), DYN.gravity(q0)
    for backend in ("compiled", "python"):
        for lab in labels:
            x, s, u = (data[f"{lab}/{k}"] for k in "xsu")
            delay, sub, resync = data[f"{lab}/config"]
            N = int(round(delay / 0.01))
            method = "heun2" if "heun2" in lab else "rk4"
            if lab.startswith("rollout"):
                pred = RolloutPredictor(DYN, 0.01, N, substeps=int(sub), method=method,
                                        backend=backend)
            else:
                pred = IntegralPredictor(DYN, 0.01, N, method=method, substeps=int(sub),
                                         resync=int(resync), backend=backend)
            ps = []
            for k in range(len(x)):
                state = s[k].copy()
                ps.append(np.concatenate([pred.step(state, x[k], u[k]), state]))
            out[f"P/{backend}/{lab}"] = np.array(ps)
        for name in ("rollout", "integral"):
            for method in METHODS:
                if name == "integral" and method == "heun2":
                    continue
                for sub in (1, 3):
                    p = make_predictor(name, DYN, 0.01, 23, method=method, substeps=sub,
                                       resync=5 if name == "integral" else 0, backend=backend)
                    s = p.initial_state(x0, u0)
                    r2 = np.random.default_rng(3)
                    ps = []
                    for _ in range(30):
                        xx = x0 + np.concatenate([r2.normal(0, 0.05, 7), r2.normal(0, 0.3, 7)])
                        ps.append(p.step(s, xx, u0 + r2.normal(0, 2.0, 7)))
                    out[f"PR/{backend}/{name}/{method}/{sub}"] = np.array(ps)

    # delayed closed loops, short
    for pred in ("rollout", "integral", "none"):
        exp = make_delay_diagram(0.3 if pred != "none" else 0.0, pred)
        r = simulate_experiment(exp, 1.5)
        out[f"L/{pred}/x"] = r.x
        out[f"L/{pred}/cmd"] = r.commanded
        out[f"L/{pred}/pred"] = r.prediction
    np.savez(path, **out)
    print(len(out), "arrays saved to", path)


def diff(path_a, path_b) -> int:
    a, b = np.load(path_a), np.load(path_b)
    same = 0
    for k in a.files:
        x, y = a[k], b[k]
        if np.array_equal(x, y, equal_nan=True):
            same += 1
            continue
        d = np.abs(x - y).max()
        print(f"{k:45s} {int((x != y).sum())}/{x.size} differ, max abs {d:.3g}, "
              f"rel {d / max(np.abs(x).max(), 1e-300):.3g}")
    print(f"bit-identical: {same} of {len(a.files)}")
    return same != len(a.files)


if __name__ == "__main__":
    if sys.argv[1:2] == ["save"] and len(sys.argv) == 3:
        save(sys.argv[2])
    elif sys.argv[1:2] == ["diff"] and len(sys.argv) == 4:
        sys.exit(diff(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
