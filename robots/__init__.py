"""Robot descriptions: Pinocchio (and MuJoCo) models of arms from example-robot-data.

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
