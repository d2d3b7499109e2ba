"""``render_png``: a picture of one state, rendered offscreen by MuJoCo (for reports and the README).

The scene is the MuJoCo model of the run (:func:`robots.mujoco_model.build_model`: the robot's collision
meshes, the floor and the obstacles), posed at ``q``. Rendering needs an offscreen OpenGL: EGL first
(``MUJOCO_GL=egl``, the default set here), then OSMesa (``apt-get install libosmesa6``). PyOpenGL binds one
platform per process, so when EGL fails after OpenGL was loaded the OSMesa attempt runs in a child process
(``python -m viz.snapshot``).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import importlib  # noqa: E402
import pickle  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from viz.errors import VizUnavailable  # noqa: E402

BACKENDS = ("egl", "osmesa")
#: Free camera: point looked at [m], distance [m], azimuth and elevation [deg].
CAMERA_LOOKAT_M = (0.3, 0.0, 0.35)
CAMERA_DISTANCE_M = 1.9
CAMERA_AZIMUTH_DEG = 145.0
CAMERA_ELEVATION_DEG = -22.0
HEADLIGHT_AMBIENT = (0.3, 0.3, 0.3)
HEADLIGHT_DIFFUSE = (0.5, 0.5, 0.5)
TARGET_RADIUS_M = 0.02
TARGET_RGBA = (0.1, 0.75, 0.25, 1.0)
SPHERE_RGBA = (0.2, 0.5, 0.95, 0.3)
"""Colour of the control spheres drawn with ``spheres=True``."""
#: points of clouds (cloud obstacles, a depth camera's last cloud) are drawn as small blue balls
POINT_RADIUS_M = 0.004
POINT_RGBA = (0.15, 0.45, 0.95, 1.0)
MAX_DRAWN_POINTS = 6000


class _NoContextError(Exception):
    def __init__(self, message: str, retry_in_child: bool):
        super().__init__(message)
        self.retry_in_child = retry_in_child


def _gl_context(width: int, height: int):
    """Return a current offscreen GL context, trying ``MUJOCO_GL`` first, then the other backend."""
    first = os.environ.get("MUJOCO_GL", "egl").lower()
    order = [first] + [name for name in BACKENDS if name != first]
    errors, skipped = [], False
    for name in order:
        if name not in BACKENDS:
            errors.append(f"{name}: not an offscreen backend (valid: {', '.join(BACKENDS)})")
            continue
        platform = os.environ.get("PYOPENGL_PLATFORM")
        if "OpenGL" in sys.modules and platform and platform.lower() != name:
            errors.append(f"{name}: PyOpenGL is already bound to {platform!r} in this process")
            skipped = True
            continue
        try:
            module = importlib.import_module(f"mujoco.{name}")
            context = module.GLContext(width, height)
            context.make_current()
            return context
        except Exception as error:  # noqa: BLE001 - any backend failure means "try the next one"
            errors.append(f"{name}: {type(error).__name__}: {error}")
    raise _NoContextError("; ".join(errors), retry_in_child=skipped)


def render_array(
    robot,
    q: np.ndarray,
    obstacles: Sequence = (),
    *,
    width: int = 640,
    height: int = 480,
    targets: Sequence[np.ndarray] = (),
    floor: bool = True,
    spheres: bool = False,
    points: np.ndarray | None = None,
    azimuth_deg: float = CAMERA_AZIMUTH_DEG,
) -> np.ndarray:
    """Render ``robot`` at configuration ``q`` among ``obstacles``; return RGB pixels ``(height, width, 3)``.

    Args:
        robot: the :class:`robots.Robot`.
        q: joint configuration, shape ``(robot.nq,)`` [rad].
        obstacles: obstacle primitives (world frame).
        width: image width [px].
        height: image height [px].
        targets: target positions [m] drawn as small green balls.
        floor: draw the floor.
        spheres: draw the robot's control spheres (translucent blue) over it.
        points: extra points (N, 3) [m] drawn as small blue balls (e.g. a depth camera's cloud); the points of
            point-cloud obstacles are drawn too (their MuJoCo geom is their convex hull).
        azimuth_deg: the camera's azimuth about the vertical through the point it looks at [deg].

    Raises:
        VizUnavailable: if no offscreen OpenGL backend works in this process.

    """
    import mujoco

    from rmp.errors import ShapeError
    from robots.mujoco_model import build_model

    q = np.asarray(q, dtype=float)
    if q.shape != (robot.nq,):
        raise ShapeError("q", (robot.nq,), q.shape)
    model = build_model(robot, tuple(obstacles), floor=floor)
    model.vis.global_.offwidth = max(int(width), model.vis.global_.offwidth)
    model.vis.global_.offheight = max(int(height), model.vis.global_.offheight)
    model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
    model.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE
    data = mujoco.MjData(model)
    data.qpos[: robot.nq] = q
    mujoco.mj_kinematics(model, data)
    try:
        context = _gl_context(model.vis.global_.offwidth, model.vis.global_.offheight)
    except _NoContextError as error:
        raise VizUnavailable(
            f"no offscreen OpenGL for the snapshot ({error}); install EGL or OSMesa "
            "(apt-get install libegl1 libosmesa6)"
        ) from error
    try:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = CAMERA_LOOKAT_M
        camera.distance = CAMERA_DISTANCE_M
        camera.azimuth = float(azimuth_deg)
        camera.elevation = CAMERA_ELEVATION_DEG
        scene = mujoco.MjvScene(model, maxgeom=10000 + MAX_DRAWN_POINTS)
        mujoco.mjv_updateScene(
            model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene
        )
        balls = [(np.asarray(p, dtype=float), TARGET_RADIUS_M, TARGET_RGBA) for p in targets]
        if spheres:
            balls += [(c, float(r), SPHERE_RGBA) for c, r in zip(*sphere_world(robot, q), strict=True)]
        for position, radius, rgba in balls:
            if scene.ngeom >= scene.maxgeom:
                break
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                mujoco.mjtGeom.mjGEOM_SPHERE,
                np.array([radius, 0.0, 0.0]),
                position,
                np.eye(3).ravel(),
                np.array(rgba, dtype=np.float32),
            )
            scene.ngeom += 1
        _add_points(scene, _cloud_points(obstacles, points))
        render_context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        try:
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, render_context)
            viewport = mujoco.MjrRect(0, 0, int(width), int(height))
            mujoco.mjr_render(viewport, scene, render_context)
            pixels = np.empty((int(height), int(width), 3), dtype=np.uint8)
            mujoco.mjr_readPixels(pixels, None, viewport, render_context)
        finally:
            render_context.free()
    finally:
        context.free()
    return np.flipud(pixels).copy()


def sphere_world(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World centres [m] ``(S, 3)`` and radii ``(S,)`` of ``robot``'s control spheres at ``q``."""
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q, dtype=float))
    spheres = robot.spheres
    centers = [data.oMf[int(f)].act(c) for f, c in zip(spheres.frame_ids, spheres.centers, strict=True)]
    return np.array(centers).reshape(-1, 3), np.asarray(spheres.radii, dtype=float)


def _cloud_points(obstacles: Sequence, points) -> np.ndarray:
    """The points to draw: those of point-cloud obstacles and ``points``, subsampled (seeded) to a budget."""
    clouds = [
        np.asarray(ob.points) for ob in obstacles if hasattr(ob, "field_query") and hasattr(ob, "radius")
    ]
    if points is not None:
        clouds.append(np.asarray(points, dtype=float).reshape(-1, 3))
    if not clouds:
        return np.zeros((0, 3))
    merged = np.concatenate(clouds)
    if len(merged) > MAX_DRAWN_POINTS:
        merged = merged[np.random.default_rng(0).choice(len(merged), MAX_DRAWN_POINTS, replace=False)]
    return merged


def _add_points(scene, points: np.ndarray) -> None:
    import mujoco

    size = np.array([POINT_RADIUS_M, 0.0, 0.0])
    rgba = np.array(POINT_RGBA, dtype=np.float32)
    for point in points:
        if scene.ngeom >= scene.maxgeom:
            break
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, size, point, np.eye(3).ravel(), rgba
        )
        scene.ngeom += 1


def render_png(
    robot,
    q: np.ndarray,
    obstacles: Sequence,
    path: str | os.PathLike,
    width: int = 640,
    height: int = 480,
    *,
    targets: Sequence[np.ndarray] = (),
    spheres: bool = False,
    points: np.ndarray | None = None,
    azimuth_deg: float = CAMERA_AZIMUTH_DEG,
) -> Path:
    """Render ``robot`` at ``q`` among ``obstacles`` (see :func:`render_array`) and write a PNG to ``path``.

    The file is written atomically (temporary file in the same folder, then ``os.replace``). If EGL fails
    after OpenGL was bound in this process, the render is retried with OSMesa in a child process.

    Returns:
        The path written.

    Raises:
        VizUnavailable: if neither EGL nor OSMesa can render.

    """
    path = Path(path)
    try:
        pixels = render_array(
            robot,
            q,
            obstacles,
            width=width,
            height=height,
            targets=targets,
            spheres=spheres,
            points=points,
            azimuth_deg=azimuth_deg,
        )
    except VizUnavailable as error:
        cause = error.__cause__
        if not (isinstance(cause, _NoContextError) and cause.retry_in_child):
            raise
        source = (robot.source or robot.name, dict(robot.options))
        extras = {"spheres": spheres, "points": points, "azimuth_deg": azimuth_deg}
        _render_in_child((*source, extras), q, obstacles, path, width, height, targets, error)
        return path
    write_png(pixels, path)
    return path


def write_png(pixels: np.ndarray, path: Path) -> None:
    """Write RGB ``pixels`` as a PNG at ``path``, atomically."""
    from PIL import Image

    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as file:
            Image.fromarray(pixels).save(file, format="PNG", optimize=True)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temp, 0o666 & ~umask)
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def _render_in_child(source, q, obstacles, path, width, height, targets, error) -> None:
    with tempfile.TemporaryDirectory() as folder:
        job = Path(folder) / "job.pickle"
        job.write_bytes(
            pickle.dumps(
                (
                    source,
                    np.asarray(q),
                    tuple(obstacles),
                    str(path),
                    width,
                    height,
                    [np.asarray(t) for t in targets],
                )
            )
        )
        env = dict(os.environ, MUJOCO_GL="osmesa", PYOPENGL_PLATFORM="osmesa")
        done = subprocess.run(
            [sys.executable, "-m", "viz.snapshot", str(job)],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise VizUnavailable(f"{error}; the OSMesa retry failed too: {tail}") from error


def main(argv: Sequence[str] | None = None) -> int:
    """Render one pickled job: ``((robot source, options, extras), q, obstacles, path, w, h, targets)``.

    ``extras`` holds the keyword arguments ``spheres``, ``points`` and ``azimuth_deg`` of
    :func:`render_array`; a plain robot name as the source renders with the defaults.
    """
    import robots

    args = sys.argv[1:] if argv is None else list(argv)
    source, q, obstacles, path, width, height, targets = pickle.loads(Path(args[0]).read_bytes())
    name, options, extras = (source, {}, {}) if isinstance(source, str) else source
    robot = robots.load(name, **options)
    pixels = render_array(robot, q, obstacles, width=width, height=height, targets=targets, **extras)
    write_png(pixels, Path(path))
    return 0


if __name__ == "__main__":
    sys.exit(main())
