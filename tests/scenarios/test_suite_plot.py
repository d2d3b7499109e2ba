"""``rmp bench suite ... --plot FILE.png``: the suite's picture, and bad output paths."""

import json

import numpy as np
import pytest
from PIL import Image

from scenarios.cli import main
from scenarios.suite_plot import DPI, SUCCESS_COLOR, WIDTH_IN, write_suite_plot


def _rows():
    rows = []
    for i in range(6):
        common = {"collisions": 0, "min_clearance_m": 0.02 + 0.001 * i}
        rows.append({"method": "always", "success": True, "time_to_target_s": 1.0 + 0.1 * i, **common})
        rows.append({"method": "never", "success": False, "time_to_target_s": None, **common})
    return rows


def _blue(image):
    rgb = np.array([int(SUCCESS_COLOR[k : k + 2], 16) for k in (1, 3, 5)])
    return np.abs(image.astype(int) - rgb).max(axis=2) < 20


def test_the_plot_shows_success_per_method(tmp_path):
    path = write_suite_plot(_rows(), tmp_path / "suite.png", "two methods")
    image = np.asarray(Image.open(path).convert("RGB"))
    assert image.shape == (round((1.6 + 0.42 * 2) * DPI), round(WIDTH_IN * DPI), 3)
    blue = _blue(image)
    rows = np.nonzero(blue.any(axis=1))[0]
    assert len(rows) > 10
    # one bar (the method that always succeeds, drawn on top), none for the one that never does
    assert rows.max() - rows.min() < image.shape[0] / 4
    assert rows.mean() < image.shape[0] / 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["suite.png"]


def test_rmp_bench_suite_plot_writes_the_picture(tmp_path, capsys):
    picture = tmp_path / "suite.png"
    argv = ["bench", "suite", "reach-avoid", "--n", "2", "--workers", "2", "--json", "--plot", str(picture)]
    assert main(argv) == 0
    out = capsys.readouterr()
    numbers = json.loads(out.out)  # stdout stays one JSON object
    assert f"wrote {picture}" in out.err
    image = np.asarray(Image.open(picture).convert("RGB"))
    assert image.shape == (round((1.6 + 0.42) * DPI), round(WIDTH_IN * DPI), 3)
    assert _blue(image).any() == (numbers["success_rate"] > 0)


@pytest.mark.parametrize("bad", ["suite.jpg", "missing/suite.png", "folder"])
def test_a_bad_plot_path_exits_2_and_writes_nothing(tmp_path, capsys, bad):
    (tmp_path / "folder").mkdir()
    argv = ["bench", "suite", "reach-avoid", "--n", "1", "--workers", "1"]
    argv += ["--plot", str(tmp_path / bad), "--out", str(tmp_path / "results.parquet")]
    assert main(argv) == 2
    assert "--plot" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder"]
    assert list((tmp_path / "folder").iterdir()) == []
