"""The packaged SRDFs of the built-in arms are what ``python -m robots.write_srdf`` writes."""

from __future__ import annotations

import functools

import pytest

import robots
from robots.collision_pairs import srdf_pairs
from robots.load import registered_models, spec
from robots.paths import robot_file, share_dir, spec_file
from robots.sphere_fit import FitParameters
from robots.write_srdf import _reason, differences, main, srdf_text
from tests.robots.conftest import load_quietly

SLOW = pytest.mark.slow
# UR10 and SO-100 take under a second each; the other three take a few seconds (1000 samples each).
ARMS = ["ur10", "so100", pytest.param("z1", marks=SLOW), pytest.param("kinova", marks=SLOW)]
ARMS.append(pytest.param("so101", marks=SLOW))


@functools.cache
def generated(name: str) -> str:
    """The generated SRDF of ``name``, once per test run."""
    return srdf_text(name)


@pytest.mark.parametrize("name", ARMS)
def test_the_generator_writes_the_packaged_srdf(name):
    packaged = spec_file(spec(name).srdf).read_text(encoding="utf-8")
    assert differences(packaged, generated(name)) == []
    assert generated(name) == packaged


@pytest.mark.parametrize("name", ARMS)
def test_the_generated_srdf_loads_to_the_same_pairs(name, tmp_path):
    file = tmp_path / f"{name}.srdf"
    file.write_text(generated(name), encoding="utf-8")
    model, collision, _ = registered_models(spec(name))
    srdf_pairs(model, collision, file)
    objects = collision.geometryObjects
    pairs = {frozenset((objects[p.first].name, objects[p.second].name)) for p in collision.collisionPairs}
    assert pairs == {frozenset(pair) for pair in robots.load(name).self_collision_pairs}
    collision.addAllCollisionPairs()
    assert 0 < len(pairs) < len(collision.collisionPairs)


def test_a_urdf_loaded_by_path_with_the_generated_srdf_has_the_registered_pairs(tmp_path):
    entry = spec("ur10")
    file = tmp_path / "ur10.srdf"
    file.write_text(generated("ur10"), encoding="utf-8")
    by_path = load_quietly(
        robot_file(entry.urdf),
        srdf=file,
        package_dirs=[share_dir()],
        ee_frame=entry.ee_frame,
        fit=FitParameters(tolerance=0.05, max_spheres=1),  # a coarse fit: only the pairs matter here
    )
    pairs = {frozenset(pair) for pair in by_path.self_collision_pairs}
    assert pairs == {frozenset(pair) for pair in robots.load("ur10").self_collision_pairs}


def test_check_exits_1_with_a_diff_when_the_file_differs(tmp_path, capsys):
    file = tmp_path / "so100.srdf"
    file.write_text(generated("so100"), encoding="utf-8")
    assert main(["so100", "--check", "--out", str(file)]) == 0
    file.write_text(generated("so100").replace('reason="Never"', 'reason="Always"', 1), encoding="utf-8")
    capsys.readouterr()
    assert main(["so100", "--check", "--out", str(file)]) == 1
    out = capsys.readouterr().out
    assert '-  <disable_collisions link1="base" link2="upper_arm" reason="Always"/>' in out
    assert '+  <disable_collisions link1="base" link2="upper_arm" reason="Never"/>' in out
    assert "so100: differs from so100.srdf" in out


def test_write_then_check_round_trips(tmp_path):
    file = tmp_path / "out.srdf"
    assert main(["ur10", "--out", str(file)]) == 0
    assert file.read_text(encoding="utf-8") == generated("ur10")
    assert main(["ur10", "--check", "--out", str(file)]) == 0


def test_an_arm_with_the_srdf_of_example_robot_data_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["panda"])
    assert exit_info.value.code == 2
    assert "['kinova', 'so100', 'so101', 'ur10', 'z1']" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["ur10", "so100"])
def test_reasons_follow_moveit_precedence(name):
    model, _, _ = registered_models(spec(name))
    base, child, far = 0, 1, 3
    assert model.parents[child] == base and model.parents[far] not in (base, child)
    assert _reason(model, base, child, True, 0.0) == "Adjacent"
    assert _reason(model, base, base, False, 0.5) == "Adjacent"
    assert _reason(model, base, far, True, 0.0) == "Default"
    assert _reason(model, base, far, False, 0.95) == "Always"
    assert _reason(model, base, far, False, 0.0) == "Never"
    assert _reason(model, base, far, False, 0.001) is None
    assert _reason(model, base, far, False, 0.94) is None
