"""The compilation settings every kernel uses, and where the compiled code is cached.

Numba keys its on-disk cache on the source file of each function only: a kernel compiled with a helper
from another file would keep the old machine code after that helper changes. The cache therefore lives in
a folder named after a hash of every source file of the ``rmp`` package (``__pycache__/numba-<hash>``
inside the package, or the user's cache folder if the package is read-only), so any edit compiles afresh.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

import numba

PACKAGE = Path(__file__).resolve().parents[1]


def source_hash(package: Path = PACKAGE) -> str:
    """A short hash of the names and contents of every ``.py`` file under ``package``."""
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_dir() -> Path:
    name = f"numba-{source_hash()}"
    for root in (PACKAGE / "__pycache__", Path(tempfile.gettempdir()) / "rmp-centroids-cache"):
        try:
            root.mkdir(parents=True, exist_ok=True)
            if not os.access(root, os.W_OK):
                continue
            for old in root.glob("numba-*"):
                if old.name != name:
                    shutil.rmtree(old, ignore_errors=True)
            return root / name
        except OSError:
            continue
    return Path(tempfile.mkdtemp(prefix="rmp-centroids-numba-"))


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(_cache_dir())

#: No compiled code was cached for these sources when the process started: the first step of a flow will
#: compile the kernels it uses (about 15 s for the whole set on one core).
COLD_CACHE = not Path(numba.config.CACHE_DIR).exists()

#: ``@njit``: compiled on first call, machine code cached on disk, strict IEEE arithmetic (no fastmath), so
#: results are reproducible bit for bit and finite differences stay meaningful. Division by zero gives
#: ``inf``/``nan`` as in numpy (no per-division check); callers test the outputs for finiteness.
njit = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy")

#: ``@inline``: the same, for small helpers called inside kernels; numba inlines them into the caller
#: (a call that passes array views otherwise costs more than the helper's arithmetic).
inline = numba.njit(cache=True, fastmath=False, nogil=True, error_model="numpy", inline="always")
