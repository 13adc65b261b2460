"""The vessels on NMEA 2000 and NMEA 0183: every frame and sentence read by independent
decoders (the `nmea2000` package, canboat's database compiled in; pynmeagps), the address
claim and ISO requests against another node on a real python-can bus, bad input counted."""

from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import time
from pathlib import Path

import can
import numpy as np
import pyarrow.parquet as pq
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from nmea2000 import NMEA2000Decoder
from pynmeagps import NMEAReader

from fleet.apps.run import Run
from fleet.config.scenario import parse_scenario
from fleet.loop import Callback
from links import nmea2000 as n2k

ROOT = Path(__file__).resolve().parent.parent
CONVOY = (ROOT / "scenarios" / "convoy.yaml").read_text()


def convoy(extra: str, duration: float = 30.0) -> str:
    return CONVOY.replace("duration: 240", f"duration: {duration:g}") + "\n" + extra


def decoded(path: Path) -> list:
    """Every message of a can.log, decoded (fast packets reassembled): (t, source, fields)."""
    d = NMEA2000Decoder()
    out = []
    for frame in can.LogReader(str(path)):
        m = d.decode(frame)
        if m is not None:
            out.append((frame.timestamp, m.source, m.PGN, {f.id: f.value for f in m.fields}))
    return out


def test_every_frame_a_run_logs_decodes_and_says_what_the_instruments_measure(tmp_path):
    out = tmp_path / "run"
    scenario = tmp_path / "convoy.yaml"
    scenario.write_text(convoy(""))
    subprocess.run([sys.executable, "-m", "fleet", "run", str(scenario), "--out", str(out),
                    "--quiet", "--can-log"], cwd=ROOT, check=True, timeout=600)
    frames = list(can.LogReader(str(out / "can.log")))
    messages = decoded(out / "can.log")
    # can-utils reads it too (make test installs them): every frame, sent, its id and data
    asc = subprocess.run(["log2asc", "-I", str(out / "can.log"), "fleet"], check=True,
                         capture_output=True, text=True, timeout=60).stdout.splitlines()
    tx = [line.split() for line in asc if " Tx " in line]
    assert len(tx) == len(frames)
    assert [int(x[2].rstrip("x"), 16) for x in tx[:500]] == [f.arbitration_id
                                                              for f in frames[:500]]
    assert [bytes.fromhex("".join(x[6:])) for x in tx[:500]] == [bytes(f.data)
                                                                  for f in frames[:500]]
    assert len(frames) > 5000
    single = [f for f in frames if n2k.parse_can_id(f.arbitration_id)[1]
              not in n2k.FAST_PACKET_PGNS]
    assert len(messages) == len(single) + 4 * 30  # every frame; one 129029 a second each
    metrics = json.loads((out / "metrics.json").read_text())["nmea2000"]
    assert metrics["frames_sent"] == len(frames) and metrics["frames_dropped"] == 0
    address = metrics["addresses"]
    epoch = frames[0].timestamp
    track = pq.read_table(out / "tracks.parquet").to_pydict()
    lat0, lon0 = 57.6742, 11.8385
    by_pgn: dict[int, list] = {}
    for t, src, pgn, fields in messages:
        by_pgn.setdefault(pgn, []).append((t - epoch, src, fields))
    assert {n2k.PGN_POSITION_RAPID, n2k.PGN_COG_SOG_RAPID, n2k.PGN_GNSS_POSITION,
            n2k.PGN_HEADING, n2k.PGN_RATE_OF_TURN, n2k.PGN_ENGINE_RAPID, n2k.PGN_RUDDER,
            n2k.PGN_SYSTEM_TIME, n2k.PGN_ADDRESS_CLAIM} <= set(by_pgn)
    for vessel in ("eb", "rr1", "rr2", "rr3"):
        rows = [k for k, v in enumerate(track["vessel"]) if v == vessel]
        t_track = np.array([track["t"][k] for k in rows])
        x = np.array([track["x"][k] for k in rows])
        y = np.array([track["y"][k] for k in rows])
        psi = np.array([track["psi"][k] for k in rows])
        mine = [(t, f) for t, src, f in by_pgn[n2k.PGN_POSITION_RAPID] if src == address[vessel]]
        assert len(mine) > 250
        errors = []
        for t, f in mine:
            if f["latitude"] is None:
                continue
            north = (f["latitude"] - lat0) * 111_320.0
            east = (f["longitude"] - lon0) * 111_320.0 * math.cos(math.radians(lat0))
            j = int(np.argmin(abs(t_track - t)))
            errors.append(math.hypot(north - x[j], east - y[j]))
        assert len(errors) > 250 and np.median(errors) < 8.0, vessel  # a GPS fix, not truth
        assert max(errors) > 0.05  # measured: never the exact truth
        headings = [(t, f["heading"]) for t, src, f in by_pgn[n2k.PGN_HEADING]
                    if src == address[vessel]]
        assert len(headings) > 250 and all(h is not None for _, h in headings)
        err = [abs((h - psi[int(np.argmin(abs(t_track - t)))] + math.pi) % (2 * math.pi)
                   - math.pi) for t, h in headings]
        assert np.median(err) < math.radians(4.0), vessel  # the AHRS's 1 deg, the samples'
        assert max(err) > 1e-3  # age: measured, not the truth
    rpm = [f["speed"] for _, _, f in by_pgn[n2k.PGN_ENGINE_RAPID]]
    assert min(rpm) > 1000 and max(rpm) < 7800


def test_the_same_seed_logs_the_same_bus(tmp_path):
    scenario = tmp_path / "convoy.yaml"
    scenario.write_text(convoy("nmea2000: {log: true}", duration=10))
    for k in "ab":
        subprocess.run([sys.executable, "-m", "fleet", "run", str(scenario), "--out",
                        str(tmp_path / k), "--quiet"], cwd=ROOT, check=True, timeout=600)
    assert (tmp_path / "a" / "can.log").read_bytes() == (tmp_path / "b" / "can.log").read_bytes()


class OtherNode:
    """Another device on the same virtual bus: the test's own python-can connection."""

    def __init__(self, channel: str):
        self.bus = can.Bus(interface="virtual", channel=channel, preserve_timestamps=True)
        self.decoder = NMEA2000Decoder()
        self.heard: list = []

    def send(self, pgn: int, source: int, data: bytes, destination: int = n2k.GLOBAL) -> None:
        self.bus.send(can.Message(arbitration_id=n2k.can_id(pgn, source, destination),
                                  data=data, is_extended_id=True))

    def listen(self) -> None:
        while (m := self.bus.recv(0.0)) is not None:
            if m.is_extended_id:
                d = self.decoder.decode(m)
                if d is not None:
                    self.heard.append((m.timestamp, d.source, d.PGN,
                                       {f.id: f.value for f in d.fields}))


@pytest.mark.boundscheck
def test_a_clash_an_iso_request_and_bad_frames_on_a_shared_bus(tmp_path):
    channel = f"test-{time.monotonic_ns()}"
    sc = parse_scenario(convoy(f"nmea2000: {{channel: {channel}}}", duration=6))
    other = OtherNode(channel)
    low_name = n2k.Name(unique_number=1, manufacturer_code=1).data()  # lower: it wins
    script = {1.0: lambda: other.send(n2k.PGN_ADDRESS_CLAIM, 11, low_name),  # rr1's address
              2.0: lambda: other.send(n2k.PGN_ISO_REQUEST, 30, n2k.iso_request(
                  n2k.PGN_PRODUCT_INFO), destination=10),
              2.5: lambda: other.send(n2k.PGN_ISO_REQUEST, 30, n2k.iso_request(130_306),
                                      destination=10),
              3.0: lambda: [other.bus.send(can.Message(arbitration_id=0x123, data=b"\x01",
                                                       is_extended_id=False)),
                            other.send(n2k.PGN_ISO_REQUEST, 30, b"\x00\xee")]}
    done = set()

    def between(t):
        for at, action in script.items():
            if t >= at and at not in done:
                done.add(at)
                action()
        other.listen()

    run = Run(sc, tmp_path)
    run.loop.add_after("marine", Callback(between))
    result = run.execute(sc.duration)
    other.listen()
    other.bus.shutdown()
    m = result.metrics["nmea2000"]
    assert m["addresses"]["rr1"] not in (11, 10, 12, 13)  # moved to a free address
    assert m["address_changes"] == 1 and m["frames_dropped"] == 2
    moved = m["addresses"]["rr1"]
    claims = [(t, src) for t, src, pgn, _ in other.heard if pgn == n2k.PGN_ADDRESS_CLAIM]
    assert any(src == moved for _, src in claims)
    after = {src for t, src, pgn, _ in other.heard if pgn == n2k.PGN_POSITION_RAPID
             and t > claims[-1][0] + 0.2}
    assert moved in after and 11 not in after  # nothing more from the address it lost
    info = [f for _, src, pgn, f in other.heard if pgn == n2k.PGN_PRODUCT_INFO and src == 10]
    assert info and info[0]["modelId"] == "egoboat" and info[0]["modelSerialCode"] == "eb"
    naks = [f for _, src, pgn, f in other.heard if pgn == n2k.PGN_ISO_ACK and src == 10]
    assert naks and naks[0]["control"] == "NAK" and naks[0]["pgn"] == 130_306
    events = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    kinds = {e["type"] for e in events}
    assert {"nmea2000_address", "nmea2000_frame_dropped"} <= kinds


@pytest.mark.parametrize("junk", [b"garbage\r\n", b"$GPRMC,1*00\r\n", b"\xff\xfe\r\n",
                                  b"$" + b"A" * 300 + b"\r\n"])
def test_nmea0183_rejects_what_is_not_a_sentence(junk):
    from links.nmea0183 import NmeaError, parse

    with pytest.raises((NmeaError, UnicodeDecodeError)):
        parse(junk.decode("ascii"))


def nmea0183_scenario(port: int, steer: bool) -> str:
    return convoy(f"nmea0183: {{address: '127.0.0.1:{port}', steer: {str(steer).lower()}}}",
                  duration=600)


def test_nmea0183_sentences_parse_and_an_rmb_steers_the_vessel(served):
    from serving import free_tcp_base, until, wait_for

    port = free_tcp_base(4, step=1)
    s = served(nmea0183_scenario(port, steer=True), 4, speedup=4.0)
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.bind(("127.0.0.1", port + 1))  # rr1's datagrams
    udp.settimeout(10)
    with socket.create_connection(("127.0.0.1", port + 1), timeout=10) as c:
        stream = c.makefile("rb")
        kinds, rmc = set(), []
        deadline = time.monotonic() + 30
        while len(kinds) < 6 and time.monotonic() < deadline:
            raw = stream.readline()
            msg = NMEAReader.parse(raw, validate=1)  # raises on a bad checksum
            kinds.add(msg.msgID)
            if msg.msgID == "RMC" and msg.status == "A":
                rmc.append(msg)
        assert kinds == {"RMC", "GGA", "VTG", "HDT", "ROT", "RSA"}
        assert rmc and abs(rmc[-1].lat - 57.6742) < 0.01 and abs(rmc[-1].lon - 11.8385) < 0.02
        data, _ = udp.recvfrom(4096)
        assert data.startswith(b"$GPRMC") and NMEAReader.parse(data.split(b"\r\n")[0])
        for junk in (b"garbage\r\n", b"$GPRMB,A*00\r\n", b"\xff\xfe\r\n"):
            c.sendall(junk)
        # OpenCPN's RMB for a leg to a point 300 m east of the start
        lat, lon = 57.6742, 11.8385 + 300 / (111_320 * math.cos(math.radians(57.6742)))
        body = (f"GPRMB,A,0.00,L,start,dest,{int(lat)}{(lat % 1) * 60:08.5f},N,"
                f"{int(lon):03d}{(lon % 1) * 60:08.5f},E,0.16,90.0,5.0,V,A")
        check = 0
        for ch in body.encode():
            check ^= ch
        c.sendall(f"${body}*{check:02X}\r\n".encode())
        gcs = s.gcs()
        guided = wait_for(gcs, "HEARTBEAT", 20, sysid=2, where=lambda m: m.custom_mode == 15)
        assert guided is not None, "rr1 did not go GUIDED on the RMB"
        gcs.close()
    udp.close()
    code, printed = s.stop()
    assert code == 0, printed
    m = s.metrics()["nmea0183"]
    assert m["rmb_steered"] >= 1 and m["lines_dropped"] == 3
    assert until(lambda: (s.out / "events.jsonl").exists(), 5)
    kinds = {json.loads(x)["type"] for x in (s.out / "events.jsonl").read_text().splitlines()}
    assert {"nmea0183_steer", "nmea0183_sentence_dropped"} <= kinds


# -- the codecs, for any input ------------------------------------------------------------------
floats = st.floats(allow_nan=True, allow_infinity=True, width=64)


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=120))
def test_any_line_parses_or_is_refused_as_nmea(line):
    from links.nmea0183 import NmeaError, parse, steer_target

    try:
        _, kind, fields = parse(line)
        if kind == "RMB":
            steer_target(fields)
    except NmeaError:
        pass


@settings(max_examples=300, deadline=None)
@given(st.floats(-89.99, 89.99), st.floats(-179.99, 179.99), st.floats(0, 60), st.floats(0, 360),
       floats, floats)
def test_every_sentence_built_has_a_valid_checksum_and_reads_back(lat, lon, sog, cog, hdg, rot):
    from links import nmea0183 as n0183

    lines = [n0183.rmc(3600.0, "010615", lat, lon, sog, cog), n0183.gga(3600.0, lat, lon, 9, 1.1),
             n0183.vtg(sog, cog), n0183.hdt(hdg), n0183.rot(rot), n0183.rsa(rot)]
    for line in lines:
        assert len(line) + 2 <= n0183.MAX_SENTENCE
        n0183.parse(line)
        msg = NMEAReader.parse(line.encode() + b"\r\n", validate=1)
        if msg.msgID == "RMC":
            assert abs(msg.lat - lat) < 1e-6 and abs(msg.lon - lon) < 1e-6


@settings(max_examples=300, deadline=None)
@given(floats, floats, floats, floats, st.integers(0, 255))
def test_every_pgn_encodes_any_value_and_decodes(a, b, c, d, sid):
    dec = NMEA2000Decoder()
    payloads = {n2k.PGN_POSITION_RAPID: n2k.frame(n2k.position_rapid, a, b),
                n2k.PGN_COG_SOG_RAPID: n2k.frame(n2k.cog_sog_rapid, sid, a, b),
                n2k.PGN_HEADING: n2k.frame(n2k.vessel_heading, sid, a),
                n2k.PGN_RATE_OF_TURN: n2k.frame(n2k.rate_of_turn, sid, a),
                n2k.PGN_ATTITUDE: n2k.frame(n2k.attitude, sid, a, b, c),
                n2k.PGN_ENGINE_RAPID: n2k.frame(n2k.engine_rapid, 0, d),
                n2k.PGN_RUDDER: n2k.frame(n2k.rudder, 0, c),
                n2k.PGN_SYSTEM_TIME: n2k.frame(n2k.system_time, sid, 16587, abs(d) % 86400
                                               if math.isfinite(d) else 0.0)}
    for pgn, data in payloads.items():
        assert len(data) == 8
        m = dec.decode(can.Message(arbitration_id=n2k.can_id(pgn, 3), data=data,
                                   is_extended_id=True))
        assert m is not None and m.PGN == pgn
    if all(math.isfinite(x) for x in (a, b)) and abs(a) <= 90 and abs(b) <= 180:
        got = {f.id: f.value for f in dec.decode(can.Message(
            arbitration_id=n2k.can_id(n2k.PGN_POSITION_RAPID, 3),
            data=payloads[n2k.PGN_POSITION_RAPID], is_extended_id=True)).fields}
        assert abs(got["latitude"] - a) <= 0.6e-7 and abs(got["longitude"] - b) <= 0.6e-7


def test_a_process_on_the_udp_multicast_bus_hears_the_fleet(tmp_path):
    """python-can's udp_multicast: another process on this machine (here the test) is a node
    on the same bus, and hears every vessel's frames."""
    group = f"239.74.163.{100 + time.monotonic_ns() % 100}"
    scenario = tmp_path / "convoy.yaml"
    scenario.write_text(convoy("", duration=8))
    with can.Bus(interface="udp_multicast", channel=group) as bus:
        proc = subprocess.Popen([sys.executable, "-m", "fleet", "run", str(scenario),
                                 "--out", str(tmp_path / "run"), "--quiet", "--can-interface",
                                 "udp_multicast", "--can-channel", group], cwd=ROOT)
        try:
            d, sources = NMEA2000Decoder(), set()
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline and (proc.poll() is None or len(sources) < 4):
                m = bus.recv(0.5)
                if m is None:
                    if proc.poll() is not None:
                        break
                    continue
                decoded_message = d.decode(m)
                if decoded_message is not None and decoded_message.PGN == n2k.PGN_POSITION_RAPID:
                    sources.add(decoded_message.source)
            assert proc.wait(timeout=120) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert sources == {10, 11, 12, 13}


@pytest.mark.parametrize(("argv", "says"), [
    (["serve", "--nmea0183", "8.8.8.8:10110"], "not on loopback"),
    (["serve", "--nmea0183-vessel", "nobody"], "no vessel with id 'nobody'"),
    (["run", "--can-interface", "socketcan", "--can-channel", "nocan7"],
     "cannot open the socketcan bus 'nocan7'"),
    (["serve", "--nmea0183", "127.0.0.1:PORT_IN_USE", "--no-tcp"], "is in use"),
])
def test_a_marine_option_that_cannot_be_is_a_clear_error_and_no_folder(tmp_path, argv, says):
    taken = socket.socket()
    taken.bind(("127.0.0.1", 0))
    taken.listen()
    argv = [a.replace("PORT_IN_USE", str(taken.getsockname()[1])) for a in argv]
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "fleet", argv[0],
                           str(ROOT / "scenarios" / "convoy.yaml"), *argv[1:], "--duration", "1",
                           "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    taken.close()
    assert done.returncode == 2, done.stderr
    assert says in done.stderr and "Traceback" not in done.stderr
    assert not out.exists()


def test_a_scenario_s_marine_sections_are_checked(tmp_path):
    from fleet.config.scenario import ScenarioError

    with pytest.raises(ScenarioError) as err:
        parse_scenario(convoy("nmea2000: {interface: can9, first_address: 300}\n"
                              "nmea0183: {address: '127.0.0.1:65530', steer: maybe}"))
    text = str(err.value)
    assert "nmea2000.interface" in text and "nmea2000.first_address" in text
    assert "nmea0183.steer" in text
