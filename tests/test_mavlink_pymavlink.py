"""`fleet serve` against a real pymavlink GCS on loopback: parameters, behaviour through
PARAM_SET, signing, hostile packets, twenty vessels on one port, the bridge under loss, the
GCS failsafe, the .tlog."""

import time

import pytest
from serving import RawGcs, bridged, mavutil, wait_for

from links import commands
from links.mavlink import PARAMS, Mode, passphrase_key

M = mavutil.mavlink
CRUISER = """
name: cruiser
duration: 3600
vessels:
  - id: eb
    type: egoboat
    start: {speed_mps: 4}
    route: {waypoints: [[2000, 0], [4000, 0], [6000, 0]]}
    autopilot: {r_a_m: 15, v_max_mps: 4, v_min_mps: 3}
"""
BRIDGED = bridged("bridged", drop_pct=35)


def params_of(conn, sysid, timeout_s=10.0):
    conn.mav.param_request_list_send(sysid, 1)
    got = {}
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = wait_for(conn, "PARAM_VALUE", deadline - time.monotonic(), sysid)
        if msg is None:
            break
        got[msg.param_index] = msg
        if len(got) == msg.param_count:
            break
    return got


def test_full_parameter_list_and_a_param_set_that_changes_the_boat(served):
    s = served(CRUISER, 1, speedup=4.0)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    got = params_of(gcs, 1)
    assert sorted(got) == list(range(len(PARAMS)))
    for k, p in enumerate(PARAMS):
        assert got[k].param_id == p.name and got[k].param_type == p.kind
        assert got[k].param_count == len(PARAMS)
    assert got[[p.name for p in PARAMS].index("SYSID_THISMAV")].param_value == 1
    hud = wait_for(gcs, "VFR_HUD", 10, 1)
    assert 3.0 < hud.groundspeed < 4.5  # v_max 4
    gcs.mav.param_set_send(1, 1, b"WP_SPEED", 8.0, M.MAV_PARAM_TYPE_REAL32)
    echo = wait_for(gcs, "PARAM_VALUE", 5, 1, lambda m: m.param_id == "WP_SPEED")
    assert echo.param_value == pytest.approx(8.0)
    fast = wait_for(gcs, "VFR_HUD", 20, 1, lambda m: m.groundspeed > 6.5)
    assert fast is not None  # the running autopilot took the new speed
    gcs.mav.param_set_send(1, 1, b"WP_RADIUS", 1000.0, M.MAV_PARAM_TYPE_REAL32)
    echo = wait_for(gcs, "PARAM_VALUE", 5, 1, lambda m: m.param_id == "WP_RADIUS")
    assert echo.param_value == pytest.approx(15.0)  # out of range: the old value answers
    code, out = s.stop()
    assert code == 0, out
    tlog = mavutil.mavlink_connection(str(s.out / "eb.tlog"))
    kinds = set()
    while (msg := tlog.recv_match(blocking=False)) is not None:
        kinds.add(msg.get_type())
    assert {"HEARTBEAT", "PARAM_VALUE", "PARAM_SET", "GLOBAL_POSITION_INT"} <= kinds
    assert s.metrics()["status"] == "interrupted"  # Ctrl-C: a complete folder


def test_signed_access(served):
    """With a key: the right key is answered; unsigned and wrongly signed are dropped."""
    s = served(CRUISER, 1, mavlink="signing_passphrase: rescue-runner")
    right = RawGcs(s.gcs_port, passphrase_key("rescue-runner"))
    right.find(1)
    addr = right.where[1]
    try:
        for key, answered in ((None, False), (passphrase_key("guess"), False),
                              (passphrase_key("rescue-runner"), True)):
            client = RawGcs(0, key)  # a socket of its own: its answers come back to it
            client.send(client.mav.param_request_read_encode(1, 1, b"WP_RADIUS", -1), addr)
            client.send(client.mav.command_long_encode(
                1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.HOLD, 0, 0, 0, 0, 0), addr)
            got = {m.get_type() for m in client.receive(2.0)}
            client.close()
            assert ({"PARAM_VALUE", "COMMAND_ACK"} <= got) == answered, (key, got)
    finally:
        right.close()
    code, out = s.stop()
    assert code == 0, out
    assert s.metrics()["mavlink"][0]["rejected_signature"] >= 4


def test_malformed_and_foreign_packets_are_counted_and_ignored(served):
    s = served(CRUISER, 1)
    finder = RawGcs(s.gcs_port)
    finder.find(1)
    addr = finder.where[1]
    finder.close()
    gcs = RawGcs(0)
    hold = gcs.mav.command_long_encode(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.HOLD, 0, 0, 0,
                                       0, 0)
    good = hold.pack(gcs.mav)
    bad_crc = bytearray(good)
    bad_crc[-1] ^= 0xFF
    for junk in (b"\xfd\x09garbage that is not mavlink" * 3, good[:-5], bytes(bad_crc)):
        gcs.sock.sendto(junk, addr)
    gcs.send(gcs.mav.command_long_encode(77, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.HOLD, 0,
                                         0, 0, 0, 0), addr)  # for another vehicle
    assert not [m for m in gcs.receive(1.5) if m.get_type() == "COMMAND_ACK"]
    gcs.send(hold, addr)
    acks = [m for m in gcs.receive(2.0) if m.get_type() == "COMMAND_ACK"]
    gcs.close()
    assert [a.result for a in acks] == [M.MAV_RESULT_ACCEPTED]  # still answering
    code, out = s.stop()
    assert code == 0, out
    counts = s.metrics()["mavlink"][0]
    assert counts["malformed"] >= 2 and counts["foreign"] >= 1


def test_twenty_vessels_on_one_gcs_port_each_answering_for_itself(served):
    vessels = "\n".join(
        f"  - {{id: b{k}, type: rescuerunner, start: {{x: {30 * k}}}}}" for k in range(20))
    s = served(f"name: twenty\nduration: 3600\nvessels:\n{vessels}\n", 20)
    gcs = RawGcs(s.gcs_port)
    try:
        gcs.find(20)
        assert sorted(gcs.where) == list(range(1, 21))
        for target in (3, 11, 20):
            request = gcs.mav.param_request_read_encode(target, 1, b"SYSID_THISMAV", -1)
            for addr in set(gcs.where.values()):  # to every vessel: only the target answers
                gcs.send(request, addr)
            answers = [(m.get_srcSystem(), m.param_value) for m in gcs.receive(2.0)
                       if m.get_type() == "PARAM_VALUE"]
            assert answers == [(target, float(target))]
    finally:
        gcs.close()


def test_a_mode_change_lands_through_a_lossy_link_and_telemetry_shows_the_loss(served):
    s = served(BRIDGED, 2)
    gcs = s.gcs()
    armed = wait_for(gcs, "HEARTBEAT", 30, 2, lambda m: m.base_mode & 128)
    assert armed is not None  # the startup sequence got through the loss
    gcs.mav.command_long_send(2, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.MANUAL, 0, 0, 0, 0, 0)
    results = []
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and (not results or results[-1] == 5):
        ack = wait_for(gcs, "COMMAND_ACK", deadline - time.monotonic(), 2,
                       lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
        if ack is not None:
            results.append(ack.result)
    assert results[-1] == M.MAV_RESULT_ACCEPTED  # the boat confirmed, retries and all
    hb = wait_for(gcs, "HEARTBEAT", 5, 2, lambda m: m.custom_mode == Mode.MANUAL)
    assert hb is not None
    radio = wait_for(gcs, "RADIO_STATUS", 20, 2, lambda m: m.rxerrors > 0)
    assert radio is not None and radio.get_srcComponent() == 68
    code, out = s.stop()
    assert code == 0, out


def test_gcs_failsafe_holds_when_the_ground_station_goes_quiet(served):
    s = served(CRUISER, 1, speedup=2.0)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    for name, value in ((b"FS_TIMEOUT", 2.0), (b"FS_ACTION", 2.0), (b"FS_GCS_ENABLE", 1.0)):
        gcs.mav.param_set_send(1, 1, name, value, M.MAV_PARAM_TYPE_REAL32)
        assert wait_for(gcs, "PARAM_VALUE", 5, 1,
                        lambda m, n=name: m.param_id == n.decode()).param_value == value
    for _ in range(6):  # a GCS heartbeat, then silence
        gcs.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        time.sleep(0.2)
    text = wait_for(gcs, "STATUSTEXT", 10, 1, lambda m: "GCS failsafe" in m.text)
    assert text is not None
    assert wait_for(gcs, "HEARTBEAT", 5, 1, lambda m: m.custom_mode == Mode.HOLD) is not None


CLEAR_LINK = bridged("clear-link", drop_pct=0)


def test_guided_go_to_and_remote_driving_over_the_bridge(served):
    s = served(CLEAR_LINK, 2, speedup=4.0)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 20, 2, lambda m: m.base_mode & 128) is not None
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 5, 2)
    target = (here.lat + round(80 / 111320 * 1e7), here.lon)  # 80 m north
    gcs.mav.command_int_send(2, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                             -1, 1, 0, 0, target[0], target[1], 0)
    ack = wait_for(gcs, "COMMAND_ACK", 10, 2, lambda m: m.command == M.MAV_CMD_DO_REPOSITION)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert wait_for(gcs, "HEARTBEAT", 5, 2, lambda m: m.custom_mode == Mode.GUIDED)

    def near(m):
        return abs(m.lat - target[0]) * 111320 / 1e7 < 12 and abs(m.lon - target[1]) < 2000

    assert wait_for(gcs, "GLOBAL_POSITION_INT", 30, 2, near) is not None  # got there
    gcs.mav.command_long_send(2, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, Mode.STEERING, 0, 0, 0, 0, 0)
    assert wait_for(gcs, "HEARTBEAT", 10, 2, lambda m: m.custom_mode == Mode.STEERING)
    deadline = time.monotonic() + 15
    fast = None
    while fast is None and time.monotonic() < deadline:  # full throttle on the sticks
        gcs.mav.manual_control_send(2, 0, 0, 1000, 0, 0)
        fast = wait_for(gcs, "VFR_HUD", 0.2, 2, lambda m: m.groundspeed > 8.0)
    assert fast is not None  # setNav from the sticks reached the boat


def test_a_mission_upload_rides_out_a_repeated_item_and_reads_back_to_a_legacy_request(served):
    """As ArduPilot: an item sent twice, or out of its turn, is refused with INVALID_SEQUENCE
    and the upload goes on; a legacy MISSION_REQUEST is answered with a MISSION_ITEM, its
    position in degrees; DO_SET_MISSION_CURRENT jumps (fleet once dropped the upload,
    answered with MISSION_ITEM_INT, and refused the command UNSUPPORTED)."""
    s = served(CRUISER, 1)
    gcs = s.gcs()
    assert wait_for(gcs, "HEARTBEAT", 10, 1) is not None
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 5, 1)
    north = [(here.lat + round(k * 100 / 111320 * 1e7), here.lon) for k in range(3)]

    def item(seq):
        lat, lon = north[seq]
        gcs.mav.mission_item_int_send(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                      M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, lat, lon, 0,
                                      M.MAV_MISSION_TYPE_MISSION)

    def asked(seq):
        return wait_for(gcs, "MISSION_REQUEST_INT", 5, 1, lambda m: m.seq == seq) is not None

    gcs.mav.mission_count_send(1, 1, 3, M.MAV_MISSION_TYPE_MISSION)
    assert asked(0)
    item(0)
    assert asked(1)
    item(1)
    assert asked(2)
    item(1)  # again
    refused = wait_for(gcs, "MISSION_ACK", 5, 1)
    assert refused is not None and refused.type == M.MAV_MISSION_INVALID_SEQUENCE
    item(2)
    done = wait_for(gcs, "MISSION_ACK", 10, 1)
    assert done is not None and done.type == M.MAV_MISSION_ACCEPTED

    gcs.mav.mission_request_send(1, 1, 2)  # the legacy request, as old GCSs send it
    got = wait_for(gcs, "MISSION_ITEM", 5, 1)
    assert got is not None and got.seq == 2 and got.command == M.MAV_CMD_NAV_WAYPOINT
    # in float32 (what MISSION_ITEM_INT was made for): 4e-6 degrees, under half a metre
    assert got.x == pytest.approx(north[2][0] / 1e7, abs=1e-5)
    assert got.y == pytest.approx(north[2][1] / 1e7, abs=1e-5)

    # the command form of MISSION_SET_CURRENT jumps as well; past the end it fails
    for seq, result in ((2, M.MAV_RESULT_ACCEPTED), (9, M.MAV_RESULT_FAILED)):
        gcs.mav.command_long_send(1, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, seq, 0, 0, 0, 0,
                                  0, 0)
        ack = wait_for(gcs, "COMMAND_ACK", 5, 1,
                       lambda m: m.command == M.MAV_CMD_DO_SET_MISSION_CURRENT)
        assert ack is not None and ack.result == result
    assert wait_for(gcs, "MISSION_CURRENT", 5, 1, lambda m: m.seq == 2) is not None


def test_set_home_tells_the_gcs_and_a_mission_with_an_unknown_command_is_refused(served):
    """As ArduPilot: DO_SET_HOME is followed by a HOME_POSITION nobody asked for, and an
    upload with a command id MAVLink does not define is refused UNSUPPORTED (fleet once
    accepted it and skipped the item when it came to it)."""
    s = served(CRUISER, 1)
    gcs = s.gcs()
    here = wait_for(gcs, "GLOBAL_POSITION_INT", 10, 1)
    assert here is not None
    home = (here.lat + round(50 / 111320 * 1e7), here.lon)
    gcs.mav.command_int_send(1, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0,
                             0, 0, home[0], home[1], 0)
    told = wait_for(gcs, "HOME_POSITION", 5, 1)
    assert told is not None and abs(told.latitude - home[0]) <= 1 and told.longitude == home[1]
    ack = wait_for(gcs, "COMMAND_ACK", 5, 1, lambda m: m.command == M.MAV_CMD_DO_SET_HOME)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED

    gcs.mav.mission_count_send(1, 1, 2, M.MAV_MISSION_TYPE_MISSION)
    for seq, command in ((0, M.MAV_CMD_NAV_WAYPOINT), (1, 31999)):
        assert wait_for(gcs, "MISSION_REQUEST_INT", 5, 1, lambda m, k=seq: m.seq == k)
        gcs.mav.mission_item_int_send(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command,
                                      0, 1, 0, 0, 0, 0, home[0], home[1], 0,
                                      M.MAV_MISSION_TYPE_MISSION)
    refused = wait_for(gcs, "MISSION_ACK", 5, 1)
    assert refused is not None and refused.type == M.MAV_MISSION_UNSUPPORTED


def test_the_command_results_are_mavlinks_numbers():
    """links.commands numbers results without loading pymavlink: as MAV_RESULT does."""
    assert (commands.ACCEPTED, commands.DENIED, commands.UNSUPPORTED, commands.FAILED) == (
        M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_DENIED, M.MAV_RESULT_UNSUPPORTED,
        M.MAV_RESULT_FAILED)
