"""Scene ground truth: walls where the YAML says, free where the robot sees."""

import numpy as np
from radarmap.eval.scene_truth import scene_truth

BOX = """
name: box
walls:
  - {material: brick, thickness: 0.3, points: [[0, 0], [10, 0], [10, 6], [0, 6]], closed: true}
  - {material: glass, thickness: 0.01, points: [[4, 2], [6, 2]]}
  - {material: brick, thickness: 0.2, points: [[-3, 3], [-3, 5]]}
robot:
  trajectory: {waypoints: [[2, 4], [8, 4]], speed: 0.5}
"""


def _cell(st, x, y):
    r, c, inside = st.grid.cell_of(np.array([x]), np.array([y]))
    assert inside.all()
    return r[0], c[0]


def test_walls_rasterized_where_the_yaml_says():
    st = scene_truth(BOX, resolution_m=0.1, margin_m=1.0)
    g = st.grid
    for x, y in [(5.0, 0.0), (10.0, 3.0), (5.0, 6.05), (0.0, 1.0), (5.0, 2.0)]:
        assert g.p[_cell(st, x, y)] == 1.0 and g.known[_cell(st, x, y)]
    # thickness 0.3 centred on the line: three cell rows (its faces run through
    # rows of cell centres: one side's row is in, the other's not), 0.25 m away not
    assert g.p[_cell(st, 5.0, -0.12)] == 1.0 and g.p[_cell(st, 5.0, 0.25)] == 0.0
    assert st.walls[:, _cell(st, 5.0, 0.0)[1]][:_cell(st, 5.0, 1.0)[0]].sum() == 3
    # a 1 cm pane still occupies one cell row
    assert st.walls[:, _cell(st, 5.0, 2.0)[1]].sum() >= 1 + 6  # pane + bottom wall + top wall cells
    # free inside, unknown behind the opaque wall
    assert g.p[_cell(st, 3.0, 3.0)] == 0.0
    assert not g.known[_cell(st, -2.0, 4.0)]
    assert g.p[_cell(st, -3.0, 4.0)] == 1.0  # a wall the robot cannot see is still a wall


def test_see_through_region_behind_glass():
    st = scene_truth(BOX, resolution_m=0.1, margin_m=1.0)
    # driving from x 2 to 8 the robot sees round the pane's ends: nothing is behind glass only
    assert st.visible[_cell(st, 3.0, 1.0)]
    assert not st.behind_see_through[st.visible].any()
    # standing at (5, 4) the pane shadows the floor below it
    one = BOX.replace("waypoints: [[2, 4], [8, 4]]", "waypoints: [[5, 4], [5.01, 4]]")
    st1 = scene_truth(one, resolution_m=0.1, margin_m=1.0)
    assert st1.behind_see_through[_cell(st1, 5.0, 1.0)]  # in the pane's shadow: seen through glass
    assert not st1.visible[_cell(st1, 5.0, 1.0)]
    assert not st1.grid.known[_cell(st1, 5.0, 1.0)]


def test_material_masks_partition_walls():
    st = scene_truth(BOX, resolution_m=0.1, margin_m=1.0)
    assert set(st.material_masks) == {"brick", "glass"}
    union = st.material_masks["brick"] | st.material_masks["glass"]
    assert np.array_equal(union, st.walls)


def _one_wall(angle_deg: float) -> str:
    a = np.radians(angle_deg)
    end = [round(float(12 * np.cos(a)), 6), round(float(12 * np.sin(a)), 6)]
    start_robot = [round(float(6 * np.cos(a) - 2 * np.sin(a)), 6), round(float(6 * np.sin(a) + 2 * np.cos(a)), 6)]
    return f"""
name: one-wall
walls:
  - {{material: brick, thickness: 0.5, points: [[0, 0], {end}]}}
robot:
  trajectory: {{waypoints: [{start_robot}, [{start_robot[0] + 0.01}, {start_robot[1]}]], speed: 0.5}}
"""


def test_a_thick_wall_is_as_many_cells_thick_along_the_axes_as_rotated():
    # 0.5 m on 0.1 m cells: both faces run through rows of cell centres when the
    # wall lies along x at y = 0; the half-open band takes one of the two rows
    along = scene_truth(_one_wall(0.0), resolution_m=0.1, margin_m=1.0)
    assert along.walls[:, _cell(along, 6.05, 0.0)[1]].sum() == 5
    cells_per_m = {deg: scene_truth(_one_wall(deg), resolution_m=0.1, margin_m=1.0).walls.sum() / 12.0
                   for deg in (0.0, 11.25, 22.5, 37.0)}
    assert max(cells_per_m.values()) / min(cells_per_m.values()) < 1.05, cells_per_m
