"""The controller file: defaults, overrides and the errors that name the culprit."""

from __future__ import annotations

import pytest

from featherbond.control import ControllerFileError, WeightError, load_spec
from featherbond.control.design import design_lqr


def test_the_shipped_defaults_load_with_every_key():
    spec = load_spec()
    assert spec.design_point["feathers_per_wing"] == 8
    assert spec.inputs == ("i_cmd", "elevator")
    assert spec.period == pytest.approx(1.0 / spec.sample_rate_hz)
    assert spec.hybrid["h2_from"] > spec.hybrid["lqr_up_to"]


def test_a_user_file_overrides_only_what_it_says(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[weights]\nroot_moment = 2.0\n[digital]\nsample_rate_Hz = 100.0\n")
    spec = load_spec(f)
    assert spec.weights["root_moment"] == 2.0 and spec.sample_rate_hz == 100.0
    assert spec.weights["load_factor"] == load_spec().weights["load_factor"]
    assert spec.source == str(f)


@pytest.mark.parametrize("text, culprit", [
    ("[weigths]\nroot_moment = 1.0\n", "weigths"),
    ("[weights]\nroot_momnet = 1.0\n", "weights.root_momnet"),
    ("[signals]\ninputs = ['aileron']\n", "signals.inputs"),
    ("[design_point]\nstrips = 0\n", "design_point.strips"),
    ("[design_point]\nbias_deflection = 1.5\n", "design_point.bias_deflection"),
    ("[hybrid]\nlqr_up_to = 5.0\nh2_from = 4.0\n", "hybrid.h2_from"),
])
def test_a_bad_controller_file_names_its_culprit(tmp_path, text, culprit):
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ControllerFileError) as err:
        load_spec(f)
    assert err.value.parameter == culprit


def test_a_toml_syntax_error_names_the_line(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[weights]\nroot_moment = = 1\n")
    with pytest.raises(ControllerFileError, match="line 2"):
        load_spec(f)


@pytest.mark.parametrize("section, key", [("weights", "i_cmd"), ("weights", "root_moment"),
                                          ("noise", "pzt_voltage"), ("noise", "actuators")])
def test_weights_and_noise_that_are_not_positive_definite_are_refused(section, key):
    with pytest.raises(WeightError) as err:
        load_spec(overrides={section: {key: 0.0}})
    assert err.value.parameter == f"{section}.{key}"
    with pytest.raises(WeightError):
        load_spec(overrides={section: {key: -1.0}})


def test_the_weights_reach_the_design(small_plant):
    """A heavier penalty on the commands (a smaller Bryson maximum... here a larger one
    on i_cmd, so a cheaper command) changes the regulator: the weights are used."""
    base = design_lqr(small_plant)
    spec = small_plant.spec
    small_plant.spec = load_spec(overrides={**{k: dict(v) for k, v in spec.raw.items()},
                                            "weights": {**spec.weights, "i_cmd": 5.0}})
    try:
        cheap = design_lqr(small_plant)
    finally:
        small_plant.spec = spec
    assert abs(cheap.K).max() > 1.5 * abs(base.K).max()
