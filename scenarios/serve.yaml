# fleet serve's example fleet (docs/mavlink.md): point QGroundControl (UDP 14550), MAVProxy
# (tcp:127.0.0.1:5770 for rr1) or MAVSDK (udpin://127.0.0.1:14550) at it.
name: serve
description: >
  The lead rescue boat on a slow square around the harbour, two Rescuerunners following it
  over the simulated Wi-Fi (bridged: GCS commands become Arduino datagrams), a third one idle
  on the ideal loop. Every vessel is a MAVLink vehicle: sysids 1-4.
duration: 86400
vessels:
  - id: eb
    type: egoboat
    sysid: 1
    start: {speed_mps: 3}
    route: {waypoints: [[150, 0], [150, 150], [0, 150], [0, 0], [150, 0], [150, 150],
                        [0, 150], [0, 0]]}
    autopilot: {r_a_m: 15, v_max_mps: 4, v_min_mps: 3, sigma_rad: 1.5}
  - id: rr1
    type: rescuerunner
    sysid: 2
    control_loop: networked
    start: {x: -25, y: 10}
    follow: {leader: eb, distance_m: 25, angle_deg: 160}
    autopilot: {r_a_m: 15, v_max_mps: 10}
  - id: rr2
    type: rescuerunner
    sysid: 3
    control_loop: networked
    start: {x: -25, y: -10}
    follow: {leader: eb, distance_m: 25, angle_deg: -160}
    autopilot: {r_a_m: 15, v_max_mps: 10}
  - id: rr3
    type: rescuerunner
    sysid: 4
    start: {x: -60, engine_running: false}
