"""URDF text as the registered arms load it: continuous joints bounded, joint names distinct from link names.

A continuous joint has two configuration coordinates in Pinocchio (``cos``, ``sin``) and one in MuJoCo. The
registered arms are loaded with each continuous joint turned into a revolute joint limited to
``[-CONTINUOUS_LIMIT, CONTINUOUS_LIMIT]`` (two turns each way, as the UR URDFs do): then ``nq = nv``, both
simulators have the same coordinates, and the joint limit leaves have a range to work with.

A joint that has the name of a link (the SO-ARM100's ``gripper``) makes Pinocchio's frame look-ups by name
ambiguous (reducing the model to lock it fails); such a joint is renamed ``{name}_joint`` everywhere in the
file (joints, mimic and transmission references).

An arm whose URDF faces another way than the others at the middle of its base joint's range (the SO-ARM100
faces ``-y``) is mounted turned about the world ``z`` axis: :func:`mount` adds a link ``MOUNT_LINK`` as the
new root, holding the old root by a fixed joint whose origin is that yaw. The arm's links, their frames and
their geometry are unchanged; only where the base stands in the world changes, for Pinocchio and MuJoCo
alike.
"""

from __future__ import annotations

import math
from pathlib import Path
from xml.etree import ElementTree

CONTINUOUS_LIMIT = 2.0 * math.pi
"""Position limit [rad] given to a continuous joint (both ways)."""
MOUNT_LINK = "mount"
"""Name of the root link that :func:`mount` adds (held by the fixed joint ``mount_joint``)."""


def bounded_urdf(path: str | Path, mount_yaw: float = 0.0) -> ElementTree.Element:
    """Parse the URDF ``path`` and return its root with every continuous joint made revolute.

    The joint keeps its velocity and effort limits; ``lower``/``upper`` become ``-/+``
    :data:`CONTINUOUS_LIMIT`. A nonzero ``mount_yaw`` [rad] turns the arm about the world ``z`` axis
    (:func:`mount`).
    """
    root = ElementTree.parse(path).getroot()
    rename_clashing_joints(root)
    if mount_yaw != 0.0:
        mount(root, mount_yaw)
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


def bounded_urdf_text(path: str | Path, mount_yaw: float = 0.0) -> str:
    """Return :func:`bounded_urdf` as a string."""
    return ElementTree.tostring(bounded_urdf(path, mount_yaw), encoding="unicode")


def mount(root: ElementTree.Element, yaw: float) -> str:
    """Stand the robot of ``root`` on a new root link turned ``yaw`` [rad] about ``z``; return the old root.

    The new link :data:`MOUNT_LINK` (no geometry, no inertia) becomes the root; a fixed joint ``mount_joint``
    with origin ``rpy = (0, 0, yaw)`` holds the old root link.

    Raises:
        ValueError: the file has no single root link, or already has a link named :data:`MOUNT_LINK`.

    """
    links = [link.get("name") for link in root.findall("link")]
    children = {child.get("link") for child in root.iter("child")}
    roots = [name for name in links if name not in children]
    if len(roots) != 1 or MOUNT_LINK in links:
        raise ValueError(f"cannot mount a URDF with root links {roots} (links: {links})")
    ElementTree.SubElement(root, "link", {"name": MOUNT_LINK})
    joint = ElementTree.SubElement(root, "joint", {"name": f"{MOUNT_LINK}_joint", "type": "fixed"})
    ElementTree.SubElement(joint, "origin", {"xyz": "0 0 0", "rpy": f"0 0 {yaw!r}"})
    ElementTree.SubElement(joint, "parent", {"link": MOUNT_LINK})
    ElementTree.SubElement(joint, "child", {"link": roots[0]})
    return roots[0]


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
