"""Bad input: each case exits with status 2, names the file and the field, and writes nothing."""

import pytest

from scenarios.cli import main


def _edit(base: str, old: str, new: str) -> str:
    assert old in base
    return base.replace(old, new, 1)


# (case id, edit of the base scenario text as (old, new) or a full text, expected substrings of stderr)
CASES = [
    ("malformed_toml", ("radius = 0.05", "radius = = 0.05"), ["malformed TOML"]),
    (
        "unknown_top_key",
        ("duration_s = 0.05", "durtion_s = 0.05"),
        ["durtion_s", "did you mean 'duration_s'"],
    ),
    (
        "unknown_obstacle_key",
        ("radius = 0.05", "radus = 0.05"),
        ["obstacles[0].radus", "did you mean 'radius'"],
    ),
    ("unknown_target_key", ("position = [0.45", "positon = [0.45"), ["targets[0].positon", "'position'"]),
    ("unknown_robot", ('robot = "panda"', 'robot = "pandas"'), ["robot:", "unknown robot 'pandas'", "ur5"]),
    (
        "unknown_resolver",
        ('resolver = "deterministic"', 'resolver = "determinstic"'),
        ["resolver:", "did you mean 'deterministic'", "constrained"],
    ),
    ("nan_radius", ("radius = 0.05", "radius = nan"), ["obstacles[0].radius", "finite"]),
    ("negative_radius", ("radius = 0.05", "radius = -0.1"), ["obstacles[0].radius: must be > 0 (got -0.1)"]),
    (
        "negative_half_extent",
        (
            'type = "sphere"\ncenter = [0.4, -0.3, 0.6]\nradius = 0.05',
            'type = "box"\ncenter = [0.4, -0.3, 0.6]\nhalf_extents = [0.1, -0.2, 0.1]',
        ),
        ["obstacles[0].half_extents[1]: must be > 0"],
    ),
    (
        "unknown_obstacle_type",
        ('type = "sphere"', 'type = "cone"'),
        ["obstacles[0]", "unknown obstacle type 'cone'"],
    ),
    (
        "start_outside_limits",
        ('start = "home"', "start = [0.0, -0.78, 0.0, -2.36, 0.0, 1.57, 3.5]"),
        ["start[6]", "outside the limits"],
    ),
    ("start_wrong_length", ('start = "home"', "start = [0.0, 0.0]"), ["start:", "7 joints"]),
    ("start_bad_word", ('start = "home"', 'start = "hom"'), ["start:", '"home"']),
    (
        "target_out_of_reach",
        ("position = [0.45, 0.2, 0.35]", "position = [2.0, 0.0, 0.5]"),
        ["targets[0].position", "out of reach"],
    ),
    (
        "target_inside_obstacle",
        ("position = [0.45, 0.2, 0.35]", "position = [0.4, -0.3, 0.6]"),
        ["targets[0].position", "inside obstacles[0]"],
    ),
    ("no_targets", ("[[targets]]\nposition = [0.45, 0.2, 0.35]\n", ""), ["targets", "required"]),
    ("negative_duration", ("duration_s = 0.05", "duration_s = -1.0"), ["duration_s: must be > 0"]),
    (
        "periods_not_multiple",
        ("duration_s = 0.05", "duration_s = 0.05\ncontrol_dt_s = 0.001\nphysics_dt_s = 0.0003"),
        ["multiple of physics_dt_s"],
    ),
    (
        "unknown_leaf",
        ("radius = 0.05\n", "radius = 0.05\n[leaves.target]\naccel_p_gain = 1.0\n"),
        ["leaves.target", "did you mean 'target_rmp'"],
    ),
    (
        "unknown_leaf_parameter",
        ("radius = 0.05\n", "radius = 0.05\n[leaves.target_rmp]\naccel_p_gian = 1.0\n"),
        ["leaves.target_rmp.accel_p_gian", "accel_p_gain"],
    ),
    (
        "posture_settle_distance_negative",
        ("radius = 0.05\n", "radius = 0.05\n[leaves.posture_rmp]\nsettle_distance = -1.0\n"),
        ["leaves.posture_rmp", "settle_distance must be >= 0"],
    ),
    (
        "posture_ik_clear_iterations_negative",
        ("radius = 0.05\n", "radius = 0.05\n[leaves.posture_rmp]\nik_clear_iterations = -5\n"),
        ["leaves.posture_rmp", "ik_clear_iterations must be >= 0"],
    ),
    (
        "motion_two_kinds",
        ("radius = 0.05", "radius = 0.05\nmotion = { velocity = [0, 1, 0], waypoints = [[0, 0, 1]] }"),
        ["obstacles[0].motion", "exactly one"],
    ),
    (
        "waypoints_without_speed",
        ("radius = 0.05", "radius = 0.05\nmotion = { waypoints = [[0, 0, 1]] }"),
        ["obstacles[0].motion", "speed_mps"],
    ),
    (
        "orientation_zero_axis",
        ("position = [0.45, 0.2, 0.35]", "position = [0.45, 0.2, 0.35]\naxis = [0, 0, 0]"),
        ["targets[0]", "non-zero"],
    ),
]


def _files(root):
    return sorted(p.relative_to(root) for p in root.rglob("*"))


@pytest.mark.parametrize(("case", "edit", "expected"), CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys, base_text, case, edit, expected):
    path = tmp_path / "scenarios" / "foo.toml"
    path.parent.mkdir()
    path.write_text(_edit(base_text, *edit))
    before = _files(tmp_path)
    out = tmp_path / "out"
    status = main(["run", str(path), "--out", str(out), "--plot", "--json"])
    err = capsys.readouterr().err
    assert status == 2, err
    assert _files(tmp_path) == before
    assert str(path) in err
    for text in expected:
        assert text in err, err


@pytest.mark.parametrize(("case", "edit", "expected"), CASES, ids=[c[0] for c in CASES])
def test_check_reports_the_same_problem(tmp_path, capsys, base_text, case, edit, expected):
    path = tmp_path / "foo.toml"
    path.write_text(_edit(base_text, *edit))
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert all(text in err for text in expected), err


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--resolver", "nope"], "unknown resolver 'nope'"),
        (["--duration", "-1"], "--duration"),
        (["--duration", "nan"], "--duration"),
        (["--seed", "-3"], "--seed"),
        (["--speed", "0"], "--speed"),
        (["--at", "1.0"], "--at"),
        (["--snapshot", "x.jpg"], "--snapshot"),
        (["--record", "nowhere/x.html"], "--record"),
    ],
)
def test_bad_options_exit_2_and_write_nothing(tmp_path, capsys, base_text, argv, expected):
    path = tmp_path / "ok.toml"
    path.write_text(base_text)
    before = _files(tmp_path)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), *argv]) == 2
    assert expected in capsys.readouterr().err
    assert _files(tmp_path) == before


def test_missing_file_exits_2(tmp_path, capsys):
    assert main(["run", str(tmp_path / "absent.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "cannot read file" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_out_that_is_a_file_exits_2(tmp_path, capsys, base_text):
    path = tmp_path / "ok.toml"
    path.write_text(base_text)
    (tmp_path / "out").write_text("not a folder")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "not a folder" in capsys.readouterr().err


def test_check_lists_every_problem(tmp_path, capsys, base_text):
    text = base_text.replace("radius = 0.05", "radius = -1.0").replace("duration_s = 0.05", "duration_s = -2")
    path = tmp_path / "two.toml"
    path.write_text(text)
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert any("obstacles[0].radius" in line for line in err)
    assert any("duration_s" in line for line in err)


def test_check_accepts_valid_files(tmp_path, capsys, base_text):
    path = tmp_path / "ok.toml"
    path.write_text(base_text)
    assert main(["check", str(path), "free_reach"]) == 0
    assert "ok" in capsys.readouterr().out
