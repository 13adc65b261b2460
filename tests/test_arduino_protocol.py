"""The Arduino text protocol codec against the shared vectors; hostile input never crashes."""

import json

from conftest import ROOT
from hypothesis import given
from hypothesis import strategies as st

from links.arduino import (
    MAX_DATAGRAM,
    BoatData,
    Command,
    Op,
    Rejected,
    format_data,
    parse,
    parse_data,
    set_nav,
)

VECTORS = json.loads((ROOT / "tests" / "vectors" / "arduino_protocol.json").read_text())


def datagram(case) -> bytes:
    return bytes.fromhex(case["datagram_hex"]) if "datagram_hex" in case \
        else case["datagram"].encode("ascii")


def test_every_parse_vector():
    assert len(VECTORS["parse"]) > 30
    for case in VECTORS["parse"]:
        got = parse(datagram(case))
        want = case["expect"]
        if "rejected" in want:
            assert got == Rejected(want["rejected"]), case
        else:
            assert isinstance(got, Command) and got.op == Op(want["op"]), case
            assert got.steering_deg == want.get("steering_deg", 0), case
            assert got.throttle_pct == want.get("throttle_pct", 0), case


def test_set_nav_encoding_vectors_and_round_trip():
    for case in VECTORS["set_nav"]:
        out = set_nav(case["steering_deg"], case["throttle_pct"])
        assert out == case["datagram"].encode(), case
        back = parse(out)
        assert isinstance(back, Command) and back.op is Op.SET_NAV


def test_data_vectors_format_and_parse_back():
    for case in VECTORS["data"]:
        d = BoatData(case["lon_e7"], case["lat_e7"], case["speed_cms"], case["heading_deg"],
                     case.get("heading_imu_deg"), case.get("status"))
        assert format_data(d) == case["reply"].encode(), case
        assert parse_data(case["reply"].encode()) == d, case
    for case in VECTORS["data_rejected"]:
        assert parse_data(case["reply"].encode()) == Rejected(case["expect"]), case


@given(st.binary(max_size=64))
def test_any_bytes_parse_to_a_command_or_a_reason(raw):
    got = parse(raw)
    assert isinstance(got, Command | Rejected)
    if len(raw) > MAX_DATAGRAM:
        assert got == Rejected("oversized")


@given(st.integers(-60, 60), st.integers(-20, 150))
def test_set_nav_always_produces_a_valid_datagram(steering, throttle):
    got = parse(set_nav(steering, throttle))
    assert isinstance(got, Command)
    assert got.steering_deg == max(-30, min(30, steering))
    assert got.throttle_pct == max(0, min(100, throttle))


@given(st.binary(max_size=80))
def test_any_reply_parses_to_data_or_a_reason(raw):
    assert isinstance(parse_data(raw), BoatData | Rejected)
