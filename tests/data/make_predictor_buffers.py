"""Record predictor steps from closed-loop runs, for tests/controllers/test_predictor_kernels.py.

The recording in ``predictor_buffers.npz`` was made with the implementation before the
compiled kernels (commit 8ed7065, NumPy around pinocchio.aba):

    git show 8ed7065:armlab/controllers/predictor.py > /tmp/predictor_8ed7065.py
    git worktree add /tmp/armlab-2e5b19a 2e5b19a
    PYTHONPATH=/tmp/armlab-2e5b19a python tests/data/make_predictor_buffers.py \
        /tmp/predictor_8ed7065.py

It drives the diagram API of that time (the predictor inside the controller), so it
runs against commit 2e5b19a, the last one with it; the buffers do not depend on the
diagram's API, only on the predictor and the closed loop, which are unchanged.

For each scenario it runs the delayed closed loop with that module's predictor in the
controller and keeps every ``EVERY``-th step: the measured state x, the predictor's
state s before the step, the torque u_last pushed, and the prediction P it returned.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

from armlab.diagrams.delay import make_delay_diagram, simulate_experiment
from armlab.io import atomic_save_npz

#: (label, predictor, delay s, method, substeps, resync, noise rad, duration s)
SCENARIOS = (
    ("rollout_heun2_D1", "rollout", 1.0, "heun2", 1, 0, 0.0, 6.0),
    ("rollout_heun2_noise", "rollout", 0.5, "heun2", 1, 0, 1e-4, 4.0),
    ("rollout_rk4_sub2", "rollout", 0.3, "rk4", 2, 0, 0.0, 3.0),
    ("rollout_heun2_sub3", "rollout", 0.3, "heun2", 3, 0, 0.0, 3.0),
    ("integral_rk4", "integral", 0.3, "rk4", 1, 0, 0.0, 3.0),
    ("integral_rk4_resync7", "integral", 0.3, "rk4", 1, 7, 1e-4, 3.0),
)
EVERY = 37


def _load(path):
    spec = importlib.util.spec_from_file_location("reference_predictor", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Recorder:
    def __init__(self, inner):
        self.inner, self.k, self.rows = inner, 0, []

    def step(self, s, x, u_last):
        before = s.copy()
        p = self.inner.step(s, x, u_last)
        if self.k % EVERY == 0:
            self.rows.append((np.array(x), before, np.array(u_last), np.array(p)))
        self.k += 1
        return p

    def __getattr__(self, name):
        return getattr(self.inner, name)


def main(reference: str, out: str) -> None:
    mod = _load(reference)
    arrays = {}
    for label, name, delay, method, sub, resync, noise, duration in SCENARIOS:
        exp = make_delay_diagram(delay, name, predictor_method=method, predictor_substeps=sub,
                                 predictor_resync=resync, noise=noise)
        ours = exp.controller.predictor
        kw = dict(resync=resync) if name == "integral" else {}
        cls = mod.RolloutPredictor if name == "rollout" else mod.IntegralPredictor
        ref = cls(ours.model.dyn, ours.period, ours.steps, method=method, substeps=sub, **kw)
        rec = Recorder(ref)
        exp.controller._predictor = rec
        run = simulate_experiment(exp, duration)
        assert run.outcome.status == "ok", (label, run.outcome)
        x, s, u, p = (np.array(a) for a in zip(*rec.rows))
        arrays.update({f"{label}/x": x, f"{label}/s": s, f"{label}/u": u, f"{label}/p": p,
                       f"{label}/config": np.array([delay, sub, resync])})
        print(label, len(rec.rows), "steps recorded")
    atomic_save_npz(out, **arrays)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2] if len(sys.argv) > 2 else
         str(Path(__file__).with_name("predictor_buffers.npz")))
