"""``render_png``: a picture of one state, rendered offscreen by MuJoCo (for reports and the README).

The scene is the MuJoCo model of the run (:func:`robots.mujoco_model.build_spec`: the robot's collision
meshes, the floor and the obstacles), posed at ``q``, under a light sky, on a light floor. The camera frames
the arm, the obstacles, the targets and the drawn motion (:func:`viz.framing.frame_robot`: everything fits,
from the side that hides the least of the arm). Over it: the targets (green balls in a halo), the tool's
trace (a purple polyline), ghosted poses along the way (translucent blue), the control spheres on request,
and the points of point clouds.

Rendering needs an offscreen OpenGL (:mod:`viz.gl`): EGL first (``MUJOCO_GL=egl``, the default set here),
then OSMesa (``apt-get install libosmesa6``); when EGL fails after OpenGL was bound in this process, the
OSMesa attempt runs in a child process (``python -m viz.snapshot``).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pickle  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from viz.errors import VizUnavailable  # noqa: E402
from viz.framing import CAMERA_REFERENCE_LENGTH_M, View, camera_scale, frame_robot, sphere_world  # noqa: E402
from viz.gl import NoContextError, gl_context  # noqa: E402
from viz.overlay import add_ball, add_ghosts, add_trace  # noqa: E402

__all__ = [
    "CAMERA_REFERENCE_LENGTH_M",
    "SPHERE_RGBA",
    "camera_scale",
    "render_array",
    "render_png",
    "snapshot_view",
    "sphere_world",
    "write_png",
]

HEADLIGHT_AMBIENT = (0.35, 0.35, 0.35)
HEADLIGHT_DIFFUSE = (0.55, 0.55, 0.55)
SKY_TOP_RGB = (0.95, 0.96, 0.98)
SKY_BOTTOM_RGB = (0.7, 0.78, 0.88)
FLOOR_RGB = ((0.9, 0.91, 0.93), (0.8, 0.82, 0.86))
FLOOR_EMISSION = 0.35
TARGET_RADIUS_M = 0.02
TARGET_HALO_SCALE = 2.2
TARGET_RGBA = (0.1, 0.75, 0.25, 1.0)
TARGET_HALO_RGBA = (0.1, 0.85, 0.3, 0.3)
SPHERE_RGBA = (0.2, 0.5, 0.95, 0.3)
"""Colour of the control spheres drawn with ``spheres=True``."""
#: points of clouds (cloud obstacles, a depth camera's last cloud) are drawn as small blue balls
POINT_RADIUS_M = 0.004
POINT_RGBA = (0.15, 0.45, 0.95, 1.0)
MAX_DRAWN_POINTS = 6000


def snapshot_view(
    robot,
    q: np.ndarray,
    obstacles: Sequence = (),
    *,
    targets: Sequence[np.ndarray] = (),
    trace: np.ndarray | None = None,
    ghosts: Sequence[np.ndarray] = (),
    aspect: float = 4.0 / 3.0,
    azimuth_deg: float | None = None,
) -> View:
    """The camera of a snapshot: :func:`viz.framing.frame_robot` on the arm at ``q`` and at the ``ghosts``.

    The targets (with their halo) and the ``trace`` are framed and kept in sight too; ``azimuth_deg`` fixes
    the azimuth instead of choosing it.
    """
    marks = [np.asarray(p, dtype=float).reshape(-1, 3) for p in targets]
    radii = [np.full(1, TARGET_HALO_SCALE * TARGET_RADIUS_M * camera_scale(robot)) for _ in marks]
    if trace is not None and len(trace):
        marks.append(np.asarray(trace, dtype=float).reshape(-1, 3))
        radii.append(np.zeros(len(marks[-1])))
    return frame_robot(
        robot,
        [np.asarray(q, dtype=float), *ghosts],
        obstacles,
        marks=np.concatenate([np.zeros((0, 3)), *marks]),
        mark_radii=np.concatenate([np.zeros(0), *radii]),
        aspect=aspect,
        azimuth_deg=azimuth_deg,
    ).view


def _model(robot, obstacles: Sequence, floor: bool, width: int, height: int, view: View):
    """The compiled MuJoCo scene under a light sky, on a light floor, sized for the picture."""
    import mujoco

    from robots.mujoco_model import build_spec

    spec = build_spec(robot, tuple(obstacles), floor=floor)
    for texture in spec.textures:
        if texture.name == "grid":
            texture.rgb1, texture.rgb2 = FLOOR_RGB
    for material in spec.materials:
        if material.name == "grid":
            material.emission = FLOOR_EMISSION
    sky = spec.add_texture()
    sky.name = "sky"
    sky.type = mujoco.mjtTexture.mjTEXTURE_SKYBOX
    sky.builtin = mujoco.mjtBuiltin.mjBUILTIN_GRADIENT
    sky.rgb1, sky.rgb2 = SKY_TOP_RGB, SKY_BOTTOM_RGB
    sky.width, sky.height = 64, 384
    model = spec.compile()
    model.vis.global_.offwidth = max(int(width), model.vis.global_.offwidth)
    model.vis.global_.offheight = max(int(height), model.vis.global_.offheight)
    model.vis.global_.fovy = view.fovy_deg
    model.vis.headlight.ambient[:] = HEADLIGHT_AMBIENT
    model.vis.headlight.diffuse[:] = HEADLIGHT_DIFFUSE
    model.vis.rgba.haze[:] = (*SKY_BOTTOM_RGB, 1.0)
    return model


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
    azimuth_deg: float | None = None,
    view: View | None = None,
    trace: np.ndarray | None = None,
    ghosts: Sequence[np.ndarray] = (),
) -> np.ndarray:
    """Render ``robot`` at configuration ``q`` among ``obstacles``; return RGB pixels ``(height, width, 3)``.

    Args:
        robot: the :class:`robots.Robot`.
        q: joint configuration, shape ``(robot.nq,)`` [rad].
        obstacles: obstacles (world frame): primitives, meshes, point clouds.
        width: image width [px].
        height: image height [px].
        targets: target positions [m] drawn as green balls in a halo.
        floor: draw the floor.
        spheres: draw the robot's control spheres (translucent blue) over it.
        points: extra points (N, 3) [m] drawn as small blue balls (e.g. a depth camera's cloud); the points of
            point-cloud obstacles are drawn too (their MuJoCo geom is their convex hull).
        azimuth_deg: fix the camera's azimuth [deg] (default: chosen, see :func:`snapshot_view`).
        view: the camera (default: :func:`snapshot_view`).
        trace: tool positions (N, 3) [m] drawn as a polyline.
        ghosts: configurations drawn as translucent poses.

    Raises:
        VizUnavailable: if no offscreen OpenGL backend works in this process.

    """
    import mujoco

    from rmp.errors import ShapeError

    q = np.asarray(q, dtype=float)
    if q.shape != (robot.nq,):
        raise ShapeError("q", (robot.nq,), q.shape)
    ghosts = [np.asarray(g, dtype=float) for g in ghosts]
    for ghost in ghosts:
        if ghost.shape != (robot.nq,):
            raise ShapeError("ghost configuration", (robot.nq,), ghost.shape)
    if view is None:
        view = snapshot_view(
            robot,
            q,
            obstacles,
            targets=targets,
            trace=trace,
            ghosts=ghosts,
            aspect=width / height,
            azimuth_deg=azimuth_deg,
        )
    model = _model(robot, obstacles, floor, width, height, view)
    data = mujoco.MjData(model)
    data.qpos[: robot.nq] = q
    mujoco.mj_kinematics(model, data)
    try:
        context = gl_context(model.vis.global_.offwidth, model.vis.global_.offheight)
    except NoContextError as error:
        raise VizUnavailable(
            f"no offscreen OpenGL for the snapshot ({error}); install EGL or OSMesa "
            "(apt-get install libegl1 libosmesa6)"
        ) from error
    try:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = view.lookat
        camera.distance = view.distance_m
        camera.azimuth = view.azimuth_deg
        camera.elevation = view.elevation_deg
        scene = mujoco.MjvScene(model, maxgeom=12000 + MAX_DRAWN_POINTS)
        mujoco.mjv_updateScene(
            model, data, mujoco.MjvOption(), None, camera, mujoco.mjtCatBit.mjCAT_ALL, scene
        )
        add_ghosts(model, data, scene, ghosts, robot.nq)
        if trace is not None:
            add_trace(scene, trace)
        radius = camera_scale(robot) * TARGET_RADIUS_M
        for target in targets:
            add_ball(scene, target, radius, TARGET_RGBA)
            add_ball(scene, target, TARGET_HALO_SCALE * radius, TARGET_HALO_RGBA)
        if spheres:
            for center, r in zip(*sphere_world(robot, q), strict=True):
                add_ball(scene, center, float(r), SPHERE_RGBA)
        for point in _cloud_points(obstacles, points):
            add_ball(scene, point, POINT_RADIUS_M, POINT_RGBA)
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
    azimuth_deg: float | None = None,
    view: View | None = None,
    trace: np.ndarray | None = None,
    ghosts: Sequence[np.ndarray] = (),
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
            view=view,
            trace=trace,
            ghosts=ghosts,
        )
    except VizUnavailable as error:
        cause = error.__cause__
        if not (isinstance(cause, NoContextError) and cause.retry_in_child):
            raise
        source = (robot.source or robot.name, dict(robot.options))
        extras = {"spheres": spheres, "points": points, "azimuth_deg": azimuth_deg, "view": view}
        extras.update(trace=trace, ghosts=[np.asarray(g) for g in ghosts])
        _render_in_child((*source, extras), q, obstacles, path, width, height, targets, error)
        return path
    write_png(pixels, path)
    return path


def write_png(pixels: np.ndarray, path: Path) -> None:
    """Write RGB ``pixels`` as a PNG at ``path``, atomically (:func:`rmp.files.write_bytes`)."""
    import io

    from PIL import Image

    from rmp.files import write_bytes

    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    Image.fromarray(pixels).save(buffer, format="PNG", optimize=True)
    write_bytes(path, buffer.getvalue())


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

    ``extras`` holds the keyword arguments ``spheres``, ``points``, ``azimuth_deg``, ``view``, ``trace`` and
    ``ghosts`` of :func:`render_array`; a plain robot name as the source renders with the defaults.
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
