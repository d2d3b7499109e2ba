"""URDF text as the registered arms load it: continuous joints bounded, joint names distinct from link names.

A continuous joint has two configuration coordinates in Pinocchio (``cos``, ``sin``) and one in MuJoCo. The
registered arms are loaded with each continuous joint turned into a revolute joint limited to
``[-CONTINUOUS_LIMIT, CONTINUOUS_LIMIT]`` (two turns each way, as the UR URDFs do): then ``nq = nv``, both
simulators have the same coordinates, and the joint limit leaves have a range to work with.

A joint that has the name of a link (the SO-ARM100's ``gripper``) makes Pinocchio's frame look-ups by name
ambiguous (reducing the model to lock it fails); such a joint is renamed ``{name}_joint`` everywhere in the
file (joints, mimic and transmission references).
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.etree import ElementTree

CONTINUOUS_LIMIT = 2.0 * math.pi
"""Position limit [rad] given to a continuous joint (both ways)."""


def bounded_urdf(path: str | Path) -> ElementTree.Element:
    """Parse the URDF ``path`` and return its root with every continuous joint made revolute.

    The joint keeps its velocity and effort limits; ``lower``/``upper`` become ``-/+``
    :data:`CONTINUOUS_LIMIT`.
    """
    root = ElementTree.parse(path).getroot()
    rename_clashing_joints(root)
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ElementTree.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", repr(-CONTINUOUS_LIMIT))
        limit.set("upper", repr(CONTINUOUS_LIMIT))
    return root


def bounded_urdf_text(path: str | Path) -> str:
    """Return :func:`bounded_urdf` as a string."""
    return ElementTree.tostring(bounded_urdf(path), encoding="unicode")


def rename_clashing_joints(root: ElementTree.Element) -> dict[str, str]:
    """Rename every joint whose name is also a link name to ``{name}_joint``; return ``{old: new}``."""
    links = {link.get("name") for link in root.findall("link")}
    renamed = {}
    for joint in root.findall("joint"):
        name = joint.get("name")
        if name in links:
            renamed[name] = f"{name}_joint"
    for element in root.iter():
        if element.tag == "joint" and element.get("name") in renamed:
            element.set("name", renamed[element.get("name")])
        elif element.tag == "mimic" and element.get("joint") in renamed:
            element.set("joint", renamed[element.get("joint")])
    return renamed
