"""Background ship traffic from SUMO (issue 14): real libsumo on the committed Gothenburg net,
the ships mirrored into the stepped world as kinematic hulls. References: a second SUMO of
the same route file in a process of its own (positions through SUMO's own convertGeo), pyais
decoding the run's ais.nmea, the tracks of a first run to place a boat on a ship's way."""

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, completed, digest
from pyais import decode

from fleet.apps.run import Run, run_scenario
from fleet.config.scenario import load_scenario
from fleet.config.traffic import TRAFFIC_MMSI_FIRST
from fleet.sim.geo import Origin
from fleet.traffic.ships import TrafficError

NET = ROOT / "scenarios" / "nets" / "gothenburg.net.xml"
ORIGIN = Origin(57.6742, 11.8385)

# Feeders up the fairway past Skandia after a 15 min warm-up; our one boat idles far off.
FEEDERS = f"""
name: feeders
seed: 1
duration: 120
vessels:
  - {{id: rr, type: rescuerunner, start: {{x: -3000, y: 3000, engine_running: false}}}}
traffic:
  net: {NET}
  warmup_s: 900
  flows:
    - {{class: cargo, from: in_rivo_dana, to: in_skandia_turn_alvsborg, per_hour: 40}}
"""

# One leisure boat out of Långedrag at t = 0 (a route file of our own, no flows).
ONE_BOAT_ROUTES = """<routes>
    <vType id="cruiser" vClass="ship" length="10" width="3.5" maxSpeed="8" minGap="20"
           accel="0.5" decel="1.0" sigma="0"/>
    <vehicle id="cruiser.1" type="cruiser" depart="0" departSpeed="max">
        <route edges="in_langedrag_alvsborg"/>
    </vehicle>
</routes>
"""


def one_boat(tmp_path, boat: str, see_fleet: bool = False, duration: float = 90) -> str:
    (tmp_path / "one.rou.xml").write_text(ONE_BOAT_ROUTES)
    return f"""
name: one-boat
seed: 1
duration: {duration}
vessels:
{textwrap.indent(boat, "  ")}
traffic:
  net: {NET}
  routes: one.rou.xml
  see_fleet: {str(see_fleet).lower()}
"""


def write(tmp_path, text: str, name: str = "sc.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def tracks(folder) -> dict[str, dict[str, np.ndarray]]:
    with (folder / "tracks.parquet").open("rb") as f:
        table = pq.read_table(f).to_pydict()
    out: dict[str, dict[str, list]] = {}
    for k, vessel in enumerate(table["vessel"]):
        row = out.setdefault(vessel, {c: [] for c in table})
        for c, values in table.items():
            row[c].append(values[k])
    return {v: {c: np.array(x) if c not in ("vessel", "class") else x for c, x in cols.items()}
            for v, cols in out.items()}


def events(folder, kind: str) -> list[dict]:
    return [e for e in map(json.loads, (folder / "events.jsonl").read_text().splitlines())
            if e["type"] == kind]


REPLAY = """
import json, math, sys
import libsumo as traci
net, routes, step, seed, warmup, until = sys.argv[1:7]
traci.start(["sumo", "-n", net, "-r", routes, "--step-length", step, "--seed", seed,
             "--no-step-log", "--no-warnings", "--lanechange.duration", "30"])
out = {}
while traci.simulation.getTime() < float(warmup) + float(until) - 1e-9:
    traci.simulationStep()
    t = round(traci.simulation.getTime() - float(warmup), 3)
    for v in traci.vehicle.getIDList():
        x, y = traci.vehicle.getPosition(v)
        a = math.radians(traci.vehicle.getAngle(v))
        ahead = (x + 10 * math.sin(a), y + 10 * math.cos(a))
        out.setdefault(v, []).append((t, *traci.simulation.convertGeo(x, y),
                                      *traci.simulation.convertGeo(*ahead),
                                      traci.vehicle.getSpeed(v)))
traci.close()
print(json.dumps(out))
"""


def test_the_ships_are_where_sumo_has_them_with_their_headings_and_class(tmp_path):
    sc = load_scenario(write(tmp_path, FEEDERS))
    result = completed(run_scenario(sc, tmp_path / "run", plots=False))
    # SUMO again, on the run's own route file, in a process of its own (one a process)
    ref = json.loads(subprocess.run(
        [sys.executable, "-c", REPLAY, str(NET), str(tmp_path / "run" / "traffic.rou.xml"),
         "0.5", "1", "900", "120"], capture_output=True, text=True, timeout=120,
        check=True).stdout.splitlines()[-1])
    got = tracks(tmp_path / "run")
    ships = {v: tr for v, tr in got.items() if v != "rr"}
    assert set(ships) == set(ref) and len(ships) >= 3, (sorted(ships), sorted(ref))
    assert result.metrics["traffic"]["ships_peak"] == len(ships)
    worst_m = worst_deg = 0.0
    speed_off = []
    for v, samples in ref.items():
        tr = ships[v]
        assert set(tr["class"]) == {"cargo"}
        # SUMO moves a ship by the speed it has at the step's end: the world's velocity over
        # a SUMO step is the speed SUMO gives at its end
        speed_after = {round(t - 0.5, 3): speed for t, *_, speed in samples}
        for t, lon, lat, lon_ahead, lat_ahead, _ in samples:
            k = np.flatnonzero(np.isclose(tr["t"], t))
            if not k.size:  # between the tracks' samples, or not yet in the world
                continue
            k = int(k[0])
            if t in speed_after:
                speed_off.append(abs(tr["sog"][k] - speed_after[t]))
            n, e = ORIGIN.to_ned(lat, lon)
            worst_m = max(worst_m, math.hypot(tr["x"][k] - n, tr["y"][k] - e))
            n2, e2 = ORIGIN.to_ned(lat_ahead, lon_ahead)
            bearing = math.atan2(e2 - e, n2 - n)
            off = math.degrees(abs(math.remainder(tr["psi"][k] - bearing, 2 * math.pi)))
            worst_deg = max(worst_deg, off)
    assert worst_m < 0.5, worst_m  # the net's plane fitted to the scenario's NED
    assert worst_deg < 0.1, worst_deg
    # and its speed over ground SUMO's speed, but where SUMO's lanes bend at a junction (its
    # distance along a junction's lane is not the distance it moves)
    assert np.mean(np.array(speed_off) < 0.05) > 0.9, np.percentile(speed_off, [50, 90, 100])
    assert np.all(np.isnan(ships[next(iter(ships))]["throttle"]))
    assert set(got["rr"]["class"]) == {"rescuerunner"}


def test_the_ships_transmit_class_a_ais_with_their_identity_and_size(tmp_path):
    sc = load_scenario(write(tmp_path, FEEDERS))
    completed(run_scenario(sc, tmp_path / "run", plots=False))
    names = {v for v in tracks(tmp_path / "run") if v != "rr"}
    lines = (tmp_path / "run" / "ais.nmea").read_text().splitlines()
    reports: dict[int, int] = {}
    statics = {}
    pending = []
    for line in lines:
        pending.append(line)
        if int(line.split(",")[1]) > int(line.split(",")[2]):
            continue  # a part of a two-sentence message
        msg = decode(*pending).asdict()
        pending = []
        if not TRAFFIC_MMSI_FIRST <= msg["mmsi"] < TRAFFIC_MMSI_FIRST + 100_000:
            continue
        if msg["msg_type"] == 1:
            reports[msg["mmsi"]] = reports.get(msg["mmsi"], 0) + 1
        elif msg["msg_type"] == 5:
            statics[msg["mmsi"]] = msg
        else:
            raise AssertionError(f"a ship sent type {msg['msg_type']}")
    assert {m["shipname"] for m in statics.values()} == {n.upper() for n in names}
    for m in statics.values():
        assert m["ship_type"] == 70 and m["to_bow"] + m["to_stern"] == 200
        assert m["to_port"] + m["to_starboard"] == 30 and m["draught"] == 10.0
    # a feeder at 14.6 knots reports every 6 s (ITU-R M.1371): 120 s, some ships joining late
    assert max(reports.values()) in (20, 21) and set(reports) == set(statics)


def _placed_on_the_cruisers_way(tmp_path) -> tuple[float, float, float]:
    """Where the cruiser is 40 s out of Långedrag, and its heading (from a first run)."""
    sc = load_scenario(write(tmp_path, one_boat(tmp_path, "- {id: rr, type: rescuerunner, "
                                                 "start: {x: -3000, y: 3000}}", duration=45),
                             "first.yaml"))
    completed(run_scenario(sc, tmp_path / "first", plots=False))
    tr = tracks(tmp_path / "first")["cruiser.1"]
    k = int(np.flatnonzero(np.isclose(tr["t"], 40.0))[0])
    return tr["x"][k], tr["y"][k], math.degrees(tr["psi"][k])


def test_a_ship_that_does_not_see_a_drifting_boat_runs_it_down(tmp_path):
    x, y, heading = _placed_on_the_cruisers_way(tmp_path)
    boat = (f"- {{id: rr, type: rescuerunner, start: {{x: {x}, y: {y}, "
            f"heading_deg: {heading + 90}, engine_running: false}}}}")
    sc = load_scenario(write(tmp_path, one_boat(tmp_path, boat)))
    result = completed(run_scenario(sc, tmp_path / "run", plots=False))
    hit = events(tmp_path / "run", "contact")
    assert [(e["vessel"], e["other"]) for e in hit][:1] == [("rr", "cruiser.1")]
    assert 6.0 < hit[0]["impact_speed_mps"] < 9.0  # the cruiser at its 8 m/s
    assert 35.0 < hit[0]["t"] < 45.0
    rr = tracks(tmp_path / "run")["rr"]
    assert math.hypot(rr["x"][-1] - x, rr["y"][-1] - y) > 10.0  # pushed away
    m = result.metrics["vessels"]["rr"]
    assert m["contacts"] >= 1 and m["closest_approach_m"] < 6.0  # a near miss and more


def test_a_ship_that_sees_the_fleet_stops_behind_a_boat_in_its_lane(tmp_path):
    x, y, heading = _placed_on_the_cruisers_way(tmp_path)
    boat = (f"- {{id: rr, type: rescuerunner, start: {{x: {x}, y: {y}, "
            f"heading_deg: {heading}, engine_running: false}}}}")
    sc = load_scenario(write(tmp_path, one_boat(tmp_path, boat, see_fleet=True)))
    completed(run_scenario(sc, tmp_path / "run", plots=False))
    assert events(tmp_path / "run", "contact") == []
    got = tracks(tmp_path / "run")
    ship, rr = got["cruiser.1"], got["rr"]
    gap = np.hypot(ship["x"] - rr["x"][:len(ship["x"])], ship["y"] - rr["y"][:len(ship["x"])])
    assert gap.min() > 12.0  # its minGap 20 m, centre to centre less half lengths
    assert ship["sog"][-1] < 0.5 and gap[-1] < 60.0  # waiting behind the boat


def test_one_sumo_a_process(tmp_path):
    sc = load_scenario(write(tmp_path, FEEDERS))
    first = Run(sc, None)
    with pytest.raises(TrafficError, match="one SUMO simulation per process"):
        Run(sc, None)
    completed(first.execute(1.0))  # its end lets SUMO go
    completed(Run(sc, None).execute(1.0))


def test_the_same_seed_gives_the_same_traffic_bit_for_bit(tmp_path):
    path = write(tmp_path, FEEDERS.replace("duration: 120", "duration: 30"))
    for name in ("a", "b"):
        out = subprocess.run([sys.executable, "-m", "fleet", "run", str(path), "--out",
                              str(tmp_path / name), "--quiet"], capture_output=True,
                             text=True, timeout=300)
        assert out.returncode == 0, out.stderr
    for f in ("tracks.parquet", "events.jsonl", "ais.nmea", "traffic.rou.xml",
              "metrics.json"):
        assert digest(tmp_path / "a" / f) == digest(tmp_path / "b" / f), f
    other = write(tmp_path, FEEDERS.replace("seed: 1", "seed: 4"), "other.yaml")
    sc = load_scenario(other)
    completed(run_scenario(sc, tmp_path / "c", duration=1.0, plots=False))
    assert digest(tmp_path / "c" / "traffic.rou.xml") != digest(tmp_path / "a" /
                                                               "traffic.rou.xml")


def _not_for_ships(tmp_path):
    """The committed net with the edge in_rivo_dana's lanes for cars only."""
    text = NET.read_text()
    start = text.index('<edge id="in_rivo_dana"')
    end = text.index("</edge>", start)
    edge = text[start:end].replace('allow="ship"', 'allow="passenger"')
    (tmp_path / "roads.net.xml").write_text(text[:start] + edge + text[end:])
    return tmp_path / "roads.net.xml"


@pytest.mark.parametrize("case", ["missing", "not_a_net", "cars_only", "unknown_edge",
                                  "no_way", "mmsi", "unsorted", "untyped", "disjoint"])
def test_bad_traffic_is_a_located_error_before_the_run(tmp_path, case):
    text, on_line = FEEDERS, "- {class: cargo"  # where the error is: its line says this
    if case == "missing":
        text, where, says = text.replace(str(NET), "nowhere.net.xml"), "traffic.net", "no such"
        on_line = "net:"
    elif case == "not_a_net":
        text = text.replace(str(NET), str(NET.with_name("gothenburg.nod.xml")))
        where, says, on_line = "traffic.net", "is not a SUMO net", "net:"
    elif case == "cars_only":
        text = text.replace(str(NET), str(_not_for_ships(tmp_path)))
        where, says = "traffic.flows[0].from", "'in_rivo_dana' does not allow ships"
    elif case == "unknown_edge":
        text = text.replace("to: in_skandia_turn_alvsborg", "to: in_nowhere")
        where, says = "traffic.flows[0].to", "no edge 'in_nowhere'"
    elif case == "no_way":
        text = text.replace("from: in_rivo_dana", "from: in_skandia_turn_skandia")
        where, says = "traffic.flows[0]", "no waterway from"
    elif case == "mmsi":
        text = text.replace("type: rescuerunner,", f"type: rescuerunner, mmsi: "
                            f"{TRAFFIC_MMSI_FIRST + 5},")
        where, says, on_line = "vessels[0].mmsi", "is in the traffic ships' block", "mmsi:"
    elif case == "unsorted":
        (tmp_path / "late.rou.xml").write_text(ONE_BOAT_ROUTES.replace(
            "</routes>", '<vehicle id="early" type="cruiser" depart="-1">'
            '<route edges="in_langedrag_alvsborg"/></vehicle></routes>'))
        text += "  routes: late.rou.xml\n"
        where, says, on_line = "traffic.routes", "sort the vehicles by departure time", \
            "routes:"
    elif case == "untyped":
        (tmp_path / "yacht.rou.xml").write_text(ONE_BOAT_ROUTES.replace(
            'type="cruiser" depart', 'type="yacht" depart'))
        text += "  routes: yacht.rou.xml\n"
        where, says, on_line = "traffic.routes", "of type 'yacht', which is not a vType", \
            "routes:"
    else:
        (tmp_path / "jump.rou.xml").write_text(ONE_BOAT_ROUTES.replace(
            'edges="in_langedrag_alvsborg"', 'edges="in_sea_vinga in_skandia_turn_skandia"'))
        text += "  routes: jump.rou.xml\n"
        where, says, on_line = "traffic.routes", "which the net does not connect", "routes:"
    path = write(tmp_path, text)
    line = next(k + 1 for k, t in enumerate(text.splitlines()) if on_line in t)
    for command in (["validate", str(path)], ["run", str(path), "--out",
                                                str(tmp_path / "out")]):
        out = subprocess.run([sys.executable, "-m", "fleet", *command],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
        assert f"{path}:{line}: {where}: " in out.stderr and says in out.stderr, out.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("helm", [False, True])
def test_the_ego_boat_gives_way_to_a_ship_crossing_from_starboard(tmp_path, helm):
    """The cruiser holds its course (SUMO does not see us); the ego boat would meet it where
    it is at 40 s. With the helm on, on the ship's AIS, it passes astern, well clear."""
    x, y, heading = _placed_on_the_cruisers_way(tmp_path)
    h = math.radians(heading + 90.0)  # across its lane, the ship on our starboard side
    sx, sy = x - 200.0 * math.cos(h), y - 200.0 * math.sin(h)
    ex, ey = x + 300.0 * math.cos(h), y + 300.0 * math.sin(h)
    boat = (f"- {{id: eb, type: egoboat, start: {{x: {sx}, y: {sy}, heading_deg: "
            f"{math.degrees(h)}, speed_mps: 5}}, route: {{waypoints: [[{ex}, {ey}]]}}, "
            "autopilot: {r_a_m: 15, v_max_mps: 5, v_min_mps: 5, "
            f"avoidance: {{enabled: {str(helm).lower()}}}}}}}")
    sc = load_scenario(write(tmp_path, one_boat(tmp_path, boat, duration=150)))
    result = completed(run_scenario(sc, tmp_path / "run", plots=False))
    m = result.metrics["vessels"]["eb"]
    judged = [e for e in events(tmp_path / "run", "colregs") if e["vessel"] == "eb"]
    assert [(e["other"], e["situation"], e["rule"]) for e in judged] == \
        [("cruiser.1", "crossing_give_way", 16)]
    if not helm:
        assert m["contacts"] >= 1 and not judged[0]["passed"]
        return
    # never within the encounters' watch range (None), the judge's CPA well beyond it
    assert m["contacts"] == 0 and m["closest_approach_m"] is None
    assert judged[0]["cpa_m"] > 40.0 and judged[0]["passed"] and not judged[0]["crossed_ahead"]
    assert m["waypoints_reached"] == 1
    avoided = events(tmp_path / "run", "avoidance")
    assert avoided and avoided[0]["targets"] == ["cruiser.1"]


def test_ships_beyond_the_slots_are_counted_and_a_slot_taken_again_carries_its_new_ship(
        tmp_path):
    """Boats every 30 s on a harbour edge of 4.6 min, in 4 slots: the ships that find them
    full are counted; as slots free up, later ships take them, each its own track and
    transponder."""
    text = FEEDERS.replace("duration: 120", "duration: 600").replace(
        "warmup_s: 900", "warmup_s: 0\n  max_ships: 4").replace(
        "{class: cargo, from: in_rivo_dana, to: in_skandia_turn_alvsborg, per_hour: 40}",
        "{class: leisure, from: in_skandia_turn_skandia, to: in_skandia_turn_skandia, "
        "per_hour: 120}")
    sc = load_scenario(write(tmp_path, text))
    m = completed(run_scenario(sc, tmp_path / "run", plots=False)).metrics["traffic"]
    assert m["ships_peak"] == 4 and m["traffic_unmirrored"] > 0 and m["ships_arrived"] > 0
    ships = {v: tr for v, tr in tracks(tmp_path / "run").items() if v != "rr"}
    assert len(ships) > 4  # slots taken again
    for v, tr in ships.items():  # no leaps: the harbour's 3 m/s between samples, and turns
        step = np.hypot(np.diff(tr["x"]), np.diff(tr["y"]))
        assert np.all(np.diff(tr["t"]) < 0.21) and step.max() < 3.0 * 0.2 * 1.5, v
    names = {}
    lines = (tmp_path / "run" / "ais.nmea").read_text().splitlines()
    for k in range(len(lines) - 1):
        if lines[k].startswith("!AIVDM,2,1"):
            msg = decode(lines[k], lines[k + 1]).asdict()
            names.setdefault(msg["shipname"], set()).add(msg["mmsi"])
    ship_mmsis = {n: s for n, s in names.items() if n != "RR"}
    assert set(ship_mmsis) == {v.upper() for v in ships}
    assert all(len(s) == 1 for s in ship_mmsis.values())  # one MMSI a ship
    assert len(set().union(*ship_mmsis.values())) == len(ships)  # and none shared


def test_a_sweep_of_the_traffic_runs_it_in_its_workers_with_its_net_beside_the_scenario(
        tmp_path):
    """A scenario whose net is a file beside it, swept from elsewhere: each worker finds the
    net, and results.parquet has the traffic's figures."""
    (tmp_path / "nets").mkdir()
    (tmp_path / "nets" / "approach.net.xml").write_bytes(NET.read_bytes())
    path = write(tmp_path, FEEDERS.replace(str(NET), "nets/approach.net.xml")
                 .replace("duration: 120", "duration: 5"))
    out = subprocess.run([sys.executable, "-m", "fleet", "sweep", str(path), "--set",
                          "traffic.flows.0.per_hour=10,80", "--out", str(tmp_path / "sweep"),
                          "--workers", "2"], capture_output=True, text=True, timeout=600,
                         cwd=ROOT / "docs")
    assert out.returncode == 0, out.stderr
    with (tmp_path / "sweep" / "results.parquet").open("rb") as f:
        rows = pq.read_table(f).to_pylist()
    assert [r["status"] for r in rows] == ["completed", "completed"], rows
    few, many = (r["traffic.ships_scheduled"] for r in rows)
    assert few < many and rows[1]["traffic.ships_peak"] > rows[0]["traffic.ships_peak"]


@pytest.mark.parametrize("command", ["run", "serve"])
def test_a_route_file_sumo_refuses_is_a_clean_error_and_leaves_no_folder(tmp_path, command):
    """A departure SUMO does not read: its own check, as it starts."""
    path = write(tmp_path, one_boat(tmp_path, "- {id: rr, type: rescuerunner}"))
    (tmp_path / "one.rou.xml").write_text(ONE_BOAT_ROUTES.replace('depart="0"',
                                                                  'depart="soon"'))
    out = subprocess.run([sys.executable, "-m", "fleet", command, str(path), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr
    assert f"fleet {command}: SUMO would not start" in out.stderr, out.stderr
    assert "Invalid departure time for vehicle 'cruiser.1'" in out.stderr
    assert not (tmp_path / "out").exists()
