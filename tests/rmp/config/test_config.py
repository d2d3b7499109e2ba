"""RMPflow configuration files: the Lula layout loads, our defaults round-trip, bad names are errors."""

import warnings

import pytest

import robots
from rmp import config
from rmp.leaves import LEAVES

#: A file in the Isaac Sim / Lula layout, with Lula's own sections and keys (values changed from ours).
LULA = """
api_version: 1.0
joint_limit_buffers: [.01, .03, .01, .01, .01, .01, .01]
rmp_params:
    cspace_target_rmp:
        metric_scalar: 50.
        position_gain: 100.
        damping_gain: 50.
        robust_position_term_thresh: .5
        inertia: 1.
    cspace_trajectory_rmp:
        p_gain: 100.
        d_gain: 10.
        ff_gain: .25
        weight: 50.
    cspace_affine_rmp:
        final_handover_time_std_dev: .25
        weight: 2000.
    joint_limit_rmp:
        metric_scalar: 1000.
        metric_length_scale: .01
        metric_exploder_eps: 1e-3
        metric_velocity_gate_length_scale: .01
        accel_damper_gain: 200.
        accel_potential_gain: 1.
        accel_potential_exploder_length_scale: .1
        accel_potential_exploder_eps: 1e-2
    joint_velocity_cap_rmp:
        max_velocity: 4.
        velocity_damping_region: 1.5
        damping_gain: 1000.0
        metric_weight: 100.
    target_rmp:
        accel_p_gain: 30.
        accel_d_gain: 85.
        accel_norm_eps: .075
        metric_alpha_length_scale: .05
        min_metric_alpha: .01
        max_metric_scalar: 10000
        min_metric_scalar: 2500
        proximity_metric_boost_scalar: 20.
        proximity_metric_boost_length_scale: .02
        xi_estimator_gate_std_dev: 20000.
        accept_user_weights: false
    axis_target_rmp:
        accel_p_gain: 210.
        accel_d_gain: 60.
        metric_scalar: 10
        proximity_metric_boost_scalar: 3000.
        proximity_metric_boost_length_scale: .08
        xi_estimator_gate_std_dev: 20000.
        accept_user_weights: false
    collision_rmp:
        damping_gain: 50.
        damping_std_dev: .04
        damping_robustness_eps: 1e-2
        damping_velocity_gate_length_scale: .01
        repulsion_gain: 800.
        repulsion_std_dev: .01
        metric_modulation_radius: .5
        metric_scalar: 10000.
        metric_exploder_std_dev: .02
        metric_exploder_eps: .001
    damping_rmp:
        accel_d_gain: 30.
        metric_scalar: 50.
        inertia: 100.
canonical_resolve:
    max_acceleration_norm: 50.
    projection_tolerance: .01
    verbose: false
body_cylinders:
    - name: base
      pt1: [0,0,.333]
      pt2: [0,0,0.]
      radius: .05
body_collision_controllers:
    - name: panda_hand
      radius: .05
"""


def test_a_lula_file_maps_every_name_and_warns_once_about_the_rest(tmp_path):
    path = tmp_path / "franka_rmpflow_config.yaml"
    path.write_text(LULA)
    with pytest.warns(config.UnsupportedParameters) as caught:
        loaded = config.load(path)
    assert len(caught) == 1
    message = str(caught[0].message)
    expected = [
        "rmp_params.cspace_target_rmp.inertia",
        "rmp_params.cspace_trajectory_rmp",
        "rmp_params.cspace_affine_rmp",
        "rmp_params.joint_velocity_cap_rmp.max_velocity",
        "rmp_params.target_rmp.xi_estimator_gate_std_dev",
        "rmp_params.target_rmp.accept_user_weights",
        "rmp_params.axis_target_rmp.proximity_metric_boost_scalar",
        "rmp_params.damping_rmp.inertia",
        "canonical_resolve.projection_tolerance",
        "canonical_resolve.verbose",
        "body_cylinders",
        "body_collision_controllers",
    ]
    for name in expected:
        assert name in message and name in loaded.unsupported
    assert loaded.leaves["target_rmp"]["accel_p_gain"] == 30.0
    assert loaded.leaves["joint_limit_rmp"]["metric_exploder_eps"] == 1e-3  # "1e-3": a string to YAML 1.1
    assert loaded.leaves["cspace_target_rmp"] == {
        "metric_scalar": 50.0,
        "position_gain": 100.0,
        "damping_gain": 50.0,
        "robust_position_term_thresh": 0.5,
    }
    assert loaded.leaves["joint_velocity_cap_rmp"]["velocity_damping_region"] == 1.5
    assert loaded.resolver == {"max_accel": 50.0}
    assert loaded.joint_limit_buffers == (0.01, 0.03, 0.01, 0.01, 0.01, 0.01, 0.01)
    for family, params in loaded.leaves.items():  # every value lands on a real parameter of the leaf
        assert set(params) <= set(LEAVES[family].defaults)


@pytest.mark.parametrize("robot", ["panda", "ur5"])
def test_defaults_round_trip(robot, tmp_path, capsys):
    from scenarios.cli import main

    model = robots.load(robot)
    path = tmp_path / "defaults.yaml"
    assert main(["config", "dump", "--robot", robot, "--out", str(path)]) == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # our own file: nothing unsupported
        loaded = config.load(path)
    assert loaded.same_parameters(config.defaults(model))
    assert loaded.joint_limit_buffers == (0.0,) * model.nq
    assert set(loaded.leaves) >= {"target_rmp", "collision_rmp", "joint_limit_rmp", "damping_rmp"}
    capsys.readouterr()
    assert main(["config", "dump", "--robot", robot]) == 0
    assert capsys.readouterr().out == path.read_text()
    assert config.loads(config.dumps(loaded)).same_parameters(loaded)


@pytest.mark.parametrize(
    ("text", "key", "listed"),
    [
        (
            "rmp_params:\n  target_rmp:\n    accel_p_gian: 3.\n",
            "rmp_params.target_rmp.accel_p_gian",
            "accel_p_gain",
        ),
        ("rmp_params:\n  targte_rmp: {}\n", "rmp_params.targte_rmp", "target_rmp"),
        (
            "canonical_resolve:\n  max_accel_norm: 3.\n",
            "canonical_resolve.max_accel_norm",
            "max_acceleration_norm",
        ),
        ("rmp_parms: {}\n", "rmp_parms", "rmp_params"),
        (
            "rmp_params:\n  target_rmp:\n    accel_p_gain: fast\n",
            "rmp_params.target_rmp.accel_p_gain",
            "number",
        ),
        ("joint_limit_buffers: [0.1, -0.1]\n", "joint_limit_buffers[1]", ">= 0"),
        ("rmp_params: [1, 2]\n", "rmp_params", "table"),
        ("rmp_params:\n  target_rmp: {accel_p_gain: .nan}\n", "rmp_params.target_rmp.accel_p_gain", "finite"),
        ("rmp_params: {target_rmp: [}\n", None, "malformed YAML"),
    ],
)
def test_bad_names_and_values_are_errors_that_list_the_valid_ones(text, key, listed):
    with pytest.raises(config.ConfigError) as caught:
        config.loads(text, "bad.yaml")
    assert caught.value.file == "bad.yaml" and caught.value.key == key
    assert listed in str(caught.value)


def test_a_bad_config_exits_2_and_writes_nothing(tmp_path, capsys):
    from scenarios.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text("rmp_params:\n  target_rmp:\n    accel_p_gian: 3.\n")
    out = tmp_path / "r.parquet"
    argv = ["bench", "suite", "reach-avoid", "--n", "1", "--config", str(bad), "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "accel_p_gian" in err and "valid: accel_d_gain, accel_norm_eps, accel_p_gain" in err
    assert not out.exists() and not (tmp_path / "r.parquet.parts").exists()
    assert main(["run", "free_reach", "--config", str(tmp_path / "missing.yaml")]) == 2
    assert "cannot read the file" in capsys.readouterr().err
    short = tmp_path / "short.yaml"
    short.write_text("joint_limit_buffers: [0.1, 0.1]\n")
    assert main(["run", "free_reach", "--config", str(short)]) == 2
    assert "expected 7 values" in capsys.readouterr().err
