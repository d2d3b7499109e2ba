"""Per-robot facts that the URDF does not carry: files, tool frame, locked joints, home pose, limits."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class RobotSpec:
    """How to load one arm from example-robot-data.

    Attributes:
        name: registry name (``robots.load(name)``).
        urdf: URDF path relative to ``example-robot-data/robots``.
        srdf: SRDF path (disabled collision pairs), same root; a path starting with ``robots/`` is a file
            shipped in this package (for arms whose data has no SRDF with disabled pairs).
        ee_frame: end-effector (tool-centre) frame name.
        home: home configuration of the unlocked joints [rad].
        locked: joints removed from the model, with the value they are locked at [rad or m].
        accel_limit: joint acceleration limits [rad/s^2] (URDFs carry none).
        mount_yaw: rotation [rad] about the world ``z`` axis of the arm's base, for an arm whose URDF faces
            another way than ``+x`` at the middle of its base joint's range
            (:func:`robots.urdf_edit.mount`).
        description: one line for listings.

    """

    name: str
    urdf: str
    srdf: str
    ee_frame: str
    home: tuple[float, ...]
    accel_limit: tuple[float, ...]
    locked: dict[str, float] = field(default_factory=dict)
    description: str = ""
    mount_yaw: float = 0.0


SPECS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            name="panda",
            urdf="panda_description/urdf/panda.urdf",
            srdf="panda_description/srdf/panda.srdf",
            ee_frame="panda_hand_tcp",
            home=(0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398),
            # Franka Emika datasheet limits.
            accel_limit=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
            locked={"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04},
            description="Franka Emika Panda, 7 joints (fingers locked open)",
        ),
        RobotSpec(
            name="ur5",
            urdf="ur_description/urdf/ur5_robot.urdf",
            srdf="ur_description/srdf/ur5.srdf",
            ee_frame="tool0",
            home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0),
            accel_limit=(8.0, 8.0, 8.0, 12.0, 12.0, 12.0),
            description="Universal Robots UR5, 6 joints",
        ),
        RobotSpec(
            name="xarm7",
            urdf="xarm_description/urdf/xarm7.urdf",
            srdf="xarm_description/srdf/xarm7.srdf",
            ee_frame="link_eef",
            home=(0.0, -0.3, 0.0, 1.0, 0.0, 1.3, 0.0),
            accel_limit=(10.0, 10.0, 10.0, 10.0, 12.0, 12.0, 12.0),
            description="UFACTORY xArm7, 7 joints",
        ),
        RobotSpec(
            name="ur3",
            urdf="ur_description/urdf/ur3_robot.urdf",
            srdf="ur_description/srdf/ur3_gripper.srdf",
            ee_frame="tool0",
            # shoulder pan turned against the shoulder and wrist offsets: the tool sits on the +x axis
            home=(-0.2825, -1.2, 1.2, -1.5708, -1.5708, 0.0),
            accel_limit=(8.0, 8.0, 8.0, 12.0, 12.0, 12.0),
            description="Universal Robots UR3, 6 joints",
        ),
        RobotSpec(
            name="ur10",
            urdf="ur_description/urdf/ur10_robot.urdf",
            srdf="robots/data/ur10.srdf",
            ee_frame="tool0",
            home=(0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0),
            accel_limit=(6.0, 6.0, 8.0, 12.0, 12.0, 12.0),
            description="Universal Robots UR10, 6 joints",
        ),
        RobotSpec(
            name="z1",
            urdf="z1_description/urdf/z1.urdf",
            srdf="robots/data/z1.srdf",
            ee_frame="gripperMover",
            home=(0.0, 1.5, -1.3, -0.2, 0.0, 0.0),
            accel_limit=(10.0, 10.0, 10.0, 10.0, 10.0, 10.0),
            locked={"jointGripper": 0.0},
            description="Unitree Z1, 6 joints (gripper locked closed)",
        ),
        RobotSpec(
            name="kinova",
            urdf="kinova_description/robots/kinova.urdf",
            srdf="robots/data/kinova.srdf",
            ee_frame="j2s6s200_end_effector",
            home=(3.23, 2.92, 1.0, 4.2, 1.44, 1.32),
            accel_limit=(4.0, 4.0, 4.0, 6.0, 6.0, 6.0),
            description="Kinova Jaco 2 (j2s6s200), 6 joints, two fixed fingers",
        ),
        RobotSpec(
            name="so100",
            urdf="so_arm_description/urdf/so100.urdf",
            srdf="robots/data/so100.srdf",
            ee_frame="jaw",
            # The URDF faces -y at shoulder_pan = 0, the middle of its +-2 rad range: mounted a quarter turn,
            # it faces +x like the other arms, and the home pan of 0 leaves 2 rad either way.
            home=(0.0, 1.2, -1.2, -0.3, 0.0),
            mount_yaw=1.5707963267948966,
            accel_limit=(10.0, 10.0, 10.0, 10.0, 10.0),
            locked={"gripper_joint": 0.0},
            description="SO-ARM100 (LeRobot), 5 joints (gripper locked closed)",
        ),
        RobotSpec(
            name="so101",
            urdf="so_arm_description/urdf/so101.urdf",
            srdf="robots/data/so101.srdf",
            ee_frame="gripper_frame_link",
            home=(0.0, -0.8, 1.0, 0.8, 0.0),
            accel_limit=(10.0, 10.0, 10.0, 10.0, 10.0),
            locked={"gripper": 0.0},
            description="SO-101 (LeRobot), 5 joints (gripper locked closed)",
        ),
    )
}
