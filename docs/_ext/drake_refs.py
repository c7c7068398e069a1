"""Offline cross-references to pydrake's documentation.

Drake's Python API reference lives at https://drake.mit.edu/pydrake/, one page per
module (``pydrake.systems.framework.html``) with one anchor per object
(``#pydrake.systems.framework.LeafSystem``). The docs build has no network, so
intersphinx cannot fetch Drake's ``objects.inv``. Instead this extension resolves
every Python cross-reference that names a pydrake object -- written out in a
docstring (``:class:`pydrake.systems.framework.LeafSystem```) or produced by autodoc
from a type hint -- against the *installed* pydrake: the name is imported, and only a
name that exists gets a link, to the page of the module it is imported from. A
reference to a pydrake name that does not exist is a warning (so ``-W`` fails the
build), as is any unresolved reference to an ``armlab.`` object.

A short name in a type hint (``MultibodyPlant`` in a module that did
``from pydrake.multibody.plant import MultibodyPlant``) is looked up in the module
being documented. So is a short name of an armlab object that the module imports
from another armlab module (``:class:`ArmRegressor``` in a module that imported it):
the reference goes to where the object is documented.
"""

from __future__ import annotations

import importlib
import inspect
import re

from docutils import nodes
from sphinx.util import logging

logger = logging.getLogger(__name__)

DRAKE_URL = "https://drake.mit.edu/pydrake/"
# a template instantiation's suffix, e.g. MultibodyPlant_[float] -> MultibodyPlant
_TEMPLATE = re.compile(r"_\[[^\]]*\]$")


def _resolve(dotted: str):
    """The object named by a dotted path, or None."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for p in parts[i:]:
                obj = getattr(obj, p)
        except AttributeError:
            return None
        return obj
    return None


def _public_module(dotted: str) -> str | None:
    """The documented pydrake module that holds ``dotted`` (the longest importable
    prefix that is a module)."""
    parts = dotted.split(".")
    for i in range(len(parts) - 1, 0, -1):
        name = ".".join(parts[:i])
        try:
            importlib.import_module(name)
        except ImportError:
            continue
        return name
    return None


def drake_target(target: str, module: str | None) -> str | None:
    """The fully qualified pydrake name a reference target stands for, or None."""
    target = _TEMPLATE.sub("", target.lstrip("~."))
    if target.startswith("pydrake."):
        return target
    if module:
        head, _, rest = target.partition(".")
        mod = _resolve(module)
        obj = getattr(mod, head, None) if mod is not None else None
        owner = getattr(obj, "__module__", None) or ""
        if obj is not None and owner.startswith("pydrake"):
            name = f"{owner}.{getattr(obj, '__name__', head)}"
            return _TEMPLATE.sub("", name + (f".{rest}" if rest else ""))
    return None


def drake_url(name: str) -> str | None:
    """The URL of pydrake object ``name`` in Drake's reference, if the object exists."""
    if _resolve(name) is None:
        return None
    module = _public_module(name)
    if module is None:
        return None
    return f"{DRAKE_URL}{module}.html#{name}"


def _imported_armlab_target(target: str, module: str | None) -> str | None:
    """The documented name of an armlab object that ``module`` imported as ``target``."""
    if not module:
        return None
    head, _, rest = target.lstrip("~.").partition(".")
    mod = _resolve(module)
    obj = getattr(mod, head, None) if mod is not None else None
    if obj is None:
        return None
    if inspect.ismodule(obj):
        name = obj.__name__
    else:
        owner = getattr(obj, "__module__", None) or ""
        if not owner.startswith("armlab") or owner == module:
            return None
        name = f"{owner}.{getattr(obj, '__qualname__', head)}"
    if not name.startswith("armlab"):
        return None
    return name + (f".{rest}" if rest else "")


def _missing_reference(app, env, node, contnode):
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    imported = _imported_armlab_target(target, node.get("py:module"))
    if imported is not None and imported != target:
        retry = node.deepcopy()
        retry["reftarget"] = imported
        found = env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder,
                                                  node["reftype"], imported, retry,
                                                  contnode)
        if found is not None:
            return found
    name = drake_target(target, node.get("py:module"))
    if name is not None:
        url = drake_url(name)
        if url is not None:
            ref = nodes.reference("", "", internal=False, refuri=url,
                                  reftitle=f"(in Drake) {name}")
            ref.append(contnode)
            return ref
        logger.warning("pydrake has no %r (reference %r)", name, target,
                       location=node, type="drake_refs")
        return None
    bare = target.lstrip("~.")
    if bare.startswith("armlab.") and not any(p.startswith("_") for p in bare.split(".")):
        logger.warning("unresolved reference to %r", target, location=node,
                       type="armlab_refs")
    return None


def setup(app):
    # after the Python domain, before the default "reference target not found"
    app.connect("missing-reference", _missing_reference, priority=600)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
