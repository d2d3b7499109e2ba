"""Robots from a URDF path: tool frame, joints, home, limits, self-collision pairs, mesh paths, errors."""

from __future__ import annotations

import shutil
import warnings

import numpy as np
import pytest

import robots
from robots.collision_pairs import SrdfError
from robots.paths import share_dir
from tests.robots.arm_urdf import ARM_URDF, write_arm
from tests.robots.conftest import load_quietly, ur5_urdf

FAST = robots.FitParameters(tolerance=0.02, max_spheres=3)
"""A coarse sphere fit, for the tests of everything but the spheres."""


def test_registered_names_still_return_one_object():
    assert robots.load("panda") is robots.load("panda")
    assert robots.load("panda").spheres_origin == "packaged"


def test_options_with_a_registered_name_are_an_error():
    with pytest.raises(robots.RobotError, match="ee_frame"):
        robots.load("panda", ee_frame="panda_link8")


def test_unknown_name_lists_the_registered_robots():
    with pytest.raises(robots.UnknownRobot, match="panda"):
        robots.load("no_such_robot")


def test_same_path_same_object_and_str_or_path(arm_path):
    first = load_quietly(arm_path)
    assert load_quietly(str(arm_path)) is first
    assert load_quietly(arm_path.parent / ".." / arm_path.parent.name / arm_path.name) is first


def test_the_single_leaf_is_the_tool_frame(arm):
    assert arm.ee_frame == "tool"


def test_two_leaves_need_ee_frame_and_the_error_lists_them():
    with pytest.raises(robots.ToolFrameError) as error:
        load_quietly(ur5_urdf(), package_dirs=[share_dir()])
    assert "tool0" in str(error.value) and "ee_link" in str(error.value)


def test_unknown_ee_frame_lists_the_links(arm_path):
    with pytest.raises(robots.ToolFrameError, match="valid tool frames.*hand"):
        load_quietly(arm_path, ee_frame="gripper")


def test_continuous_joint_is_an_unbounded_angle(arm):
    assert arm.continuous_joints == ("wrist_roll",)
    assert arm.nq == arm.nv == 4
    assert arm.q_min[3] == -np.inf and arm.q_max[3] == np.inf
    assert arm.v_max[3] == 3.0 and arm.tau_max[3] == 10.0


def test_home_is_the_middle_of_the_limits(arm):
    np.testing.assert_array_equal(arm.home, np.zeros(4))
    skewed = ARM_URDF.replace('lower="-2.4" upper="2.4"', 'lower="-1.0" upper="2.0"')
    robot = load_quietly(write_arm(arm_dir(arm), skewed, "skewed.urdf"), fit=FAST)
    assert robot.home[2] == pytest.approx(0.5)


def arm_dir(arm):
    return arm.urdf_path.parent


def test_default_acceleration_limits_warn_with_the_fix(tmp_path):
    path = write_arm(tmp_path)
    with pytest.warns(UserWarning, match="acceleration_limits.*Lula"):
        robot = robots.load(path)
    np.testing.assert_array_equal(robot.a_max, np.full(4, 10.0))


def test_srdf_gives_pairs_and_home(tmp_path):
    path = write_arm(tmp_path)
    srdf = tmp_path / "arm.srdf"
    srdf.write_text(
        """<robot name="test_arm">
  <group_state name="ready" group="arm">
    <joint name="shoulder_pitch" value="0.4"/><joint name="elbow" value="1.1"/>
  </group_state>
  <group_state name="other" group="arm"><joint name="elbow" value="-1.0"/></group_state>
  <disable_collisions link1="base_link" link2="shoulder" reason="Adjacent"/>
  <disable_collisions link1="upper_arm" link2="hand" reason="Never"/>
</robot>"""
    )
    robot = load_quietly(path, srdf=srdf)
    np.testing.assert_allclose(robot.home, [0.0, 0.4, 1.1, 0.0])
    pairs = {frozenset(p) for p in robot.self_collision_pairs}
    assert frozenset(("upper_arm_0", "hand_0")) not in pairs
    assert frozenset(("base_link_0", "shoulder_0")) not in pairs
    assert frozenset(("base_link_0", "hand_0")) in pairs
    assert robot.dropped_pairs == ()


def test_sampled_pairs_drop_adjacent_links_and_keep_the_rest(arm):
    reasons = {frozenset(row[:2]): row[2] for row in arm.dropped_pairs}
    assert reasons[frozenset(("base_link_0", "shoulder_0"))] == "adjacent links"
    assert reasons[frozenset(("forearm_0", "hand_1"))] == "adjacent links"
    kept = {frozenset(p) for p in arm.self_collision_pairs}
    assert frozenset(("base_link_0", "hand_0")) in kept and frozenset(("upper_arm_0", "hand_1")) in kept
    assert not kept & set(reasons)
    link = {g.name: arm.model.frames[g.parentFrame].name for g in arm.collision_model.geometryObjects}
    assert all(link[a] != link[b] for a, b in arm.self_collision_pairs)


def test_a_pair_in_contact_at_home_is_dropped(tmp_path):
    # a big ball on the hand touches the upper arm (not adjacent) at home
    text = ARM_URDF.replace('<sphere radius="0.035"/>', '<sphere radius="0.3"/>')
    robot = load_quietly(write_arm(tmp_path, text), fit=FAST)
    reasons = {frozenset(row[:2]): row[2] for row in robot.dropped_pairs}
    assert reasons[frozenset(("upper_arm_0", "hand_0"))] == "in contact at home"
    assert frozenset(("upper_arm_0", "hand_0")) not in {frozenset(p) for p in robot.self_collision_pairs}


def test_home_option_is_checked(arm_path):
    with pytest.raises(robots.HomeError, match="expected 4 values"):
        load_quietly(arm_path, home=[0.0, 0.0])
    with pytest.raises(robots.HomeError, match="elbow"):
        load_quietly(arm_path, home=[0.0, 0.0, 3.0, 0.0])


def _mesh_arm(folder, filename):
    """The test arm with the UR5 wrist mesh as the hand's collision geometry, named ``filename``."""
    text = ARM_URDF.replace(
        '<geometry><sphere radius="0.035"/></geometry>', f'<geometry><mesh filename="{filename}"/></geometry>'
    )
    return write_arm(folder, text)


def _copy_wrist_mesh(target, name="wrist3.stl"):
    source = share_dir() / "example-robot-data/robots/ur_description/meshes/ur5/collision" / name
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(source, target)
    return target


def test_meshes_resolve_relative_to_the_urdf(tmp_path):
    mesh = _copy_wrist_mesh(tmp_path / "meshes" / "wrist.stl")
    robot = load_quietly(_mesh_arm(tmp_path, "meshes/wrist.stl"), fit=FAST)
    assert str(mesh.resolve()) in {g.meshPath for g in robot.collision_model.geometryObjects}


def test_meshes_resolve_through_package_dirs(tmp_path):
    mesh = _copy_wrist_mesh(tmp_path / "shared" / "my_arm" / "meshes" / "wrist.stl")
    path = _mesh_arm(tmp_path / "urdf", "package://my_arm/meshes/wrist.stl")
    robot = load_quietly(path, package_dirs=[tmp_path / "shared"], fit=FAST)
    assert str(mesh.resolve()) in {g.meshPath for g in robot.collision_model.geometryObjects}


def test_a_missing_mesh_names_the_file(tmp_path):
    path = _mesh_arm(tmp_path, "package://my_arm/meshes/gone.stl")
    with pytest.raises(robots.MeshMissing) as error:
        load_quietly(path)
    assert "gone.stl" in str(error.value) and str(path) in str(error.value)


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("<robot name='a'><link name='b'>", "not XML"),
        ("<sdf version='1.6'/>", "<robot>"),
        ("<robot name='a'/>", "no <link>"),
        (
            "<robot name='a'><link name='b'/><joint name='j' type='fixed'><parent link='b'/>"
            "<child link='zz'/></joint></robot>",
            "unknown links",
        ),
        (
            "<robot name='a'><link name='b'/><link name='c'/><joint name='j' type='continuous'>"
            "<parent link='b'/><child link='c'/><limit velocity='fast'/></joint></robot>",
            "must be numbers",
        ),
    ],
)
def test_malformed_urdf_names_the_file(tmp_path, text, reason):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    with pytest.raises(robots.RobotFileError, match=reason) as error:
        load_quietly(path)
    assert error.value.file == str(path)


def test_missing_urdf_and_srdf_name_the_file(tmp_path, arm_path):
    with pytest.raises(robots.RobotFileError, match="gone.urdf"):
        robots.load(tmp_path / "gone.urdf")
    bad = tmp_path / "bad.srdf"
    bad.write_text("<robot><disable_collisions link1='a'/></robot>")
    with pytest.raises(SrdfError, match="bad.srdf.*link2"):
        load_quietly(arm_path, srdf=bad)
    with pytest.raises(SrdfError, match="gone.srdf"):
        load_quietly(arm_path, srdf=tmp_path / "gone.srdf")


def test_an_edited_urdf_loads_again(tmp_path):
    path = write_arm(tmp_path)
    first = load_quietly(path, fit=FAST)
    path.write_text(ARM_URDF.replace('velocity="2.5"', 'velocity="1.5"'))
    second = load_quietly(path, fit=FAST)
    assert second is not first and second.v_max[2] == 1.5


def test_reload_rebuilds_from_source_and_options(ur5_path_robot):
    again = robots.reload(ur5_path_robot)
    assert again is robots.reload(again)
    assert again.source == ur5_path_robot.source and again.ee_frame == "tool0"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert robots.reload(robots.load("ur5")) is robots.load("ur5")
