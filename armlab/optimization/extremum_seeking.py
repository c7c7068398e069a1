"""Discrete-time multivariable gradient extremum seeking (2.26)-(2.30) as a Drake LeafSystem.

The scheme of Fig. 2.7, in the iteration domain l (one Drake time unit per
iteration), in the ES coordinates u (u = B, or u = ln B; see
:mod:`armlab.optimization.es_design` for the design and its reasons):

* washout (2.27): y = W(z)[E], W(z) = (z - 1)/(z + h), realized as
  w(l+1) = -h w(l) + E(l), y(l) = E(l) - (1 + h) w(l);
* demodulation (2.27), (2.30): zeta_k = (2/a_k) cos(omega_k l - phi_k) y;
* (``averaging="period"``) zeta averaged over the last ``window`` iterations;
* integrator (2.26): uhat(l+1) = Proj[uhat(l) - s(l) eps K zeta(l)], each step
  limited to ``slew`` a_k when a rate limit is set, s(l) the gain adaptation;
* dither (2.28)-(2.29): u(l) = uhat(l) + a_k cos(omega_k l), clipped to the box
  (``projection="probe"``) or with uhat kept in [lower + a, upper - a] (``"center"``);
  either way every probed B lies within the bounds (2.15)-(2.16).

Averaging (Sec. 2.5): zeta averages to g_k Re{e^{j phi_k} W(e^{j omega_k})}, g the
gradient, so the design needs Re{e^{j phi_k} W(e^{j omega_k})} > 0 (Theorem 1); with
phi_k = -arg W(e^{j omega_k}) it equals |W(e^{j omega_k})|. :class:`ESDesign` checks
every condition of the seed when the system is built and rejects a bad design with
one line naming the bad value.

Window logic: every ``window`` iterations (one period of the dithers' fundamental
frequency, i.e. the common period of all cos(omega_k l)), the running mean of E over
the last window is compared with the previous one. The run stops (Drake
``EventStatus.ReachedTermination``) when the mean changed by less than ``tol_E``
(relative) and uhat moved by less than ``tol_B`` (ES coordinates, infinity norm)
over the window, or after ``max_iterations``. With gain adaptation, s is multiplied
by ``adapt[1]`` after a window whose mean rose and by ``adapt[0]`` after one whose
mean fell.

Under measurement noise (``design.settle``, set when the cost's noise sigma_E > 0)
the window test is not evidence of convergence: it passes as soon as one window's
descent is hidden by the noise, and the estimate then still wanders with the noisy
gradient estimates. There a first pass of the test only starts a *settling phase*:
ES goes on, and each window's mean of uhat and mean of E are collected. Once
:data:`~armlab.optimization.es_design.SETTLE_MIN_WINDOWS` windows are in, the
least-squares slope of their E means is tested: a descent beyond two standard errors
(sigma_w sqrt(12 / (m (m^2 - 1))) per window, sigma_w = sigma_E / sqrt(P) the noise
of a window mean, recovered from tol_E = 2 sqrt(2) sigma_w / E) means ES is still
descending: the phase restarts from that window. Otherwise the run stops, and the
estimate it returns is the average of the phase's window means of uhat
(Polyak-Ruppert iterate averaging: the stationary iterates' average has the noise
of one window divided by the square root of the windows; coordinates along which E
is flat may wander without moving E, which is why the test is on E, not on uhat).
Noise-free (``settle`` False) the first pass stops the run,
as before.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from armlab.optimization.es_design import (  # noqa: F401  (re-exported)
    DEFAULT_ADAPT,
    DEFAULT_AMPLITUDE,
    DEFAULT_B_FREQ,
    DEFAULT_H,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_SIGMA,
    NEWTON_B_FREQ,
    ODD_B_FREQ,
    PLAIN_B_FREQ,
    SCHEMES,
    ESDesign,
    washout_response,
)
from armlab.optimization.es_gain import (  # noqa: F401  (re-exported)
    MapScales,
    averaged_loop_limit,
    es_design_for,
    estimate_map_scales,
)


class _Layout:
    """Slices of the one discrete-state vector of :class:`ExtremumSeeker`."""

    VECTORS = ("u", "u_prev", "E", "Z", "Z_sum", "Hz", "Hz_sum", "u_win", "u_bsum")

    def __init__(self, n: int, P: int, averaging: bool, newton: bool = False,
                 settle: bool = False):
        fields = [("u", n), ("w", 1), ("l", 1), ("E", P), ("E_sum", 1), ("prev_mean", 1),
                  ("u_prev", n), ("stop", 1), ("scale", 1), ("cuts", 1), ("grows", 1),
                  ("ascale", 1)]
        if averaging:
            fields += [("Z", P * n), ("Z_sum", n)]
        if newton:
            fields += [("Hz", P * n), ("Hz_sum", n)]
        if settle:
            fields += [("phase", 1), ("batches", 1), ("e_sum", 1), ("je_sum", 1), ("u_win", n),
                       ("u_bsum", n)]
        i = 0
        for name, size in fields:
            setattr(self, name, slice(i, i + size) if name in self.VECTORS else i)
            i += size
        self.size = i


class ExtremumSeeker(LeafSystem):
    """(2.26)-(2.30) as a discrete system with one update per iteration (period 1).

    Ports:
        cost (input, size 1): E(l) = J(B(l)).
        B (output, size n): the probe B(l), in the map's units.
        B_hat (output, size n): the estimate, in the map's units.
        running_mean (output, size 1): mean of E over the last ``window`` iterations.
        iteration (output, size 1): l, the iteration whose probe ``B`` is (a cost
            block may key its measurement noise on it).

    State (one discrete group, see :class:`_Layout`): [uhat (n), w (washout), l,
    E ring buffer (window), its sum, previous window mean, uhat at the previous window
    (n), stop flag, gain scale s, cuts, growths, and with averaging the zeta ring buffer
    (window x n) and its sum (n)].
    """

    def __init__(self, design: ESDesign):
        super().__init__()
        self.design = d = design
        n, P = d.n, d.window
        self._n, self._P = n, P
        self._avg = d.averaging == "period"
        self._newton = d.newton
        self._settle = bool(d.settle)
        self._L = L = _Layout(n, P, self._avg, self._newton, self._settle)
        if self._newton:
            self._eight_over_a2 = 8.0 / (d.a ** 2 * d.W2_abs)
            self._psi = d.psi.copy()
        ulo, uhi = d.to_u(d.lower), d.to_u(d.upper)
        if d.projection == "center":
            self._lo, self._hi = ulo + d.a, uhi - d.a
        else:
            self._lo, self._hi = ulo, uhi
        self._ulo, self._uhi = ulo, uhi
        self._clip_probe = d.projection == "probe"
        self._omega = np.pi * d.b
        self._two_over_a = 2.0 / d.a
        self._max_step = None if d.slew is None else d.slew * d.a
        x0 = np.zeros(L.size)
        x0[L.u] = np.clip(d.to_u(d.B0), self._lo, self._hi)
        x0[L.u_prev] = x0[L.u]
        x0[L.scale] = 1.0
        x0[L.ascale] = 1.0
        self._state = self.DeclareDiscreteState(BasicVector(x0))
        self._cost_port = self.DeclareVectorInputPort("cost", 1)
        self._h, self._phi, self._gain = float(d.h), d.phi.copy(), d.gain.copy()
        self.DeclareVectorOutputPort("B", n, self._calc_B,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("B_hat", n, self._calc_B_hat,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("running_mean", 1, self._calc_mean,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclareVectorOutputPort("iteration", 1, self._calc_iteration,
                                     prerequisites_of_calc={self.xd_ticket()})
        self.DeclarePeriodicDiscreteUpdateEvent(1.0, 0.0, self._update)

    def _x(self, context):
        return context.get_discrete_state(self._state).value()

    def probe(self, u, l, ascale=1.0):
        """B(l) for the estimate u (ES coordinates) at iteration l."""
        d = self.design
        v = u + (ascale * d.a) * np.cos(self._omega * l)
        if self._clip_probe:
            v = np.minimum(np.maximum(v, self._ulo), self._uhi)
        return np.minimum(np.maximum(d.from_u(v), d.lower), d.upper)

    def _calc_B(self, context, output):
        x = self._x(context)
        output.SetFromVector(self.probe(x[self._L.u], int(x[self._L.l]), x[self._L.ascale]))

    def _calc_B_hat(self, context, output):
        output.SetFromVector(self.design.from_u(self._x(context)[self._L.u]))

    def _calc_iteration(self, context, output):
        output.SetFromVector([self._x(context)[self._L.l]])

    def _calc_mean(self, context, output):
        x = self._x(context)
        m = min(int(x[self._L.l]), self._P)
        output.SetFromVector([x[self._L.E_sum] / m if m else np.nan])

    def _update(self, context, discrete_state):
        """One iteration l: washout and demodulation ((2.27), (2.30)), the step of
        (2.26), the projection, the running mean of E; at a window's end the stopping
        test and the gain adaptation (:meth:`_window_end`)."""
        d, L, P = self.design, self._L, self._P
        x = self._x(context).copy()
        if x[L.stop] > 0:
            return EventStatus.ReachedTermination(self, "ES stopped")
        l = int(x[L.l])
        E = float(self._cost_port.Eval(context)[0])
        if not math.isfinite(E):
            return EventStatus.Failed(self, f"cost is not finite at iteration {l}")
        sa = x[L.ascale]
        y, zeta = self._demodulate(x, l, E, sa)
        step = self._step(x, l, y, zeta, sa)
        if self._clip_probe:
            lo, hi = self._lo, self._hi
        else:  # center projection: one (current) dither amplitude inside the box
            lo, hi = self._ulo + sa * d.a, self._uhi - sa * d.a
        x[L.u] = np.minimum(np.maximum(x[L.u] - step, lo), hi)
        if self._settle:
            x[L.u_win] += x[L.u]
        i = L.E.start + l % P
        x[L.E_sum] += E - x[i]
        x[i] = E
        l += 1
        x[L.l] = l
        stop = self._window_end(x, l) if l % P == 0 else False
        if stop or l >= d.max_iterations:
            x[L.stop] = 1.0
            if self._settle and x[L.batches] > 0:
                x[L.u] = x[L.u_bsum] / x[L.batches]  # the settled estimate: the average
        discrete_state.get_mutable_vector(self._state).SetFromVector(x)
        if x[L.stop] > 0:
            return EventStatus.ReachedTermination(self, "ES stopped")
        return EventStatus.Succeeded()

    def _demodulate(self, x, l: int, E: float, sa: float):
        """(y, zeta): the washed-out cost and its demodulation (2.27), (2.30), averaged
        over the last window with ``averaging="period"``; updates the washout state
        and the zeta ring buffer in x."""
        L, P, h = self._L, self._P, self._h
        w = E / (1.0 + h) if l == 0 else x[L.w]  # washout at rest at l = 0: y(0) = 0
        y = E - (1.0 + h) * w
        x[L.w] = -h * w + E
        zeta = (self._two_over_a / sa) * np.cos(self._omega * l - self._phi) * y
        if self._avg:
            k = L.Z.start + (l % P) * self._n
            row = slice(k, k + self._n)
            x[L.Z_sum] += zeta - x[row]
            x[row] = zeta
            zeta = x[L.Z_sum] / P
        return y, zeta

    def _step(self, x, l: int, y: float, zeta, sa: float):
        """s eps K zeta of (2.26), divided by the curvature estimate (Newton) and
        rate-limited; updates the curvature ring buffer in x."""
        d, L, P = self.design, self._L, self._P
        step = x[L.scale] * self._gain * zeta
        if self._newton:
            # diagonal Newton: divide by |curvature| (window mean of N_k y), floored
            k = L.Hz.start + (l % P) * self._n
            row = slice(k, k + self._n)
            hz = (self._eight_over_a2 / sa ** 2) * np.cos(2.0 * self._omega * l - self._psi) * y
            x[L.Hz_sum] += hz - x[row]
            x[row] = hz
            curv = np.abs(x[L.Hz_sum] / P) if l + 1 >= P else d.curvature0
            step = step / np.maximum(curv, d.newton_floor * max(float(curv.max()), 1e-300))
        if self._max_step is not None:
            m = sa * self._max_step
            step = np.minimum(np.maximum(step, -m), m)
        return step

    def _window_end(self, x, l: int) -> bool:
        """At the end of a window of P iterations: re-sync the running sums, test the
        window means for a stop, adapt the gain (and the dither) to whether E rose;
        whether to stop."""
        d, L, P = self.design, self._L, self._P
        stop = False
        buf = x[L.E]
        x[L.E_sum] = mean = float(buf.sum())  # re-sync the running sums
        mean /= P
        if self._avg:
            x[L.Z_sum] = x[L.Z].reshape(P, self._n).sum(axis=0)
        if self._newton:
            x[L.Hz_sum] = x[L.Hz].reshape(P, self._n).sum(axis=0)
        if l >= 2 * P:
            prev_mean = x[L.prev_mean]
            dE = abs(mean - prev_mean) / max(abs(mean), 1e-300)
            dB = float(np.max(np.abs(x[L.u] - x[L.u_prev])))
            stop = dE <= d.tol_E and dB <= d.tol_B
            if self._settle:
                stop = self._settling(x, stop, mean)
            if d.adapt is not None and not stop:
                self._adapt(x, mean > prev_mean)
        x[L.prev_mean] = mean
        x[L.u_prev] = x[L.u]
        if self._settle:
            x[L.u_win] = 0.0
        return stop

    def _adapt(self, x, rose: bool) -> None:
        """The gain scale cut (and the dither, with ``dither_cut``) when E rose over the
        window, grown otherwise."""
        d, L = self.design, self._L
        if rose:
            x[L.scale] *= d.adapt[1]
            x[L.cuts] += 1
            if d.dither_cut is not None:
                x[L.ascale] = max(x[L.ascale] * d.dither_cut, d.dither_floor)
        else:
            x[L.scale] *= d.adapt[0]
            x[L.grows] += 1

    def _settling(self, x, passed: bool, mean: float) -> bool:
        """The noisy stopping rule (module docstring): a first pass of the window test
        starts the settling phase; then stop once SETTLE_MIN_WINDOWS window means of E
        show no significant descent. Updates the phase and the batch sums in x."""
        d, L = self.design, self._L
        if x[L.phase] == 0:
            x[L.phase] = 1.0 if passed else 0.0
            return False
        j = x[L.batches]
        x[L.batches] = m = j + 1
        x[L.u_bsum] += x[L.u_win] / self._P
        x[L.e_sum] += mean
        x[L.je_sum] += j * mean
        if m < d.settle_min_windows:
            return False
        # slope of E over windows 0..m-1: (sum j E - mean(j) sum E) / sum (j - mean(j))^2
        sxx = m * (m * m - 1.0) / 12.0
        slope = (x[L.je_sum] - 0.5 * (m - 1.0) * x[L.e_sum]) / sxx
        sigma_w = d.tol_E * abs(x[L.e_sum] / m) / (2.0 * math.sqrt(2.0))
        if slope < -2.0 * sigma_w / math.sqrt(sxx):
            x[L.batches] = x[L.e_sum] = x[L.je_sum] = 0.0  # still descending: restart
            x[L.u_bsum] = 0.0
            return False
        return True

    def settling(self, context) -> dict | None:
        """The settling phase's record (None noise-free): windows averaged."""
        if not self._settle:
            return None
        x = self._x(context)
        return {"settling_started": bool(x[self._L.phase] > 0),
                "windows_averaged": int(x[self._L.batches])}

    def iterations(self, context) -> int:
        return int(self._x(context)[self._L.l])

    def stopped(self, context) -> bool:
        return bool(self._x(context)[self._L.stop] > 0)

    def gain_adaptation(self, context) -> dict:
        x = self._x(context)
        L = self._L
        return {"final_gain_scale": float(x[L.scale]), "cuts": int(x[L.cuts]),
                "growths": int(x[L.grows]), "final_dither_scale": float(x[L.ascale])}


class StaticMap(LeafSystem):
    """A static map B -> J(B) as a system (the cost block of Fig. 2.7).

    Ports:
        B (input, size n); cost (output, size 1). The output is cached by Drake, so
        each probe is evaluated once.
    """

    def __init__(self, fn, n: int):
        super().__init__()
        self._fn = fn
        self.evaluations = 0
        self.DeclareVectorInputPort("B", n)
        self.DeclareVectorOutputPort("cost", 1, self._calc)

    def _calc(self, context, output):
        self.evaluations += 1
        output.SetFromVector([float(self._fn(self.get_input_port(0).Eval(context)))])
