"""The compiled (Numba) chain dynamics of armlab, each piece written once, with its
Python reference beside it.

=====================  ==============================================================
module                 holds
=====================  ==============================================================
``chain``              :class:`~armlab.models.kernels.chain.ChainConstants`: every
                       constant read from the Pinocchio model (the URDF), any serial
                       revolute arm canonicalized to revolute-z joints (NumPy only)
``vec3``               3-vector primitives, inlined
``spring``             the S1 spring's share of G (2.3)-(2.6) and its derivative
``rnea``               inverse dynamics (2.5), values and forward-mode tangent lanes
                       in one recursion; ``BatchedRNEA``
``aba``                forward dynamics of the links (2.5); ``CompiledABA``
``arm_model``          f(X, U) of (3.1): spring, damping, ABA; ``KernelModel``
``integrators``        every method of ``METHODS`` over held torques, roll-outs
                       (the predictors (3.8)/(3.11))
``scurve_energy``      the energy (2.13)/(2.20) of S-curve motions, fused
``friction_plant``     the plant with friction, one linearly implicit Euler step
``delay_plant``        the delayed loop's robot side over one period (3.7): plant,
                       friction, saturation, local loop, momentum observer
``reference``          the Python references (NumPy/Pinocchio) of all of the above
                       (the spring's: :mod:`armlab.models.spring`), which the tests
                       hold the kernels to (round-off) and the predictor's
                       ``backend="python"`` runs
=====================  ==============================================================

Callers: the energy cost (:mod:`armlab.optimization.energy`), the predictor steps
(:mod:`armlab.controllers.predictor_kernels`, :mod:`armlab.controllers.predictor`), the
compiled delayed loop (:mod:`armlab.simulation.delay_kernel`).
Every compiled source is listed in :data:`armlab.models.numba_cache.KERNEL_SOURCES`,
whose hash keys the on-disk cache. This package's ``__init__`` imports nothing, so
importing a reference does not start Numba.
"""
