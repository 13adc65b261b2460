# A scripted total outage: the Rescuerunner follows the ego boat in Follow me, steered over the
# link by the controller, and the link carries nothing for 10 s from t = 68 s, across the
# ego boat's turn at its second waypoint. The board's failsafe idles and centres the jet
# after 1.5 s of silence; when the link returns the controller finds the follower far from its
# station and brings it back (station_recovery_s in metrics.json: seconds from the link's
# return until the follow distance is within 20 % of the set 25 m again):
#   fleet sweep scenarios/link_outage.yaml --repeats 20
name: link-outage
description: Networked Follow me through a 10 s total link outage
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
    autopilot: {r_a_m: 15, v_max_mps: 10}
links:
  router: eb
  radio: {model: fixed, drop_pct: 0, latency_ms: 3, outages_s: [[68, 78]]}
