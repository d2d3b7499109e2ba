"""The packaged SRDF (disabled self-collision pairs) of a registered arm: ``python -m robots.write_srdf``.

The arm is built as :func:`robots.load` builds it (continuous joints bounded, clashing joint names renamed,
the spec's joints locked, collision meshes replaced by their convex hulls). Its links are paired as MoveIt's
setup assistant pairs them; a link pair is in contact when any of its collision objects are (coal). A pair is
disabled, with the first reason that applies,

- ``Adjacent``: one joint connects the links, counting links rigidly attached to each other (no joint left
  between them once the locked joints are removed) as one link;
- ``Default``: in contact at the spec's home pose;
- ``Always``: in contact in at least :data:`robots.collision_pairs.ALWAYS` of the samples;
- ``Never``: in contact in none of the samples,

where the samples are :data:`SAMPLES` configurations drawn uniformly within the joint limits
(:func:`robots.collision_pairs.random_configurations`, seed :data:`robots.collision_pairs.SEED`). The pairs
are written in the order of the links' first collision objects.

Usage: ``python -m robots.write_srdf NAME [--out FILE] [--check]`` writes the packaged file (or ``FILE``);
with ``--check`` it compares instead, and exits with status 1, printing a unified diff, when they differ.
"""

from __future__ import annotations

import argparse
import difflib
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pinocchio as pin

from robots.collision_pairs import ALWAYS, SEED, contact_matrix, random_configurations
from robots.load import registered_models, spec
from robots.paths import spec_file

SAMPLES = 1000
"""Random configurations checked for contacts."""

HEADER = (
    "Self-collision pairs to skip: adjacent links, pairs in contact at the home pose and pairs never (or\n"
    "       always) in contact over {samples} uniformly random configurations of the collision hulls of\n"
    "       example-robot-data {version} (seed {seed}), as the MoveIt setup assistant computes them."
)
"""The file's comment (the lines of the packaged files, indented as they are)."""


def disabled_pairs(name: str, samples: int = SAMPLES) -> list[tuple[str, str, str]]:
    """Return ``(link1, link2, reason)`` for each link pair of arm ``name`` to disable (module docstring).

    Raises:
        UnknownRobot: ``name`` is not registered.
        RobotDataMissing: example-robot-data is not installed.

    """
    entry = spec(name)
    model, collision, _ = registered_models(entry)
    objects = collision.geometryObjects
    links: list[str] = []
    joint_of: dict[str, int] = {}
    for item in objects:
        link = model.frames[item.parentFrame].name
        if link not in joint_of:
            links.append(link)
            joint_of[link] = item.parentJoint
    link_pairs = [(a, b) for k, a in enumerate(links) for b in links[k + 1 :]]
    pair_index = {frozenset(pair): index for index, pair in enumerate(link_pairs)}
    owner_link = [model.frames[item.parentFrame].name for item in objects]
    object_pairs, owner = [], []
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            if owner_link[i] != owner_link[j]:
                object_pairs.append((i, j))
                owner.append(pair_index[frozenset((owner_link[i], owner_link[j]))])
    home = np.array(entry.home, dtype=float)
    low, high = model.lowerPositionLimit, model.upperPositionLimit
    configurations = np.vstack([home, random_configurations(low, high, samples)])
    object_contacts = contact_matrix(model, collision, object_pairs, configurations)
    contacts = np.zeros((len(configurations), len(link_pairs)), dtype=bool)
    for column, index in enumerate(owner):
        contacts[:, index] |= object_contacts[:, column]
    share = contacts[1:].mean(axis=0)
    disabled = []
    for index, (a, b) in enumerate(link_pairs):
        reason = _reason(model, joint_of[a], joint_of[b], contacts[0, index], share[index])
        if reason is not None:
            disabled.append((a, b, reason))
    return disabled


def _reason(model: pin.Model, joint_a: int, joint_b: int, at_home: bool, share: float) -> str | None:
    """MoveIt's reason to disable a link pair (moved by joints ``joint_a``, ``joint_b``), or ``None``."""
    if joint_a == joint_b or model.parents[joint_a] == joint_b or model.parents[joint_b] == joint_a:
        return "Adjacent"
    if at_home:
        return "Default"
    if share >= ALWAYS:
        return "Always"
    if share == 0.0:
        return "Never"
    return None


def srdf_text(name: str, samples: int = SAMPLES) -> str:
    """Return the SRDF file of arm ``name``: the header comment and its disabled pairs."""
    header = HEADER.format(samples=samples, version=metadata.version("example-robot-data"), seed=SEED)
    lines = ['<?xml version="1.0" ?>', f'<robot name="{name}">', f"  <!-- {header} -->"]
    lines += [
        f'  <disable_collisions link1="{a}" link2="{b}" reason="{reason}"/>'
        for a, b, reason in disabled_pairs(name, samples)
    ]
    return "\n".join([*lines, "</robot>", ""])


def differences(expected: str, actual: str, name: str = "packaged") -> list[str]:
    """Return a unified diff (``-`` expected, ``+`` actual lines) of two SRDF texts; empty if equal."""
    return list(
        difflib.unified_diff(expected.splitlines(), actual.splitlines(), name, "generated", lineterm="", n=0)
    )


def main(argv: list[str] | None = None) -> int:
    """Write (or with ``--check`` compare) the SRDF of one registered arm; return the exit status."""
    parser = argparse.ArgumentParser(prog="python -m robots.write_srdf", description=__doc__.splitlines()[0])
    parser.add_argument("name", help="registered arm whose spec names a packaged SRDF")
    parser.add_argument("--out", type=Path, help="file to write or check (default: the packaged file)")
    parser.add_argument("--check", action="store_true", help="compare with the file instead of writing it")
    args = parser.parse_args(argv)
    entry = spec(args.name)
    if not entry.srdf.startswith("robots/"):
        packaged = sorted(n for n in _names() if spec(n).srdf.startswith("robots/"))
        parser.error(
            f"{args.name!r} uses the SRDF of example-robot-data; arms with a packaged SRDF: {packaged}"
        )
    text = srdf_text(args.name)
    target = Path(args.out or spec_file(entry.srdf))
    if args.check:
        try:
            existing = target.read_text(encoding="utf-8")
        except OSError as error:
            print(f"{target}: cannot read: {error.strerror or error}", file=sys.stderr)
            return 2
        lines = differences(existing, text, target.name)
        for line in lines:
            print(line)
        print(f"{args.name}: {'differs from' if lines else 'matches'} {target.name}")
        return 1 if lines else 0
    target.write_text(text, encoding="utf-8")
    print(f"wrote {target}")
    return 0


def _names() -> list[str]:
    from robots.load import names

    return names()


if __name__ == "__main__":
    sys.exit(main())
