"""The dither frequencies of extremum seeking (2.26)-(2.30) and what they must avoid:
the washout's response W(e^{j omega}), the common period of the dithers (the window of
period averaging), and the coincidences that bias the gradient (omega_k = omega_i +-
omega_j, 2 omega_i, an even harmonic of a clipped probe) or, in the Newton variant, the
curvature estimate (2 omega_k on another combination). Frequencies are given as
b = omega / pi and folded into [0, 1].
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def washout_response(omega, h):
    """W(e^{j omega}) for W(z) = (z - 1)/(z + h)."""
    z = np.exp(1j * np.asarray(omega, dtype=float))
    return (z - 1.0) / (z + h)


def _fold(b):
    b = abs(b) % 2.0
    return 2.0 - b if b > 1.0 else b


def common_period(b) -> int:
    """Smallest L >= 1 with b_k L even for every k (cos(b_k pi l) all repeat)."""
    L = 1
    for bk in b:
        f = Fraction(float(abs(bk))).limit_denominator(10000)
        # b L = 2 m  <=>  L multiple of 2 q / gcd(2 q, p) with b = p / q
        need = (2 * f.denominator) // math.gcd(2 * f.denominator, f.numerator)
        L = L * need // math.gcd(L, need)
    return L


def intermodulation_warnings(b, rectified: bool = False) -> list[str]:
    """Frequencies that coincide with 2 omega_i or omega_i +- omega_j of two others, or
    (``rectified``: probes clipped at a bound) with an even harmonic 2 m omega_i.

    Not a condition of Theorem 1, but such a coincidence leaves a DC term from the
    quadratic part of the map (or from a clipped dither) after demodulation: an O(a)
    bias of the estimate.
    """
    b = [abs(float(x)) for x in b]
    out = []
    for k, bk in enumerate(b):
        others = [i for i in range(len(b)) if i != k]
        for ii, i in enumerate(others):
            for j in others[ii:]:
                combos = [("+", _fold(b[i] + b[j]))]
                if i != j:
                    combos.append(("-", _fold(b[i] - b[j])))
                for label, s in combos:
                    if abs(s - bk) < 1e-9:
                        out.append(f"omega[{k}] = omega[{i}] {label} omega[{j}] (folded): "
                                   "the gradient estimate is biased by O(a)")
        if rectified:
            # the rectified cosine's 2nd, 4th and 6th harmonics (42, 8.5 and 3.6 % of its
            # fundamental; higher ones are below 2 %)
            for i in others:
                for m in (2, 4, 6):
                    if abs(_fold(m * b[i]) - bk) < 1e-9:
                        out.append(f"omega[{k}] = {m} omega[{i}] (folded): a clipped probe of "
                                   f"joint {i} biases the estimate of {k}")
                        break
    return out


def hessian_warnings(b) -> list[str]:
    """2 omega_k (the curvature demodulation) coinciding with omega_i, omega_i +- omega_j
    ({i, j} != {k, k}) or 2 omega_j: that curvature estimate is contaminated."""
    b = [abs(float(x)) for x in b]
    n = len(b)
    out = []
    for k in range(n):
        t = _fold(2 * b[k])
        hits = [f"omega[{i}]" for i in range(n) if abs(_fold(b[i]) - t) < 1e-9]
        hits += [f"2 omega[{j}]" for j in range(n) if j != k and abs(_fold(2 * b[j]) - t) < 1e-9]
        for i in range(n):
            for j in range(i, n):
                if i == j == k:
                    continue
                if abs(_fold(b[i] + b[j]) - t) < 1e-9:
                    hits.append(f"omega[{i}] + omega[{j}]")
                if i != j and abs(_fold(b[i] - b[j]) - t) < 1e-9:
                    hits.append(f"omega[{i}] - omega[{j}]")
        out += [f"2 omega[{k}] = {h} (folded): the curvature estimate of {k} is biased"
                for h in hits]
    return out
