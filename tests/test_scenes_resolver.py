"""One scene resolver: every name its error message offers resolves, in every
command that takes a scene."""

import re

import pytest
from radarmap.errors import SceneError
from radarmap.scenes import resolve_scene_path, scene_names


def _offered() -> list[str]:
    with pytest.raises(SceneError) as exc:
        resolve_scene_path("no-such-scene")
    listed = re.search(r"\(built-in scenes: (.*)\)", str(exc.value)).group(1)
    return listed.split(", ")


def test_every_name_the_error_lists_resolves():
    names = _offered()
    assert names == scene_names() and "atrium-generator" in names and "thesis/atrium-generator" in names
    for name in names:
        assert resolve_scene_path(name).is_file(), name


def test_every_listed_name_simulates():
    from radarmap.pipeline.inputs import open_input

    for name in _offered():
        assert open_input(name).simulator.duration_s > 0, name


def test_bare_and_folder_thesis_names_are_the_same_scene():
    assert resolve_scene_path("atrium-generator") == resolve_scene_path("thesis/atrium-generator")


def test_a_missing_yaml_path_says_no_such_file(tmp_path):
    with pytest.raises(SceneError, match="no such scene file"):
        resolve_scene_path(tmp_path / "nope.yaml")
