"""Read a user's URDF file: check it, resolve its mesh paths, and prepare it for Pinocchio and MuJoCo.

Mesh ``filename`` attributes are resolved, in this order:

- ``package://PKG/REST``: ``DIR/PKG/REST`` or (when ``DIR`` is the package folder itself, named ``PKG``)
  ``DIR/REST`` for each ``DIR`` of ``package_dirs``, then the same for each folder above the URDF (a URDF
  inside its package finds its own meshes);
- ``file://ABS``: the absolute path ``ABS``;
- anything else: relative to the URDF's folder (absolute paths stay as they are).

A mesh that resolves to no existing file is a :class:`MeshMissing` error naming the mesh and the URDF.

Continuous joints become revolute joints whose coordinate is the unwrapped angle [rad] with infinite position
limits, so ``nq == nv`` and every joint-space map, resolver and the simulator (MuJoCo's hinge is the same
unwrapped angle) treat them like any other joint; their velocity and effort limits are the URDF's (infinite
when it gives none).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from robots.errors import RobotError

PLACEHOLDER_LIMIT_RAD = 1.0
"""Position limit written for continuous joints before the model's limits are set to infinity."""


class RobotFileError(RobotError, ValueError):
    """A robot description file (URDF, SRDF, Lula YAML) that is missing or malformed.

    Attributes:
        file: the offending file.
        reason: what is wrong with it.

    """

    def __init__(self, file: str | Path, reason: str):
        self.file, self.reason = str(file), reason
        super().__init__(f"{file}: {reason}")


class MeshMissing(RobotFileError, FileNotFoundError):
    """A mesh that a URDF names and that no package folder or relative path resolves to."""


@dataclass(frozen=True)
class UrdfDocument:
    """A checked URDF with its mesh paths resolved.

    Attributes:
        path: the URDF file (absolute).
        xml: the URDF text for Pinocchio: absolute mesh paths, continuous joints made revolute.
        meshes: every mesh file it names (absolute, collision and visual), in document order.
        collision_meshes: the meshes of ``<collision>`` elements.
        continuous: names of the joints that are continuous in the file.
        limits: ``(velocity [rad/s], effort [N m])`` of each continuous joint (``inf`` when not given).
        parent_link: the parent link of each child link (the URDF tree).
        links: every link name, in document order.
        digest: SHA-256 of the file's bytes.

    """

    path: Path
    xml: str
    meshes: tuple[Path, ...]
    collision_meshes: tuple[Path, ...]
    continuous: tuple[str, ...]
    limits: dict[str, tuple[float, float]]
    parent_link: dict[str, str]
    links: tuple[str, ...]
    digest: str

    def leaf_links(self) -> list[str]:
        """Links that are no joint's parent (the ends of the chain), in document order."""
        parents = set(self.parent_link.values())
        return [link for link in self.links if link not in parents]

    def adjacent(self, a: str, b: str) -> bool:
        """Whether links ``a`` and ``b`` are connected by one joint."""
        return self.parent_link.get(a) == b or self.parent_link.get(b) == a


def resolve_mesh(filename: str, urdf_dir: Path, package_dirs=()) -> Path | None:
    """Return the existing file that a URDF mesh ``filename`` names, or ``None`` (module docstring)."""
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        roots = [Path(d) for d in package_dirs] + list(Path(urdf_dir).resolve().parents)
        for root in roots:
            for candidate in (root / package / rest, root / rest if root.name == package else None):
                if candidate is not None and candidate.is_file():
                    return candidate.resolve()
        return None
    if filename.startswith("file://"):
        path = Path(filename[len("file://") :])
    else:
        path = Path(filename) if Path(filename).is_absolute() else Path(urdf_dir) / filename
    return path.resolve() if path.is_file() else None


def read_urdf(path: str | Path, package_dirs=()) -> UrdfDocument:
    """Read and check the URDF at ``path`` (see the module docstring).

    Raises:
        RobotFileError: the file is missing, not XML, not a ``<robot>``, or a joint lacks parent/child.
        MeshMissing: a mesh it names does not resolve to a file.

    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise RobotFileError(path, f"cannot read the URDF: {error.strerror or error}") from None
    try:
        root = ElementTree.fromstring(raw)
    except ElementTree.ParseError as error:
        raise RobotFileError(path, f"malformed URDF (not XML): {error}") from None
    if root.tag != "robot":
        raise RobotFileError(path, f"the root element is <{root.tag}>, a URDF's is <robot>")
    links = tuple(link.get("name", "") for link in root.findall("link"))
    if not links:
        raise RobotFileError(path, "the URDF has no <link>")
    parent_link, continuous, limits = {}, [], {}
    for joint in root.findall("joint"):
        name = joint.get("name", "")
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            raise RobotFileError(path, f"joint {name!r} needs a <parent link=...> and a <child link=...>")
        unknown = [x for x in (parent.get("link"), child.get("link")) if x not in links]
        if unknown:
            raise RobotFileError(path, f"joint {name!r} names unknown links {unknown}")
        parent_link[child.get("link")] = parent.get("link")
        if joint.get("type") == "continuous":
            continuous.append(name)
            try:
                limits[name] = _make_revolute(joint)
            except ValueError:
                raise RobotFileError(
                    path, f"joint {name!r}: <limit> velocity and effort must be numbers"
                ) from None
    meshes, collision_meshes = [], []
    for element in root.iter():
        if element.tag not in ("collision", "visual"):
            continue
        for mesh in element.iter("mesh"):
            filename = mesh.get("filename", "")
            resolved = resolve_mesh(filename, path.parent, package_dirs)
            if resolved is None:
                searched = ", ".join(str(d) for d in package_dirs) or "none given"
                raise MeshMissing(
                    path, f"mesh {filename!r} not found (package_dirs: {searched}; relative to {path.parent})"
                )
            mesh.set("filename", str(resolved))
            meshes.append(resolved)
            if element.tag == "collision":
                collision_meshes.append(resolved)
    return UrdfDocument(
        path=path.resolve(),
        xml=ElementTree.tostring(root, encoding="unicode"),
        meshes=tuple(meshes),
        collision_meshes=tuple(collision_meshes),
        continuous=tuple(continuous),
        limits=limits,
        parent_link=parent_link,
        links=links,
        digest=hashlib.sha256(raw).hexdigest(),
    )


def _make_revolute(joint: ElementTree.Element) -> tuple[float, float]:
    """Turn a continuous joint element into a revolute one; return its ``(velocity, effort)`` limits."""
    limit = joint.find("limit")
    velocity = float(limit.get("velocity", math.inf)) if limit is not None else math.inf
    effort = float(limit.get("effort", math.inf)) if limit is not None else math.inf
    if limit is None:
        limit = ElementTree.SubElement(joint, "limit")
    joint.set("type", "revolute")
    limit.set("lower", str(-PLACEHOLDER_LIMIT_RAD))
    limit.set("upper", str(PLACEHOLDER_LIMIT_RAD))
    limit.set("velocity", limit.get("velocity", "0"))
    limit.set("effort", limit.get("effort", "0"))
    return velocity, effort


def file_digest(path: str | Path | None) -> str:
    """SHA-256 of a file's bytes (empty for ``None`` or a file that cannot be read)."""
    if path is None:
        return ""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""
