"""The kernel cache follows the sources: any edit of the package selects a fresh cache folder."""

from __future__ import annotations

import os
from pathlib import Path

import numba

from rmp.kernels import jit


def test_source_hash_changes_with_any_file(tmp_path: Path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    first = jit.source_hash(tmp_path)
    assert jit.source_hash(tmp_path) == first
    (tmp_path / "sub" / "b.py").write_text("y = 3\n")
    assert jit.source_hash(tmp_path) != first
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    assert jit.source_hash(tmp_path) == first
    (tmp_path / "c.py").write_text("")
    assert jit.source_hash(tmp_path) != first


def test_cache_folder_is_named_after_the_current_sources():
    if os.environ.get("NUMBA_CACHE_DIR"):  # a folder chosen by the user wins
        assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]
    else:
        assert Path(numba.config.CACHE_DIR).name == f"numba-{jit.source_hash()}"
