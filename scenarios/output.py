"""Run outputs written atomically (JSON, ``.npz``): a crash or Ctrl-C leaves the previous file or the new one.

Every writer goes through :func:`rmp.files.write_bytes` (re-exported here).
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np

from rmp.files import write_bytes


def jsonable(value):
    """Convert numpy scalars/arrays and non-finite floats (to ``None``) for JSON."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def write_json(path: str | Path, obj) -> Path:
    """Write ``obj`` as indented JSON atomically (non-finite floats become ``null``)."""
    text = json.dumps(jsonable(obj), indent=2, sort_keys=False) + "\n"
    return write_bytes(path, text.encode("utf-8"))


def write_npz(path: str | Path, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` as an uncompressed ``.npz`` atomically."""
    buffer = io.BytesIO()
    np.savez(buffer, **{k: np.asarray(v) for k, v in arrays.items()})
    return write_bytes(path, buffer.getvalue())
