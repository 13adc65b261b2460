"""The world's step against an independent integration of the same equations.

The reference integrates the body-frame model (vessels.hull.nu_dot) and eta_dot = R(psi) nu
together with RK4 at a tenth of the world's dt, under the forces the world's jet produced in
each of its steps (its thrust and handlebar after the step, held over it). The world must
give the same manoeuvres: steady turns both ways, a zig-zag, acceleration and coast-down,
within 2 %. It once counted the body frame's rotation twice (the velocity projected onto the
new heading after nu_dot had already turned it) and turned every boat three times too tight.
"""

import dataclasses
import math

import numpy as np
import pytest

from fleet.sim.world import World, actuation
from vessels.catalog import CATALOG
from vessels.hull import Hull, hull_table, nu_dot
from vessels.waterjet import Actuation, JetParam, JetState, jet_forces

DT = 0.02
SUBSTEPS = 10
pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1


def _derivative(hull, state, tau):
    _, _, psi, u, v, r = state
    du, dv, dr = nu_dot(hull, 0, u, v, r, 0.0, 0.0, *tau)
    c, s = math.cos(psi), math.sin(psi)
    return np.array([u * c - v * s, u * s + v * c, r, du, dv, dr])


def reference(world0_state, hull, taus):
    """RK4 of (eta, nu) from world0_state (x, y, psi, u, v, r), each step's tau held."""
    state = np.array(world0_state, dtype=float)
    out, h = [], DT / SUBSTEPS
    for tau in taus:
        for _ in range(SUBSTEPS):
            k1 = _derivative(hull, state, tau)
            k2 = _derivative(hull, state + 0.5 * h * k1, tau)
            k3 = _derivative(hull, state + 0.5 * h * k2, tau)
            k4 = _derivative(hull, state + h * k3, tau)
            state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(state.copy())
    return np.array(out)


def drive(vessel: str, start_speed: float, steps: int, command_at):
    """The world stepped under command_at(k, state) -> (throttle %, helm deg, engine): its
    states after each step, the reference's, and the forces."""
    vt = CATALOG[vessel]
    w = World([vt], np.array([[0.0, 0.0, 0.0, start_speed]]), DT)
    start = [*w.eta[0], *w.nu[0]]
    command = actuation(1, np.ones(1))
    states, taus = [], []
    state = np.array(start)
    for k in range(steps):
        throttle, helm_deg, engine = command_at(k, state)
        command[Actuation.THROTTLE_PCT], command[Actuation.ENGINE] = throttle, engine
        command[Actuation.HELM_RAD] = math.radians(helm_deg)
        w.step(command)
        p, s = w.prop.params[:, 0], w.prop.state[:, 0]
        taus.append(jet_forces(s[JetState.THRUST], s[JetState.HANDLEBAR]
                               * p[JetParam.NOZZLE_RATIO], p[JetParam.JET_ARM]))
        state = np.array([*w.eta[0], *w.nu[0]])
        states.append(state)
    return np.array(states), reference(start, w.hull, taus), w.hull


def steady_turn(states):
    """Speed, diameter of the CG's circle and drift angle over the last 60 s."""
    last = states[-3000:]
    diameter = 0.5 * (np.ptp(last[:, 0]) + np.ptp(last[:, 1]))
    u, v = last[-1, 3], last[-1, 4]
    return math.hypot(u, v), diameter, math.degrees(math.atan2(-v, u))


@pytest.mark.parametrize("vessel", ["rescuerunner", "egoboat"])
@pytest.mark.parametrize("throttle", [30.0, 100.0])
@pytest.mark.parametrize("side", [1, -1])
def test_steady_turns_both_ways_match_the_reference(vessel, throttle, side):
    states, ref, _ = drive(vessel, 2.0, 6000, lambda k, s: (throttle, 30.0 * side, 1.0))
    world, want = steady_turn(states), steady_turn(ref)
    for got, expected in zip(world, want, strict=True):
        assert got == pytest.approx(expected, rel=0.02)
    assert math.copysign(1.0, states[-1, 5]) == side  # the yaw rate's sense: starboard +


@pytest.mark.parametrize("vessel", ["rescuerunner", "egoboat"])
def test_a_full_lock_turn_at_top_speed_keeps_planing(vessel):
    """A planing hull's turn: from top speed at full helm it keeps most of its speed and turns
    a circle several boat lengths across (before the cross-flow drag and speed-dependent
    lift, the Rescuerunner slowed from 20.5 to 4 m/s in a circle of 1.5 lengths)."""
    vt = CATALOG[vessel]
    states, _, _ = drive(vessel, vt.top_speed, 6000, lambda k, s: (100.0, 30.0, 1.0))
    speed, diameter, drift = steady_turn(states)
    assert speed > 0.6 * vt.top_speed
    assert diameter > 5 * vt.geometry.length
    assert 2.0 < drift < 20.0


@pytest.mark.parametrize("vessel", ["rescuerunner", "egoboat"])
@pytest.mark.parametrize("share_of_top_speed", [0.0, 0.25, 0.5, 1.0])
def test_with_the_helm_centred_a_disturbed_hull_runs_straight_again(vessel, share_of_top_speed):
    """Directional stability on the world, from idle to top speed: a yaw kick dies out (the
    stern fin's work: Clarke's derivatives alone leave a beamy hull unstable)."""
    vt = CATALOG[vessel]
    u0 = vt.idle_speed + share_of_top_speed * (vt.top_speed - vt.idle_speed)
    w = World([vt], np.array([[0.0, 0.0, 0.0, u0]]), DT)
    w.nu[0, 2] = 0.5
    command = actuation(1, np.ones(1))
    command[Actuation.THROTTLE_PCT] = vt.throttle_holding(u0)
    for _ in range(1500):
        w.step(command)
    assert abs(w.nu[0, 2]) < 1e-3


def test_a_20_20_zig_zag_matches_the_reference():
    helm = {"side": 1.0}

    def zig(k, s):
        psi = math.degrees(s[2])
        if helm["side"] > 0 and psi >= 20.0:
            helm["side"] = -1.0
        elif helm["side"] < 0 and psi <= -20.0:
            helm["side"] = 1.0
        return 60.0, 20.0 * helm["side"], 1.0

    states, ref, _ = drive("rescuerunner", 8.0, 3000, zig)
    psi, psi_ref = np.degrees(states[:, 2]), np.degrees(ref[:, 2])
    assert np.ptp(psi) > 40.0  # it zig-zags
    assert np.abs(psi - psi_ref).max() <= 0.02 * np.abs(psi_ref).max()
    assert np.abs(states[:, :2] - ref[:, :2]).max() <= 0.02 * np.ptp(ref[:, 0])


def test_acceleration_matches_the_reference():
    states, ref, _ = drive("rescuerunner", 0.0, 3000, lambda k, s: (100.0, 0.0, 1.0))
    top = CATALOG["rescuerunner"].top_speed
    t = (np.arange(3000) + 1) * DT

    def time_to(speeds, fraction):
        return t[np.argmax(speeds >= fraction * top)]

    for fraction in (0.5, 0.9):
        assert time_to(states[:, 3], fraction) == pytest.approx(time_to(ref[:, 3], fraction),
                                                                rel=0.02)
    assert states[-1, 0] == pytest.approx(ref[-1, 0], rel=0.02)


def test_coast_down_with_the_engine_off_matches_the_reference():
    states, ref, _ = drive("rescuerunner", 15.0, 2000, lambda k, s: (0.0, 0.0, 0.0))
    t = (np.arange(2000) + 1) * DT
    slow_world, slow_ref = t[np.argmax(states[:, 3] <= 3.0)], t[np.argmax(ref[:, 3] <= 3.0)]
    assert 5.0 < slow_ref < 35.0
    assert slow_world == pytest.approx(slow_ref, rel=0.02)
    assert states[-1, 0] == pytest.approx(ref[-1, 0], rel=0.02)  # the distance run


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_without_damping_or_thrust_a_spinning_sliding_hull_keeps_its_energy(share):
    """C(nu) is skew-symmetric with C_A whole (share 1) or cut whole (0, the catalog's): the
    Coriolis forces do no work, and the world's step keeps 1/2 nu^T M nu."""
    vt = CATALOG["rescuerunner"]
    w = World([vt], np.array([[0.0, 0.0, 0.0, 3.0]]), DT, engine_on=np.zeros(1))
    w.hull[[Hull.X_U, Hull.X_UU, Hull.Y_V, Hull.N_R, Hull.Y_UV, Hull.Y_UR, Hull.N_UV, Hull.N_UR,
            Hull.FIN_Y_UV, Hull.FIN_Y_UR, Hull.FIN_N_UV, Hull.FIN_N_UR, Hull.CROSS_FLOW]] = 0.0
    kept = hull_table([dataclasses.replace(vt.model3, added_coriolis=share)])
    w.hull[[Hull.COR_X, Hull.COR_Y, Hull.COR_N]] = kept[[Hull.COR_X, Hull.COR_Y, Hull.COR_N]]
    w.nu[0] = (3.0, 1.0, 0.5)  # surging, sliding and spinning
    mass = w.hull[[Hull.M11, Hull.M22, Hull.M66], 0]
    energy = lambda: 0.5 * float(mass @ w.nu[0] ** 2)  # noqa: E731
    e0 = energy()
    command = actuation(1, np.zeros(1))
    nus = []
    for _ in range(1500):  # 30 s
        w.step(command)
        nus.append(w.nu[0].copy())
    nus = np.array(nus)
    assert w.prop.thrust[0] == 0.0
    assert energy() == pytest.approx(e0, rel=1e-3)
    # and the energy moved between the degrees of freedom all along
    assert np.ptp(nus[:, 0]) > 3.0
    assert np.ptp(nus[:, 2]) > 1.0 if share else np.ptp(nus[:, 2]) == 0.0
