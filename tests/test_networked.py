"""The thesis's real architecture in the world: controller, boards, radio and network."""

import json
import socket
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, scenario

from fleet.apps.run import run_scenario
from fleet.config.scenario import load_scenario
from links.network import MAX_PAYLOAD, Node, SimNetwork, UdpNetwork
from links.radio import LinkParams, RadioLinks, link_generators

FOLLOW = """
name: networked-follow
seed: {seed}
duration: 120
vessels:
  - id: eb
    type: egoboat
    start: {{speed_mps: 4}}
    route: {{waypoints: [[200, 0], [300, 100], [300, 250]]}}
    autopilot: {{r_a_m: 15, v_max_mps: 5, v_min_mps: 3, sigma_rad: 1.5}}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {{x: -25}}
    follow: {{leader: eb, distance_m: 25, angle_deg: 180}}
    autopilot: {{r_a_m: 15, v_max_mps: 10}}
links:
  radio: {{model: fixed, drop_pct: {loss}, latency_ms: 3, outages_s: {outages}}}
"""


def events(folder):
    return [json.loads(x) for x in (folder / "events.jsonl").read_text().splitlines()]


def settled_distance(folder, after_s=40.0):
    """Median follower-leader distance once caught up (the follower starts engine off)."""
    t = pq.read_table(folder / "tracks.parquet")
    v = np.array(t.column("vessel").to_pylist())
    time, x, y = (t.column(c).to_numpy() for c in ("t", "x", "y"))
    d = np.hypot(x[v == "rr"] - x[v == "eb"], y[v == "rr"] - y[v == "eb"])
    return float(np.median(d[time[v == "rr"] > after_s]))


@pytest.mark.boundscheck
def test_networked_follower_follows_over_the_link(tmp_path):
    result = run_scenario(scenario(FOLLOW.format(seed=12, loss=0, outages=[])), tmp_path)
    assert settled_distance(tmp_path) == pytest.approx(25, rel=0.2)
    assert result.metrics["vessels"]["rr"]["waypoints_missed"] <= 2
    (link,) = result.metrics["links"]
    assert link["link"] == "rr" and link["loss_pct"] == 0.0
    assert link["packets_sent"] > 3 * 3 * 100  # polls, answers and setNav, 3 a second
    assert 6.0 < link["rtt_mean_ms"] < 8.0  # 2 x (3 ms + wired hops) + a world step at most
    ev = events(tmp_path)
    startup = next(e for e in ev if e["type"] == "mode" and e.get("mode") == "networked")
    assert startup["t"] < 3.0  # connect, start, init, steering and relays acknowledged
    # the engine was started by RRstart: nothing moves for the 4 s crank
    t = pq.read_table(tmp_path / "tracks.parquet")
    rr_rows = np.array(t.column("vessel").to_pylist()) == "rr"
    sog = t.column("sog").to_numpy()[rr_rows]
    time = t.column("t").to_numpy()[rr_rows]
    assert sog[time < 4.0].max() < 0.5 and sog[time > 20].mean() > 3.0


def test_a_follower_waiting_for_its_engine_is_not_wound_up_by_its_autopilot(tmp_path):
    """Until the 4 s crank is over the boat cannot answer its controller's autopilot: it is
    held centred and idle, and it sets off on what the reference models ask. The controller
    once integrated the heading and speed errors meanwhile: 18 degrees of handlebar held at
    rest, 70-85 % throttle the moment the engine caught, and a swing of 27 degrees off the
    leader's track."""
    result = run_scenario(scenario(FOLLOW.format(seed=21, loss=0, outages=[])), tmp_path,
                          plots=False)
    assert result.status == "completed"
    t = pq.read_table(tmp_path / "tracks.parquet")
    rr_rows = np.array(t.column("vessel").to_pylist()) == "rr"
    time, steering, throttle, psi = (t.column(c).to_numpy()[rr_rows]
                                     for c in ("t", "steering", "throttle", "psi"))
    swept = time[(np.abs(steering) > 29.0) & (time < 4.0)].max()  # RRinit finds the stop
    waiting = (time > swept + 1.0) & (time < 4.0)  # centred again, the engine still cranking
    assert waiting.sum() >= 5
    assert np.abs(steering[waiting]).max() < 1.0 and throttle[waiting].max() == 0.0
    assert throttle[(time >= 4.0) & (time < 5.0)].max() < 30.0
    assert np.degrees(np.abs(psi[time < 20.0])).max() < 25.0


def test_following_degrades_gracefully_as_loss_grows(tmp_path):
    def follow(loss, seed=12):
        out = tmp_path / f"{loss}-{seed}"
        result = run_scenario(scenario(FOLLOW.format(seed=seed, loss=loss, outages=[])), out,
                              plots=False)
        assert result.status == "completed"
        return settled_distance(out), result.metrics["links"][0]["loss_pct"]

    clean, _ = follow(0)
    lossy = [follow(20, seed) for seed in (12, 13, 14)]
    bad, loss60 = follow(60)
    assert all(loss == pytest.approx(20, abs=3) for _, loss in lossy)
    assert loss60 == pytest.approx(60, abs=4)
    # a fifth of the datagrams lost: it holds its station in every seed (before the
    # controller's filter, copies and pursuit a seed whose losses came at a bad moment fell
    # behind for good: the cliff of docs/links.md's loss study)
    assert all(d < 1.2 * clean for d, _ in lossy)
    assert bad < 1.5 * clean  # most of them lost: it lags a little, and keeps up


@pytest.mark.boundscheck
def test_failsafe_fires_when_the_link_dies_and_clears_when_it_returns(tmp_path):
    text = FOLLOW.format(seed=12, loss=0, outages=[[30.0, 36.0]])
    run_scenario(scenario(text), tmp_path, plots=False)
    fs = [e for e in events(tmp_path) if e["type"] == "failsafe"]
    assert [e["state"] for e in fs] == ["active", "cleared"]
    assert fs[0]["vessel"] == "rr"
    # 1.5 s (the default) after the last setNav, which came at most one period before 30 s
    assert 30.0 + 1.5 - 0.34 <= fs[0]["t"] <= 30.0 + 1.5 + 0.05
    assert 36.0 <= fs[1]["t"] <= 36.5  # the next setNav after the outage
    t = pq.read_table(tmp_path / "tracks.parquet")
    rr = np.array(t.column("vessel").to_pylist()) == "rr"
    time, thr = t.column("t").to_numpy()[rr], t.column("throttle").to_numpy()[rr]
    # the world-side throttle column is what reached the engine: idle during the failsafe
    assert thr[(time > 31.6) & (time < 35.9)].max() == 0.0
    lost = [e for e in events(tmp_path) if e["type"] == "packet_lost"]
    assert lost and all(30.0 <= e["t"] <= 36.0 for e in lost)


@pytest.mark.boundscheck
def test_range_test_scenario_reports_its_links(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "range_test.yaml")
    result = run_scenario(sc, tmp_path, duration=60.0)
    (link,) = result.metrics["links"]
    assert {"link", "packets_sent", "packets_received", "loss_pct", "rtt_mean_ms",
            "loss_pct_by_range"} <= set(link)
    assert link["packets_received"] <= link["packets_sent"]
    by_range = link["loss_pct_by_range"]
    assert all("-" in k for k in by_range)
    # the course keeps 65 m and more from the router: every 10 m bin from 70 m to its
    # corners is there, lossless up to 100 m (the thesis's field test: none lost below ~120 m)
    assert {"70-80", "80-90", "90-100", "100-110", "110-120", "120-130"} <= set(by_range)
    assert [by_range[k] for k in ("70-80", "80-90", "90-100")] == [0.0, 0.0, 0.0]
    assert link["datagrams_truncated"] == 0 and result.metrics["datagrams_truncated"] == 0
    table = pq.read_table(tmp_path / "links.parquet")
    assert table.num_rows == link["packets_sent"]
    assert set(table.column_names) >= {"t", "link", "distance_m", "rssi_dbm", "snr_db",
                                       "delivered", "latency_ms", "attempts"}
    assert (tmp_path / "plots" / "links.png").exists()


@pytest.mark.boundscheck
def test_sim_network_orders_deliveries_and_wired_hops_are_lossless():
    radio = RadioLinks([LinkParams(model="fixed", drop_pct=100)],
                       link_generators(np.random.SeedSequence(0), 1))
    nodes = [Node("ctl", "10.0.0.1", 1), Node("eb:eb", "10.0.0.2", 2391),
             Node("rr:rr", "10.0.0.3", 2390, wifi_link=0)]
    pose, velocity = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]]), np.zeros((2, 2))
    net = SimNetwork(nodes, radio, np.array([[1], [0]]), pose, velocity)  # 50 m apart
    net.send(0.0, "ctl", "eb:eb", b"EB_getData")
    net.send(0.0, "ctl", "eb:eb", b"EBconnect")
    net.send(0.0, "ctl", "rr:rr", b"RR_getData")  # over the dead Wi-Fi link
    net.flush(0.0)
    assert net.due(0.0) == []
    got = net.due(1.0)
    assert [d.payload for d in got] == [b"EB_getData", b"EBconnect"]  # send order kept
    assert net.counters[0].lost == 1 and net.counters[0].sent == 1


@pytest.mark.boundscheck
def test_a_datagram_too_long_for_the_queue_arrives_cut_and_counted_on_its_link():
    radio = RadioLinks([LinkParams(model="fixed", drop_pct=0, latency_ms=1)],
                       link_generators(np.random.SeedSequence(0), 1))
    nodes = [Node("ctl", "10.0.0.1", 1), Node("rr:rr", "10.0.0.3", 2390, wifi_link=0)]
    pose, velocity = np.array([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0]]), np.zeros((2, 2))
    net = SimNetwork(nodes, radio, np.array([[1], [0]]), pose, velocity)
    long = b"RR_getData" + b"x" * (MAX_PAYLOAD + 10)
    net.send(0.0, "ctl", "rr:rr", long)
    net.send(0.0, "ctl", "rr:rr", b"RR_getData")
    got = net.due(1.0)
    assert [d.payload for d in got] == [long[:MAX_PAYLOAD], b"RR_getData"]
    assert net.counters[0].truncated == 1 and net.truncated == 1


def test_a_networked_batch_run_loads_no_mavlink():
    """fleet run of a networked scenario needs neither pymavlink nor MAVSDK."""
    code = ("import sys; from fleet.apps.run import run_scenario; "
            "from fleet.config.scenario import load_scenario; "
            "r = run_scenario(load_scenario('scenarios/loss_study.yaml'), None, duration=2.0); "
            "assert r.status == 'completed', r.error; "
            "print(sorted(m for m in sys.modules if 'mav' in m))")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"


def free_ports(n):
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def test_udp_network_carries_the_protocol_over_real_sockets():
    from vessels.onboard import RescuerunnerBoard

    p_ctl, p_rr = free_ports(2)
    net = UdpNetwork([Node("ctl", "127.0.0.1", p_ctl), Node("rr", "127.0.0.1", p_rr)])
    board = RescuerunnerBoard(np.random.default_rng(0))
    try:
        net.send(0.0, "ctl", "rr", b"RRconnect")
        got = []
        for _ in range(50):  # bounded: at most 50 x 20 ms
            for d in net.due(0.0, timeout_s=0.02):
                if d.dst == "rr":
                    net.send(0.0, "rr", d.src, board.handle(0.0, d.payload))
                else:
                    got.append(d)
            if got:
                break
        assert [(d.src, d.payload) for d in got] == [("rr", b"RRconnected")]
    finally:
        net.close()


def test_two_point_sweep_on_a_local_cluster(tmp_path):
    from fleet.apps.sweep import parse_set, run_sweep

    path = tmp_path / "s.yaml"
    path.write_text(FOLLOW.format(seed=3, loss=0, outages=[]).replace("duration: 120",
                                                                     "duration: 20"))
    rows = run_sweep(path, [parse_set("links.radio.drop_pct=0,50"),
                            parse_set("vessels.rr.autopilot.r_a_m=10,12")], 1,
                     tmp_path / "out", progress=False)
    table = pq.read_table(tmp_path / "out" / "results.parquet").to_pylist()
    assert len(table) == len(rows) == 4
    ok = [r for r in table if r["status"] == "completed"]
    assert len(ok) == 4
    assert [(r["set.links.radio.drop_pct"], r["set.vessels.rr.autopilot.r_a_m"]) for r in ok] \
        == [(0, 10), (0, 12), (50, 10), (50, 12)]  # in grid order
    assert all(r["seed"] == 3 and "vessels.rr.mean_follow_distance_m" in r for r in ok)
    loss = {r["set.links.radio.drop_pct"]: r["links.rr.loss_pct"] for r in ok}
    assert loss[0] == 0.0 and loss[50] > 30.0


MODES = """
name: modes
duration: 40
vessels:
  - {{id: eb, type: egoboat, start: {{engine_running: false}}}}
  - id: rr
    type: rescuerunner
    control_loop: networked
    start: {{x: 20}}
    controller: {controller}
"""


def test_semi_manual_holds_the_heading_and_speed_the_user_set(tmp_path):
    run_scenario(scenario(MODES.format(controller="{mode: semi_manual, heading_deg: 90, "
                                       "speed_mps: 4}")), tmp_path, plots=False)
    t = pq.read_table(tmp_path / "tracks.parquet")
    rr = np.array(t.column("vessel").to_pylist()) == "rr"
    time = t.column("t").to_numpy()[rr]
    late = time > 25
    psi = np.degrees(t.column("psi").to_numpy()[rr][late]) % 360
    assert np.median(psi) == pytest.approx(90, abs=5)
    assert np.median(t.column("sog").to_numpy()[rr][late]) == pytest.approx(4.0, abs=0.6)


def test_manual_mode_leaves_the_boat_to_its_rider(tmp_path):
    run_scenario(scenario(MODES.format(controller="{mode: manual}")), tmp_path, plots=False)
    ev = events(tmp_path)
    assert any(e["type"] == "mode" and e.get("mode") == "manual" for e in ev)
    t = pq.read_table(tmp_path / "tracks.parquet")
    rr = np.array(t.column("vessel").to_pylist()) == "rr"
    assert t.column("sog").to_numpy()[rr].max() < 0.1  # engine never started by the GUI
    assert t.column("throttle").to_numpy()[rr].max() == 0.0


def test_link_records_stream_to_parquet_in_row_groups(tmp_path, monkeypatch):
    """A long networked run writes its link log as it goes, keeping nothing in memory."""
    from fleet.outputs.record import LinkRecorder

    monkeypatch.setattr(LinkRecorder, "CHUNK", 4)
    rec = LinkRecorder(tmp_path / "links.parquet", ["rr"])
    for k in range(10):
        # t, link, distance_m, rssi_dbm, snr_db, delivered, latency_s, attempts (LOG_*)
        rec.extend(np.array([[k * 0.1, 0, 100.0 + k, -90.0, 4.0, k % 3 != 0, 0.003, 1]]))
        assert rec.rows < 4
    rec.close()
    f = pq.ParquetFile(tmp_path / "links.parquet")
    assert f.metadata.num_row_groups == 3 and f.metadata.num_rows == 10
    table = f.read()
    assert table.column("distance_m").to_pylist() == [100.0 + k for k in range(10)]
    assert table.column("delivered").to_pylist() == [k % 3 != 0 for k in range(10)]
    assert table.column("latency_ms").to_pylist()[0] == pytest.approx(3.0)


@pytest.mark.boundscheck
def test_a_fleet_wide_outage_fires_every_failsafe_at_once(tmp_path):
    """1100 networked boats lose their links in the same instant: 1100 failsafes in one
    exchange (more than any fixed buffer this loop once had), all cleared when it ends."""
    text = """
name: fleet-outage
seed: 2
duration: 14
outputs: {track_interval_s: 1.0, plots: false}
links:
  radio: {model: fixed, drop_pct: 0, latency_ms: 3, outages_s: [[8.0, 11.0]]}
groups:
  - count: 1100
    id_prefix: p
    spacing_m: 300
    columns: 50
    vessels:
      - {id: eb, type: egoboat, start: {speed_mps: 4}, route: {waypoints: [[400, 0]]}}
      - id: rr
        type: rescuerunner
        control_loop: networked
        start: {x: -25}
        follow: {leader: eb, distance_m: 25, angle_deg: 180}
        autopilot: {r_a_m: 15, v_max_mps: 10}
"""
    result = run_scenario(scenario(text), tmp_path, plots=False)
    assert result.status == "completed", result.error
    fs = [e for e in events(tmp_path) if e["type"] == "failsafe"]
    active = [e for e in fs if e["state"] == "active"]
    cleared = [e for e in fs if e["state"] == "cleared"]
    assert len(active) == len(cleared) == 1100
    assert len({e["t"] for e in active}) == 1  # one step
