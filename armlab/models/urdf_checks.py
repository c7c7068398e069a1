"""The per-element checks of a URDF chain (:mod:`armlab.models.urdf_chain`).

Each check raises one :class:`~armlab.errors.ArmlabInputError` line that names the
file, the element and the offending value, so that no parser (ElementTree, Drake,
Pinocchio) ever sees a number it would turn into a traceback or, worse, accept:

* every ``<origin xyz rpy>`` and ``<axis xyz>`` of a kept element is three finite
  numbers, and a moving joint's axis is not zero;
* a moving joint's ``<limit>`` is there (revolute, prismatic), its range finite and
  not empty, its ``effort`` and ``velocity`` finite and >= 0;
* ``<dynamics damping friction>`` are finite and >= 0 (a negative damping feeds
  energy in: no physical joint does);
* a link's mass is finite and >= 0, its inertia positive semi-definite and within
  the triangle inequality, and zero when the mass is zero (Drake's parser reads a
  massless link with an inertia as a 1 kg body, Pinocchio as a massless one);
* no ``<mimic>`` on the chain, nor a joint off the chain mimicking one on it.

**Effort or velocity 0.** The URDF requires both attributes; exporters (the
SolidWorks one, say) write ``0`` where the designer gave none, and a literal zero
would make the joint immovable (Drake then drops its actuator). armlab reads 0 as
*unspecified*: no limit (:data:`UNLIMITED` in the text), reported as unbounded.

**Mimic joints are refused, not modelled.** A mimic joint removes a degree of
freedom: the chain's coordinates would no longer be its joints, and every model
armlab builds from one text (the compiled kernels, the Euler-Lagrange oracle, the
controllers' regressors, the per-joint actuators) assumes one independent,
actuated coordinate per moving joint. Refusing keeps them all right; the user can
end the chain before the mimic joint or remove the tag.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from armlab.errors import ArmlabInputError

#: Effort / velocity limit written where the URDF gives none (or 0, "unspecified").
UNLIMITED = 1e9
MOVING = ("revolute", "continuous", "prismatic")


def triple(el: ET.Element | None, attr: str, label: str, where: str,
           default: str = "0 0 0") -> np.ndarray:
    """Three finite numbers from ``el.attr``, or a one-line error naming them."""
    raw = default if el is None or el.get(attr) is None else el.get(attr)
    try:
        values = [float(t) for t in raw.split()]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ArmlabInputError(f"URDF {label!r}: {where} <{el.tag} {attr}={raw!r}> is not "
                               "three finite numbers")
    return np.array(values)


def number(el: ET.Element, attr: str, label: str, where: str, default: str | None = None,
           nonnegative: bool = False) -> float:
    """A finite number from ``el.attr`` (>= 0 with ``nonnegative``), or one line."""
    raw = el.get(attr, default)
    try:
        value = float(raw)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or (nonnegative and value < 0):
        need = "a finite number >= 0" if nonnegative else "a finite number"
        raise ArmlabInputError(f"URDF {label!r}: {where} <{el.tag} {attr}={raw!r}> is not "
                               f"{need}")
    return value


def check_joint_numbers(joint: ET.Element, label: str) -> None:
    """Origin, axis, limit and dynamics of a kept joint (module docstring)."""
    where = f"joint {joint.get('name')!r}"
    origin = joint.find("origin")
    triple(origin, "xyz", label, where)
    triple(origin, "rpy", label, where)
    if joint.get("type") not in MOVING:
        return
    axis = joint.find("axis")
    if not np.any(triple(axis, "xyz", label, where, default="1 0 0")):
        raise ArmlabInputError(f"URDF {label!r}: {where} has a zero axis "
                               f"<axis xyz={axis.get('xyz')!r}>")
    limit = joint.find("limit")
    if limit is not None:
        for attr in ("effort", "velocity"):
            if limit.get(attr) is not None:
                number(limit, attr, label, where, nonnegative=True)
    dynamics = joint.find("dynamics")
    if dynamics is not None:
        for attr in ("damping", "friction"):
            number(dynamics, attr, label, where, default="0", nonnegative=True)


def limit_check(joint: ET.Element, label: str) -> None:
    """A chain joint's type and ``<limit>`` (module docstring)."""
    name, jtype = joint.get("name"), joint.get("type")
    if jtype in ("floating", "planar"):
        raise ArmlabInputError(f"URDF {label!r}: joint {name!r} on the chain is {jtype}: "
                               "armlab needs a serial chain of revolute or prismatic joints")
    if jtype in MOVING and joint.find("mimic") is not None:
        raise ArmlabInputError(
            f"URDF {label!r}: joint {name!r} on the chain mimics joint "
            f"{joint.find('mimic').get('joint')!r} (<mimic>): armlab models independent "
            "joints only; end the chain before it or remove the <mimic>")
    check_joint_numbers(joint, label)
    if jtype not in ("revolute", "prismatic"):
        return
    limit = joint.find("limit")
    if limit is None:
        raise ArmlabInputError(f"URDF {label!r}: {jtype} joint {name!r} has no <limit> "
                               "(its range, effort and velocity limits)")
    try:
        lo, hi = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    except ValueError:
        raise ArmlabInputError(f"URDF {label!r}: joint {name!r} has a non-numeric "
                               "limit") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise ArmlabInputError(f"URDF {label!r}: joint {name!r} has an empty or invalid "
                               f"range [{limit.get('lower')}, {limit.get('upper')}]")
    if limit.get("effort") is None:
        raise ArmlabInputError(f"URDF {label!r}: joint {name!r} has no effort limit")


def mimic_check(joints, on_chain: set[str], label: str) -> None:
    """A kept joint off the chain that mimics a chain joint would be locked at zero
    while its leader moves: refused (module docstring)."""
    for j in joints:
        mimic = j.find("mimic")
        if mimic is not None and j.get("name") not in on_chain \
                and mimic.get("joint") in on_chain:
            raise ArmlabInputError(
                f"URDF {label!r}: joint {j.get('name')!r} mimics chain joint "
                f"{mimic.get('joint')!r} (<mimic>): armlab would lock it at zero while "
                "its leader moves; remove the <mimic> or the joint")


def with_unspecified_limits(joint: ET.Element) -> ET.Element:
    """``joint`` with an effort or velocity limit of 0 (unspecified) written as
    :data:`UNLIMITED` (module docstring); other limits verbatim."""
    limit = joint.find("limit")
    if limit is None:
        return joint
    for attr in ("effort", "velocity"):
        if limit.get(attr) is not None and float(limit.get(attr)) == 0.0:
            limit.set(attr, repr(UNLIMITED))
    return joint


def visual_check(visual: ET.Element, link: str, label: str) -> None:
    """A kept ``<visual>``'s origin (pictures and replays draw it)."""
    triple(visual.find("origin"), "xyz", label, f"link {link!r} visual")
    triple(visual.find("origin"), "rpy", label, f"link {link!r} visual")


def inertial_check(link: ET.Element, label: str) -> None:
    """Mass, centre of mass and inertia of a kept link (module docstring)."""
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = link.get("name")
    origin = inertial.find("origin")
    triple(origin, "xyz", label, f"link {name!r} inertial")
    triple(origin, "rpy", label, f"link {name!r} inertial")
    mass_el, inertia_el = inertial.find("mass"), inertial.find("inertia")
    try:
        mass = float(mass_el.get("value")) if mass_el is not None else 0.0
        keys = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        vals = {k: float(inertia_el.get(k, "0")) if inertia_el is not None else 0.0
                for k in keys}
    except (TypeError, ValueError):
        raise ArmlabInputError(f"URDF {label!r}: link {name!r} has a non-numeric "
                               "inertial") from None
    if not math.isfinite(mass) or mass < 0:
        raise ArmlabInputError(f"URDF {label!r}: link {name!r} has mass {mass!r} kg "
                               "(must be finite and >= 0)")
    I = np.array([[vals["ixx"], vals["ixy"], vals["ixz"]],
                  [vals["ixy"], vals["iyy"], vals["iyz"]],
                  [vals["ixz"], vals["iyz"], vals["izz"]]])
    if not np.all(np.isfinite(I)):
        raise ArmlabInputError(f"URDF {label!r}: link {name!r} has a non-finite inertia")
    if mass == 0.0 and np.any(I != 0.0):
        # no body turns without mass; Drake's parser and Pinocchio read this apart
        raise ArmlabInputError(
            f"URDF {label!r}: link {name!r} has mass {mass_el.get('value')!r} kg but a "
            f"non-zero inertia (ixx={vals['ixx']!r}): no body has rotational inertia "
            "without mass; give its mass or zero its inertia")
    eig = np.linalg.eigvalsh(I)
    tol = 1e-12 * max(1.0, float(np.abs(eig).max()))
    triangle = all(eig[i] + eig[j] >= eig[k] - tol
                   for i, j, k in ((0, 1, 2), (0, 2, 1), (1, 2, 0)))
    if eig[0] < -tol or not triangle:
        raise ArmlabInputError(
            f"URDF {label!r}: link {name!r} has an inertia that is not positive definite "
            f"or breaks the triangle inequality (principal moments "
            f"{', '.join(f'{e:.4g}' for e in eig)} kg m^2)")
