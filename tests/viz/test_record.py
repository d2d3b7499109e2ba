import base64
import re

import numpy as np
import pytest
import umsgpack

from tests.viz.conftest import chromium, screenshot, synthetic_run
from viz.framing import sphere_world
from viz.record import HtmlRecorder


def decoded_commands(html: str) -> list[dict]:
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [umsgpack.unpackb(base64.b64decode(blob)) for blob in blobs]


@pytest.fixture(scope="module")
def recording(panda, tmp_path_factory):
    folder = tmp_path_factory.mktemp("record")
    path = folder / "run.html"
    recorder = HtmlRecorder(path)
    synthetic_run(recorder, panda, duration_s=1.0)
    return path, recorder


def test_recording_holds_the_animation(recording, panda):
    path, recorder = recording
    html = path.read_text(encoding="utf-8")
    assert recorder.frames == 31  # 1 s at 30 Hz, frames 0..30
    commands = decoded_commands(html)
    animation = commands[-1]
    assert animation["type"] == "set_animation"
    clips = {entry["path"]: entry["clip"] for entry in animation["animations"]}
    link = next(p for p in clips if p.startswith(f"/meshcat/{panda.name}/visuals/panda_link4"))
    times = [key["time"] for key in clips[link]["tracks"][0]["keys"]]
    assert times == list(range(31))
    obstacle = clips["/meshcat/rmp/obstacles/0"]
    position = next(t for t in obstacle["tracks"] if t["name"] == ".position")
    ys = np.array([key["value"][1] for key in position["keys"]])
    steps = np.arange(501) * 0.002
    shown = [steps[np.searchsorted(np.floor(steps * 30 + 1e-9), k)] for k in range(31)]
    np.testing.assert_allclose(ys, 0.1 * np.sin(2 * np.pi * np.array(shown)), atol=1e-9)
    # The collision leaf dominates, so the nearest obstacle's highlight is shown.
    highlight = clips["/meshcat/rmp/obstacles/0/highlight"]["tracks"][0]
    assert highlight["name"] == ".visible" and highlight["keys"][0]["value"] is True
    objects = [c["path"] for c in commands if c["type"] == "set_object"]
    assert any(p.startswith(f"/meshcat/{panda.name}/visuals/") for p in objects)
    assert "/meshcat/rmp/targets/1/marker/triad" in objects
    assert sum(p.startswith("/meshcat/rmp/trace/") for p in objects) == 3


def test_recording_is_self_contained(recording):
    path, _ = recording
    html = path.read_text(encoding="utf-8")
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, flags=re.IGNORECASE)
    assert not re.search(r"<link[^>]*href\s*=\s*[\"']https?://", html, flags=re.IGNORECASE)
    assert "MeshCat.Viewer" in html
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left


def test_close_without_start_writes_nothing(tmp_path):
    recorder = HtmlRecorder(tmp_path / "never.html")
    recorder.close()
    recorder.close()
    assert list(tmp_path.iterdir()) == []


def test_close_replaces_an_existing_file_atomically(panda, tmp_path):
    path = tmp_path / "run.html"
    path.write_text("old")
    recorder = HtmlRecorder(path)
    synthetic_run(recorder, panda, duration_s=0.1)
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.html"]


@pytest.mark.skipif(chromium() is None, reason="chromium is not installed (apt-get install chromium)")
def test_recording_renders_offline_in_chromium(panda, tmp_path):
    with_robot = tmp_path / "robot.html"
    recorder = HtmlRecorder(with_robot)
    synthetic_run(recorder, panda, duration_s=1.0, dominant=None)
    without_robot = tmp_path / "empty.html"
    recorder = HtmlRecorder(without_robot)
    original = recorder.close
    recorder.close = lambda: (recorder.scene.vis[panda.name].delete(), original())
    synthetic_run(recorder, panda, duration_s=1.0, dominant=None)

    shot = screenshot(with_robot, tmp_path / "robot.png", tmp_path)
    empty = screenshot(without_robot, tmp_path / "empty.png", tmp_path)
    assert shot.shape == (480, 640, 3)
    assert shot.std(axis=(0, 1)).max() > 20.0  # not a blank page
    robot_pixels = np.abs(shot - empty).max(axis=2) > 40
    assert robot_pixels.sum() > 0.05 * robot_pixels.size  # the framed arm fills a good part of the view
    border = np.ones_like(robot_pixels)
    border[8:-8, 8:-8] = False
    assert robot_pixels[border].mean() < 0.05  # and it is inside it, not cut at the edges
    # The robot is light grey/white, unlike the blue background it hides.
    assert shot[robot_pixels].mean() > empty[robot_pixels].mean() + 20


def test_the_recording_opens_framed_on_the_run(recording, panda):
    path, recorder = recording
    commands = decoded_commands(path.read_text(encoding="utf-8"))
    shift = [c for c in commands if c["type"] == "set_transform" and c["path"] == "/meshcat"]
    camera = [
        c
        for c in commands
        if c["type"] == "set_property" and c["path"] == "/Cameras/default/rotated/<object>"
    ]
    assert len(shift) == 1 and camera and camera[-1]["property"] == "position"
    lookat = -np.array(shift[0]["matrix"]).reshape(4, 4).T[:3, 3]  # meshcat matrices are column-major
    x, y, z = camera[-1]["value"]  # the camera in its y-up frame
    eye = np.array([x, -z, y])  # in the world, relative to the look-at point
    forward = -eye / np.linalg.norm(eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    tan_v = np.tan(np.radians(75.0) / 2)  # meshcat's default camera
    poses = recorder.scene.poses
    assert len(poses) == recorder.frames
    for q in poses[:: max(1, len(poses) // 10)]:
        centers, radii = sphere_world(panda, q)
        relative = centers - lookat - eye
        depth = relative @ forward
        assert np.all(np.abs(relative @ up) + radii <= tan_v * depth + 1e-6)
        assert np.all(np.abs(relative @ right) + radii <= 4 / 3 * tan_v * depth + 1e-6)
    # framed, not far away: the arm spans more than a third of the height at some pose
    centers, radii = sphere_world(panda, poses[0])
    relative = centers - lookat - eye
    spans = (relative @ up) / (tan_v * (relative @ forward))
    assert spans.max() - spans.min() > 0.6
