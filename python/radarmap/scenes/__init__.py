"""The scene files shipped with radarmap, and the one resolver of "scene name
or path": `resolve_scene_path`.

A built-in name is a file's path below this folder without `.yaml`
(`indoor`, `thesis/atrium-generator`); the thesis scenes also answer to their
bare name (`atrium-generator`). Every name `scene_names()` lists resolves.
"""

from __future__ import annotations

import os
from pathlib import Path

from radarmap.errors import SceneError

SCENES_DIR = Path(__file__).resolve().parent
THESIS_DIR = SCENES_DIR / "thesis"


def builtin_scene_names() -> list[str]:
    """Names of the shipped scenes, one folder level deep (e.g. thesis/entrance-hall)."""
    names = [p.stem for p in SCENES_DIR.glob("*.yaml")]
    for d in SCENES_DIR.iterdir():
        if d.is_dir() and not d.name.startswith(("_", ".")):
            names += [f"{d.name}/{p.stem}" for p in d.glob("*.yaml")]
    return sorted(names)


def thesis_scene_names() -> list[str]:
    """Bare names of the thesis scenes (scenes/thesis/*.yaml), sorted."""
    return sorted(p.stem for p in THESIS_DIR.glob("*.yaml"))


def scene_names() -> list[str]:
    """Every name `builtin_scene_path` accepts: the built-in names and the bare thesis names."""
    return sorted(set(builtin_scene_names()) | set(thesis_scene_names()))


def _name_path(name: str) -> Path | None:
    if name in builtin_scene_names():
        return SCENES_DIR.joinpath(*f"{name}.yaml".split("/"))
    if name in thesis_scene_names():
        return THESIS_DIR / f"{name}.yaml"
    return None


def builtin_scene_path(name: str) -> Path:
    """File of a shipped scene by name (see scene_names())."""
    path = _name_path(name)
    if path is None:
        raise SceneError(f"scene: unknown built-in '{name}' (known: {', '.join(scene_names())})")
    return path


def thesis_scene_path(name: str) -> Path:
    """File of a thesis scene by bare name."""
    if name not in thesis_scene_names():
        raise SceneError(f"thesis scene {name!r}: not built in; expected one of {thesis_scene_names()}")
    return THESIS_DIR / f"{name}.yaml"


def resolve_scene_path(spec: str | os.PathLike) -> Path:
    """A scene file that exists, else a built-in scene by name."""
    path = Path(spec)
    if path.is_file():
        return path
    found = _name_path(str(spec))
    if found is not None:
        return found
    what = "no such scene file" if path.suffix in (".yaml", ".yml") else "neither a scene file nor a built-in scene"
    raise SceneError(f"{spec}: {what} (built-in scenes: {', '.join(scene_names())})")
