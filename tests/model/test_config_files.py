"""Scenario files that cannot be read give a ConfigError naming the path and what was expected."""

from __future__ import annotations

import pytest

from gtp_env.config import ConfigError, load_scenario


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


def test_malformed_yaml(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("time: {dt: 0.1\n")
    with pytest.raises(ConfigError, match=r"broken\.yaml' is not valid YAML at line 2, column 1"):
        load_scenario(path)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("description: caf\xe9\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"latin1\.yaml' is not UTF-8 text.*expected a UTF-8"):
        load_scenario(path)


def test_folder_is_not_a_scenario_file(tmp_path):
    folder = tmp_path / "scenes.yaml"
    folder.mkdir()
    with pytest.raises(ConfigError, match=r"scenes\.yaml' is a folder; expected a YAML file"):
        load_scenario(folder)


@pytest.mark.parametrize("text", ["default.yaml", "case1.yml"])
def test_shipped_name_with_suffix_hints_the_name(text, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    stem = text.split(".")[0]
    with pytest.raises(
        ConfigError, match=rf"does not exist; did you mean the shipped scenario '{stem}'"
    ):
        load_scenario(text)


def test_missing_yaml_lists_the_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(
        ConfigError, match=r"'nope\.yaml' does not exist; expected an existing.*case1"
    ):
        load_scenario("nope.yaml")


def test_shipped_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "case1").mkdir()
    assert load_scenario("case1").name == "case1"


def test_an_existing_file_wins_over_a_shipped_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "case1").write_text("description: mine\n")
    cfg = load_scenario("case1")
    assert cfg.description == "mine"


def test_extreme_time_grid_and_accelerations_are_refused():
    with pytest.raises(ConfigError, match=r"horizon / dt = 12.0 / 1e-07 is more than 100000 steps"):
        load_scenario("default", time={"dt": 1e-7})
    with pytest.raises(ConfigError, match=r"ego.vehicle.b_max = 1e-09 must be at least 0.1"):
        load_scenario("default", ego={"vehicle": {"b_max": 1e-9}})
