"""The shelf of the ``shelf_mesh_reach`` scenario as a binary STL (``python -m scenarios.shelf_mesh``).

Five boards (bottom, top, back, left, right side) as closed boxes in the shelf's frame: origin on the
floor under the middle of the shelf, ``x`` into the shelf (the open side faces ``-x``), ``z`` up. The sides
and the back stand on the floor; the boards touch but do not overlap, so every piece is one convex part.
``scenarios/builtin/shelf.stl`` is this module's output (a test checks that they agree).
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

import numpy as np

#: (centre, half extents) [m] of each board, in the shelf frame
BOARDS = (
    ((0.0, 0.0, 0.19), (0.12, 0.25, 0.01)),  # bottom
    ((0.0, 0.0, 0.62), (0.12, 0.25, 0.01)),  # top
    ((0.13, 0.0, 0.315), (0.01, 0.25, 0.315)),  # back
    ((0.0, 0.26, 0.315), (0.14, 0.01, 0.315)),  # left
    ((0.0, -0.26, 0.315), (0.14, 0.01, 0.315)),  # right
)
OUTPUT = Path(__file__).parent / "builtin" / "shelf.stl"

# a cube's 8 corners (bit 0: x, bit 1: y, bit 2: z) and its 12 outward triangles
_CORNERS = np.array([[(i >> 0) & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float) * 2 - 1
_TRIANGLES = np.array(
    [
        [0, 2, 3], [0, 3, 1], [4, 5, 7], [4, 7, 6],  # z-, z+
        [0, 1, 5], [0, 5, 4], [2, 6, 7], [2, 7, 3],  # y-, y+
        [0, 4, 6], [0, 6, 2], [1, 3, 7], [1, 7, 5],  # x-, x+
    ]
)  # fmt: skip


def box_triangles(center, half_extents) -> np.ndarray:
    """The 12 outward-facing triangles (12, 3, 3) [m] of an axis-aligned box."""
    corners = np.asarray(center, dtype=float) + _CORNERS * np.asarray(half_extents, dtype=float)
    return corners[_TRIANGLES]


def shelf_triangles() -> np.ndarray:
    """All triangles (60, 3, 3) [m] of the shelf, in its frame."""
    return np.concatenate([box_triangles(c, h) for c, h in BOARDS])


def stl_bytes(triangles: np.ndarray, header: bytes = b"rmp-centroids shelf") -> bytes:
    """A binary STL of ``triangles`` (T, 3, 3): 80-byte header, count, then normal, corners, attribute."""
    out = [header.ljust(80, b"\0"), struct.pack("<I", len(triangles))]
    for tri in triangles:
        normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        normal = normal / np.linalg.norm(normal)
        out.append(struct.pack("<12fH", *normal, *tri.reshape(-1), 0))
    return b"".join(out)


def main(argv: list[str] | None = None) -> int:
    """Write the shelf STL to ``argv[0]`` (default :data:`OUTPUT`)."""
    argv = sys.argv[1:] if argv is None else argv
    path = Path(argv[0]) if argv else OUTPUT
    path.write_bytes(stl_bytes(shelf_triangles()))
    print(f"wrote {path} ({len(shelf_triangles())} triangles)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
