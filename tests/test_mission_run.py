"""links.mission on any mission a GCS could upload: jumps, conditions, loiters and unknown
commands in any order never hang it or make it raise, and a mission with something to drive
to runs its navigation commands in their order (hypothesis). The helm here records what the
mission asks; tests/test_mavlink_missions.py flies missions on the world."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import ardupilotmega as M

from links.mission import MAX_JUMPS, MAX_ROUTE, Item, MissionRun


class Helm:
    """Where the vessel is steered; a route's waypoints are passed one a step, as the
    navigator reports them (fleet.apps.vehicles.RowNavigator.take_reached)."""

    def __init__(self):
        self.home = (57.0, 11.0)
        self.routes: list[list[tuple[float, float]]] = []
        self.passed = 0  # of the last route; None: not on a route
        self.orbits = 0
        self.speeds: list[float] = []

    def route(self, points, radius_m):
        assert radius_m > 0
        self.routes.append(list(points))
        self.passed = 0

    def orbit(self, centre, radius_m):
        assert radius_m >= 0
        self.orbits += 1
        self.passed = None

    def take_reached(self) -> list[int]:
        if self.passed is None or self.passed >= len(self.routes[-1]):
            return []
        self.passed += 1
        return [self.passed - 1]

    def set_speed(self, speed_mps):
        self.speeds.append(speed_mps)
        return True

    def here(self):
        return self.home

    def rtl_point(self):
        return self.home

    def param(self, name):
        return {"WP_RADIUS": 5.0, "LOIT_RADIUS": 2.0}[name]


COMMANDS = [M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LOITER_UNLIM,
            M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_DO_JUMP,
            M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_CONDITION_DELAY, M.MAV_CMD_CONDITION_DISTANCE,
            M.MAV_CMD_NAV_LAND, M.MAV_CMD_DO_SET_SERVO]
numbers = st.floats(-1e3, 1e3) | st.sampled_from([-1.0, 0.0, 1.0, 500.0, math.nan, math.inf])
items = st.builds(lambda c, p, k: Item(c, M.MAV_FRAME_GLOBAL, p, 57.0 + k, 11.0),
                  st.sampled_from(COMMANDS), st.tuples(numbers, numbers, numbers, numbers),
                  st.floats(0, 0.01))


def fly(mission: list[Item], steps: int = 400) -> tuple[MissionRun, Helm, list[int]]:
    helm = Helm()
    run = MissionRun(mission, helm, 0.0)
    done: list[int] = []
    for k in range(steps):
        if run.done:
            break
        run.step(k * 1.0, helm.take_reached())
        done += run.reached
        run.reached.clear()
    return run, helm, done


@settings(max_examples=300, deadline=None)
@given(st.lists(items, min_size=1, max_size=12))
def test_no_mission_hangs_or_raises(body):
    mission = [Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), 0.0, 0.0), *body]
    _run, helm, done = fly(mission)
    assert all(0 < seq < len(mission) for seq in done)
    assert all(0 < v <= 20.0 for v in helm.speeds)  # 500 m/s taken as the fastest allowed


def test_waypoints_and_holds_in_order_then_done():
    wp = [Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (hold, radius, 0, 0), 57 + k, 11)
          for k, (hold, radius) in enumerate(((0, 0), (0, 0), (3, 0), (0, 20)))]
    home = Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), 0, 0)
    run, helm, done = fly([home, *wp])
    assert run.done and done == [1, 2, 3, 4]
    # One route for the first three (same radius, no hold before the third), then the 20 m one.
    assert [len(r) for r in helm.routes] == [3, 1]
    assert helm.orbits == 1  # the 3 s hold


def test_a_jump_loop_with_a_waypoint_in_it_runs_its_repeats():
    wp = Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), 57, 11)
    jump = Item(M.MAV_CMD_DO_JUMP, M.MAV_FRAME_MISSION, (1, 2, 0, 0), 0, 0)
    run, _, done = fly([wp, wp, jump])
    assert run.done and done == [1, 1, 1]  # once, then two repeats


def test_a_jump_to_itself_ends_the_mission_after_max_jumps():
    wp = Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), 57, 11)
    jump = Item(M.MAV_CMD_DO_JUMP, M.MAV_FRAME_MISSION, (2, -1, 0, 0), 0, 0)
    run, _, done = fly([wp, wp, jump])
    assert run.done and done == [1]
    assert run.jumps_done[2] == MAX_JUMPS


def test_a_long_mission_goes_to_the_navigator_in_routes_its_queue_holds():
    wp = [Item(M.MAV_CMD_NAV_WAYPOINT, M.MAV_FRAME_GLOBAL, (0, 0, 0, 0), 57 + k * 1e-4, 11)
          for k in range(301)]
    run, helm, done = fly(wp, steps=1000)
    assert run.done and done == list(range(1, 301))
    assert max(len(r) for r in helm.routes) == MAX_ROUTE
