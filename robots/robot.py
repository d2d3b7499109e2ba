"""The :class:`Robot`: a Pinocchio model with its collision geometry, control spheres and limits."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class Spheres:
    """Collision spheres attached to link frames, stored as stacked arrays (one row per sphere).

    Attributes:
        frames: name of the link frame each sphere is attached to, shape ``(S,)``.
        frame_ids: Pinocchio frame index of each sphere's link, shape ``(S,)``.
        centers: sphere centres in their link frame [m], shape ``(S, 3)``.
        radii: sphere radii [m], shape ``(S,)``.

    """

    frames: tuple[str, ...]
    frame_ids: np.ndarray
    centers: np.ndarray
    radii: np.ndarray

    def __len__(self) -> int:
        return len(self.radii)

    def select(self, mask: np.ndarray) -> Spheres:
        """Return the spheres where ``mask`` (boolean or index array) selects them."""
        index = np.arange(len(self))[mask]
        return Spheres(
            tuple(self.frames[i] for i in index),
            self.frame_ids[index],
            self.centers[index],
            self.radii[index],
        )


@dataclass(frozen=True, eq=False)
class Robot:
    """One arm, loaded once: everything the controller and the simulator need to know about it.

    Attributes:
        name: registry name.
        model: Pinocchio kinematic/dynamic model (locked joints removed).
        collision_model: collision geometry; meshes replaced by their convex hulls.
        visual_model: visual geometry (for viewers).
        ee_frame: end-effector frame name.
        home: home configuration, shape ``(nq,)`` [rad].
        q_min: lower position limits, shape ``(nq,)`` [rad].
        q_max: upper position limits, shape ``(nq,)`` [rad].
        v_max: velocity limits, shape ``(nv,)`` [rad/s].
        a_max: acceleration limits, shape ``(nv,)`` [rad/s^2].
        tau_max: effort limits, shape ``(nv,)`` [N m].
        spheres: control spheres covering each link's collision geometry.
        self_collision_pairs: geometry-name pairs kept after the SRDF's disabled pairs.
        urdf_path: URDF file the models were built from.
        srdf_path: SRDF file of the disabled collision pairs (``None`` when there is none).
        package_dir: folder that resolves ``package://`` mesh paths.
        locked: joints removed from the model and the values they are locked at.
        description: one line for listings.
        package_dirs: further folders that resolve ``package://`` mesh paths (robots loaded from a path).
        source: what :func:`robots.load` was given: the registered name, or the URDF's absolute path.
        options: the other keyword arguments of :func:`robots.load` that rebuild this robot from ``source``.
        dropped_pairs: collision-object pairs left out of ``self_collision_pairs`` without an SRDF, each
            ``(a, b, reason)``.
        spheres_origin: where the control spheres come from: ``"packaged"``, ``"fitted"`` (now, then
            cached), ``"cached"`` (user cache folder) or ``"lula"`` (the Lula robot description).
        continuous_joints: joints that are continuous in the URDF (unwrapped angle, infinite limits).
        lula_path: the Lula robot description the robot was loaded with.

    """

    name: str
    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    ee_frame: str
    home: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    tau_max: np.ndarray
    spheres: Spheres
    self_collision_pairs: tuple[tuple[str, str], ...]
    urdf_path: Path
    srdf_path: Path | None
    package_dir: Path
    locked: dict[str, float]
    description: str = ""
    package_dirs: tuple[Path, ...] = ()
    source: str = ""
    options: dict = field(default_factory=dict)
    dropped_pairs: tuple[tuple[str, str, str], ...] = ()
    spheres_origin: str = "packaged"
    continuous_joints: tuple[str, ...] = ()
    lula_path: Path | None = None

    @property
    def nq(self) -> int:
        """Number of configuration coordinates."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Number of velocity coordinates (degrees of freedom)."""
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in model order."""
        return list(self.model.names)[1:]

    def __repr__(self) -> str:
        return (
            f"Robot(name={self.name!r}, nv={self.nv}, ee_frame={self.ee_frame!r}, "
            f"spheres={len(self.spheres)}, self_collision_pairs={len(self.self_collision_pairs)})"
        )
