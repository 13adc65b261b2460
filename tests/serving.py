"""Helpers for the MAVLink tests: `fleet serve` as a real process on free loopback ports."""

from __future__ import annotations

import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

ROOT = Path(__file__).resolve().parent.parent
FLEET = str(Path(sys.executable).with_name("fleet"))
START_TIMEOUT_S = 60.0


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_tcp_base(n: int, step: int = 10) -> int:
    """A base port with base + step i free for i < n (fleet serve's TCP layout: step 10; its
    NMEA 0183 servers: step 1)."""
    for _ in range(50):
        base = random.randrange(20000, 60000 - step * n, step)
        socks = []
        try:
            for i in range(n):
                s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
                socks.append(s)
                s.bind(("127.0.0.1", base + step * i))
            return base
        except OSError:
            continue
        finally:
            for s in socks:
                s.close()
    raise RuntimeError("no free TCP port range")


class Served:
    """`fleet serve SCENARIO` on a free GCS port and TCP range; stop() with Ctrl-C."""

    def __init__(self, scenario_text: str, folder: Path, vessels: int, speedup: float = 1.0,
                 mavlink: str = "", args: tuple[str, ...] = ()):
        """mavlink: more of the scenario's mavlink section, e.g. 'signing_passphrase: x';
        args: more of fleet serve's options."""
        self.gcs_port = free_udp_port()
        self.tcp_base = free_tcp_base(vessels)
        self.out = folder / "run"
        path = folder / "scenario.yaml"
        extra = f", {mavlink}" if mavlink else ""
        path.write_text(f"{scenario_text}\nmavlink: {{tcp_base_port: {self.tcp_base}{extra}}}\n")
        self.proc = subprocess.Popen(
            [FLEET, "serve", str(path), "--out", str(self.out), "--speedup", str(speedup),
             "--gcs", f"127.0.0.1:{self.gcs_port}", *args],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.banner = []
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.banner.append(line)
            if line.startswith("serving"):
                return
        self.stop()
        raise RuntimeError("fleet serve did not start: " + "".join(self.banner))

    def gcs(self, **kw) -> mavutil.mavfile:
        """A pymavlink GCS listening where the vessels send (sysid 255)."""
        return mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.gcs_port}",
                                          source_system=255, **kw)

    def stop(self) -> tuple[int, str]:
        """Ctrl-C; the exit code and what it printed. Always leaves no process behind."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            out, _ = self.proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, _ = self.proc.communicate()
        return self.proc.returncode, "".join(self.banner) + (out or "")

    def metrics(self) -> dict:
        return json.loads((self.out / "metrics.json").read_text())


def bridged(name: str, drop_pct: float) -> str:
    """A scenario of an ego boat and a networked Rescuerunner 30 m astern of it, whose link
    loses drop_pct % of the datagrams (3 ms each way)."""
    return f"""
name: {name}
duration: 3600
vessels:
  - id: eb
    type: egoboat
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {{x: -30}}
links:
  per_link: {{rr: {{model: fixed, drop_pct: {drop_pct:g}, latency_ms: 3}}}}
"""


def until(check, timeout_s: float, every_s: float = 0.2):
    """check() polled until it gives something true (returned) or timeout_s has passed."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = check()
        if value:
            return value
        time.sleep(every_s)
    return check()


def wait_for(conn, kind: str, timeout_s: float, sysid: int | None = None, where=None):
    """The first message of a type (from sysid, satisfying where), or None."""
    deadline = time.monotonic() + timeout_s
    while (left := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type=kind, blocking=True, timeout=min(left, 0.5))
        if msg is None:
            continue
        if sysid is not None and msg.get_srcSystem() != sysid:
            continue
        if where is None or where(msg):
            return msg
    return None


class RawGcs:
    """A GCS on a bare UDP socket at the GCS port: who sent what, from which address."""

    def __init__(self, port: int, key: bytes | None = None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.mav = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        if key is not None:
            self.mav.signing.secret_key, self.mav.signing.sign_outgoing = key, True
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 1e5)
        self.parser = mavutil.mavlink.MAVLink(None)
        self.where: dict[int, tuple] = {}  # sysid -> the vessel's address

    def receive(self, timeout_s: float) -> list:
        """Messages that arrive within timeout_s (learning each sender's address)."""
        out, deadline = [], time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                data, addr = self.sock.recvfrom(4096)
            except TimeoutError:
                continue
            for m in self.parser.parse_buffer(data) or []:
                if m.get_type() != "BAD_DATA":
                    self.where.setdefault(m.get_srcSystem(), addr)
                    out.append(m)
        return out

    def find(self, n: int, timeout_s: float = 15.0) -> None:
        deadline = time.monotonic() + timeout_s
        while len(self.where) < n and time.monotonic() < deadline:
            self.receive(0.2)

    def send(self, msg, addr) -> None:
        self.sock.sendto(msg.pack(self.mav), addr)

    def close(self) -> None:
        self.sock.close()
