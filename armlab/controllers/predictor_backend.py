"""What the two predictor schemes of :mod:`armlab.controllers.predictor` share: the
names of the schemes, backends and default methods, the checks of a method, a backend
and a state vector, the dispatch ``Scheme(..., backend=b)`` to the class of a backend,
and the compiled backend's set-up (the model read into the kernels' constants, the
kernel loaded before the first control step).
"""

from __future__ import annotations

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.models.kernels.arm_model import KernelModel
from armlab.models.kernels.integrators import METHOD_CODES
from armlab.models.kernels.reference import METHODS, ArmModel
from armlab.validation import positive_float, positive_int

PREDICTORS = ("none", "rollout", "integral")
BACKENDS = ("compiled", "python")
DEFAULT_BACKEND = "compiled"
#: Defaults chosen by the step-size study (README, ``armlab delay study``).
DEFAULT_ROLLOUT_METHOD = "heun2"
DEFAULT_ROLLOUT_SUBSTEPS = 1
DEFAULT_INTEGRAL_METHOD = "rk4"


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise ArmlabInputError(f"unknown integration method {method!r}; choose from "
                               f"{', '.join(METHODS)}")
    return method


def _check_backend(backend: str) -> str:
    if backend not in BACKENDS:
        raise ArmlabInputError(f"unknown predictor backend {backend!r}; choose from "
                               f"{', '.join(BACKENDS)}")
    return backend


def _settings(predictor, dyn, period, steps, substeps, method) -> None:
    """What both schemes take, checked in this order (one line naming a bad one): the
    model, Ts, N, the substeps and the method; ``evaluations`` starts at 0."""
    predictor.model = ArmModel(dyn)
    predictor.period = positive_float("period", period)
    predictor.steps = positive_int("predictor steps", steps)
    predictor.substeps = positive_int("substeps", substeps)
    predictor.method = _check_method(method)
    predictor.n = predictor.model.n
    predictor.evaluations = 0


def _warm_up(predictor) -> None:
    """One step on a scratch state, so that loading the compiled kernel (about 0.5 s for
    Numba's start-up in a fresh process; compiling it, once per install, about 15 s)
    happens when the predictor is built, not inside the first control step of a run."""
    n = predictor.n
    x = np.zeros(2 * n)
    predictor.step(predictor.initial_state(x, np.zeros(n)), x, np.zeros(n))
    predictor.evaluations = 0


def _f64(a) -> np.ndarray:
    """``a`` as a writable, C-contiguous float64 array (no copy when it already is):
    one array type for the kernels, so one compiled specialization."""
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous \
            and a.flags.writeable:
        return a
    return np.array(a, dtype=float)


def _check_state(s, size: int) -> None:
    if not (type(s) is np.ndarray and s.dtype == np.float64 and s.flags.c_contiguous
            and s.flags.writeable and s.shape == (size,)):
        raise ArmlabInputError(f"the predictor state must be a writable float64 vector of "
                               f"{size}, got {type(s).__name__} {getattr(s, 'shape', '')}")


class _ByBackend:
    """``Scheme(..., backend=b)`` constructs the scheme's class for backend ``b``; each
    scheme's module enters its classes in :attr:`BACKEND_CLASSES`."""

    BACKEND_CLASSES: dict = {}

    def __new__(cls, *args, backend: str = DEFAULT_BACKEND, **kwargs):
        if cls in _ByBackend.BACKEND_CLASSES:
            cls = _ByBackend.BACKEND_CLASSES[cls][_check_backend(backend)]
        return super().__new__(cls)


class _Compiled:
    """The compiled backend's set-up, shared by both schemes: f(X, U) read into the
    kernels' constants, the method's code, and the kernel loaded before the first step."""

    backend = "compiled"

    def __init__(self, dyn, *args, **kwargs):
        super().__init__(dyn, *args, **kwargs)
        self._kernel = KernelModel(dyn)
        self._code = METHOD_CODES[self.method]
        _warm_up(self)
