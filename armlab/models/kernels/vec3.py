"""3-vector primitives of the compiled kernels, inlined into every caller.

3-vectors are tuples (Numba keeps them in registers). A joint frame sits at P in its
parent's, rotated by R0 Rz(q) (:mod:`armlab.models.kernels.chain`); :func:`to_child`
and :func:`to_parent` apply that rotation with c, s = cos q, sin q.
"""

from __future__ import annotations

from armlab.models.numba_cache import njit


@njit(cache=True, inline="always")
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, inline="always")
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, inline="always")
def scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


@njit(cache=True, inline="always")
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, inline="always")
def mat(R, x):
    """R x for a 3x3 array R."""
    return (R[0, 0] * x[0] + R[0, 1] * x[1] + R[0, 2] * x[2],
            R[1, 0] * x[0] + R[1, 1] * x[1] + R[1, 2] * x[2],
            R[2, 0] * x[0] + R[2, 1] * x[1] + R[2, 2] * x[2])


@njit(cache=True, inline="always")
def mat_T(R, x):
    """R^T x for a 3x3 array R."""
    return (R[0, 0] * x[0] + R[1, 0] * x[1] + R[2, 0] * x[2],
            R[0, 1] * x[0] + R[1, 1] * x[1] + R[2, 1] * x[2],
            R[0, 2] * x[0] + R[1, 2] * x[1] + R[2, 2] * x[2])


@njit(cache=True, inline="always")
def rot_z(c, s, x):
    """Rz(q) x, with c, s = cos q, sin q."""
    return (c * x[0] - s * x[1], s * x[0] + c * x[1], x[2])


@njit(cache=True, inline="always")
def to_child(R0, c, s, x):
    """(R0 Rz(q))^T x: a parent-frame vector in the child frame."""
    y = mat_T(R0, x)
    return (c * y[0] + s * y[1], c * y[1] - s * y[0], y[2])


@njit(cache=True, inline="always")
def to_parent(R0, c, s, x):
    """(R0 Rz(q)) x: a child-frame vector in the parent frame."""
    return mat(R0, rot_z(c, s, x))


@njit(cache=True, inline="always")
def get(X, i):
    """Row i of an (n, 3) array as a 3-vector."""
    return (X[i, 0], X[i, 1], X[i, 2])


@njit(cache=True, inline="always")
def put(X, i, x):
    """Row i of an (n, 3) array <- the 3-vector x."""
    X[i, 0] = x[0]
    X[i, 1] = x[1]
    X[i, 2] = x[2]


@njit(cache=True, inline="always")
def get_lane(X, i, t):
    """X[i, t] of an (n, T, 3) array (joint i, tangent lane t) as a 3-vector."""
    return (X[i, t, 0], X[i, t, 1], X[i, t, 2])


@njit(cache=True, inline="always")
def put_lane(X, i, t, x):
    X[i, t, 0] = x[0]
    X[i, t, 1] = x[1]
    X[i, t, 2] = x[2]
