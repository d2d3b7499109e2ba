"""Fitted control spheres, cached on disk in the user's cache folder (never inside the installed package).

The folder is ``$RMP_CENTROIDS_CACHE`` when set, else ``$XDG_CACHE_HOME/rmp-centroids``, else
``~/.cache/rmp-centroids``. One JSON file per fit, named by a SHA-256 key of everything the fit depends on:
the robot's URDF (as prepared for Pinocchio), the bytes of each collision mesh, the locked joints, the fitting
parameters and :data:`FIT_VERSION` (raised whenever the fitter's output changes). An edited URDF or mesh, or
another parameter, is another key: the robot is fitted again. A cache folder that cannot be written only
costs the fit on the next load (with a warning).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import warnings
from dataclasses import asdict
from pathlib import Path

import numpy as np

from robots.robot import Robot, Spheres
from robots.sphere_fit import FitParameters, fit_robot

ENV = "RMP_CENTROIDS_CACHE"
"""Environment variable that overrides the cache folder."""
FIT_VERSION = 2
"""Version of the fitter's output (part of every key)."""

_fits = 0


def fit_count() -> int:
    """Number of sphere fits this process has run (a cache hit runs none)."""
    return _fits


def cache_dir() -> Path:
    """Return the cache folder (module docstring); it may not exist yet."""
    if os.environ.get(ENV):
        return Path(os.environ[ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "rmp-centroids"


def cache_key(xml: str, meshes, locked: dict[str, float], parameters: FitParameters) -> str:
    """Return the SHA-256 key of a fit (module docstring)."""
    digest = hashlib.sha256()
    digest.update(f"fit-version {FIT_VERSION}\n".encode())
    digest.update(json.dumps(asdict(parameters), sort_keys=True).encode())
    digest.update(json.dumps(sorted(locked.items())).encode())
    digest.update(xml.encode())
    for mesh in sorted({str(m) for m in meshes}):
        digest.update(mesh.encode())
        digest.update(hashlib.sha256(Path(mesh).read_bytes()).digest())
    return digest.hexdigest()


def cached_spheres(robot: Robot, key: str, parameters: FitParameters) -> tuple[Spheres, bool]:
    """Return the spheres of ``robot`` under ``key``, and whether they came from the cache (else a fit)."""
    global _fits
    file = cache_dir() / f"{_safe(robot.name)}-{key[:24]}.json"
    spheres = _read(robot, file, key)
    if spheres is not None:
        return spheres, True
    _fits += 1
    spheres = fit_robot(robot, parameters)
    _write(file, key, robot.name, parameters, spheres)
    return spheres, False


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)[:40] or "robot"


def _read(robot: Robot, file: Path, key: str) -> Spheres | None:
    try:
        document = json.loads(file.read_text())
        if document.get("key") != key:
            return None
        rows = document["spheres"]
        frames = tuple(row["frame"] for row in rows)
        model = robot.model
        if not all(model.existFrame(f) for f in frames):
            return None
        return Spheres(
            frames,
            np.array([model.getFrameId(f) for f in frames], dtype=int),
            np.array([row["center"] for row in rows], dtype=float).reshape(-1, 3),
            np.array([row["radius"] for row in rows], dtype=float),
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _write(file: Path, key: str, name: str, parameters: FitParameters, spheres: Spheres) -> None:
    document = {
        "key": key,
        "robot": name,
        "fit_version": FIT_VERSION,
        "parameters": asdict(parameters),
        "spheres": [
            {"frame": f, "center": [float(x) for x in c], "radius": float(r)}
            for f, c, r in zip(spheres.frames, spheres.centers, spheres.radii, strict=True)
        ],
    }
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        handle, temp = tempfile.mkstemp(prefix=f".{file.name}.", suffix=".tmp", dir=file.parent)
        with os.fdopen(handle, "w") as stream:
            json.dump(document, stream, indent=1)
        os.replace(temp, file)
    except OSError as error:
        warnings.warn(
            f"cannot write the sphere cache {file}: {error}; set {ENV} to a writable folder", stacklevel=3
        )
