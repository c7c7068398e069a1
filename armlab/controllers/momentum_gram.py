"""Discrete accumulators of BaLSI's Z and G (4.16)-(4.17) for momentum data.

With ``A(t) = int_t0^t (tau - known)`` and ``B(t) = Phi(t) - int_t0^t D`` (rows ``n``,
parameters ``p``; armlab.controllers.balsi_chain), the double integrals over
``[t0, tau]^2`` are

    G = 2 W int (B - m_B)^T (B - m_B) dt,   Z = 2 W int (B - m_B)^T (A - m_A) dt,

``W = tau - t0``, ``m`` the time means. :class:`MomentumGram` keeps the two integrals
by a weighted Welford recursion over quadrature nodes: O(n p^2) per node, no
history, no cancellation of large numbers, and G, Z available at any node.

The torque is held constant over each interval ``[t_k, t_k + h)`` (a zero-order hold),
so the integrands are smooth inside an interval and jump in their derivatives only at
its ends. Two rules, both applied interval by interval:

* ``"trapezoid"``: nodes at the interval ends; error ``O(h^2)`` per unit time;
* ``"simpson"``: nodes at the ends and the midpoint; the inner integrals at the
  midpoint by the quadratic through the three values,
  ``int_0^{h/2} = h (5 f_0 + 8 f_m - f_1) / 24``, the outer ones with weights
  ``(1, 4, 1) h / 6``; error ``O(h^4)`` per unit time.

The flat state ``x`` (a Drake discrete state in the identifier) holds ``W``, ``J``
(= int D), ``A``, the means, ``M_BB``, ``M_BA`` and the last node's ``B``, ``A``, ``D``,
``known``, then ``M_AA`` and the number of intervals (for the residual of the identity,
:meth:`MomentumGram.residual`); :meth:`view` names the pieces.
"""

from __future__ import annotations

import numpy as np

from armlab.errors import ArmlabInputError

QUADRATURES = ("trapezoid", "simpson")


class MomentumGram:
    """Z and G of momentum data, node by node (pure NumPy, state in a flat array).

    Args:
        n: rows (joints).
        p: parameters.
        quadrature: ``"trapezoid"`` or ``"simpson"`` (module docstring).
    """

    def __init__(self, n: int, p: int, quadrature: str = "simpson"):
        if quadrature not in QUADRATURES:
            raise ArmlabInputError(f"unknown quadrature {quadrature!r}; choose from "
                                   f"{', '.join(QUADRATURES)}")
        self.n, self.p, self.quadrature = n, p, quadrature
        np_ = n * p
        sizes = [("W", 1), ("J", np_), ("A", n), ("mB", np_), ("mA", n), ("MBB", p * p),
                 ("MBA", p), ("pB", np_), ("pA", n), ("pD", np_), ("pk", n), ("MAA", 1),
                 ("K", 1)]
        self.slices = {}
        k = 0
        for name, size in sizes:
            self.slices[name] = slice(k, k + size)
            k += size
        self.size = k
        self._matrices = {"J", "mB", "pB", "pD"}

    def view(self, x, name):
        v = x[self.slices[name]]
        if name in self._matrices:
            return v.reshape(self.n, self.p)
        if name == "MBB":
            return v.reshape(self.p, self.p)
        return v

    def reset(self, Phi, D, known) -> np.ndarray:
        """The state at the window's start ``t0``: ``B(t0) = Phi(t0)``, ``A(t0) = 0``."""
        x = np.zeros(self.size)
        self.view(x, "pB")[:] = Phi
        self.view(x, "pD")[:] = D
        self.view(x, "pk")[:] = known
        return x

    def _add(self, x, w, B, A) -> None:
        """Welford: one node of weight ``w``."""
        W = x[0]
        W_new = W + w
        mB, mA = self.view(x, "mB"), self.view(x, "mA")
        dB = B - mB
        dA = A - mA
        f = w / W_new
        mB += f * dB
        mA += f * dA
        g = w * W / W_new
        self.view(x, "MBB")[:] += g * (dB.T @ dB)
        self.view(x, "MBA")[:] += g * (dB.T @ dA)
        self.view(x, "MAA")[:] += g * (dA @ dA)
        x[0] = W_new

    def step(self, x, h: float, end, tau, mid=None) -> None:
        """Advance ``x`` in place over one hold interval of length ``h``.

        Args:
            end: ``(Phi, D, known)`` at the interval's end.
            tau: the torque held over the interval.
            mid: ``(Phi, D, known)`` at its midpoint (required by ``"simpson"``).
        """
        Phi1, D1, k1 = end
        J, A = self.view(x, "J"), self.view(x, "A")
        pB, pA = self.view(x, "pB"), self.view(x, "pA")
        D0, k0 = self.view(x, "pD"), self.view(x, "pk")
        if self.quadrature == "trapezoid":
            self._add(x, 0.5 * h, pB, pA)
            J += 0.5 * h * (D0 + D1)
            A += h * tau - 0.5 * h * (k0 + k1)
            B1 = Phi1 - J
            self._add(x, 0.5 * h, B1, A)
        else:
            if mid is None:
                raise ArmlabInputError("simpson quadrature needs the midpoint sample")
            Phim, Dm, km = mid
            self._add(x, h / 6.0, pB, pA)
            Bm = Phim - (J + h / 24.0 * (5.0 * D0 + 8.0 * Dm - D1))
            Am = A + 0.5 * h * tau - h / 24.0 * (5.0 * k0 + 8.0 * km - k1)
            self._add(x, 4.0 * h / 6.0, Bm, Am)
            J += h / 6.0 * (D0 + 4.0 * Dm + D1)
            A += h * tau - h / 6.0 * (k0 + 4.0 * km + k1)
            B1 = Phi1 - J
            self._add(x, h / 6.0, B1, A)
        pB[:] = B1
        pA[:] = A
        D0[:] = D1
        k0[:] = k1
        self.view(x, "K")[:] += 1.0

    def gram(self, x) -> tuple[np.ndarray, np.ndarray, float]:
        """``(G, Z, W)`` of (4.16)-(4.17) over the window so far."""
        W = float(x[0])
        G = 2.0 * W * self.view(x, "MBB")
        return 0.5 * (G + G.T), 2.0 * W * self.view(x, "MBA").copy(), W

    def residual(self, x) -> tuple[float, int]:
        """``(S, m)``: ``S = 2W int |A - m_A|^2`` (the "Z" of the torque side with
        itself, so that ``(S - 2 th^T Z + th^T G th) / 2W`` is the identity's residual
        energy at ``th``) and ``m``, the number of scalar equations of the window: ``n``
        per quadrature node, less the ``n`` the means take."""
        nodes = int(round(float(self.view(x, "K")[0]))) * (2 if self.quadrature == "simpson"
                                                            else 1)
        return 2.0 * float(x[0]) * float(self.view(x, "MAA")[0]), self.n * nodes
