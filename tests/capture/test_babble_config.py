import pytest

from pipeline.capture.config import BabbleConfig, from_dict, load
from pipeline.errors import ParamError


def test_defaults_and_repo_params_are_valid():
    assert from_dict({}) == BabbleConfig()
    cfg = load("params.yaml")
    assert cfg.samples > 0 and cfg.controls_per_sample * cfg.steps_per_control > 0


@pytest.mark.parametrize("raw, key", [
    ({"sample_rate": -4.0}, "babble.sample_rate"),
    ({"control_rate": 0}, "babble.control_rate"),
    ({"colour": 3}, "babble.colour"),
    ({"u_max": 500.0}, "babble.u_max"),
    ({"sine": "square"}, "babble.sine"),
    ({"samples": "many"}, "babble.samples"),
    ({"samples": 2.5}, "babble.samples"),
    ({"seed": True}, "babble.seed"),
    ({"control_rate": 10.0}, "babble.control_rate"),  # not a multiple of sample_rate 4
    ({"joint_limits": {"elbow": [25, 85]}}, "babble.joint_limits.shoulder_pitch"),
    ({"joint_limits": {"shoulder_pitch": [-200, 0], "shoulder_roll": [15, 55],
                       "shoulder_yaw": [-15, 35], "elbow": [25, 85]}}, "babble.joint_limits.shoulder_pitch"),
    ({"joint_limits": {"shoulder_pitch": [-60, -15], "shoulder_roll": [15, 55],
                       "shoulder_yaw": [-15, 35], "elbow": [25, 85], "wrist": [0, 1]}}, "babble.joint_limits.wrist"),
    ({"image_format": "bmp"}, "babble.image_format"),
    ({"keyboard_position": [0, 0]}, "babble.keyboard_position"),
    ({"pattern": "spiral"}, "babble.pattern"),
    ({"pattern": "out_and_back", "sine": "full"}, "babble.pattern"),
    ({"home": {"elbow": 1.0}}, "babble.home"),
    ({"home": {"shoulder_pitch": 1.5, "shoulder_roll": 0.5, "shoulder_yaw": 0.5, "elbow": 1.0}},
     "babble.home.shoulder_pitch"),
    ({"reach": [0.8, 0.2]}, "babble.reach"),
    ({"reach": [0.5]}, "babble.reach"),
])
def test_bad_params_fail_naming_the_parameter(raw, key):
    with pytest.raises(ParamError) as err:
        from_dict(raw)
    assert err.value.key == key
    assert key in str(err.value)


def test_bad_file_names_the_file_and_the_key(tmp_path):
    path = tmp_path / "params.yaml"
    path.write_text("babble:\n  sample_rate: -1\n")
    with pytest.raises(ParamError) as err:
        load(path)
    assert err.value.key == "babble.sample_rate" and str(path) in str(err.value)
    (tmp_path / "other.yaml").write_text("train: {}\n")
    with pytest.raises(ParamError, match="section missing"):
        load(tmp_path / "other.yaml")


@pytest.mark.parametrize("tip", [[0.0, 0.0, 0.0], [0.0, 0.0, 0.5, 0.006], [0.0, 0.0, 0.0, 0.0], [0, 0, 0, 0.05], "tip"])
def test_a_bad_fingertip_is_a_param_error_naming_it(tip):
    with pytest.raises(ParamError, match="babble.fingertip"):
        from_dict({"fingertip": tip})
    assert from_dict({"fingertip": [-0.08, 0.0, -0.02, 0.006]}).fingertip == (-0.08, 0.0, -0.02, 0.006)
    assert from_dict({}).fingertip is None
