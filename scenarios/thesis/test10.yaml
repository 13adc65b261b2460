# Thesis Table 6.1, simulation test 10: zigzag path, v_max = 10 m/s, r_a = 8 m,
# v_min = 2.1 m/s (the Rescuerunner's idle speed). A Rescuerunner follows a predefined route
# (thesis 3.1.1, 6.1): 9 legs of 30 m alternating 50 degrees either side of north (100 degree turns).
# As in the thesis's simulations the speed comes from the turn angle only and there is no
# extra throttle for turning.
name: thesis-test10
description: "Thesis simulation test 10: zigzag path, v_max 10 m/s, r_a 8 m"
seed: 0
duration: 240
dt: 0.02
vessels:
  - id: rr
    type: rescuerunner
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 2.1}
    route:
      waypoints: [[19.3, 23.0], [38.6, 0.0], [57.9, 23.0], [77.1, 0.0], [96.4, 23.0], [115.7, 0.0], [135.0, 23.0], [154.3, 0.0], [173.6, 23.0]]
    autopilot:
      r_a_m: 8
      v_max_mps: 10
      v_min_mps: 2.1
      sigma_rad: 2.0
      slow_off_course: false
      turn_throttle_pct: 0
