"""f(X, U) of (3.1) and every integration method, compiled, against the Python reference,
on Baxter (with the S1 spring) and on arms without it."""

from pathlib import Path

import numpy as np
import pytest

from armlab.errors import ArmlabInputError
from armlab.models.dynamics import ArmDynamics
from armlab.models.kernels import reference as ref
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.kernels.integrators import (
    METHOD_CODES,
    METHODS,
    period_kernel,
    rollout_kernel,
)
from armlab.models.options import ModelOptions

ROOT = Path(__file__).resolve().parents[3]
OPTIONS = {
    "baxter": ("right", ModelOptions()),
    "baxter_damped": ("right", ModelOptions(damping=True)),
    "lab6": ("right", ModelOptions(urdf=ROOT / "examples" / "data" / "lab6.urdf")),
    "lab6_damped": ("right", ModelOptions(urdf=ROOT / "examples" / "data" / "lab6.urdf",
                                          damping=True)),
    "skew5": ("right", ModelOptions(urdf=ROOT / "tests" / "data" / "unaligned_arm.urdf")),
}
#: ||compiled - reference||_inf <= REL ||reference||_inf: the ABA's round-off carried
#: through the steps (observed <= 1e-14)
REL = 1e-12
_CACHE = {}


def _models(name):
    if name not in _CACHE:
        dyn = ArmDynamics(*OPTIONS[name])
        _CACHE[name] = dyn, KernelModel(dyn), ref.ArmModel(dyn)
    return _CACHE[name]


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def _case(dyn, N, seed):
    """A state inside the ranges and N torques around the holding torque."""
    rng = np.random.default_rng(seed)
    lo, hi = dyn.sampling_bounds()
    q = lo + rng.uniform(0.3, 0.7, dyn.n) * (hi - lo)
    x = np.concatenate([q, rng.normal(0, 0.3, dyn.n)])
    inputs = dyn.gravity(q) + rng.normal(0, 0.05, (N, dyn.n)) * dyn.effort_limits
    return x, inputs


@pytest.mark.parametrize("name", list(OPTIONS))
def test_model_evaluation_equals_the_reference(name):
    dyn, kernel, model = _models(name)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x, tau = _case(dyn, 1, int(rng.integers(1 << 30)))
        q, v = x[:dyn.n], x[dyn.n:]
        assert _rel(kernel.accel(q, v, tau[0]), model.accel(q, v, tau[0])) <= REL


@pytest.mark.parametrize("name", ["baxter", "lab6_damped", "skew5"])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("substeps", [1, 3])
def test_rollout_equals_the_reference(name, method, substeps):
    """Odd N with heun2 covers the step left over after the pairs."""
    dyn, kernel, model = _models(name)
    h = 0.01 if not dyn.options.damping else 2e-4  # damped wrists are stiff
    for N, seed in ((7, 0), (10, 1)):
        x, inputs = _case(dyn, N, seed)
        out = np.empty(2 * dyn.n)
        evals = rollout_kernel(kernel.chain, kernel.extra, METHOD_CODES[method], x, inputs,
                               h, substeps, out)
        expect = ref.rollout(model, x, inputs, h, substeps, method)
        assert _rel(out, expect) <= REL, (method, substeps, N)
        stages = {"euler": 1, "symplectic_euler": 1, "rk4": 4}.get(method, 2)
        if method == "heun2":
            assert evals == 2 * (N * substeps // 2) + 2 * (N * substeps % 2)
        else:
            assert evals == stages * substeps * N


@pytest.mark.parametrize("name", ["baxter_damped", "lab6"])
@pytest.mark.parametrize("method", [m for m in METHODS if m != "heun2"])
def test_one_period_equals_the_reference(name, method):
    dyn, kernel, model = _models(name)
    h = 2e-4 if dyn.options.damping else 0.01
    x, inputs = _case(dyn, 1, 3)
    q, v = x[:dyn.n].copy(), x[dyn.n:].copy()
    period_kernel(kernel.chain, kernel.extra, METHOD_CODES[method], q, v, inputs[0], h, 2)
    q_ref, v_ref = ref.integrate_period(model, x[:dyn.n], x[dyn.n:], inputs[0], h, 2, method)
    assert _rel(np.concatenate([q, v]), np.concatenate([q_ref, v_ref])) <= REL


def test_heun_two_periods_is_the_inlined_rollout():
    """ArmModel.rollout_heun2 (the fast reference loop) is heun_two_periods over pairs."""
    dyn, _, model = _models("baxter")
    x, inputs = _case(dyn, 6, 4)
    q, v = x[:7], x[7:]
    for j in range(0, 6, 2):
        q, v = ref.heun_two_periods(model, q, v, inputs[j], inputs[j + 1], 0.01)
    q2, v2 = model.rollout_heun2(x[:7], x[7:], inputs, 0.01)
    np.testing.assert_allclose(np.concatenate([q2, v2]), np.concatenate([q, v]),
                               rtol=1e-14, atol=1e-14)


def test_reference_refuses_unknown_and_two_period_methods():
    dyn, _, model = _models("lab6")
    x, inputs = _case(dyn, 1, 0)
    for method, match in (("heun2", "roll-out method only"), ("leapfrog", "unknown")):
        with pytest.raises(ArmlabInputError, match=match):
            ref.integrate_period(model, x[:6], x[6:], inputs[0], 0.01, 1, method)


def test_the_references_need_no_compiler():
    """The package's __init__ imports nothing: the references load without Numba."""
    import subprocess
    import sys

    code = ("import sys, armlab.models.kernels.reference, armlab.models.kernels.chain; "
            "sys.exit('numba' in sys.modules)")
    assert subprocess.run([sys.executable, "-c", code], cwd=ROOT).returncode == 0
