"""Robot descriptions: Pinocchio (and MuJoCo) models of arms from example-robot-data.

What lives here: loading a robot (:mod:`robots.load`, by name from example-robot-data or by URDF path
with its SRDF and Lula files), the :class:`robots.Robot` it returns, the control spheres fitted to its
collision geometry and their cache, the self-collision pairs, and its MuJoCo model built from the same URDF
(:mod:`robots.mujoco_model`, the world around it in :mod:`robots.mujoco_world`). Per-robot data files live
in ``robots/data``.

Layer: may import ``rmp``; nothing of ``viz`` or ``scenarios``. The MuJoCo model places ``rmp.geometry``
obstacles, so it takes their types from there.

>>> import robots
>>> robot = robots.load("panda")
>>> robot.nv
7
"""

from robots.errors import RobotDataMissing, RobotError, UnknownRobot
from robots.from_urdf import HomeError, ToolFrameError
from robots.load import is_path, load, names, reload, spec
from robots.lula import LulaError, export_lula, read_lula
from robots.robot import Robot, Spheres
from robots.sphere_fit import FitParameters
from robots.urdf_file import MeshMissing, RobotFileError

__all__ = [
    "FitParameters",
    "HomeError",
    "LulaError",
    "MeshMissing",
    "Robot",
    "RobotDataMissing",
    "RobotError",
    "RobotFileError",
    "Spheres",
    "ToolFrameError",
    "UnknownRobot",
    "export_lula",
    "is_path",
    "load",
    "names",
    "read_lula",
    "reload",
    "spec",
]
