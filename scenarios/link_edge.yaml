# Follow me at the edge of the Wi-Fi's range: the radio model of the thesis's range test
# (two-ray path loss, shadowing, fading and its Gilbert-Elliott blockage bursts; no loss below
# about 90 m, 12 % at 130-140 m, next to nothing through from 150 m) and a Rescuerunner set
# 145 m astern of the ego boat that carries the router. Link-aware station keeping takes the
# distance at which the controller's polls start going unanswered as the link's range, keeps
# the station inside it, and opens out again slowly while the polls are answered, between 60
# and 150 m; without it the follower drives out to where the link is gone:
#   fleet sweep scenarios/link_edge.yaml --repeats 20
name: link-edge
description: Networked Follow me set beyond the lossless Wi-Fi range, link-aware
seed: 11
duration: 240
dt: 0.02
vessels:
  - id: eb
    type: egoboat
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 4}
    route:
      waypoints: [[400, 0], [600, 200], [600, 500], [300, 600], [100, 400]]
    autopilot: {r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: -60, y: 0, heading_deg: 0, speed_mps: 0}
    follow:
      leader: eb
      distance_m: 145
      angle_deg: 180
      link_aware: {min_distance_m: 60, max_distance_m: 150}
    autopilot: {r_a_m: 15, v_max_mps: 10}
links:
  router: eb
outputs: {track_interval_s: 0.5}
