# A large fleet: 250 copies of one ego boat with a Rescuerunner in follow-me behind it,
# on a grid 400 m apart (500 vessels). Each pair runs the same square route, shifted to its
# grid cell. For throughput studies see bench/world_scaling.py.
name: large-fleet
description: 250 ego-boat / Rescuerunner pairs on a grid
seed: 7
duration: 120
dt: 0.02
outputs: {track_interval_s: 1.0, plot_vessels_max: 4}
groups:
  - count: 250
    id_prefix: pair
    spacing_m: 400
    columns: 25
    vessels:
      - id: eb
        type: egoboat
        start: {x: 0, y: 0, heading_deg: 0, speed_mps: 5}
        route:
          waypoints: [[150, 0], [150, 150], [0, 150], [0, 0]]
        autopilot: {r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}
      - id: rr
        type: rescuerunner
        start: {x: -25, y: 0, heading_deg: 0, speed_mps: 5}
        follow: {leader: eb, distance_m: 25, angle_deg: 180}
        autopilot: {r_a_m: 10, v_max_mps: 10}
