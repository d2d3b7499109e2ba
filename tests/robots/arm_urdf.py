"""A small arm written by the tests: four joints (the wrist continuous), box, cylinder and sphere geometry."""

from __future__ import annotations

from pathlib import Path

ARM_URDF = """<?xml version="1.0"?>
<robot name="test_arm">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.16 0.16 0.1"/></geometry></collision>
  </link>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="base_link"/><child link="shoulder"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="50" velocity="2.0"/>
  </joint>
  <link name="shoulder">
    <inertial><origin xyz="0 0 0.06"/><mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.002"/></inertial>
    <collision><origin xyz="0 0 0.06"/>
      <geometry><cylinder radius="0.05" length="0.12"/></geometry></collision>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder"/><child link="upper_arm"/><origin xyz="0 0 0.12"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="50" velocity="2.0"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.07 0.07 0.3"/></geometry></collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="2.4" effort="30" velocity="2.5"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0 0 0.125"/><mass value="0.8"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.0005"/></inertial>
    <collision><origin xyz="0 0 0.125"/>
      <geometry><cylinder radius="0.03" length="0.25"/></geometry></collision>
  </link>
  <joint name="wrist_roll" type="continuous">
    <parent link="forearm"/><child link="hand"/><origin xyz="0 0 0.25"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="3.0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.01 0 0.04"/><mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0003"/></inertial>
    <collision><origin xyz="0 0 0.03"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0.02 0 0.07" rpy="0 0.3 0"/>
      <geometry><box size="0.04 0.06 0.04"/></geometry></collision>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/><child link="tool"/><origin xyz="0 0 0.1"/>
  </joint>
  <link name="tool"/>
</robot>
"""


def write_arm(folder: Path, text: str = ARM_URDF, name: str = "arm.urdf") -> Path:
    """Write the test arm's URDF into ``folder``; return its path."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path
