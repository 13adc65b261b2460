"""`fleet serve` against MAVSDK (the PyPI package, its bundled C++ core): a 4-vessel fleet
seen, position and health read, a Rescuerunner armed, a mission uploaded, started and flown
to its end over the Arduino link, hold, then Follow me behind the ego boat."""

import math

import pyarrow.parquet as pq
import pytest
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action.action import Action
from mavsdk.plugins.follow_me.follow_me import FollowMe
from mavsdk.plugins.mission.mission import Mission, MissionItem, MissionPlan
from mavsdk.plugins.mission_raw.mission_raw import MissionItem as RawItem
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw
from mavsdk.plugins.param.param import Param
from mavsdk.plugins.telemetry.telemetry import FlightMode, Telemetry
from serving import Served, until

FLEET = """
name: mavsdk-fleet
duration: 3600
vessels:
  - id: eb
    type: egoboat
    start: {engine_running: false}  # lying still: the Rescuerunners' router stays put
  - id: rr1
    type: rescuerunner
    control_loop: networked
    start: {x: -30, y: 20}
  - id: rr2
    type: rescuerunner
    control_loop: networked
    start: {x: -30, y: -20}
  - id: rr3
    type: rescuerunner
    start: {x: -60}
"""
M_PER_DEG = 111_320.0


@pytest.fixture
def fleet(tmp_path):
    served = Served(FLEET, tmp_path, 4, speedup=4.0)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        sdk.add_any_connection(f"udpin://127.0.0.1:{served.gcs_port}")
        yield served, sdk
    finally:
        sdk.destroy()
        served.stop()


def test_mavsdk_flies_a_mission_over_the_link_and_follows_the_ego_boat(fleet):
    served, sdk = fleet
    assert until(lambda: sdk.system_count() == 4, 20)
    systems = {s.get_system_id(): s for s in sdk.get_systems()}
    assert sorted(systems) == [1, 2, 3, 4]
    rr = systems[2]
    tel = Telemetry(rr)
    assert until(lambda: not math.isnan(tel.position().latitude_deg), 10)
    assert until(lambda: tel.health_all_ok(), 10)
    start = tel.position()
    # Where the scenario put it (30 m south of the origin), idling forward since.
    assert start.latitude_deg == pytest.approx(57.6742 - 30 / M_PER_DEG, abs=3e-4)

    Param(rr).set_param_int("FOLL_SYSID", 1)  # whom FOLLOW follows: the ego boat
    Action(rr).arm()
    assert until(lambda: tel.armed(), 10)
    deg_e = 1.0 / (M_PER_DEG * math.cos(math.radians(start.latitude_deg)))
    # MAVSDK's Mission plugin sends its first item as item 0, which ArduPilot (and fleet)
    # take as home: the first item is where the boat is (docs/mavlink.md).
    items = [MissionItem(latitude_deg=start.latitude_deg + dn / M_PER_DEG,
                         longitude_deg=start.longitude_deg + de * deg_e,
                         relative_altitude_m=0.0, speed_m_s=5.0, is_fly_through=True,
                         acceptance_radius_m=8.0)
             for dn, de in ((0, 0), (50, 0), (50, 50), (20, 20))]  # ends 40 m from the ego boat
    mission = Mission(rr)
    mission.upload_mission(MissionPlan(items))
    mission.start_mission()
    assert until(lambda: tel.flight_mode() == FlightMode.MISSION, 10)
    seen = []

    def finished():
        p = mission.mission_progress()
        seen.append(p.current)
        return p.total == 4 and p.current == 4

    assert until(finished, 90, 0.5)  # ~80 s of sea at 4x over the simulated Wi-Fi
    assert mission.is_mission_finished()
    assert sorted(set(seen))[-3:] == [2, 3, 4]  # progress moved through the items

    # MAVSDK calls it finished once the last item, a DO_CHANGE_SPEED, has run: as the last
    # leg begins, as ArduPilot reports it. At its end the mission leaves the boat in HOLD
    # (ArduPilot's MIS_DONE_BEHAVE 0).
    assert until(lambda: tel.flight_mode() == FlightMode.HOLD, 60)

    FollowMe(rr).start()
    assert until(lambda: tel.flight_mode() == FlightMode.FOLLOW_ME, 10)
    lead_tel = Telemetry(systems[1])
    assert until(lambda: not math.isnan(lead_tel.position().latitude_deg), 10)
    lead = lead_tel.position()

    def behind_the_lead():
        p = tel.position()
        dn = (p.latitude_deg - lead.latitude_deg) * M_PER_DEG
        de = (p.longitude_deg - lead.longitude_deg) / deg_e
        return math.hypot(dn, de) < 40.0

    assert until(behind_the_lead, 60, 0.5)  # back to its station near the ego boat
    code, out = served.stop()
    assert code == 0, out
    track = pq.read_table(served.out / "tracks.parquet").to_pydict()
    rows = [k for k, v in enumerate(track["vessel"]) if v == "rr1"]
    for it in items[1:]:  # the true boat passed every waypoint, not only its GCS view of itself
        miss = min(math.hypot((track["lat"][k] - it.latitude_deg) * M_PER_DEG,
                              (track["lon"][k] - it.longitude_deg) / deg_e) for k in rows)
        assert miss < 15.0, (items.index(it), miss)


def test_mavsdk_mission_raw_round_trips_and_flies_a_hold_and_a_return_home(fleet):
    """MissionRaw (what MAVSDK users on ArduPilot use): item 0 home, a waypoint with a 5 s
    hold and its own 10 m radius, RTL. Read back as sent (item 0 as the vehicle's home);
    flown to its end, the vessel in HOLD at home."""
    served, sdk = fleet
    assert until(lambda: sdk.system_count() == 4, 20)
    rr = {s.get_system_id(): s for s in sdk.get_systems()}[4]  # rr3, on the world's autopilot
    tel = Telemetry(rr)
    assert until(lambda: not math.isnan(tel.position().latitude_deg), 10)
    here = tel.position()
    # 60 m south: clear of the ego boat, which lies still 60 m north of rr3 (a waypoint on it
    # ran rr3 into it, and the return home, slowed, ended on the missed-waypoint timeout)
    south = round((here.latitude_deg - 60 / M_PER_DEG) * 1e7)
    lat, lon = round(here.latitude_deg * 1e7), round(here.longitude_deg * 1e7)
    rel, cmd = 6, 2  # MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MAV_FRAME_MISSION
    items = [RawItem(0, 0, 16, 0, 1, 0, 0, 0, 0, lat, lon, 0, 0),
             RawItem(1, rel, 16, 1, 1, 5, 10, 0, 0, south, lon, 0, 0),
             RawItem(2, cmd, 20, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)]
    raw = MissionRaw(rr)
    raw.upload_mission(items)
    back = raw.download_mission()
    assert [(i.seq, i.command) for i in back] == [(0, 16), (1, 16), (2, 20)]
    assert (back[1].param1, back[1].param2, back[1].x, back[1].y) == (5, 10, south, lon)
    raw.start_mission()
    assert until(lambda: tel.flight_mode() == FlightMode.MISSION, 10)
    assert until(lambda: tel.flight_mode() == FlightMode.HOLD, 120, 0.5)  # done: HOLD
    p = raw.mission_progress()
    assert (p.current, p.total) == (3, 3)
    home = tel.position()
    assert abs(home.latitude_deg - here.latitude_deg) * M_PER_DEG < 30.0
    code, out = served.stop()
    assert code == 0, out
