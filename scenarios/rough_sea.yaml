# The convoy in a fresh breeze off Långedrag: a south-westerly of 10 m/s with gusts, a metre
# of wind sea from the south-west, and the Rescuerunners 6-DOF (they heave, roll, pitch and
# lean into their turns; tracks.parquet has z, phi, theta and wave_elevation).
name: rough_sea
description: The convoy in 10 m/s of wind and 1 m waves, the Rescuerunners 6-DOF
seed: 1
duration: 240
dt: 0.02
origin: {lat: 57.6742, lon: 11.8385}
environment:
  wind: {speed_mps: 10, direction_deg: 225, gusts: npd}
  waves: {significant_height_m: 1.0, peak_period_s: 4.5, direction_deg: 225,
          spectrum: jonswap, spreading_s: 10}
vessels:
  - id: eb
    type: egoboat
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 4}
    route:
      waypoints: [[300, 0], [400, 150], [300, 300], [100, 350], [-50, 200], [0, 0]]
    autopilot: {r_a_m: 15, v_max_mps: 6, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr1
    type: rescuerunner
    dynamics: 6dof
    start: {x: -20, y: 0, heading_deg: 0, speed_mps: 3}
    follow: {leader: eb, distance_m: 25, angle_deg: 180}
    autopilot: {r_a_m: 10, v_max_mps: 10}
  - id: rr2
    type: rescuerunner
    dynamics: 6dof
    start: {x: -20, y: -20, heading_deg: 0, speed_mps: 3}
    follow: {leader: eb, distance_m: 30, angle_deg: 225}
    autopilot: {r_a_m: 10, v_max_mps: 10}
