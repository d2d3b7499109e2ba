"""``rmp robot ...``, and scenarios or suites naming a URDF: output; exit 2 on bad files, nothing written."""

from __future__ import annotations

import json
import warnings

import pytest

import robots
from scenarios.cli import main
from tests.robots.arm_urdf import ARM_URDF, write_arm


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.fixture(scope="module")
def arm_file(tmp_path_factory):
    return write_arm(tmp_path_factory.mktemp("cli_arm"))


def test_robot_list(capsys):
    assert main(["robot", "list"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in robots.names())


def test_show_a_urdf(arm_file, capsys):
    assert main(["robot", "show", str(arm_file)]) == 0
    out = capsys.readouterr().out
    for text in (
        "4 joints",
        "tool frame 'tool'",
        "wrist_roll",
        "continuous",
        "coverage error",
        "self-collision pairs",
    ):
        assert text in out
    assert "dropped pairs" in out and "adjacent links" in out


def test_show_json_of_a_registered_robot(capsys):
    assert main(["robot", "show", "ur5", "--json"]) == 0
    facts = json.loads(capsys.readouterr().out)
    assert facts["nv"] == 6 and facts["ee_frame"] == "tool0" and facts["spheres"] > 0
    assert facts["coverage_error_m"] <= 0.005
    assert [j["name"] for j in facts["joints"]][0] == "shoulder_pan_joint"


def test_spheres_out_writes_lula_that_loads_back(arm_file, tmp_path, capsys):
    out = tmp_path / "spheres.yaml"
    assert main(["robot", "spheres", str(arm_file), "--out", str(out)]) == 0
    again = robots.load(arm_file, lula=out)
    assert again.spheres_origin == "lula" and len(again.spheres) == len(robots.load(arm_file).spheres)


def _bad_files(tmp_path):
    malformed = tmp_path / "malformed.urdf"
    malformed.write_text("<robot name='x'><link name='a'>")
    mesh = write_arm(
        tmp_path, ARM_URDF.replace('<sphere radius="0.035"/>', '<mesh filename="gone.stl"/>'), "mesh.urdf"
    )
    srdf = tmp_path / "bad.srdf"
    srdf.write_text("<robot><group_state name='s'><joint name='elbow' value='x'/></group_state></robot>")
    lula = tmp_path / "bad.yaml"
    lula.write_text("cspace: [elbow]\nvelocity_limits: [1]\n")
    return {
        "missing urdf": ([str(tmp_path / "gone.urdf")], "gone.urdf"),
        "malformed urdf": ([str(malformed)], "malformed.urdf"),
        "missing mesh": ([str(mesh)], "gone.stl"),
        "malformed srdf": ([str(tmp_path / "arm.urdf"), "--srdf", str(srdf)], "bad.srdf"),
        "missing srdf": ([str(tmp_path / "arm.urdf"), "--srdf", str(tmp_path / "no.srdf")], "no.srdf"),
        "malformed lula": ([str(tmp_path / "arm.urdf"), "--lula", str(lula)], "velocity_limits"),
        "missing lula": ([str(tmp_path / "arm.urdf"), "--lula", str(tmp_path / "no.yaml")], "no.yaml"),
        "unknown name": (["pandas"], "unknown robot 'pandas'"),
    }


CASES = [
    "missing urdf",
    "malformed urdf",
    "missing mesh",
    "malformed srdf",
    "missing srdf",
    "malformed lula",
    "missing lula",
    "unknown name",
]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("action", ["show", "spheres"])
def test_bad_robot_files_exit_2_name_the_file_and_write_nothing(tmp_path, capsys, case, action):
    write_arm(tmp_path)
    argv, expected = _bad_files(tmp_path)[case]
    out = tmp_path / "out" / "spheres.yaml"
    shot = tmp_path / "out" / "shot.png"
    extra = ["--out", str(out), "--snapshot", str(shot)] if action == "spheres" else []
    assert main(["robot", action, *argv, *extra]) == 2
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_spheres_needs_an_output(arm_file, capsys):
    assert main(["robot", "spheres", str(arm_file)]) == 2
    assert "--out" in capsys.readouterr().err


SCENARIO = """
name = "arm_scenario"
duration_s = 0.05
{robot}

[[targets]]
position = [0.35, 0.25, 0.45]
"""


def _scenario(tmp_path, robot_text):
    path = tmp_path / "scenario.toml"
    path.write_text(SCENARIO.format(robot=robot_text))
    return path


@pytest.mark.parametrize("case", CASES[:-1])
def test_a_scenario_naming_a_bad_robot_file_exits_2(tmp_path, capsys, case):
    write_arm(tmp_path)
    argv, expected = _bad_files(tmp_path)[case]
    table = f'[robot]\nurdf = "{argv[0]}"\n'
    for option, value in zip(argv[1::2], argv[2::2], strict=True):
        table += f'{option[2:]} = "{value}"\n'
    path = _scenario(tmp_path, table)
    out = tmp_path / "out"
    for command in (["run", str(path), "--out", str(out)], ["check", str(path)]):
        assert main(command) == 2
        err = capsys.readouterr().err
        assert str(path) in err and "robot" in err and expected in err
    assert not out.exists()


def test_a_scenario_urdf_path_is_relative_to_the_scenario_file(tmp_path, capsys, monkeypatch):
    write_arm(tmp_path / "robots")
    path = _scenario(tmp_path, 'robot = "robots/arm.urdf"')
    monkeypatch.chdir(tmp_path.parent)
    assert main(["check", str(path)]) == 0
    assert str((tmp_path / "robots" / "arm.urdf").resolve()) in capsys.readouterr().out
    assert main(["run", str(path), "--json"]) in (0, 1)


def test_a_scenario_robot_table_with_options(tmp_path, capsys):
    write_arm(tmp_path)
    path = _scenario(tmp_path, '[robot]\nurdf = "arm.urdf"\nee_frame = "hand"\nhome = [0.0, 0.3, 0.9, 0.0]\n')
    assert main(["check", str(path)]) == 0
    unknown = _scenario(tmp_path, '[robot]\nurdf = "arm.urdf"\nee_fram = "hand"\n')
    assert main(["check", str(unknown)]) == 2
    assert "robot.ee_fram" in capsys.readouterr().err


def test_a_start_of_the_wrong_size_for_a_urdf_robot(tmp_path, capsys):
    write_arm(tmp_path)
    path = _scenario(tmp_path, 'robot = "arm.urdf"\nstart = [0.0, 0.0]')
    assert main(["check", str(path)]) == 2
    assert "4 joints" in capsys.readouterr().err


def test_suite_takes_a_urdf_path(arm_file, capsys):
    status = main(
        ["bench", "suite", "reach-avoid", "--robot", str(arm_file), "--n", "2", "--workers", "1", "--json"]
    )
    assert status == 0
    numbers = json.loads(capsys.readouterr().out)
    assert numbers["runs"] == 2


def test_suite_with_a_bad_urdf_exits_2(tmp_path, capsys):
    assert main(["bench", "suite", "reach-avoid", "--robot", str(tmp_path / "gone.urdf")]) == 2
    assert "gone.urdf" in capsys.readouterr().err
