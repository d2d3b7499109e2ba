"""What the simulator detects: robot geoms touching or penetrating obstacles, and clearances.

Obstacles are detected, never felt (:mod:`robots.mujoco_model`: robot geoms collide only with the floor and
obstacle geoms, and the physics runs with contacts disabled). :class:`ContactQueries` is the part of
:class:`scenarios.sim.Simulator` that asks MuJoCo about them at the current state:
:meth:`~ContactQueries.contacts` lists every robot geom touching or penetrating an obstacle or the floor with
its signed distance (negative = penetration depth), :meth:`~ContactQueries.collided` is the ground truth of a
scenario's "collided" (a penetration of an obstacle, the floor excluded), and
:meth:`~ContactQueries.min_clearance` gives the distance when there is no contact.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from robots.mujoco_model import FLOOR, OBSTACLE_PREFIX, ROBOT_BIT, detect_contacts, obstacle_name

FLOOR_INDEX = -1
"""Obstacle index that :class:`Contact` uses for the floor."""


class Contact(NamedTuple):
    """A robot geom near or touching an obstacle.

    Attributes:
        geom: name of the robot geom (its link name, ``link_1``, ... for a link's further geoms).
        obstacle: index of the obstacle in the simulator's list, :data:`FLOOR_INDEX` for the floor.
        distance: signed distance [m]; negative = penetration depth.

    """

    geom: str
    obstacle: int
    distance: float


class ContactQueries:
    """Contact and clearance queries of a :class:`scenarios.sim.Simulator` (module docstring).

    The simulator provides ``_model``, ``_data``, ``_obstacles``, ``_moving`` and ``_refresh_kinematics()``
    (fresh geom poses after obstacles moved), calls :meth:`_index_geoms` once the model is built, and sets
    ``_contacts = None`` whenever the state changes.
    """

    def _index_geoms(self) -> None:
        """Map each geom id to its role: robot geom (-2), floor (-1) or obstacle index."""
        model = self._model
        self._geom_obstacle = np.full(model.ngeom, -2, dtype=int)
        self._geom_names = [model.geom(i).name for i in range(model.ngeom)]
        for i in range(model.ngeom):
            if self._geom_names[i] == FLOOR:
                self._geom_obstacle[i] = FLOOR_INDEX
        self._obstacle_geoms = np.array(
            [model.geom(obstacle_name(i)).id for i in range(len(self._obstacles))], dtype=int
        )
        self._geom_obstacle[self._obstacle_geoms] = np.arange(len(self._obstacles))
        for i in range(model.ngeom):  # the further geoms of a mesh obstacle (one per piece)
            body = model.body(model.geom_bodyid[i]).name
            if body.startswith(OBSTACLE_PREFIX) and self._geom_obstacle[i] == -2:
                self._geom_obstacle[i] = int(body[len(OBSTACLE_PREFIX) :])
        self._all_obstacle_geoms = np.flatnonzero(self._geom_obstacle >= 0)
        self._robot_geoms = np.flatnonzero(model.geom_contype & ROBOT_BIT)
        self._mocap = {
            i: int(model.body_mocapid[model.geom_bodyid[self._obstacle_geoms[i]]]) for i in self._moving
        }

    def contacts(self) -> list[Contact]:
        """Return each robot geom touching or penetrating an obstacle or the floor, at the current state."""
        return list(self._detect())

    def _detect(self) -> list[Contact]:
        """The contacts at the current state, detected once per state (the list is shared: do not modify)."""
        if self._contacts is None:
            count = self._collide()
            found = []
            if count:
                pairs = self._data.contact.geom[:count]
                distances = self._data.contact.dist[:count]
                for (g1, g2), distance in zip(pairs, distances, strict=True):
                    robot, other = (g1, g2) if self._geom_obstacle[g1] == -2 else (g2, g1)
                    found.append(
                        Contact(self._geom_names[robot], int(self._geom_obstacle[other]), float(distance))
                    )
            self._contacts = found
        return self._contacts

    def _collide(self) -> int:
        """Run MuJoCo's collision detection at the current state; return the number of contacts found."""
        self._refresh_kinematics()
        return detect_contacts(self._model, self._data)

    def robot_obstacle_contacts(self) -> list[Contact]:
        """Return the contacts between robot geoms and obstacles (the floor excluded)."""
        return [contact for contact in self.contacts() if contact.obstacle >= 0]

    def collided(self) -> bool:
        """Return whether any robot geom penetrates an obstacle (signed distance < 0; the floor excluded).

        What :meth:`contacts` would say, read from MuJoCo's contact arrays without making the
        :class:`Contact` list (a later :meth:`contacts` at the same state detects them again).
        """
        if self._contacts is not None:
            return any(contact.distance < 0.0 and contact.obstacle >= 0 for contact in self._contacts)
        count = self._collide()
        if not count:
            self._contacts = []
            return False
        contact, role = self._data.contact, self._geom_obstacle
        pairs = contact.geom[:count]
        first = role[pairs[:, 0]]  # as in _detect: the other geom is the first one unless that is the robot's
        obstacle = np.where(first == -2, role[pairs[:, 1]], first)
        return bool(np.any((contact.dist[:count] < 0.0) & (obstacle >= 0)))

    def min_clearance(self, distmax: float = 1.0) -> float:
        """Return the smallest signed distance [m] between robot geoms and obstacles, at most ``distmax``.

        MuJoCo's ``mj_geomDistance`` on every robot-geom/obstacle pair (convex hulls of meshes); costs a few
        microseconds per pair. ``inf`` without obstacles.
        """
        if not len(self._obstacle_geoms):
            return math.inf
        self._refresh_kinematics()
        model, data = self._model, self._data
        best = float(distmax)
        for obstacle in self._all_obstacle_geoms:
            for geom in self._robot_geoms:
                best = min(best, mujoco.mj_geomDistance(model, data, int(geom), int(obstacle), best, None))
        return best
