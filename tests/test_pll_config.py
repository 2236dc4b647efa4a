"""The scene's pll: section: presets, validation, clear errors."""

from __future__ import annotations

import dataclasses
import math

import pytest

from vines_msgs_py.errors import VinesError
from vines_msgs_py.params import FIG9_NORMALIZED_STATE, TABLE1
from vines_msgs_py.state import PlantState
from vines_pll_node.config import PLLConfig, parse_pll_section
from vines_pll_node.pll import PhaseLockedLoop


def test_empty_section_is_the_default_preset():
    config = parse_pll_section({}, TABLE1)
    assert config == PLLConfig()
    assert config.preset == "default"
    assert config.lock_tolerance == pytest.approx(math.pi / 180.0)


def test_table2_preset_has_the_papers_values():
    config = parse_pll_section({"preset": "table2"}, TABLE1)
    assert (config.Omega_L, config.Omega_VCO, config.K_p, config.K_I) == (2.0, 0.9901, 1e-6, 1e-6)


def test_keys_override_the_preset():
    config = parse_pll_section({"preset": "table2", "K_p": 0.5, "lock_periods": 5}, TABLE1)
    assert config.K_p == 0.5 and config.K_I == 1e-6 and config.lock_periods == 5


def test_every_field_is_a_valid_key():
    names = {f.name for f in dataclasses.fields(PLLConfig)}
    mapping = {name: getattr(PLLConfig(), name) for name in names}
    assert parse_pll_section(mapping, TABLE1) == PLLConfig()


@pytest.mark.parametrize(
    ("mapping", "words"),
    [
        ({"Kp": 1.0}, ["Kp", "K_p"]),
        ({"K_p": -1.0}, ["pll.K_p", ">= 0"]),
        ({"Omega_L": 0.0}, ["pll.Omega_L", "> 0"]),
        ({"lock_periods": 2.5}, ["pll.lock_periods", "integer"]),
        ({"reference": "q2"}, ["pll.reference", "barycentric", "q1"]),
        ({"phase_reference": "velocity"}, ["pll.phase_reference", "force"]),
        ({"preset": "fast"}, ["pll.preset", "table2"]),
        ({"control_rate": 20.0}, ["pll.control_rate", "Hz"]),
        ({"K_I": float("nan")}, ["pll.K_I", "finite"]),
        ({"initial_phase": "zero"}, ["pll.initial_phase", "number"]),
        ({"existence_check": "yes"}, ["pll.existence_check", "true or false"]),
        ({"preset": [1]}, ["pll.preset", "table2"]),  # unhashable YAML value from --set
        ({"lock_periods": float("inf")}, ["pll.lock_periods", "integer"]),
    ],
)
def test_bad_settings_name_the_key_and_the_allowed_range(mapping, words):
    with pytest.raises(VinesError) as info:
        parse_pll_section(mapping, TABLE1)
    for word in words:
        assert word in str(info.value)


def test_config_is_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PLLConfig().K_p = 1.0  # type: ignore[misc]


def test_the_loop_itself_refuses_a_control_rate_that_does_not_resolve_the_rig():
    """A config built directly (not through a scene) is checked against the rig too."""
    fast_rig = dataclasses.replace(TABLE1, k=100.0 * TABLE1.k)  # f0 = 88 Hz: 100 Hz is too slow
    with pytest.raises(VinesError, match=r"pll\.control_rate"):
        PhaseLockedLoop(fast_rig, PLLConfig(), 1.1)


def test_steps_out_of_order_are_a_clear_error():
    pll = PhaseLockedLoop(TABLE1, PLLConfig(), 1.1)
    state = PlantState(*TABLE1.from_normalized_state(*FIG9_NORMALIZED_STATE))
    pll.step(0, state)
    with pytest.raises(VinesError, match="consecutive"):
        pll.step(2, state)
