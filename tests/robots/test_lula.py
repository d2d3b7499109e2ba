"""Lula robot descriptions: import honours cspace, default_q, limits and spheres; export then import."""

from __future__ import annotations

import textwrap
import warnings

import numpy as np
import pytest
import yaml

import robots
from robots.paths import share_dir
from tests.robots.conftest import ur5_urdf

DESCRIPTION = """
api_version: 1.0
cspace:
    - elbow
    - shoulder_yaw
    - shoulder_pitch
root_link: base_link
default_q: [0.9, 0.1, 0.3]
acceleration_limits: [12.0, 5.0, 7.5]
jerk_limits: [500.0, 500.0, 500.0]
cspace_to_urdf_rules:
    - {name: wrist_roll, rule: fixed, value: 0.5}
composite_task_spaces: []
collision_spheres:
  - upper_arm:
    - "center": [0.0, 0.0, 0.1]
      "radius": 0.05
    - "center": [0.0, 0.0, 0.2]
      "radius": 0.045
  - hand:
    - "center": [0.0, 0.0, 0.03]
      "radius": 0.04
"""


def write(tmp_path, text, name="robot_description.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def load(source, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load(source, **options)


def test_import_honours_cspace_home_limits_and_spheres(arm_path, tmp_path):
    robot = load(arm_path, lula=write(tmp_path, DESCRIPTION))
    assert robot.joint_names == ["shoulder_yaw", "shoulder_pitch", "elbow"]  # model order
    assert robot.locked == {"wrist_roll": 0.5}
    np.testing.assert_allclose(robot.home, [0.1, 0.3, 0.9])
    np.testing.assert_allclose(robot.a_max, [5.0, 7.5, 12.0])
    assert robot.spheres_origin == "lula"
    assert robot.spheres.frames == ("upper_arm", "upper_arm", "hand")
    np.testing.assert_allclose(robot.spheres.radii, [0.05, 0.045, 0.04])
    np.testing.assert_allclose(robot.spheres.centers[1], [0.0, 0.0, 0.2])
    assert robot.spheres.frame_ids[2] == robot.model.getFrameId("hand")


def test_locked_joint_holds_its_rule_value(arm, arm_path, tmp_path):
    import pinocchio as pin

    robot = load(arm_path, lula=write(tmp_path, DESCRIPTION))
    full, reduced = arm.model.createData(), robot.model.createData()
    q = np.array([0.1, 0.3, 0.9])
    pin.framesForwardKinematics(arm.model, full, np.append(q, 0.5))
    pin.framesForwardKinematics(robot.model, reduced, q)
    a, b = full.oMf[arm.model.getFrameId("tool")], reduced.oMf[robot.model.getFrameId("tool")]
    np.testing.assert_allclose(a.homogeneous, b.homogeneous, atol=1e-12)


def test_joints_outside_cspace_without_a_rule_lock_at_zero(arm_path, tmp_path):
    text = DESCRIPTION.replace("    - {name: wrist_roll, rule: fixed, value: 0.5}\n", "").replace(
        "cspace_to_urdf_rules:\n", "cspace_to_urdf_rules: []\n"
    )
    assert load(arm_path, lula=write(tmp_path, text)).locked == {"wrist_roll": 0.0}


@pytest.mark.parametrize("which", ["arm", "ur5"])
def test_export_then_import_gives_the_same_robot(which, arm, ur5_path_robot, tmp_path):
    robot = arm if which == "arm" else ur5_path_robot
    options = {} if which == "arm" else {"ee_frame": "tool0", "package_dirs": [share_dir()]}
    file = robots.export_lula(robot, tmp_path / "exported.yaml")
    again = load(robot.urdf_path, lula=file, **options)
    assert again.joint_names == robot.joint_names
    assert again.ee_frame == robot.ee_frame
    np.testing.assert_allclose(again.home, robot.home)
    np.testing.assert_array_equal(again.q_min, robot.q_min)
    np.testing.assert_array_equal(again.q_max, robot.q_max)
    np.testing.assert_array_equal(again.v_max, robot.v_max)
    np.testing.assert_allclose(again.a_max, robot.a_max)
    assert again.spheres.frames == robot.spheres.frames
    np.testing.assert_allclose(again.spheres.centers, robot.spheres.centers, atol=1e-6)
    np.testing.assert_allclose(again.spheres.radii, robot.spheres.radii, atol=1e-6)
    np.testing.assert_array_equal(again.spheres.frame_ids, robot.spheres.frame_ids)


def test_export_keeps_locked_joints(arm_path, tmp_path):
    robot = load(arm_path, lula=write(tmp_path, DESCRIPTION))
    again = load(arm_path, lula=robots.export_lula(robot, tmp_path / "again.yaml"))
    assert again.locked == robot.locked and again.joint_names == robot.joint_names
    np.testing.assert_allclose(again.home, robot.home)


def test_the_written_file_has_the_lula_layout(arm, tmp_path):
    data = yaml.safe_load(robots.export_lula(arm, tmp_path / "d.yaml").read_text())
    assert list(data)[:3] == ["api_version", "root_link", "cspace"]
    assert data["cspace"] == arm.joint_names
    first = data["collision_spheres"][0]
    ((link, spheres),) = first.items()
    assert link == arm.spheres.frames[0] and set(spheres[0]) == {"center", "radius"}


BAD = [
    ("cspace: [elbow]\nspeed_limits: [1]\n", "unknown key 'speed_limits'"),
    ("cspace: [elbow\n", "malformed YAML"),
    ("- elbow\n", "a mapping of keys"),
    ("cspace: elbow\n", "key 'cspace'"),
    ("default_q: [0.0]\n", "key 'cspace'"),
    ("cspace: [elbow, elbow]\n", "listed twice"),
    ("cspace: [elbow]\ndefault_q: [0.0, 1.0]\n", "key 'default_q': expected 1"),
    ("cspace: [elbow]\ndefault_q: [.nan]\n", "key 'default_q'"),
    ("cspace: [elbow]\nacceleration_limits: [-1.0]\n", "key 'acceleration_limits'.*> 0"),
    (
        "cspace: [elbow]\ncspace_to_urdf_rules: [{name: wrist_roll, rule: interpolate, value: 0}]\n",
        "unknown rule",
    ),
    ("cspace: [elbow]\ncspace_to_urdf_rules: [{name: wrist_roll, rule: fixed}]\n", "'value'"),
    ("cspace: [elbow]\ncollision_spheres: [{hand: [{center: [0, 0], radius: 0.1}]}]\n", r"hand\[0\]\.center"),
    ("cspace: [elbow]\ncollision_spheres: [{hand: [{center: [0, 0, 0], radius: 0}]}]\n", "radius"),
    ("cspace: [elbow]\napi_version: one\n", "api_version"),
    ("cspace: [elbow, knee]\n", "unknown joint 'knee'; valid joints: shoulder_yaw"),
    (
        "cspace: [elbow]\ncspace_to_urdf_rules: [{name: ankle, rule: fixed, value: 0}]\n",
        "unknown joint 'ankle'",
    ),
    (
        "cspace: [elbow]\ncollision_spheres: [{claw: [{center: [0, 0, 0], radius: 0.1}]}]\n",
        "unknown link 'claw'.*hand",
    ),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m for _, m in BAD])
def test_malformed_files_are_typed_errors_naming_file_and_key(arm_path, tmp_path, text, message):
    path = write(tmp_path, text, "bad.yaml")
    with pytest.raises(robots.LulaError, match=message) as error:
        load(arm_path, lula=path)
    assert error.value.file == str(path) and str(path) in str(error.value)


def test_a_missing_file_is_a_typed_error(arm_path, tmp_path):
    with pytest.raises(robots.LulaError, match="gone.yaml"):
        load(arm_path, lula=tmp_path / "gone.yaml")


def test_real_files_ignored_keys_are_reported(tmp_path):
    description = robots.read_lula(write(tmp_path, DESCRIPTION))
    assert set(description.ignored) == {"api_version", "root_link", "jerk_limits", "composite_task_spaces"}


def test_ur5_by_path_with_a_lula_subset(tmp_path):
    text = """
    cspace: [shoulder_pan_joint, shoulder_lift_joint, elbow_joint]
    default_q: [0.0, -1.2, 1.4]
    acceleration_limits: [8.0, 8.0, 8.0]
    cspace_to_urdf_rules:
      - {name: wrist_1_joint, rule: fixed, value: -1.5708}
      - {name: wrist_2_joint, rule: fixed, value: -1.5708}
    collision_spheres:
      - forearm_link: [{center: [0.0, 0.0, 0.2], radius: 0.06}]
    """
    robot = load(ur5_urdf(), ee_frame="tool0", package_dirs=[share_dir()], lula=write(tmp_path, text))
    assert robot.nv == 3 and robot.locked == {
        "wrist_1_joint": -1.5708,
        "wrist_2_joint": -1.5708,
        "wrist_3_joint": 0.0,
    }
    assert robot.spheres_origin == "lula" and robot.spheres.frames == ("forearm_link",)
