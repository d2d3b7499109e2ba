"""The MuJoCo model agrees with the Pinocchio model built from the same URDF."""

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from rmp.geometry.primitives import Box, Capsule, Plane, Sphere
from robots.mujoco_model import (
    EE_SITE,
    FLOOR,
    ROBOT_BIT,
    ObstacleError,
    build_model,
    build_spec,
    detect_contacts,
    lock_joints,
    obstacle_name,
    urdf_text,
)
from tests.conftest import ALL_ROBOTS, load_robot


@pytest.fixture(scope="module")
def world(every_robot):
    model = build_model(every_robot)
    return every_robot, model, mujoco.MjData(model)


def random_configurations(robot, count, seed):
    rng = np.random.default_rng(seed)
    low, high = np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi)
    return rng.uniform(low, high, size=(count, robot.nq))


def full_mass_matrix(model, data):
    mass = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass)  # MuJoCo 4 signature (model, data, dst)
    return mass


def test_joint_order_and_sizes(world):
    robot, model, _ = world
    assert model.nq == robot.nq and model.nv == robot.nv
    assert [model.joint(i).name for i in range(model.njnt)] == robot.joint_names
    assert [model.actuator(i).name for i in range(model.nu)] == robot.joint_names
    assert np.all(model.actuator_gear[:, 0] == 1.0)
    assert not model.actuator_ctrllimited.any() and not model.actuator_forcelimited.any()
    assert not model.jnt_actfrclimited.any()  # the URDF effort limits would clamp the motors
    np.testing.assert_allclose(model.jnt_range[:, 0], robot.q_min)
    np.testing.assert_allclose(model.jnt_range[:, 1], robot.q_max)


def test_mass_matrix_matches_pinocchio(world):
    robot, model, data = world
    pdata = robot.model.createData()
    for q in random_configurations(robot, 10, seed=1):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        expected = pin.crba(robot.model, pdata, q)
        expected = np.triu(expected) + np.triu(expected, 1).T
        np.testing.assert_allclose(full_mass_matrix(model, data), expected, atol=1e-8)


def test_bias_and_damping_match_pinocchio(world):
    robot, model, data = world
    pdata = robot.model.createData()
    rng = np.random.default_rng(2)
    for q in random_configurations(robot, 5, seed=2):
        v = rng.normal(size=robot.nv)
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_forward(model, data)
        rnea = pin.rnea(robot.model, pdata, q, v, np.zeros(robot.nv))
        np.testing.assert_allclose(data.qfrc_bias, rnea, atol=1e-8)
        np.testing.assert_allclose(data.qfrc_passive, -robot.model.damping * v, atol=1e-12)


def test_ee_site_matches_pinocchio_frame(world):
    robot, model, data = world
    pdata = robot.model.createData()
    frame = robot.model.getFrameId(robot.ee_frame)
    site = model.site(EE_SITE).id
    for q in random_configurations(robot, 10, seed=3):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pin.framesForwardKinematics(robot.model, pdata, q)
        np.testing.assert_allclose(data.site_xpos[site], pdata.oMf[frame].translation, atol=1e-9)
        np.testing.assert_allclose(data.site_xmat[site].reshape(3, 3), pdata.oMf[frame].rotation, atol=1e-9)


def test_every_link_body_matches_pinocchio(world):
    """Each MuJoCo body (static links kept) sits where Pinocchio puts the frame of the same name."""
    robot, model, data = world
    pdata = robot.model.createData()
    q = random_configurations(robot, 1, seed=4)[0]
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    pin.framesForwardKinematics(robot.model, pdata, q)
    checked = 0
    for body in range(1, model.nbody):
        name = model.body(body).name
        if robot.model.existFrame(name):
            placement = pdata.oMf[robot.model.getFrameId(name)]
            np.testing.assert_allclose(data.xpos[body], placement.translation, atol=1e-9)
            np.testing.assert_allclose(data.xmat[body].reshape(3, 3), placement.rotation, atol=1e-9)
            checked += 1
    assert checked >= robot.nv


def test_panda_fingers_are_locked():
    robot = load_robot("panda")
    spec = build_spec(robot)
    model = spec.compile()
    names = [model.joint(i).name for i in range(model.njnt)]
    assert not any("finger" in name for name in names)
    assert model.neq == 0
    assert {"panda_leftfinger", "panda_rightfinger"} <= {model.body(i).name for i in range(model.nbody)}


def test_meshes_resolved_to_installed_files():
    for name in ALL_ROBOTS:
        spec = build_spec(load_robot(name))
        assert spec.meshes
        for mesh in spec.meshes:
            assert not mesh.file.startswith("package://")
            assert Path(mesh.file).is_file() and not mesh.file.endswith(".dae")


def test_physics_options(world):
    _, model, _ = world
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    for flag in ("EULERDAMP", "CONTACT", "LIMIT", "FRICTIONLOSS", "EQUALITY"):
        assert model.opt.disableflags & int(getattr(mujoco.mjtDisableBit, f"mjDSBL_{flag}"))
    assert model.opt.enableflags & int(mujoco.mjtEnableBit.mjENBL_INVDISCRETE)


def test_collision_bits(world):
    _, model, _ = world
    floor = model.geom(FLOOR).id
    for geom in range(model.ngeom):
        if geom == floor:
            assert (model.geom_contype[geom], model.geom_conaffinity[geom]) == (0, ROBOT_BIT)
        else:
            assert (model.geom_contype[geom], model.geom_conaffinity[geom]) == (ROBOT_BIT, 0)


def test_no_self_contacts_but_they_would_exist():
    """Random Panda poses that self-intersect report nothing; with self-contacts enabled they would."""
    robot = load_robot("panda")
    model = build_model(robot, floor=False)
    spec = build_spec(robot, floor=False)
    for geom in spec.geoms:
        geom.conaffinity = ROBOT_BIT
    selfish = spec.compile()
    data, selfish_data = mujoco.MjData(model), mujoco.MjData(selfish)
    self_contacts = 0
    for q in random_configurations(robot, 30, seed=5):
        data.qpos[:] = selfish_data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_kinematics(selfish, selfish_data)
        assert detect_contacts(model, data) == 0
        self_contacts += detect_contacts(selfish, selfish_data)
    assert self_contacts > 0


def test_base_on_floor_is_not_a_contact(world):
    robot, model, data = world
    data.qpos[:] = robot.home
    mujoco.mj_kinematics(model, data)
    assert detect_contacts(model, data) == 0


def test_link_below_floor_is_a_contact(world):
    robot, model, data = world
    site = model.site(EE_SITE).id
    for q in random_configurations(robot, 200, seed=6):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        if data.site_xpos[site][2] < -0.05:
            break
    else:
        pytest.fail("no random pose puts the tool below the floor")
    count = detect_contacts(model, data)
    floor = model.geom(FLOOR).id
    assert count > 0
    assert all(floor in pair for pair in data.contact.geom[:count])
    assert data.contact.dist[:count].min() < -0.05 + 1e-6


OBSTACLES = (
    Sphere([0.5, 0.0, 0.5], 0.1),
    Box([0.4, 0.3, 0.3], [0.1, 0.05, 0.2], rotation=pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)),
    Capsule([0.3, -0.3, 0.2], [0.4, -0.2, 0.6], 0.05),
    Plane([0.0, 0.0, -1.0], offset=-1.2),
)


def test_all_primitives_build_as_named_geoms():
    model = build_model(load_robot("panda"), OBSTACLES, moving=[0, 2])
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    geoms = [model.geom(obstacle_name(i)) for i in range(len(OBSTACLES))]
    expected = [mujoco.mjtGeom.mjGEOM_SPHERE, mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CAPSULE]
    assert [int(g.type[0]) for g in geoms[:3]] == [int(t) for t in expected]
    assert int(geoms[3].type[0]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
    sphere, box, capsule, plane = (g.id for g in geoms)
    np.testing.assert_allclose(data.geom_xpos[sphere], OBSTACLES[0].center)
    np.testing.assert_allclose(model.geom_size[sphere][0], 0.1)
    np.testing.assert_allclose(model.geom_size[box], OBSTACLES[1].half_extents)
    np.testing.assert_allclose(data.geom_xmat[box].reshape(3, 3), OBSTACLES[1].rotation, atol=1e-12)
    radius, half = model.geom_size[capsule][:2]
    axis = data.geom_xmat[capsule].reshape(3, 3)[:, 2]
    center = data.geom_xpos[capsule]
    np.testing.assert_allclose(radius, 0.05)
    np.testing.assert_allclose(center - half * axis, OBSTACLES[2].a, atol=1e-12)
    np.testing.assert_allclose(center + half * axis, OBSTACLES[2].b, atol=1e-12)
    np.testing.assert_allclose(data.geom_xmat[plane].reshape(3, 3)[:, 2], OBSTACLES[3].normal, atol=1e-12)
    np.testing.assert_allclose(OBSTACLES[3].normal @ data.geom_xpos[plane], OBSTACLES[3].offset, atol=1e-12)
    bodies = [model.geom_bodyid[g.id] for g in geoms]
    assert [int(model.body_mocapid[b]) >= 0 for b in bodies] == [True, False, True, False]
    for g in geoms:
        assert (model.geom_contype[g.id], model.geom_conaffinity[g.id]) == (0, ROBOT_BIT)


def test_plane_obstacle_is_the_half_space():
    """A ceiling plane at z = 0.5 (free side below) cuts the Panda at home; one at 1.2 does not."""
    robot = load_robot("panda")
    for offset, touching in ((-0.5, True), (-1.2, False)):
        model = build_model(robot, [Plane([0.0, 0.0, -1.0], offset=offset)], floor=False)
        data = mujoco.MjData(model)
        data.qpos[:] = robot.home
        mujoco.mj_kinematics(model, data)
        assert (detect_contacts(model, data) > 0) == touching


def test_invalid_obstacles_raise():
    robot = load_robot("panda")
    with pytest.raises(ObstacleError, match="valid types"):
        build_spec(robot, ["not a primitive"])
    with pytest.raises(ObstacleError, match="out of range"):
        build_spec(robot, OBSTACLES[:1], moving=[1])


def test_no_floor():
    model = build_model(load_robot("ur5"), floor=False)
    assert FLOOR not in [model.geom(i).name for i in range(model.ngeom)]


@pytest.mark.parametrize("joint, value", [("panda_joint4", -1.2), ("panda_joint6", 0.7)])
def test_locking_a_hinge_equals_holding_it(joint, value):
    """A hinge locked at ``value`` puts every body where the free joint at ``value`` does."""
    robot = load_robot("panda")
    free = mujoco.MjSpec.from_string(urdf_text(robot))
    lock_joints(free, robot.locked)
    locked = mujoco.MjSpec.from_string(urdf_text(robot))
    lock_joints(locked, {**robot.locked, joint: value})
    free_model, locked_model = free.compile(), locked.compile()
    assert locked_model.nq == free_model.nq - 1
    q = robot.home.copy()
    q[robot.joint_names.index(joint)] = value
    free_data, locked_data = mujoco.MjData(free_model), mujoco.MjData(locked_model)
    free_data.qpos[:] = q
    locked_data.qpos[:] = np.delete(q, robot.joint_names.index(joint))
    mujoco.mj_kinematics(free_model, free_data)
    mujoco.mj_kinematics(locked_model, locked_data)
    for body in range(free_model.nbody):
        other = locked_model.body(free_model.body(body).name).id
        np.testing.assert_allclose(locked_data.xpos[other], free_data.xpos[body], atol=1e-12)
        np.testing.assert_allclose(locked_data.xmat[other], free_data.xmat[body], atol=1e-12)
