"""URDF edits of the registered arms: continuous joints bounded, joint names that clash with links renamed."""

from xml.etree import ElementTree

import numpy as np
import pinocchio as pin
import pytest

from robots.urdf_edit import CONTINUOUS_LIMIT, bounded_urdf, bounded_urdf_text

URDF = """<robot name="two">
  <link name="base"/><link name="arm"/><link name="hand"/>
  <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  <joint name="hand" type="revolute"><parent link="arm"/><child link="hand"/><axis xyz="0 1 0"/>
    <origin xyz="0 0 0.3"/><limit lower="-1" upper="1" effort="5" velocity="2"/></joint>
  <transmission name="t"><joint name="hand"/></transmission>
</robot>"""


def test_continuous_joint_becomes_bounded_revolute(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    model = pin.buildModelFromXML(bounded_urdf_text(path))
    assert model.nq == model.nv == 2
    assert (
        model.lowerPositionLimit[0] == -CONTINUOUS_LIMIT and model.upperPositionLimit[0] == CONTINUOUS_LIMIT
    )
    assert model.upperPositionLimit[1] == 1.0  # other limits untouched


def test_joint_named_like_a_link_is_renamed_everywhere(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    root = bounded_urdf(path)
    assert [j.get("name") for j in root.findall("joint")] == ["spin", "hand_joint"]
    assert root.find("transmission/joint").get("name") == "hand_joint"
    original = pin.buildModelFromXML(URDF)
    assert "hand" in list(original.names)
    assert list(pin.buildModelFromXML(ElementTree.tostring(root, encoding="unicode")).names)[1:] == [
        "spin",
        "hand_joint",
    ]


def test_mount_turns_the_arm_about_z_and_keeps_its_links(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF)
    plain = pin.buildModelFromXML(bounded_urdf_text(path))
    turned = pin.buildModelFromXML(bounded_urdf_text(path, mount_yaw=0.5 * np.pi))
    assert turned.nq == plain.nq and list(turned.names) == list(plain.names)
    q = np.array([0.3, 0.7])
    poses = []
    for model in (plain, turned):
        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        poses.append(data.oMf[model.getFrameId("hand")])
    quarter = pin.utils.rotate("z", 0.5 * np.pi)
    point = np.array([0.1, 0.0, 0.2])  # a point on the hand, off the z axis: a turn moves it
    assert np.hypot(*poses[0].act(point)[:2]) > 0.05
    np.testing.assert_allclose(poses[1].act(point), quarter @ poses[0].act(point), atol=1e-12)
    np.testing.assert_allclose(poses[1].rotation, quarter @ poses[0].rotation, atol=1e-12)


def test_mount_needs_a_single_root(tmp_path):
    path = tmp_path / "two.urdf"
    path.write_text(URDF.replace('<link name="base"/>', '<link name="base"/><link name="loose"/>'))
    with pytest.raises(ValueError, match="root links"):
        bounded_urdf(path, mount_yaw=1.0)
