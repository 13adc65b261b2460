# The thesis's communication-range test (6.2.2.2): the ego boat lies still with the router
# aboard; a Rescuerunner, steered over the Wi-Fi link by the controller (three polls and
# setNav commands a second), drives a rectangular course 230 m x 130 m centred on the router,
# reaching 132 m at the corners (a little more where it swings wide), for about three minutes. Field figures: 426 packets
# sent, 411 received (3.5 % lost), none lost below ~120 m, 6.41 ms mean response time.
name: range-test
description: Thesis communication-range test, a rectangle round the router
seed: 1
duration: 190
dt: 0.02
vessels:
  - id: eb
    type: egoboat
    start: {x: 0, y: 0, heading_deg: 90, engine_running: false}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: 115, y: -20, heading_deg: 90, speed_mps: 0}
    route:
      waypoints: [[115, 65], [-115, 65], [-115, -65], [115, -65], [115, 55]]
    autopilot: {r_a_m: 10, v_max_mps: 5.35, v_min_mps: 3.0, sigma_rad: 3.0, missed_factor_k: 3}
links:
  router: eb
  controller: {rate_hz: 3}
outputs: {track_interval_s: 0.5}
