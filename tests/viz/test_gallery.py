"""The gallery script ``docs/gallery/make.py``: its pictures, their size, and the page that lists them."""

import importlib.util
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def gallery():
    spec = importlib.util.spec_from_file_location("gallery_make", ROOT / "docs" / "gallery" / "make.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.modules.pop(spec.name, None)


def test_every_picture_is_listed_once_with_a_command(gallery):
    names = [p.name for p in gallery.PICTURES]
    files = [p.file for p in gallery.PICTURES]
    assert len(set(names)) == len(names) and len(set(files)) == len(files)
    assert all(f.startswith("docs/") and f.endswith(".png") for f in files)
    for picture in gallery.PICTURES:
        assert "{out}" in picture.args  # the command writes the picture it is listed with
        assert picture.file in gallery.shown_command(picture)
    # the README's pictures and the gallery's kinds are all made here
    expected = {"docs/snapshot.png", "docs/escape.png", "docs/robot_spheres.png", "docs/shelf_mesh_reach.png"}
    assert expected <= set(files)
    assert sum(p.args[0] == "figure" for p in gallery.PICTURES) == 4
    assert any("--plot" in p.args for p in gallery.PICTURES)


def test_shrink_keeps_pictures_small(gallery, tmp_path):
    smooth = np.linspace(0, 255, 1500 * 900 * 3).reshape(900, 1500, 3).astype(np.uint8)
    noise = np.random.default_rng(0).integers(0, 256, (900, 1500, 3), dtype=np.uint8)
    for name, pixels in (("smooth", smooth), ("noise", noise)):
        path = tmp_path / f"{name}.png"
        Image.fromarray(pixels).save(path)
        width, height, size = gallery.shrink(path)
        image = Image.open(path)
        assert (width, height) == image.size and abs(width / height - 1500 / 900) < 0.01
        assert width == 1000 if name == "smooth" else width <= 1000
        assert size == path.stat().st_size <= gallery.MAX_BYTES


def test_unknown_names_are_refused(gallery, tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        gallery.main(["--only", "nope", "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and "valid:" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_script_makes_pictures_and_the_page(gallery, tmp_path):
    assert gallery.main(["--quick", "--only", "spheres_xarm7,figure_tyranny", "--out", str(tmp_path)]) == 0
    page = (tmp_path / "index.md").read_text(encoding="utf-8")
    links = re.findall(r"!\[[^\]]+\]\(([^)]+)\)", page)
    assert sorted(links) == ["figure_tyranny.png", "spheres_xarm7.png"]
    assert "rmp robot spheres xarm7 --snapshot docs/gallery/spheres_xarm7.png" in page
    for link in links:
        image = Image.open(tmp_path / link)
        assert image.width <= gallery.MAX_WIDTH_PX and (tmp_path / link).stat().st_size <= gallery.MAX_BYTES
        assert np.asarray(image.convert("L")).std() > 10  # a picture, not a blank
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "figure_tyranny.png",
        "index.md",
        "spheres_xarm7.png",
    ]
