# Thesis 6.4.4 (Fig. 6.19, A.10/A.11): outdoor test in the inner yard of the CTU
# complex. One building (18 m × 10 m, plausible from the figure) with cars parked
# along its left wall (A) and stairs at its lower right corner (B), inside a yard
# enclosed by other buildings. Polylines are the faces the radar sees; `thickness`
# is drawn centred on them in ground-truth rasters.
# Trajectory: counter-clockwise round the building along its walls (sensor facing
# left = the building), outside the parked cars and the stairs.
version: 1
name: inner-yard
description: "Thesis 6.4.4: outdoor inner yard (building outline, parked cars, stairs)"
walls:
  # the building the robot drives round (18 m × 10 m), brick; stairs at the lower right
  - {material: brick, thickness: 0.5, points: [[14.0, 0.0], [0.0, 0.0], [0.0, 10.0], [18.0, 10.0], [18.0, 0.6], [17.4, 0.6], [17.4, 0.0], [14.0, 0.0]]}
  # concrete stairs in front of the lower right corner: step edges 0.3 m apart; the step at
  # sensor height is indented into the outline and makes the inner corner B
  - {material: concrete, thickness: 0.1, points: [[13.4, -1.2], [18.0, -1.2]]}
  - {material: concrete, thickness: 0.1, points: [[13.4, -0.9], [18.0, -0.9]]}
  - {material: concrete, thickness: 0.1, points: [[13.4, -0.6], [18.0, -0.6]]}
  - {material: concrete, thickness: 0.1, points: [[13.4, -0.3], [18.0, -0.3]]}
  - {material: concrete, thickness: 0.1, points: [[13.4, 0.0], [13.4, -1.2]]}
  - {material: concrete, thickness: 0.1, points: [[18.0, -1.2], [18.0, 0.0]]}
  # cars parked along the left wall (A): metal bodies 1.8 m × 4.4 m, 0.8 m from the wall
  - {material: metal, thickness: 0.05, closed: true, points: [[-2.6, 0.4], [-0.8, 0.4], [-0.8, 4.8], [-2.6, 4.8]]}
  - {material: metal, thickness: 0.05, closed: true, points: [[-2.6, 5.3], [-0.8, 5.3], [-0.8, 9.7], [-2.6, 9.7]]}
  # the buildings round the yard, with a 4 m gateway on the upper side
  - {material: brick, thickness: 0.6, points: [[8.0, 19.0], [-11.0, 19.0], [-11.0, -9.0], [28.0, -9.0], [28.0, 19.0], [12.0, 19.0]]}
robot:
  trajectory:
    speed: 0.4
    turn_rate_deg_s: 30
    waypoints: [[3.0, -3.0], [21.0, -3.0], [21.0, 13.0], [-4.5, 13.0], [-4.5, -3.0], [3.0, -3.0]]
sensor:
  mount: {x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90}
  rate_hz: 50
  config: {pattern: saw, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}
laser: {beams: 180, fov_deg: 180, max_range_m: 30}   # the SICK PLS of the outdoor platform
seed: 644
