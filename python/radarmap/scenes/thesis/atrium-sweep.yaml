# Thesis 6.4.2 (Figs. 6.15–6.17, A.3–A.7): the glass atrium between building A and
# the inner yard. A 22 m × 11 m room, sizes plausible from the hand-drawn plans:
# glass facades (A), the concrete facade of building A (B) with 1.3 m doors (I),
# a low concrete railing at sensor height (C) parallel to B, and a steel
# generator in a glass exhibition box (D) in the middle. Polylines are the faces
# the radar sees; `thickness` is drawn centred on them in ground-truth rasters.
# Second pass: same trajectory, the sensor sweeps ±70° about the side-facing mount.
version: 1
name: atrium-sweep
description: "Thesis 6.4.2, second pass: glass atrium, sensor sweeping ±70°"
walls:
  # A: glass facades towards the inner yard (upper) and the passage (left)
  - {material: glass, thickness: 0.05, points: [[0, 0], [0, 11.0], [22.0, 11.0]]}
  # B: concrete facade of building A (lower) with two 1.3 m doors (I, and the one right of it)
  - {material: concrete, thickness: 0.5, points: [[0, 0], [12.0, 0]]}
  - {material: concrete, thickness: 0.5, points: [[13.3, 0], [17.0, 0]]}
  - {material: concrete, thickness: 0.5, points: [[18.3, 0], [22.0, 0]]}
  # the corridor of building A behind those doors
  - {material: brick, thickness: 0.3, points: [[10.0, -3.0], [20.0, -3.0]]}
  # thick outer brick wall of the neighbouring building (right), entrance door at y 4.5..5.8
  - {material: brick, thickness: 0.6, points: [[22.0, 0], [22.0, 4.5]]}
  - {material: brick, thickness: 0.6, points: [[22.0, 5.8], [22.0, 11.0]]}
  # C: low concrete railing at sensor height (around the stairs down), parallel to B
  - {material: concrete, thickness: 0.15, points: [[2.5, 2.2], [11.0, 2.2]]}
  # D: a massive steel generator in a glass exhibition box
  - {material: glass, thickness: 0.05, closed: true, points: [[8.75, 5.0], [13.25, 5.0], [13.25, 8.0], [8.75, 8.0]]}
  - {material: metal, thickness: 0.1, closed: true, points: [[9.75, 5.75], [12.25, 5.75], [12.25, 7.25], [9.75, 7.25]]}
robot:
  trajectory:
    # start in front of the right-hand door, then clockwise round the room: the
    # left-facing sensor looks at the walls (right, B and railing C, left glass, upper glass)
    speed: 0.3
    turn_rate_deg_s: 30
    waypoints: [[20.5, 6.5], [20.5, 3.4], [1.5, 3.4], [1.5, 9.8], [20.5, 9.8], [20.5, 6.5]]
sensor:
  mount: {x: 0.0, y: 0.0, z: 0.5, yaw_deg: 90}
  sweep: {amplitude_deg: 70, period_s: 6}
  rate_hz: 50
  config: {pattern: saw, slope: 128, nincr: 512, bw_mhz: 250, divisor: 8, samples: 288, padding: 1}
laser: {beams: 181, fov_deg: 240, max_range_m: 5.6}   # the small Hokuyo under the radar
ceiling: {height_m: 6.0, material: glass}
seed: 643
