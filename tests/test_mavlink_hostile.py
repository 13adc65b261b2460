"""Hostile MAVLink into real endpoints (a bridged Rescuerunner and a lead boat of a served
world): random bytes and well-formed messages with random fields never raise, and the
vehicles still answer afterwards."""

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from serving import mavutil

from fleet.apps.serve import Server
from fleet.config.scenario import parse_scenario

M = mavutil.mavlink
SCENARIO = """
name: hostile
duration: 3600
vessels:
  - id: eb
    type: egoboat
    route: {waypoints: [[200, 0], [200, 200]]}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {x: -30}
mavlink: {tcp_base_port: 0}
"""
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                    st.integers(-(2**31), 2**31 - 1).map(float))
ints16 = st.integers(0, 65535)
ints32 = st.integers(-(2**31), 2**31 - 1)
COMMANDS = [400, 176, 300, 20, 178, 192, 179, 410, 511, 512, 520, 246, 0, 65535]
PARAM_NAMES = [p.encode() for p in ("WP_RADIUS", "WP_SPEED", "FOLL_SYSID", "FS_ACTION",
                                    "THS_MISSED_K", "THS_REF_OMEGA", "SYSID_THISMAV", "NOPE",
                                    "FENCE_ENABLE", "FENCE_ACTION", "LOIT_RADIUS")]
# Mission items: waypoints, loiters, RTL, jumps, conditions, speeds, fences, rally points.
ITEM_COMMANDS = [16, 178, 21, 0, 17, 19, 20, 177, 112, 114, 179, 5001, 5002, 5003, 5004, 5100]
MISSION_TYPES = [0, 1, 2, 3, 255]
small = st.integers(0, 4) | st.integers(0, 65535)  # counts and seqs an upload may complete


def messages(target):
    return st.one_of(
        st.builds(lambda c, p: M.MAVLink_command_long_message(target, 1, c, 0, *p),
                  st.sampled_from(COMMANDS), st.lists(numbers, min_size=7, max_size=7)),
        st.builds(lambda c, p, x, y: M.MAVLink_command_int_message(
            target, 1, 6, c, 0, 0, *p, x, y, 0.0),
            st.sampled_from(COMMANDS), st.lists(numbers, min_size=4, max_size=4), ints32,
            ints32),
        st.builds(lambda b, m: M.MAVLink_set_mode_message(target, b, m),
                  st.integers(0, 255), st.integers(0, 2**32 - 1)),
        st.builds(lambda n, v, k: M.MAVLink_param_set_message(target, 1, n, v, k),
                  st.sampled_from(PARAM_NAMES), numbers, st.integers(0, 10)),
        st.builds(lambda c, k: M.MAVLink_mission_count_message(target, 1, c, k), small,
                  st.sampled_from(MISSION_TYPES)),
        st.builds(lambda s, cmd, x, y, p, k: M.MAVLink_mission_item_int_message(
            target, 1, s, 6, cmd, s % 3, 1, *p, x, y, 0.0, k),
            small, st.sampled_from(ITEM_COMMANDS), ints32, ints32,
            st.lists(numbers, min_size=4, max_size=4), st.sampled_from(MISSION_TYPES[:3])),
        st.builds(lambda s: M.MAVLink_mission_request_int_message(target, 1, s, 0), ints16),
        st.builds(lambda s: M.MAVLink_mission_set_current_message(target, 1, s), ints16),
        st.builds(lambda x, y, z: M.MAVLink_manual_control_message(target, x, y, z, 0, 0),
                  st.integers(-32768, 32767), st.integers(-32768, 32767),
                  st.integers(-32768, 32767)),
        st.builds(lambda chans: M.MAVLink_rc_channels_override_message(target, 1, *chans),
                  st.lists(ints16, min_size=8, max_size=8)),
        st.builds(lambda la, lo: M.MAVLink_set_position_target_global_int_message(
            0, target, 1, 6, 0, la, lo, 0, 0, 0, 0, 0, 0, 0, 0, 0), ints32, ints32),
        st.builds(lambda s, r, on: M.MAVLink_request_data_stream_message(target, 1, s, r, on),
                  st.integers(0, 255), ints16, st.integers(0, 1)),
        st.builds(lambda p: M.MAVLink_file_transfer_protocol_message(0, target, 1, p),
                  st.lists(st.integers(0, 255), min_size=251, max_size=251)),
    )


@pytest.fixture(scope="module")
def server():
    s = Server(parse_scenario(SCENARIO, "<test>"), None, 1.0, "127.0.0.1:9")
    yield s
    s.close()


def answers_a_parameter_request(server, k):
    ep = server.endpoints[k]
    sent = []
    send, ep._send = ep._send, lambda data, conn: sent.append(data)
    try:
        mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
        ep.receive("check", mav.param_request_read_encode(ep.sysid, 1, b"WP_RADIUS", -1)
                   .pack(mav), ep.t)
    finally:
        ep._send = send
    parsed = [m for b in sent for m in M.MAVLink(None).parse_buffer(b) or []]
    return any(m.get_type() == "PARAM_VALUE" for m in parsed)


@settings(max_examples=300, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_messages_and_bytes_never_raise(server, data):
    k = data.draw(st.integers(0, 1))
    ep = server.endpoints[k]
    mav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    for _ in range(data.draw(st.integers(1, 6))):
        if data.draw(st.booleans()):
            packet = data.draw(messages(ep.sysid)).pack(mav)
        else:
            packet = data.draw(st.binary(max_size=300))
        ep.receive(("fuzz", k), packet, ep.t)
    world = server.run.world
    server.run.loop.step()  # the world takes whatever the messages did
    for e in server.endpoints:
        e.tick(world.t)
    assert all(math.isfinite(v) for v in world.eta.ravel())
    assert answers_a_parameter_request(server, k)
