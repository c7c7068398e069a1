"""Independent Euler-Lagrange model of a serial arm: the test oracle of Sec. 2.2.1.

Written from the seed's method alone, with no Drake or Pinocchio dynamics: the URDF
is read with ElementTree, link frames are chained with homogeneous transforms, and

* M(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i            (2.2)
* G_k = dP/dq_k with P = sum_i m_i g^T r_ci + 1/2 k_eq x^2            (2.3), (2.6)
* c_ijk = 1/2 (d d_kj/dq_i + d d_ki/dq_j - d d_ij/dq_k),
  C_kj = sum_i c_ijk qd_i                                            (2.7)-(2.8)

The partial derivatives dM/dq_k are *exact*: for revolute joint k upstream of a
point p, dp/dq_k = z_k x (p - o_k), dz_j/dq_k = z_k x z_j (k upstream of j) and
d(R I R^T)/dq_k = [z_k] R I R^T - R I R^T [z_k]; for a prismatic joint k,
dp/dq_k = z_k and neither axes nor inertias turn. No finite differences anywhere, so
the oracle agrees with the libraries to round-off (about 1e-14), not to 1e-6.

The sums run over rigid bodies, not URDF links: links hung by fixed joints (a flange,
sensors, a locked hand) are summed once into the body that carries them, by the
parallel-axis theorem, so a locked hand of many links costs nothing per state.

This module is for verification only; nothing in armlab's controllers uses it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(t) for t in (text or default).split()])


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' formula."""
    k = axis / np.linalg.norm(axis)
    K = _skew(k)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ten times more on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


@dataclass
class _Joint:
    name: str
    parent: str
    child: str
    R: np.ndarray      # fixed rotation parent -> joint frame
    p: np.ndarray      # fixed translation
    axis: np.ndarray   # in joint frame
    revolute: bool


@dataclass
class _Inertial:
    mass: float
    com: np.ndarray    # in link frame
    R: np.ndarray      # inertial frame orientation in link frame
    I: np.ndarray      # about the COM, in the inertial frame


class LagrangeArm:
    """Euler-Lagrange dynamics of the chain of ``joint_names`` in a URDF.

    Args:
        urdf_text: URDF XML.
        joint_names: the moving (revolute or prismatic) joints, in generalized-coordinate
                order.
        gravity: magnitude of g along -z of the URDF root frame.
        spring: optional ``(k_eq, x0, a, b, psi_sign, index)`` for the S1 spring of
            (2.3)-(2.4) acting on coordinate ``index``.
    """

    def __init__(self, urdf_text: str, joint_names, gravity: float = 9.81, spring=None):
        root = ET.fromstring(urdf_text)
        self.joint_names = list(joint_names)
        self.n = len(self.joint_names)
        self.g = np.array([0.0, 0.0, -gravity])
        self.spring = spring
        joints = {}
        for el in root.findall("joint"):
            origin = el.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
            rpy = _floats(origin.get("rpy") if origin is not None else None, "0 0 0")
            axis_el = el.find("axis")
            joints[el.find("child").get("link")] = _Joint(
                name=el.get("name"), parent=el.find("parent").get("link"),
                child=el.find("child").get("link"), R=_rpy(*rpy), p=xyz,
                axis=_floats(axis_el.get("xyz") if axis_el is not None else None, "1 0 0"),
                revolute=el.get("type") in ("revolute", "continuous"),
            )
        self._joint_of_child = joints
        self._inertials = {}
        for el in root.findall("link"):
            inertial = el.find("inertial")
            if inertial is None:
                continue
            origin = inertial.find("origin")
            xyz = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
            rpy = _floats(origin.get("rpy") if origin is not None else None, "0 0 0")
            i = inertial.find("inertia").attrib
            I = np.array([
                [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
            ])
            self._inertials[el.get("name")] = _Inertial(
                float(inertial.find("mass").get("value")), xyz, _rpy(*rpy), I)
        self._inertials = self._lumped(joints, set(self.joint_names))
        self._dM_key, self._dM = None, None
        # The links whose pose depends on q: descendants of the chain's first joint.
        self._order = []   # links in topological order, from the root outwards
        children = {}
        for j in joints.values():
            children.setdefault(j.parent, []).append(j.child)
        roots = [l for l in children if l not in joints]
        stack = list(reversed(roots))
        while stack:
            link = stack.pop()
            self._order.append(link)
            stack.extend(reversed(children.get(link, [])))
        index = {n: k for k, n in enumerate(self.joint_names)}
        self._coord = {j.child: index[j.name] for j in joints.values() if j.name in index}
        self._revolute = np.ones(self.n, dtype=bool)
        for j in joints.values():
            if j.name in index:
                self._revolute[index[j.name]] = j.revolute
        # upstream coordinates of every link (ordered root -> tip)
        self._upstream = {}
        for link in self._order:
            j = joints.get(link)
            up = [] if j is None else list(self._upstream[j.parent])
            if link in self._coord:
                up.append(self._coord[link])
            self._upstream[link] = up

    @staticmethod
    def _pose_in_body(joints, link: str, moving: set) -> tuple[str, np.ndarray, np.ndarray]:
        """The rigid body ``link`` belongs to (the nearest link at or above it whose
        parent joint moves, or the root) and the link's pose in that body's frame."""
        R, p = np.eye(3), np.zeros(3)
        while link in joints and joints[link].name not in moving:
            j = joints[link]
            R, p = j.R @ R, j.R @ p + j.p
            link = j.parent
        return link, R, p

    def _lumped(self, joints, moving: set) -> dict:
        """One inertial per rigid body: links hung by fixed joints (flanges, sensors, a
        locked hand of many fingers) are summed into the body that carries them, by
        the parallel-axis theorem; M, G and dM/dq are sums over bodies, so this is
        exact, and the per-state cost scales with the chain's joints, not the file's
        links."""
        parts: dict[str, list] = {}
        for name, inertial in self._inertials.items():
            body, R, p = self._pose_in_body(joints, name, moving)
            parts.setdefault(body, []).append(
                (inertial.mass, R @ inertial.com + p, (R @ inertial.R) @ inertial.I
                 @ (R @ inertial.R).T))
        out = {}
        for body, items in parts.items():
            mass = sum(m for m, _, _ in items)
            com = (sum(m * c for m, c, _ in items) / mass if mass > 0
                   else np.zeros(3))
            I = np.zeros((3, 3))
            for m, c, Ic in items:
                d = c - com
                I += Ic + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
            out[body] = _Inertial(mass, com, np.eye(3), I)
        return out

    def _kinematics(self, q):
        """World pose of every link, and axis z_k / origin o_k of every coordinate."""
        R = {}
        p = {}
        z = np.zeros((self.n, 3))
        o = np.zeros((self.n, 3))
        for link in self._order:
            j = self._joint_of_child.get(link)
            if j is None:
                R[link], p[link] = np.eye(3), np.zeros(3)
                continue
            Rj = R[j.parent] @ j.R
            pj = R[j.parent] @ j.p + p[j.parent]
            if link in self._coord:
                k = self._coord[link]
                z[k] = Rj @ (j.axis / np.linalg.norm(j.axis))
                o[k] = pj
                if j.revolute:
                    Rj = Rj @ _axis_angle(j.axis, q[k])
                else:  # prismatic: the child frame slides along the axis by q_k
                    pj = pj + z[k] * q[k]
            R[link], p[link] = Rj, pj
        return R, p, z, o

    def _terms(self, q, derivatives: bool):
        q = np.asarray(q, dtype=float)
        R, p, z, o = self._kinematics(q)
        n = self.n
        M = np.zeros((n, n))
        dM = np.zeros((n, n, n)) if derivatives else None  # dM[k] = dM/dq_k
        G = np.zeros(n)
        rev = self._revolute
        for link, inertial in self._inertials.items():
            up = self._upstream.get(link, [])
            if not up:
                continue
            m = inertial.mass
            pc = R[link] @ inertial.com + p[link]
            Rc = R[link] @ inertial.R
            Iw = Rc @ inertial.I @ Rc.T
            Jv = np.zeros((3, n))
            Jw = np.zeros((3, n))
            for j in up:
                if rev[j]:
                    Jv[:, j] = _cross(z[j], pc - o[j])
                    Jw[:, j] = z[j]
                else:
                    Jv[:, j] = z[j]
            M += m * Jv.T @ Jv + Jw.T @ Iw @ Jw
            G -= m * (self.g @ Jv)
            if not derivatives:
                continue
            for pos_k, k in enumerate(up):
                # a revolute q_k turns everything downstream about (o_k, z_k); a
                # prismatic one translates it along z_k
                dpc = _cross(z[k], pc - o[k]) if rev[k] else z[k]
                dJv = np.zeros((3, n))
                dJw = np.zeros((3, n))
                for pos_j, j in enumerate(up):
                    if pos_k < pos_j:       # joint k moves joint j's axis and origin
                        dz = _cross(z[k], z[j]) if rev[k] else np.zeros(3)
                        do = _cross(z[k], o[j] - o[k]) if rev[k] else z[k]
                    else:
                        dz = np.zeros(3)
                        do = np.zeros(3)
                    if rev[j]:
                        dJv[:, j] = _cross(dz, pc - o[j]) + _cross(z[j], dpc - do)
                        dJw[:, j] = dz
                    else:
                        dJv[:, j] = dz
                if rev[k]:
                    Zk = _skew(z[k])
                    dIw = Zk @ Iw - Iw @ Zk
                else:
                    dIw = np.zeros((3, 3))
                dM[k] += m * (dJv.T @ Jv + Jv.T @ dJv) + dJw.T @ Iw @ Jw \
                    + Jw.T @ dIw @ Jw + Jw.T @ Iw @ dJw
        if self.spring is not None:
            G[self.spring[5]] += self._spring_dP(q[self.spring[5]])
        return M, dM, G

    def _spring_dP(self, q2: float) -> float:
        k_eq, x0, a, b, psi_sign, _ = self.spring
        theta = 0.5 * math.pi + psi_sign * q2
        L = math.sqrt(a * a + b * b - 2.0 * a * b * math.cos(theta))
        dL_dq2 = a * b * math.sin(theta) / L * psi_sign
        return k_eq * (x0 - L) * (-dL_dq2)

    def mass_matrix(self, q) -> np.ndarray:
        """M(q) of (2.2)."""
        return self._terms(q, False)[0]

    def gravity(self, q) -> np.ndarray:
        """G(q) = dP/dq of (2.6), spring included when given."""
        return self._terms(q, False)[2]

    def mass_matrix_derivatives(self, q) -> np.ndarray:
        """dM/dq as an array D with D[k] = dM/dq_k, exact (the last q's is kept:
        C and Mdot at one state both need it)."""
        key = np.asarray(q, dtype=float).tobytes()
        if self._dM_key != key:
            self._dM_key, self._dM = key, self._terms(q, True)[1]
        return self._dM.copy()

    def coriolis_matrix(self, q, v) -> np.ndarray:
        """C(q, qd) of (2.8) from the Christoffel symbols (2.7)."""
        dM = self.mass_matrix_derivatives(q)
        v = np.asarray(v, dtype=float)
        # c[i, j, k] = 1/2 (dM[i][k, j] + dM[j][k, i] - dM[k][i, j])
        c = 0.5 * (np.einsum("ikj->ijk", dM) + np.einsum("jki->ijk", dM)
                   - np.einsum("kij->ijk", dM))
        return np.einsum("ijk,i->kj", c, v)

    def mass_matrix_dot(self, q, v) -> np.ndarray:
        """dM/dt = sum_k dM/dq_k qd_k."""
        return np.einsum("kij,k->ij", self.mass_matrix_derivatives(q), np.asarray(v, float))

    def inverse_dynamics(self, q, v, a) -> np.ndarray:
        """tau = M qdd + C qd + G of (2.5)."""
        M, dM, G = self._terms(q, True)
        return M @ a + self.coriolis_matrix(q, v) @ v + G
