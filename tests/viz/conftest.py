import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import robots
from rmp.geometry import Box, Sphere

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--virtual-time-budget=5000",
    "--window-size=640,480",
]


@pytest.fixture(scope="session")
def panda():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return robots.load("panda")


def synthetic_run(observer, robot, duration_s=1.0, dt=0.002, dominant="collision_rmp"):
    """Drive an observer with a sinusoidal joint motion and one moving sphere obstacle."""
    obstacles = [Sphere([0.45, 0.0, 0.45], 0.08)]
    targets = [(np.array([0.5, 0.2, 0.4]), None), (np.array([0.4, -0.2, 0.5]), np.eye(3))]
    data = robot.model.createData()
    frame = robot.model.getFrameId(robot.ee_frame)
    observer.start(robot, obstacles, targets, duration_s)
    try:
        for k in range(int(round(duration_s / dt)) + 1):
            t = k * dt
            q = robot.home + 0.4 * np.sin(2 * np.pi * t)
            pin.framesForwardKinematics(robot.model, data, q)
            moved = [obstacles[0].moved([0.45, 0.1 * np.sin(2 * np.pi * t), 0.45])]
            observer.update(t, q, moved, data.oMf[frame].translation.copy(), int(t > 0.5), dominant)
    finally:
        observer.close()
    return obstacles, targets


def box_scene():
    return [Box([0.4, -0.3, 0.2], [0.05, 0.05, 0.2])]


def chromium():
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(page: Path, out: Path, tmp: Path) -> np.ndarray:
    """Screenshot ``page`` with headless Chromium (three tries: its zygote is flaky); return RGB pixels.

    A recording is about 15 MB of inlined meshes: on a loaded machine parsing it takes tens of seconds, so
    each try gets 90 s.
    """
    from PIL import Image

    binary = chromium()
    for attempt in range(3):
        profile = tmp / f"profile{attempt}"
        cmd = [
            "timeout",
            "90",
            binary,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={out}",
            page.resolve().as_uri(),
        ]
        subprocess.run(cmd, capture_output=True, timeout=120)
        if out.is_file() and out.stat().st_size > 0:
            return np.asarray(Image.open(out).convert("RGB")).astype(float)
    raise AssertionError(f"chromium wrote no screenshot of {page}")
