"""The shipped configs are found from any working folder: in a checkout from the source tree,
after `pip install .` from share/f16-tsmc-sitl/configs (pyproject's data-files)."""

import pytest

from simlink.config import default_config_path


@pytest.mark.parametrize(
    "name", ["autopilot.toml", "plant.toml", "sensors.toml", "scenarios/paper.toml"]
)
def test_shipped_configs_are_found_outside_the_repository_root(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)  # no ./configs here
    path = default_config_path(name)
    assert path.is_file(), path
    assert tmp_path not in path.parents
