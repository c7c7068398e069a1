"""The S-curve joint trajectories (2.9) of Sec. 2.4.1, their bounds and normalization.

theta_i(t) = A_i tanh(B_i t^C_i) + D_i, sampled at t_k = k dt, k = 0 ... N-1
(the sums (2.13)/(2.20) run to N-1; dt = 0.01 s, N = 800, t_f = N dt = 8 s).

Table 2.6 (degrees) as printed has A = end - initial and D = initial (Table 2.5);
the text's (2.10)-(2.11) label them the other way round (A = initial, D = end -
initial), which would start every joint at the wrong angle. We follow the tables
(``tests/optimization/test_trajectory.py`` shows both facts). Table 2.6's W1 row has
A = -55.9970 where Table 2.5 gives end - initial = -55.4970: a slip of 0.5 degrees.
By default A and D are computed from Table 2.5, the task's definition; the printed
Table 2.6 A is available as ``seed_trajectory(a_source="table_2_6")``.

Every quantity is analytic in t and B: q, qd, qdd, the jerk qddd and d/dB of q, qd,
qdd (for exact gradients). Angles are converted to radians for the dynamics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from armlab.errors import ArmlabInputError
from armlab.validation import as_vector, positive_float, positive_int

JOINT_LABELS = ("S0", "S1", "E0", "E1", "W0", "W1", "W2")

#: Table 2.5 as printed: range (deg), initial and end points (deg).
TABLE_2_5 = {
    "range_deg": [(-97.5, 90.0), (-80.0, 60.0), (-170.0, 170.0), (0.0, 150.0),
                  (-170.0, 170.0), (-90.0, 115.0), (-170.0, 170.0)],
    "initial_deg": [-87.0532, -50.0156, -10.1733, 20.1435, -30.1357, 9.2920, -60.0735],
    "end_deg": [-25.6510, 5.0300, 41.0350, 65.1590, -85.2770, -46.2050, 12.0360],
}

#: Table 2.6 as printed: A (deg), B x 10^2, C, D (deg).
TABLE_2_6 = {
    "A_deg": [61.4022, 55.0456, 51.2083, 45.0155, -55.1413, -55.9970, 72.1095],
    "B_x1e2": [1.532, 1.489, 1.504, 1.510, 1.490, 1.513, 1.495],
    "C": [2.9430, 2.9760, 2.9385, 2.9712, 2.9910, 2.9293, 2.9382],
    "D_deg": [-87.0532, -50.0156, -10.1733, 20.1435, -30.1357, 9.2920, -60.0735],
}

#: Bounds (2.15)-(2.16) on B.
B_MIN = np.array([68, 69, 68.5, 69, 66.5, 69.3, 69]) * 1e-4
B_MAX = np.array([1385, 1368, 1372, 1368, 1383, 1390, 1386]) * 1e-4

#: Normalization (2.25): B_n = B * 10^4.
B_SCALE = 1e4

DEFAULT_DT = 0.01
DEFAULT_N = 800


def normalize(B):
    """(2.25): B_n = B x 10^4."""
    return np.asarray(B, dtype=float) * B_SCALE


def denormalize(Bn):
    """Inverse of (2.25)."""
    return np.asarray(Bn, dtype=float) / B_SCALE


def check_B(B, name: str = "B", bounded: bool = True, n: int = 7) -> np.ndarray:
    """``B`` as a finite vector of n positive entries within (2.15)-(2.16) if ``bounded``."""
    B = as_vector(name, B, n)
    bad = np.flatnonzero(B <= 0)
    if bad.size:
        raise ArmlabInputError(f"{name}[{bad[0]}] = {float(B[bad[0]])!r} must be > 0")
    if bounded:
        tol = 1e-12
        for i in range(n):
            if B[i] < B_MIN[i] * (1 - tol) or B[i] > B_MAX[i] * (1 + tol):
                raise ArmlabInputError(
                    f"{name}[{i}] ({JOINT_LABELS[i]}) = {float(B[i])!r} is outside the bounds "
                    f"(2.15)-(2.16) [{B_MIN[i]:.4g}, {B_MAX[i]:.4g}]")
    return B


@dataclass(frozen=True)
class SCurve:
    """The family (2.9) for 7 joints, in radians.

    Attributes:
        A: amplitude (end - initial), rad.
        B: rate parameters, 1/s^C (the optimization variables).
        C: shape exponents (> 2 so that qdd(0) = 0 is finite).
        D: offset (initial angle), rad.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray

    def __post_init__(self):
        for name in ("A", "B", "C", "D"):
            object.__setattr__(self, name, as_vector(name, getattr(self, name), 7))
        if np.any(self.B <= 0):
            i = int(np.flatnonzero(self.B <= 0)[0])
            raise ArmlabInputError(f"B[{i}] = {float(self.B[i])!r} must be > 0")
        if np.any(self.C <= 1):
            i = int(np.flatnonzero(self.C <= 1)[0])
            raise ArmlabInputError(f"C[{i}] = {float(self.C[i])!r} must be > 1 (zero initial velocity)")

    def with_B(self, B) -> "SCurve":
        return SCurve(self.A, B, self.C, self.D)

    def with_C(self, C) -> "SCurve":
        return SCurve(self.A, self.B, C, self.D)

    @property
    def initial(self) -> np.ndarray:
        return self.D.copy()

    @property
    def end(self) -> np.ndarray:
        return self.A + self.D

    def evaluate(self, t, B=None, derivatives: bool = False, jerk: bool = False):
        """q, qd, qdd (7 x len(t)) at times ``t``; optionally d/dB_i and the jerk.

        Args:
            t: sample times, s (>= 0).
            B: rates to use instead of ``self.B``: shape (7,) or (m, 7) for m
                trajectories at once (outputs then gain a leading axis of size m).
            derivatives: also return dq/dB, dqd/dB, dqdd/dB (each joint depends on
                its own B_i only, so these have the shape of q).
            jerk: also return d^3 q / dt^3 (infinite at t = 0 when C < 3; the sample
                at t = 0 is returned as NaN there).

        Returns:
            dict with keys ``q``, ``qd``, ``qdd`` and, as asked, ``dq_dB``,
            ``dqd_dB``, ``dqdd_dB``, ``qddd``.
        """
        t = np.asarray(t, dtype=float)
        B = self.B if B is None else np.asarray(B, dtype=float)
        Bc = B[..., :, None]
        A = self.A[:, None]
        C = self.C[:, None]
        tc = t[None, :] ** C                       # t^C
        tc1 = t[None, :] ** (C - 1.0)             # t^(C-1)
        tc2 = t[None, :] ** (C - 2.0)             # t^(C-2), 0 at t = 0 when C > 2
        u = Bc * tc
        ud = Bc * (C * tc1)
        udd = Bc * (C * (C - 1.0) * tc2)
        T = np.tanh(u)
        s = 1.0 - T * T                            # sech^2
        out = {
            "q": A * T + self.D[:, None],
            "qd": A * s * ud,
            "qdd": A * s * (udd - 2.0 * T * ud * ud),
        }
        if derivatives:
            # du/dB = t^C, d(ud)/dB = ud / B, d(udd)/dB = udd / B; ds/dB = -2 s T t^C
            ds = -2.0 * s * T * tc
            out["dq_dB"] = A * s * tc
            out["dqd_dB"] = A * (ds * ud + s * (C * tc1))
            out["dqdd_dB"] = A * (ds * (udd - 2.0 * T * ud * ud)
                                  + s * (C * (C - 1.0) * tc2
                                         - 2.0 * (s * tc) * ud * ud
                                         - 4.0 * T * ud * (C * tc1)))
        if jerk:
            with np.errstate(divide="ignore", invalid="ignore"):
                tc3 = np.where(t[None, :] > 0, t[None, :] ** (C - 3.0), np.nan)
            uddd = Bc * (C * (C - 1.0) * (C - 2.0) * tc3)
            out["qddd"] = A * s * (uddd - 6.0 * T * ud * udd + (4.0 * T * T - 2.0 * s) * ud ** 3)
        return out

    def settle_time(self, tol_rad: float, B=None) -> np.ndarray:
        """Per joint, the time after which |theta_i - end_i| <= tol (analytic).

        |theta - end| = |A| (1 - tanh(B t^C)) <= tol  <=>  t >= (atanh(1 - tol/|A|)/B)^(1/C).
        """
        tol_rad = positive_float("tolerance", tol_rad)
        B = self.B if B is None else np.asarray(B, dtype=float)
        absA = np.abs(self.A)
        frac = np.clip(1.0 - tol_rad / np.maximum(absA, 1e-300), 0.0, None)
        return np.where(absA <= tol_rad, 0.0, (np.arctanh(frac) / B) ** (1.0 / self.C))

    def peak_speed_factor(self) -> np.ndarray:
        """f(C) with max_t |qd_i| = |A_i| B_i^(1/C_i) f(C_i) (substituting t = s B^(-1/C)).

        f(C) = max_s sech^2(s^C) C s^(C-1), found by a dense scan refined by Brent's
        method; it makes the velocity limit an exact bound on B (see
        :func:`velocity_limit_bound`).
        """
        from scipy.optimize import minimize_scalar

        out = np.empty(7)
        for i, C in enumerate(self.C):
            def neg(sv, C=C):
                return -(1.0 - math.tanh(sv ** C) ** 2) * C * sv ** (C - 1.0)

            grid = np.linspace(1e-3, 3.0, 3001)
            k = int(np.argmin([neg(g) for g in grid]))
            lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
            res = minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12})
            out[i] = -res.fun
        return out

    def velocity_limit_bound(self, velocity_limits) -> np.ndarray:
        """Largest B_i whose peak |qd_i| stays within ``velocity_limits`` (exact).

        max_t |qd_i| = |A_i| B_i^(1/C_i) f(C_i) <= v_i  <=>  B_i <= (v_i / (|A_i| f(C_i)))^C_i.
        """
        v = as_vector("velocity_limits", velocity_limits, 7)
        return (v / (np.abs(self.A) * self.peak_speed_factor())) ** self.C

    def describe(self) -> dict:
        return {
            "A_deg": np.degrees(self.A).tolist(), "B": self.B.tolist(), "C": self.C.tolist(),
            "D_deg": np.degrees(self.D).tolist(),
        }


def seed_trajectory(a_source: str = "table_2_5") -> SCurve:
    """The nominal trajectory of Tables 2.5-2.6 (A, D in radians).

    Args:
        a_source: ``"table_2_5"`` (default): A = end - initial, D = initial from
            Table 2.5; ``"table_2_6"``: A and D as printed in Table 2.6 (W1 differs).
    """
    if a_source == "table_2_5":
        ini = np.array(TABLE_2_5["initial_deg"])
        A = np.array(TABLE_2_5["end_deg"]) - ini
        D = ini
    elif a_source == "table_2_6":
        A = np.array(TABLE_2_6["A_deg"])
        D = np.array(TABLE_2_6["D_deg"])
    else:
        raise ArmlabInputError(f"a_source must be 'table_2_5' or 'table_2_6', got {a_source!r}")
    return SCurve(np.radians(A), np.array(TABLE_2_6["B_x1e2"]) * 1e-2,
                  np.array(TABLE_2_6["C"]), np.radians(D))


def sample_times(N: int = DEFAULT_N, dt: float = DEFAULT_DT) -> np.ndarray:
    """t_k = k dt, k = 0 ... N-1 (the samples summed in (2.13))."""
    N = positive_int("N", N)
    dt = positive_float("dt", dt)
    return np.arange(N) * dt
