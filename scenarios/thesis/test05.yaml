# Thesis Table 6.1, simulation test 5: circular path, v_max = 5 m/s, r_a = 15 m,
# v_min = 2.1 m/s (the Rescuerunner's idle speed). A Rescuerunner follows a predefined route
# (thesis 3.1.1, 6.1): 14 waypoints round a loop 120 m north-south by 90 m east-west.
# As in the thesis's simulations the speed comes from the turn angle only and there is no
# extra throttle for turning.
name: thesis-test05
description: "Thesis simulation test 5: circular path, v_max 5 m/s, r_a 15 m"
seed: 0
duration: 150
dt: 0.02
vessels:
  - id: rr
    type: rescuerunner
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 2.1}
    route:
      waypoints: [[26.0, 4.5], [46.9, 16.9], [58.5, 35.0], [58.5, 55.0], [46.9, 73.1], [26.0, 85.5], [0.0, 90.0], [-26.0, 85.5], [-46.9, 73.1], [-58.5, 55.0], [-58.5, 35.0], [-46.9, 16.9], [-26.0, 4.5], [-0.0, 0.0]]
    autopilot:
      r_a_m: 15
      v_max_mps: 5
      v_min_mps: 2.1
      sigma_rad: 2.0
      slow_off_course: false
      turn_throttle_pct: 0
