"""One error type for bad input across the API: the compiled bindings raise radarmap.errors.InputError (SceneError
for scene files) themselves, so Python callers catch one class and the CLI prints one line."""

import pytest
import radarmap
from radarmap import _core
from radarmap.errors import InputError, SceneError
from radarmap.mapping import Mapper


def test_sensor_config_out_of_range_is_an_input_error():
    with pytest.raises(InputError, match="bw_mhz"):
        radarmap.SensorConfig(bw_mhz=1000)


def test_mapper_bad_resolution_is_an_input_error():
    with pytest.raises(InputError, match="resolution"):
        Mapper(resolution_m=-1)


def test_binding_raises_the_project_classes_directly():
    with pytest.raises(InputError) as err:
        _core.GridMapper(0.05, "no-such-algorithm")
    assert type(err.value) is InputError
    with pytest.raises(SceneError, match="walls"):
        _core.scene_from_yaml("version: 1\nwalls: 3\n")
    # still ValueErrors, for callers that predate the project's classes
    assert issubclass(InputError, ValueError) and issubclass(SceneError, InputError)
