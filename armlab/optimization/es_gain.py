"""The gain of the extremum seeking scheme (2.26)-(2.30) from the energy map's own
scales: the averaged loop's stability limit, the map's curvature and gradient measured
at B0 by 2n + 1 probes, and the design of a scheme for a box
(:class:`~armlab.optimization.es_design.ESDesign`, whose module docstring gives each
element's reason)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.optimization.es_design import (
    COORDINATES,
    DEFAULT_ADAPT,
    DEFAULT_AMPLITUDE,
    DEFAULT_H,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_SIGMA,
    DEFAULT_TOL_E,
    ESDesign,
    GAIN_MARGIN,
    NEWTON_B_FREQ,
    ODD_B_FREQ,
    PLAIN_B_FREQ,
    SCHEMES,
    _broadcast,
    _choice,
)
from armlab.optimization.es_frequencies import common_period, washout_response
from armlab.validation import as_vector


def averaged_loop_limit(window: int, averaging: str = "period") -> float:
    """mu_max: the averaged loop x(l+1) = x(l) - mu G(z)[x] is stable iff 0 < mu < mu_max.

    G(z) = 1 without averaging: mu_max = 2. With the window mean G(z) = (1/P) sum_{m<P}
    z^-m the characteristic equation is z - 1 + mu G(z) = 0; on the unit circle,
    mu = -(z - 1)/G(z) = -2jP sin^2(theta/2) e^{j P theta/2} / sin(P theta/2), which is real
    and positive at theta_k = (2k + 1) pi / P, mu_k = 2P sin^2(theta_k / 2): the first
    crossing is mu_max = 2P sin^2(pi / (2P)) (about pi^2 / (2P); 0.1541 for P = 32).
    ``tests/optimization/test_extremum_seeking.py`` checks it against the roots.
    """
    if averaging == "none" or window <= 1:
        return 2.0
    P = int(window)
    return 2.0 * P * math.sin(math.pi / (2.0 * P)) ** 2


@dataclass
class MapScales:
    """Gradient and curvature of the map at B0 along each ES coordinate, measured
    with 2n + 1 probes u0, u0 +- a e_k (central differences of step a)."""

    gradient: np.ndarray
    curvature: np.ndarray
    value: float
    evaluations: int

    @property
    def curvature_scale(self) -> float:
        return float(np.max(np.abs(self.curvature)))

    @property
    def gradient_scale(self) -> float:
        return float(np.max(np.abs(self.gradient)))


def estimate_map_scales(fn, B0, lower, upper, a, coordinates: str = "log") -> MapScales:
    """Probe the map at B0 +- a along each coordinate (the probes stay in the box)."""
    _choice("coordinates", coordinates, COORDINATES)
    B0 = as_vector("B0", B0)
    n = B0.size
    lower, upper = as_vector("lower", lower, n), as_vector("upper", upper, n)
    a = _broadcast("a", a, n)
    to_u = np.log if coordinates == "log" else (lambda x: np.asarray(x, dtype=float))
    from_u = np.exp if coordinates == "log" else (lambda x: np.asarray(x, dtype=float))
    u0 = np.clip(to_u(B0), to_u(lower) + a, to_u(upper) - a)
    E0 = float(fn(from_u(u0)))
    g, c = np.empty(n), np.empty(n)
    for k in range(n):
        e = np.zeros(n)
        e[k] = a[k]
        Ep = float(fn(np.clip(from_u(u0 + e), lower, upper)))
        Em = float(fn(np.clip(from_u(u0 - e), lower, upper)))
        g[k] = (Ep - Em) / (2 * a[k])
        c[k] = (Ep - 2 * E0 + Em) / a[k] ** 2
    if not (np.all(np.isfinite(g)) and np.all(np.isfinite(c))):
        raise ArmlabInputError("ES design: the cost is not finite near B0")
    return MapScales(g, c, E0, 2 * n + 1)


def _design_gain(averaged: bool, newton: bool, scales, gradient_scale, a, b, sigma,
                 averaging: str, notes: dict) -> float:
    """kappa of :func:`es_design_for`'s schemes (its docstring): from the averaged
    loop's limit and the map's curvature, else the time-scale separation rule."""
    if not averaged:
        gs = gradient_scale if gradient_scale is not None else (
            scales.gradient_scale if scales is not None else None)
        if gs is None or not (math.isfinite(gs) and gs > 0):
            raise ArmlabInputError(f"ES gradient scale must be > 0, got {gs!r}")
        return sigma * float(np.max(a)) / gs
    if scales is None:
        raise ArmlabInputError("ES design: the averaged scheme needs the map's scales at "
                               "B0 (estimate_map_scales)")
    window = common_period(b)
    window = window if window <= 1000 else math.ceil(2.0 / float(np.min(np.abs(b))))
    mu_max = averaged_loop_limit(window, averaging)
    lam = scales.curvature_scale
    amax = float(np.max(a))
    if newton:
        kappa = mu_max / GAIN_MARGIN  # the curvature is divided out online
    elif lam > 0 and math.isfinite(lam):
        kappa = mu_max / (GAIN_MARGIN * lam)
    elif scales.gradient_scale > 0:
        kappa = sigma * amax / scales.gradient_scale
    else:
        raise ArmlabInputError("ES design: the map is flat at B0 (no gradient, no "
                               "curvature at the dither amplitude)")
    notes.update(mu_max=mu_max, curvature_scale=lam, gain_margin=GAIN_MARGIN,
                 gradient_at_B0=scales.gradient.tolist(),
                 curvature_at_B0=scales.curvature.tolist())
    return kappa


def es_design_for(B0, lower, upper, scales=None, *, scheme: str = "averaged",
                  gradient_scale=None, a=None, h=DEFAULT_H, sigma=DEFAULT_SIGMA, kappa=None,
                  phases=None, b=None, max_iterations=DEFAULT_MAX_ITERATIONS,
                  tol_E=None, adapt=DEFAULT_ADAPT, coordinates=None,
                  projection=None, averaging=None, rate_limit=True,
                  dither_cut=None, settle=False) -> ESDesign:
    """The ES designs used on the energy maps.

    In both schemes eps K_k = kappa / |W(e^{j omega_k})| and phi_k = -arg W(e^{j omega_k}),
    so Re{e^{j phi} W} = |W| and the averaged system (2.59) is
    Btilde(l+1) = (I - kappa H) Btilde for every coordinate alike.

    ``averaged`` (module docstring): kappa = mu_max(P) / (GAIN_MARGIN lambda_hat) with
    lambda_hat = ``scales.curvature_scale`` (:func:`estimate_map_scales` at B0), rate
    limit sigma, gain adaptation, probe projection, u = ln B. If the map shows no
    curvature at B0, kappa falls back to sigma a / |grad|_inf (time-scale separation).

    ``newton``: the averaged scheme with each gradient component divided by its
    curvature, estimated online (diagonal of Ghaffari, Krstic & Nesic 2012, saddle-free:
    |H_kk|, floored at NEWTON_FLOOR of the largest), kappa = mu_max / GAIN_MARGIN, the
    frequencies NEWTON_B_FREQ (period 92). Evaluated, not the default (README).

    ``plain`` (the first implementation, kept for comparison): kappa = sigma a /
    gradient_scale, with gradient_scale = |dE/du|_inf at B0; no averaging, no rate limit,
    fixed gain, center projection, u = B (normalized units).

    The stopping rule watches the running mean of J only (tol_B = inf): a coordinate that
    barely changes J (W2's B) wanders within the ripple without mattering. ``settle``
    (a noisy cost): the settling phase of :class:`ESDesign` after the first pass.
    """
    _choice("scheme", scheme, SCHEMES)
    newton = scheme == "newton"
    averaged = scheme in ("averaged", "newton")
    coordinates = coordinates or ("log" if averaged else "linear")
    projection = projection or ("probe" if averaged else "center")
    a = DEFAULT_AMPLITUDE["plain" if scheme == "plain" else "averaged"] if a is None else a
    if b is None:
        b = NEWTON_B_FREQ if newton else ODD_B_FREQ if averaged else PLAIN_B_FREQ
    b = np.asarray(b, dtype=float)
    averaging = ("period" if averaged else "none") if averaging is None else averaging
    # plain: the first implementation's 1e-5; averaged: the GA's TolFun 1e-6
    tol_E = (DEFAULT_TOL_E if averaged else 1e-5) if tol_E is None else tol_E
    notes = {"scheme": scheme}
    # probes spent on the design count as evaluations whenever the scales were measured
    evaluations = 0 if scales is None else scales.evaluations
    if kappa is None:
        kappa = _design_gain(averaged, newton, scales, gradient_scale, a, b, sigma,
                             averaging, notes)
    notes["kappa"] = float(kappa)
    W = np.abs(washout_response(np.pi * b, h)) if 0 < h < 1 else np.ones_like(b)
    return ESDesign(lower=lower, upper=upper, B0=B0, a=a, b=b, h=h, gain=kappa / W,
                    phi=phases, coordinates=coordinates, averaging=averaging,
                    slew=sigma if (averaged and rate_limit) else None,
                    adapt=adapt if averaged else None, projection=projection,
                    newton=newton, curvature0=None if scales is None else scales.curvature,
                    dither_cut=dither_cut if averaged else None,
                    tol_E=tol_E, tol_B=math.inf, settle=bool(settle),
                    max_iterations=max_iterations, design_evaluations=evaluations, notes=notes)
