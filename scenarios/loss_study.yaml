# Packet-loss study: a Rescuerunner in Follow me behind the ego boat, steered over the link by
# the controller, while the loss grows. The link here is the simple fixed-loss model, so that
# loss is the only thing that changes:
#   fleet sweep scenarios/loss_study.yaml --set links.radio.drop_pct=0,20,40,60,80 --repeats 3
# gives follow distance, cross-track error and missed waypoints against loss (results.parquet
# and plots/). Sweep links.radio.excess_loss_db with model: wifi for loss that grows with range.
name: loss-study
description: Networked Follow me with growing packet loss
seed: 11
duration: 150
dt: 0.02
vessels:
  - id: eb
    type: egoboat
    start: {x: 0, y: 0, heading_deg: 0, speed_mps: 4}
    route:
      waypoints: [[200, 0], [300, 100], [300, 250], [150, 300], [50, 200]]
    autopilot: {r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: -25, y: 0, heading_deg: 0, speed_mps: 0}
    follow: {leader: eb, distance_m: 25, angle_deg: 180}
    autopilot: {r_a_m: 15, v_max_mps: 10}  # a 3 Hz loop needs a longer reach than 10 m
links:
  router: eb
  radio: {model: fixed, drop_pct: 0, latency_ms: 3}
