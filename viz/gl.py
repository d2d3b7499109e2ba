"""An offscreen OpenGL context for MuJoCo: EGL first (``MUJOCO_GL=egl``), then OSMesa.

PyOpenGL binds one platform per process: when EGL fails after OpenGL was loaded, the OSMesa attempt cannot
run here, and :class:`NoContextError` says so (``retry_in_child``) so that the caller renders in a child
process.
"""

from __future__ import annotations

import importlib
import os
import sys

BACKENDS = ("egl", "osmesa")


class NoContextError(Exception):
    """No backend gave a context; ``retry_in_child``: one was skipped only because of PyOpenGL's binding."""

    def __init__(self, message: str, retry_in_child: bool):
        super().__init__(message)
        self.retry_in_child = retry_in_child


def gl_context(width: int, height: int):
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
    raise NoContextError("; ".join(errors), retry_in_child=skipped)
