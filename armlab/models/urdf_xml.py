"""URDF text as XML: parsing with one-line errors, and the elements armlab writes into
the URDFs it generates (the Baxter file, an arm's chain)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from armlab.errors import ArmlabInputError


def parse_urdf_text(text: str, label: str = "<string>") -> ET.Element:
    """The ``<robot>`` element of URDF ``text``, or a one-line error naming ``label``."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ArmlabInputError(f"URDF {label!r} is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise ArmlabInputError(f"URDF {label!r} has root element <{root.tag}>, not <robot>")
    return root


def transmission(joint: str, name: str, actuator: str) -> ET.Element:
    """A simple effort transmission of ``joint`` (reduction 1): what Drake's parser reads
    as the joint's actuator."""
    tr = ET.Element("transmission", {"name": name})
    ET.SubElement(tr, "type").text = "transmission_interface/SimpleTransmission"
    j = ET.SubElement(tr, "joint", {"name": joint})
    ET.SubElement(j, "hardwareInterface").text = "EffortJointInterface"
    act = ET.SubElement(tr, "actuator", {"name": actuator})
    ET.SubElement(act, "mechanicalReduction").text = "1"
    return tr
