"""Scenarios as data: the shipped YAML files load and validate, the plant's settings are Drake's
MultibodyPlantConfig with today's defaults, and bad files fail with one line."""

from __future__ import annotations

import pytest
from pydrake.multibody.plant import MultibodyPlantConfig

from dexter_drake.dexter.scenario import (
    Scenario,
    ScenarioError,
    default_plant_config,
    load_scenario,
    load_scenario_and_fields,
    shipped_scenarios,
)


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_every_shipped_scenario_loads_and_validates(name):
    scenario = load_scenario(shipped_scenarios()[name])
    scenario.validate()
    assert isinstance(scenario.plant_config, MultibodyPlantConfig)


def test_the_shipped_scenarios_are_the_code_s():
    from dexter_drake.phases.one_handed import one_handed_scenario

    scenarios = shipped_scenarios()
    assert {"default", "yawed_box", "one_handed"} <= set(scenarios)
    assert load_scenario(scenarios["default"]) == Scenario()
    assert load_scenario(scenarios["one_handed"]) == one_handed_scenario()
    yawed, fields = load_scenario_and_fields(scenarios["yawed_box"])
    assert {"box_position", "box_yaw"} <= fields and yawed.box_yaw != 0.0


def test_the_plant_defaults_are_the_station_s():
    config = Scenario().plant_config
    assert config.time_step == 5e-3 and Scenario().time_step == 5e-3 and Scenario().control_period == 0.01
    assert config.discrete_contact_approximation == "sap"
    assert config.contact_model == "hydroelastic_with_fallback"
    # Every other field is MultibodyPlantConfig's own default.
    plain = MultibodyPlantConfig()
    for name in ("penetration_allowance", "stiction_tolerance", "sap_near_rigid_threshold",
                 "contact_surface_representation", "adjacent_bodies_collision_filters",
                 "use_sampled_output_ports"):
        assert getattr(config, name) == getattr(plain, name)
    assert Scenario().plant_config is not Scenario().plant_config  # a fresh one each


def test_a_file_sets_some_plant_fields_and_keeps_the_others(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("plant_config: {time_step: 0.001}\nseed: 4\n")
    scenario, fields = load_scenario_and_fields(path)
    assert scenario.time_step == 1e-3 and scenario.seed == 4 and fields == {"plant_config", "seed"}
    assert scenario.plant_config.contact_model == "hydroelastic_with_fallback"
    assert scenario.plant_config.discrete_contact_approximation == "sap"
    assert scenario != Scenario() and scenario.with_time_step(5e-3) == Scenario(seed=4)
    assert scenario.time_step == 1e-3  # with_time_step copied the config


@pytest.mark.parametrize("text, message", [
    ("time_step: 0.001\n", "write plant_config: {time_step: 0.001}"),
    ("plant_config: {time_step: 0.5}\n", "plant_config.time_step 0.5 s is outside"),
    ("plant_config: {contact_model: soft}\n", "plant_config.contact_model 'soft' is not one of"),
    ("plant_config: {discrete_contact_approximation: x}\n", "discrete_contact_approximation 'x'"),
    ("plant_config: {penetration_allowance: -1.0}\n", "penetration_allowance must be a positive"),
    ("plant_config: {time_stp: 0.001}\n", "malformed scenario"),
    ("plant_config: [1\n", "malformed scenario"),
    ("control_period: 0.5\n", "control_period 0.5 s is outside"),
    ("control_period: .nan\n", "not finite"),
    ("plant_config: {time_step: 0.008}\ncontrol_period: 0.005\n", "shorter than the plant's time_step"),
])
def test_a_bad_scenario_is_one_line(tmp_path, text, message):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=None) as error:
        load_scenario(path)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_station_builds_its_plant_from_the_scenario():
    from dexter_drake.dexter.station import build_station

    station = build_station(Scenario(box=False).with_time_step(1e-3))
    assert station.plant.time_step() == 1e-3
    assert station.plant.get_discrete_contact_approximation().name == "kSap"
    assert station.integrator.time_step() == 1e-3
    assert default_plant_config().time_step == 5e-3
