# Thesis 6.4.3 (Fig. 6.18, A.8/A.9): the first floor of building E, CTU Karlovo náměstí.
# A 30 m × 2.4 m corridor opening into a 8 m × 11 m hall at its east end (sizes
# plausible from the figure). The north wall has 30 cm deep door insets (B); the
# south facade has 15 cm false columns (D); behind closed doors: a narrow stairwell
# (E1), a metal elevator shaft and a common wall (E2); a metal fridge stands on the
# left of the corridor (G). Polylines are the faces the radar sees; `thickness`
# is drawn centred on them in ground-truth rasters.
# Trajectory: along the corridor eastwards (sensor facing left = the door wall),
# clockwise round the hall along its walls with one leg at an angle to the wall (A),
# and back westwards (sensor facing the false columns).
version: 1
name: corridor-e
description: "Thesis 6.4.3: building E corridor (inset doors, false columns, stairwell, elevator shaft, fridge)"
walls:
  # north wall: brick, with 30 cm deep door insets (B); the door leaves are spruce
  - {material: brick, thickness: 0.3, points: [[0.0, 2.4], [3.0, 2.4], [3.0, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[3.0, 2.7], [4.0, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[4.0, 2.7], [4.0, 2.4], [8.0, 2.4], [8.0, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[8.0, 2.7], [9.0, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[9.0, 2.7], [9.0, 2.4], [13.0, 2.4], [13.0, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[13.0, 2.7], [14.0, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[14.0, 2.7], [14.0, 2.4], [16.5, 2.4], [16.5, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[16.5, 2.7], [17.5, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[17.5, 2.7], [17.5, 2.4], [21.0, 2.4], [21.0, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[21.0, 2.7], [22.0, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[22.0, 2.7], [22.0, 2.4], [26.5, 2.4], [26.5, 2.7]]}
  - {material: spruce, thickness: 0.04, points: [[26.5, 2.7], [27.5, 2.7]]}
  - {material: brick, thickness: 0.3, points: [[27.5, 2.7], [27.5, 2.4], [30.0, 2.4]]}
  # south wall: the rooms' facade with 15 cm false columns (D) every 3.5 m
  - {material: ytong, thickness: 0.15, points: [[0.0, 0.0], [2.0, 0.0], [2.0, 0.15], [2.5, 0.15], [2.5, 0.0], [5.5, 0.0], [5.5, 0.15], [6.0, 0.15], [6.0, 0.0], [9.0, 0.0], [9.0, 0.15], [9.5, 0.15], [9.5, 0.0], [12.5, 0.0], [12.5, 0.15], [13.0, 0.15], [13.0, 0.0], [16.0, 0.0], [16.0, 0.15], [16.5, 0.15], [16.5, 0.0], [19.5, 0.0], [19.5, 0.15], [20.0, 0.15], [20.0, 0.0], [23.0, 0.0], [23.0, 0.15], [23.5, 0.15], [23.5, 0.0], [26.5, 0.0], [26.5, 0.15], [27.0, 0.15], [27.0, 0.0], [30.0, 0.0]]}
  # west end of the corridor
  - {material: brick, thickness: 0.3, points: [[0.0, 0.0], [0.0, 2.4]]}
  # E1: a narrow concrete stairwell behind the door at x 8..9
  - {material: concrete, thickness: 0.2, points: [[7.3, 2.7], [7.3, 7.5], [9.7, 7.5], [9.7, 2.7]]}
  - {material: concrete, thickness: 0.2, points: [[8.5, 3.4], [8.5, 6.8]]}
  # the metal elevator shaft behind the door at x 16.5..17.5 (very strong target)
  - {material: metal, thickness: 0.1, closed: true, points: [[16.0, 3.3], [18.0, 3.3], [18.0, 5.3], [16.0, 5.3]]}
  # E2: a common wall between rooms behind the door at x 21..22
  - {material: brick, thickness: 0.15, points: [[20.0, 2.7], [20.0, 6.5], [23.5, 6.5]]}
  # a metal-plated fridge on the left (north) side of the corridor near the hall (G)
  - {material: metal, thickness: 0.05, closed: true, points: [[24.0, 1.75], [24.7, 1.75], [24.7, 2.4], [24.0, 2.4]]}
  # the hall at the east end
  - {material: brick, thickness: 0.3, points: [[30.0, 2.4], [30.0, 7.0], [38.0, 7.0], [38.0, -4.0], [30.0, -4.0], [30.0, 0.0]]}
robot:
  trajectory:
    speed: 0.4
    turn_rate_deg_s: 30
    waypoints: [[1.0, 0.9], [30.5, 0.9], [31.0, 6.0], [37.0, 6.0], [37.0, -3.0], [32.0, -3.0], [31.0, 1.3], [1.0, 1.3]]
sensor:
  mount: {x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90}
  rate_hz: 50
  config: {pattern: saw, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}
laser: {beams: 181, fov_deg: 240, max_range_m: 5.6}   # the small Hokuyo under the radar
ceiling: {height_m: 3.2, material: concrete}
seed: 643
