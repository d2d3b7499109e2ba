"""Self-collision pairs of a robot loaded from a URDF: from its SRDF, or found by sampling.

Without an SRDF the pairs are chosen as MoveIt's collision-matrix generator does: every pair of collision
objects on different links is a candidate, and a pair is dropped (with its reason) when

- its links are *adjacent* (one joint connects them) or *rigid* (no joint moves one against the other),
- it is in contact at ``home`` (the controller could not start clear of it), or
- it is in contact in at least :data:`ALWAYS` of :data:`SAMPLES` seeded random configurations (links that
  overlap by design, whatever the joints do).

Contacts are coal collision checks on the convex hulls the controller measures. The other pairs are kept: the
controller keeps them apart (a pair that is sometimes in contact is the reason to avoid self-collision).
"""

from __future__ import annotations

from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pinocchio as pin

from robots.urdf_file import RobotFileError, UrdfDocument

SAMPLES = 300
"""Random configurations checked for contacts."""
ALWAYS = 0.95
"""Fraction of the samples in contact above which a pair counts as always in contact."""
SEED = 0


class SrdfError(RobotFileError):
    """An SRDF file that is missing or malformed."""


def read_srdf(path: str | Path) -> tuple[ElementTree.Element, dict[str, float]]:
    """Check the SRDF at ``path``; return its root and the joint values of its first ``<group_state>``.

    Raises:
        SrdfError: the file is missing, not XML, not a ``<robot>``, or a group state value is not a number.

    """
    path = Path(path)
    try:
        root = ElementTree.fromstring(path.read_bytes())
    except OSError as error:
        raise SrdfError(path, f"cannot read the SRDF: {error.strerror or error}") from None
    except ElementTree.ParseError as error:
        raise SrdfError(path, f"malformed SRDF (not XML): {error}") from None
    if root.tag != "robot":
        raise SrdfError(path, f"the root element is <{root.tag}>, an SRDF's is <robot>")
    for pair in root.findall("disable_collisions"):
        if not pair.get("link1") or not pair.get("link2"):
            raise SrdfError(path, "<disable_collisions> needs the attributes link1 and link2")
    state = root.find("group_state")
    values: dict[str, float] = {}
    for joint in state.findall("joint") if state is not None else ():
        try:
            values[joint.get("name", "")] = float(joint.get("value", "").split()[0])
        except (ValueError, IndexError):
            raise SrdfError(
                path, f"group_state {state.get('name')!r}: joint {joint.get('name')!r} needs a numeric value"
            ) from None
    return root, values


def srdf_pairs(model: pin.Model, collision: pin.GeometryModel, srdf: Path) -> None:
    """Keep every pair of collision objects except those the SRDF disables (edits ``collision``)."""
    collision.addAllCollisionPairs()
    pin.removeCollisionPairs(model, collision, str(srdf))


def sampled_pairs(
    model: pin.Model,
    collision: pin.GeometryModel,
    urdf: UrdfDocument,
    home: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    samples: int = SAMPLES,
) -> tuple[tuple[str, str, str], ...]:
    """Choose the pairs by sampling (module docstring); edit ``collision``; return the dropped pairs.

    Args:
        model: the robot model.
        collision: its collision model (convex hulls); its pairs are replaced by the kept ones.
        urdf: the URDF (which links are adjacent).
        home: home configuration [rad].
        low: lower sampling bounds (finite) [rad].
        high: upper sampling bounds (finite) [rad].
        samples: number of random configurations.

    Returns:
        ``(object a, object b, reason)`` for each dropped pair.

    """
    objects = collision.geometryObjects
    link = [model.frames[g.parentFrame].name for g in objects]
    joint = [g.parentJoint for g in objects]
    candidates, dropped = [], []
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            if link[i] == link[j]:
                continue
            if urdf.adjacent(link[i], link[j]):
                dropped.append((objects[i].name, objects[j].name, "adjacent links"))
            elif joint[i] == joint[j]:
                dropped.append((objects[i].name, objects[j].name, "rigidly connected links"))
            else:
                candidates.append((i, j))
    configurations = [home, *random_configurations(low, high, samples)]
    contacts = contact_matrix(model, collision, candidates, configurations)
    share = contacts[1:].mean(axis=0) if samples else np.zeros(len(candidates))
    kept = []
    for index, (i, j) in enumerate(candidates):
        if contacts[0, index]:
            dropped.append((objects[i].name, objects[j].name, "in contact at home"))
        elif share[index] >= ALWAYS:
            dropped.append(
                (objects[i].name, objects[j].name, f"in contact in {100 * share[index]:.0f}% of samples")
            )
        else:
            kept.append((i, j))
    collision.removeAllCollisionPairs()
    for i, j in kept:
        collision.addCollisionPair(pin.CollisionPair(i, j))
    return tuple(dropped)


def random_configurations(low: np.ndarray, high: np.ndarray, samples: int, seed: int = SEED) -> np.ndarray:
    """Return ``samples`` configurations drawn uniformly in ``[low, high]`` [rad] (seeded), one per row."""
    rng = np.random.default_rng(seed)
    return rng.uniform(low, high, size=(samples, len(low)))


def contact_matrix(
    model: pin.Model, collision: pin.GeometryModel, pairs: list[tuple[int, int]], configurations
) -> np.ndarray:
    """Coal contact of each object pair in each configuration: ``contacts[k, p]`` for configuration ``k``.

    Args:
        model: the robot model.
        collision: its collision model; its pairs are replaced by ``pairs``.
        pairs: ``(i, j)`` indices of collision objects to check.
        configurations: configurations [rad], one per row.

    Returns:
        Boolean array of shape ``(len(configurations), len(pairs))``.

    """
    collision.removeAllCollisionPairs()
    for i, j in pairs:
        collision.addCollisionPair(pin.CollisionPair(i, j))
    contacts = np.zeros((len(configurations), len(pairs)), dtype=bool)
    data, geometry_data = model.createData(), collision.createData()
    for k, q in enumerate(configurations):
        pin.computeCollisions(model, data, collision, geometry_data, np.asarray(q, dtype=float), False)
        contacts[k] = [result.isCollision() for result in geometry_data.collisionResults]
    return contacts
