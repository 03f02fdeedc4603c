"""The built-in thesis scenes: parse, truth where the YAML says, floor plans,
and the simulator accepts them."""

import numpy as np
import pytest
from radarmap.eval.scene_truth import load_truth_scene, robot_path, scene_truth, wall_segments
from radarmap.scenes import thesis_scene_names, thesis_scene_path


def scene_as_dict(name):
    return load_truth_scene(name)[1], None


def wall_segments_of(name):
    return wall_segments(load_truth_scene(name)[0])


def scene_trajectory(name):
    return robot_path(load_truth_scene(name)[0])

EXPECTED = {"entrance-hall", "atrium-stationary", "atrium-sweep", "atrium-generator", "corridor-e", "inner-yard"}


def test_all_thesis_scenes_are_built_in():
    assert EXPECTED <= set(thesis_scene_names())


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_scene_geometry_is_plausible(name):
    d, _ = scene_as_dict(name)
    assert d["name"] == name
    assert d["sensor"]["mount"]["yaw_deg"] == 90  # side-facing, as in the thesis
    segs = wall_segments_of(name)
    xy = np.vstack([np.vstack([a, b]) for a, b, _, _ in segs])
    span = np.ptp(xy, axis=0)
    assert 8 < span.max() < 60  # rooms and buildings of tens of metres
    traj = scene_trajectory(name)
    assert len(traj) >= 4 and np.all(np.diff(traj[:, 0]) >= 0)
    st = scene_truth(d)
    r, c, inside = st.grid.cell_of(traj[:, 1], traj[:, 2])
    assert inside.all()
    assert not st.walls[r, c].any()  # the robot never drives through a wall
    assert st.visible[r, c].mean() > 0.9


def test_entrance_hall_turns_540_degrees():
    scene = load_truth_scene("entrance-hall")[0]
    theta = np.array([scene.robot_pose(t)[2] for t in np.arange(0.0, scene.duration_s, 0.01)])
    turned = np.abs(np.remainder(np.diff(theta) + np.pi, 2 * np.pi) - np.pi)
    assert 3 * np.pi - 0.01 < turned.sum() < 3 * np.pi + 0.5  # the 540° turn (straight legs add nothing)


def test_atrium_passes_differ_only_in_the_sweep():
    a = scene_as_dict("atrium-stationary")[0]
    b = scene_as_dict("atrium-sweep")[0]
    assert a["walls"] == b["walls"] and a["robot"] == b["robot"]
    assert "sweep" not in a["sensor"] and b["sensor"]["sweep"]["amplitude_deg"] == 70


def test_materials_the_thesis_names():
    mats = {n: {s[2] for s in wall_segments_of(n)} for n in EXPECTED}
    assert {"brick", "glass", "metal"} <= mats["entrance-hall"]
    assert {"glass", "concrete", "metal"} <= mats["atrium-generator"]
    assert {"metal", "spruce", "concrete"} <= mats["corridor-e"]
    assert {"brick", "metal", "concrete"} <= mats["inner-yard"]


def test_floor_plans_draw(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from radarmap.plots.floorplan import draw_floor_plan

    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    for ax, name in zip(axes.ravel(), sorted(EXPECTED)):
        d, _ = scene_as_dict(name)
        draw_floor_plan(ax, d, trajectory_xy_m=scene_trajectory(name)[:, 1:3])
        ax.set_title(name)
    out = tmp_path / "plans.png"
    fig.savefig(out, dpi=60)
    assert out.stat().st_size > 10000


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_simulator_loads_scene(name):
    from radarmap import sim

    scene = sim.load_scene(thesis_scene_path(name))
    assert scene is not None


def test_truth_walls_are_the_compiled_scenes():
    """The truth's wall pieces are the simulator's walls, closed polylines closed."""
    scene = load_truth_scene("indoor")[0]
    segs = wall_segments(scene)
    assert len(segs) == sum(len(w["points"]) - 1 + (w["closed"] and len(w["points"]) > 2) for w in scene.walls())
    assert {m for _, _, m, _ in segs} == {w["material"] for w in scene.walls()}


@pytest.mark.parametrize("name", ["indoor", "entrance-hall"])
def test_the_scene_path_followed_in_time_is_where_the_robot_is(name):
    # The truth of trajectory metrics: interpolated in time between its corners,
    # the path must put the robot where the scene does — also after a turn on
    # the spot (the moment it sets off again is a corner of its own).
    scene = load_truth_scene(name)[0]
    path = robot_path(scene)
    t = np.arange(0.0, scene.duration_s, 0.05)
    true = np.array([scene.robot_pose(float(ti))[:2] for ti in t])
    est = np.column_stack([np.interp(t, path[:, 0], path[:, 1]), np.interp(t, path[:, 0], path[:, 2])])
    assert np.max(np.hypot(*(est - true).T)) < 0.01
