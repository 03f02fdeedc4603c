# Thesis 6.4.1 (Fig. 6.14, A.1/A.2): building A entrance hall, CTU Karlovo náměstí.
# Sizes read off the hand-drawn floor plan, scaled to a plausible 12 m × 18 m hall.
# Polylines are the faces the radar sees; `thickness` is drawn centred on them in
# ground-truth rasters. The vacancies in the left (outer, 60 cm brick) and upper walls
# are glass-filled doors; the dashed line across the hall are metal tourniquets (B);
# the steam generator (A) is a large metal block; the doorkeeper's booth sits in the
# lower left corner with a narrow gap to the wall (multipath echo E).
# Trajectory: start at the upper end, drive down, turn 540° on the spot (a tiny
# 1.5-lap polygon of 45° turns), return up. The sensor faces left, so it scans the
# right wall going down and the left wall (glass doors) coming back.
version: 1
name: entrance-hall
description: "Thesis 6.4.1: building A entrance hall (brick, glass doors, metal tourniquets, steam generator; 540° turn)"
walls:
  # left: thick outer wall with two glass-filled doors
  - {material: brick, thickness: 0.6, points: [[0, 0], [0, 6.0]]}
  - {material: glass, thickness: 0.05, points: [[0, 6.0], [0, 8.6]]}
  - {material: brick, thickness: 0.6, points: [[0, 8.6], [0, 13.0]]}
  - {material: glass, thickness: 0.05, points: [[0, 13.0], [0, 15.6]]}
  - {material: brick, thickness: 0.6, points: [[0, 15.6], [0, 18.0]]}
  # upper wall with one glass-filled double door
  - {material: brick, thickness: 0.45, points: [[0, 18.0], [4.5, 18.0]]}
  - {material: glass, thickness: 0.05, points: [[4.5, 18.0], [7.5, 18.0]]}
  - {material: brick, thickness: 0.45, points: [[7.5, 18.0], [12.0, 18.0]]}
  # right and lower walls
  - {material: brick, thickness: 0.45, points: [[12.0, 18.0], [12.0, 0], [0, 0]]}
  # doorkeeper's booth (wood panels, glazed front), 0.8 m from the outer wall
  - {material: spruce, thickness: 0.05, points: [[0.8, 1.0], [3.0, 1.0], [3.0, 3.4]]}
  - {material: glass, thickness: 0.05, points: [[3.0, 3.4], [0.8, 3.4]]}
  - {material: spruce, thickness: 0.05, points: [[0.8, 3.4], [0.8, 1.0]]}
  # tourniquets: metal posts and arms, with a gate gap at x 6.2..8.0 for the robot
  - {material: metal, thickness: 0.1, points: [[2.0, 10.0], [2.5, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[2.9, 10.0], [3.4, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[3.8, 10.0], [4.3, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[4.7, 10.0], [5.2, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[5.6, 10.0], [6.1, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[8.1, 10.0], [8.6, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[9.0, 10.0], [9.5, 10.0]]}
  - {material: metal, thickness: 0.1, points: [[9.9, 10.0], [10.4, 10.0]]}
  # steam generator: a 1.2 m × 2.0 m metal block near the right wall
  - {material: metal, thickness: 0.1, closed: true, points: [[9.4, 13.0], [10.6, 13.0], [10.6, 15.0], [9.4, 15.0]]}
targets:
  # a tram passing outside, seen through the glass door (echo F)
  - {kind: point, position: [-4.5, 7.3], rcs_dbsm: 15}
ceiling: {height_m: 4.0, material: concrete}
robot:
  trajectory:
    speed: 0.3
    turn_rate_deg_s: 30
    waypoints:
      - [7.0, 16.5]
      - [7.0, 4.0]
      # 540° turn on the spot: twelve 45° turns with 6 cm legs
      - [7.042, 3.958]
      - [7.102, 3.958]
      - [7.145, 4.0]
      - [7.145, 4.06]
      - [7.102, 4.102]
      - [7.042, 4.102]
      - [7.0, 4.06]
      - [7.0, 4.0]
      - [7.042, 3.958]
      - [7.102, 3.958]
      - [7.145, 4.0]
      - [7.145, 4.06]
      - [7.145, 16.5]
sensor:
  mount: {x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90}
  rate_hz: 50
  config: {pattern: saw, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}
laser: {beams: 181, fov_deg: 240, max_range_m: 5.6}   # the small Hokuyo under the radar
seed: 641
