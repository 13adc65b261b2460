"""A real Signal K server (npm signalk-server, installed by `make test`) reads the served fleet:
NMEA 0183 from a vessel's TCP server, NMEA 2000 through the bus's gateway (Yacht Devices RAW
over UDP, its ydwg02-udp-canboatjs provider, canboatjs decoding). What its REST API says of
each source matches what fleet put on the wire, to the encoding's resolution, and the
simulated vessel."""

from __future__ import annotations

import json
import math
import os
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import can
import numpy as np
import pyarrow.parquet as pq
import pytest
from nmea2000 import NMEA2000Decoder
from serving import free_udp_port, until

from links import nmea2000 as n2k

ROOT = Path(__file__).resolve().parent.parent
SIGNALK = ROOT / "build" / "signalk" / "node_modules" / "signalk-server" / "bin" / "signalk-server"
CONVOY = (ROOT / "scenarios" / "convoy.yaml").read_text()


def free_tcp_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class SignalK:
    """signalk-server on a socket of ours on 127.0.0.1 (handed over as systemd's LISTEN_FDS,
    so it listens nowhere else), its settings written here."""

    def __init__(self, folder: Path, n0183_port: int, gateway_port: int):
        folder.mkdir()
        providers = [
            {"id": "fleet0183", "enabled": True, "pipeElements": [{
                "type": "providers/simple", "options": {
                    "logging": False, "type": "NMEA0183",
                    "subOptions": {"type": "tcp", "host": "127.0.0.1", "port": n0183_port}}}]},
            {"id": "fleetn2k", "enabled": True, "pipeElements": [{
                "type": "providers/simple", "options": {
                    "logging": False, "type": "NMEA2000",
                    "subOptions": {"type": "ydwg02-udp-canboatjs", "port": gateway_port}}}]}]
        off = dict.fromkeys(("nmea-tcp", "tcp", "mdns", "appstore", "plugins", "webapps",
                             "wasm"), False)
        (folder / "settings.json").write_text(json.dumps(
            {"interfaces": off, "ssl": False, "pipedProviders": providers}))
        (folder / "defaults.json").write_text("{}")
        (folder / "package.json").write_text(json.dumps(
            {"name": "fleet-test-signalk", "version": "0.0.1", "license": "Apache-2.0"}))
        self.listener = socket.socket()
        self.listener.bind(("127.0.0.1", 0))
        self.listener.listen(16)
        self.url = f"http://127.0.0.1:{self.listener.getsockname()[1]}/signalk/v1/api"
        fd = self.listener.fileno()
        self.log = (folder / "signalk.log").open("w")
        self.proc = subprocess.Popen(
            ["node", str(SIGNALK), "-c", str(folder)], stdout=self.log, stderr=subprocess.STDOUT,
            env={**os.environ, "LISTEN_FDS": "1"}, pass_fds=tuple({fd, 3}),
            preexec_fn=lambda: os.dup2(fd, 3))  # kept: the child closes the others after it

    def get(self, path: str):
        try:
            with urllib.request.urlopen(f"{self.url}/{path}", timeout=5) as r:
                return json.loads(r.read())
        except (OSError, ValueError):
            return None

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.listener.close()
        self.log.close()


@pytest.fixture
def signalk(tmp_path):
    if not SIGNALK.exists():
        pytest.fail("signalk-server is not installed: `make signalk` (make test does it)")
    servers = []

    def start(n0183_port, gateway_port):
        s = SignalK(tmp_path / "signalk", n0183_port, gateway_port)
        servers.append(s)
        return s

    yield start
    for s in servers:
        s.stop()


def test_signal_k_reads_every_vessel_as_fleet_put_it_on_the_wire(served, signalk, tmp_path):
    n0183_port, gateway = free_tcp_port(), free_udp_port()
    text = CONVOY.replace("duration: 240", "duration: 600") + (
        f"\nnmea0183: {{address: '127.0.0.1:{n0183_port}', vessel: rr1}}"
        f"\nnmea2000: {{gateway: '127.0.0.1:{gateway}', log: true}}")
    fleet = served(text, 4, speedup=1.0)
    sk = signalk(n0183_port, gateway)

    def sources():
        pos = (sk.get("vessels/self/navigation/position") or {}).get("values", {})
        return pos if len(pos) >= 5 else None  # four bus nodes and rr1's GNSS

    positions = until(sources, 90, every_s=1.0)
    assert positions, f"Signal K saw {sk.get('vessels/self/navigation')}"
    time.sleep(3.0)
    nav = sk.get("vessels/self/navigation")
    code, printed = fleet.stop()
    assert code == 0, printed
    addresses = fleet.metrics()["nmea2000"]["addresses"]
    # what fleet sent, decoded by an independent decoder: per source, every value it took
    sent: dict[tuple[int, int], list[dict]] = {}
    d = NMEA2000Decoder()
    for frame in can.LogReader(str(fleet.out / "can.log")):
        m = d.decode(frame)
        if m is not None:
            sent.setdefault((m.source, m.PGN), []).append({f.id: f.value for f in m.fields})
    track = pq.read_table(fleet.out / "tracks.parquet").to_pydict()
    for vessel, address in addresses.items():
        key = f"fleetn2k.{address}"
        p = nav["position"]["values"][key]["value"]
        wire = [(f["latitude"], f["longitude"]) for f in sent[(address, n2k.PGN_POSITION_RAPID)]
                if f["latitude"] is not None]
        assert min(abs(p["latitude"] - a) + abs(p["longitude"] - b) for a, b in wire) < 2e-7
        sog = nav["speedOverGround"]["values"][key]["value"]
        wire_sog = [f["sog"] for f in sent[(address, n2k.PGN_COG_SOG_RAPID)]]
        assert min(abs(sog - s) for s in wire_sog if s is not None) < 0.006
        rows = [k for k, v in enumerate(track["vessel"]) if v == vessel]
        x, y = track["x"][rows[-1]], track["y"][rows[-1]]
        north = (p["latitude"] - 57.6742) * 111_320.0
        east = (p["longitude"] - 11.8385) * 111_320.0 * math.cos(math.radians(57.6742))
        assert math.hypot(north - x, east - y) < 30.0  # the vessel, a few seconds before the end
        h = nav["headingTrue"]["values"][key]["value"]
        wire_h = [f["heading"] for f in sent[(address, n2k.PGN_HEADING)]]
        assert min(abs(h - w) for w in wire_h) < 2e-4
        psi = np.array([track["psi"][k] for k in rows[-40:]])
        assert min(abs((h - a + math.pi) % (2 * math.pi) - math.pi) for a in psi) < 0.2
    # rr1's NMEA 0183 stream: its own source, the same vessel
    nmea = [k for k in nav["position"]["values"] if k.startswith("fleet0183")]
    assert nmea, nav["position"]["values"].keys()
    p0183 = nav["position"]["values"][nmea[0]]["value"]
    p2000 = nav["position"]["values"][f"fleetn2k.{addresses['rr1']}"]["value"]
    assert abs(p0183["latitude"] - p2000["latitude"]) < 1e-4  # ~10 m: two instruments, 1 s
