"""Continuous joints read as revolute ones: Pinocchio gives a URDF ``continuous`` joint two configuration
coordinates (cos θ, sin θ; nq = 2, nv = 1), which no scene's ``q0``, no limit ratio and no peer's model expects
of a joint. The suite reads each as a revolute joint limited to ±``CONTINUOUS_RANGE_RAD`` (a full turn either
way from zero: further than any path here travels), keeping its ``<limit velocity effort>``; the same text
feeds Pinocchio, the conformance check and the Drake peers, so every method sees the same joint and limits.

May import: the standard library only.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

CONTINUOUS_RANGE_RAD = 2 * math.pi


def continuous_joints(text: str) -> tuple[str, ...]:
    """The names of the URDF's continuous joints, in file order."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return ()
    return tuple(j.get("name", "") for j in root.findall("joint") if j.get("type") == "continuous")


def continuous_as_revolute(text: str) -> str:
    """The URDF ``text`` with every continuous joint a revolute one within ±CONTINUOUS_RANGE_RAD (its velocity
    and effort limits kept; 0 where it gave none, as URDF does); the text unchanged if it has none."""
    if not continuous_joints(text):
        return text
    root = ET.fromstring(text)
    for joint in root.findall("joint"):
        if joint.get("type") != "continuous":
            continue
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:
            limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
        limit.set("lower", repr(-CONTINUOUS_RANGE_RAD))
        limit.set("upper", repr(CONTINUOUS_RANGE_RAD))
    return ET.tostring(root, encoding="unicode")
