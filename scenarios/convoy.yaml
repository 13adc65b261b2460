# The README's default scenario: an ego boat on a route off Långedrag with three
# Rescuerunners in follow-me behind it, at chosen distances and angles.
name: convoy
description: One ego boat and three Rescuerunners following it at chosen distances and angles
seed: 1
duration: 240
dt: 0.02
origin: {lat: 57.6742, lon: 11.8385}
vessels:
  - id: eb
    type: egoboat
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 4}
    route:
      waypoints: [[300, 0], [400, 150], [300, 300], [100, 350], [-50, 200], [0, 0]]
    autopilot: {r_a_m: 15, v_max_mps: 6, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr1
    type: rescuerunner
    start: {x: -20, y: 0, heading_deg: 0, speed_mps: 3}
    follow: {leader: eb, distance_m: 25, angle_deg: 180}
    autopilot: {r_a_m: 10, v_max_mps: 10}
  - id: rr2
    type: rescuerunner
    start: {x: -20, y: -20, heading_deg: 0, speed_mps: 3}
    follow: {leader: eb, distance_m: 30, angle_deg: 225}
    autopilot: {r_a_m: 10, v_max_mps: 10}
  - id: rr3
    type: rescuerunner
    start: {x: -40, y: 0, heading_deg: 0, speed_mps: 3}
    follow: {leader: rr1, distance_m: 15, angle_deg: 180}
    autopilot: {r_a_m: 10, v_max_mps: 10}
