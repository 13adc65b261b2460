"""Water jet, handlebar steering motor and digital throttle of one vessel, compiled.

The chain a Rescuerunner's autopilot drives (thesis 3.5, 6.2.1, appendix B):
    throttle % -> digital potentiometer byte -> engine and pump (first-order lag) -> jet speed
    -> thrust by momentum: the flow through the nozzle leaves at the jet speed and entered at
       the hull's speed through the water, so thrust falls as the hull speeds up
    handlebar target -> bang-bang motor with IR pulse counter -> handlebar -> nozzle angle
    thrust and nozzle angle -> surge and sway force and yaw moment about the CG.
Parameters and states of N vessels live in field-major tables, table[FIELD, vessel].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from links.board_config import (
    POT_E4_OHM_IDLE,
    POT_E4_OHM_OFFSET,
    POT_E4_OHM_PER_BYTE,
    POT_E4_OHM_PER_PCT,
)
from links.table import Fields
from vessels.catalog import VesselType
from vessels.hull import steady_thrust
from vessels.momentum import jet_speed_for, jet_thrust


class Actuation(Fields):
    """The actuator command of one step, one column per vessel: World.step's input, from the
    ideal autopilot (a helm target the plant's servo chases, as the thesis's Simulink study
    drives it) or from a board (the motor drive its firmware chases its target with)."""

    THROTTLE_PCT = "%", "throttle commanded (the potentiometer quantises it)"
    HELM_RAD = "rad", "handlebar target the plant's servo chases when MOTOR is NaN"
    MOTOR = "-", "handlebar motor drive from a board: -1 port, 0 stop, +1 starboard; NaN: none"
    MOTOR_STOP = "pulses", ("a board's drive stops after this many IR pulses within the step "
                            "(its firmware's loop reacts at each pulse); -1: it runs the step")
    ENGINE = "0/1", "the engine runs (ignition on, the starter done)"


class JetParam(Fields):
    """Engine, jet and handlebar-motor parameters, one column per vessel."""

    JET_IDLE = "m/s", "jet speed at 0 % throttle, engine running"
    JET_SPAN = "m/s", "jet speed from 0 % to 100 % throttle (pump speed linear in throttle)"
    RHO_AREA = "kg/m", "rho A_n: water density times nozzle area"
    ENGINE_TAU = "s", "engine and pump lag (first order)"
    JET_ARM = "m", "jet aft of the CG"
    BAR_MAX = "rad", "handlebar stop"
    BAR_RATE = "rad/s", "handlebar motor slew rate"
    COUNTS_PER_RAD = "1/rad", "IR pulse counts per radian of handlebar"
    DEADBAND = "counts", "the motor stops within this of its target"
    NOZZLE_RATIO = "rad/rad", "nozzle angle per handlebar angle"


class JetState(Fields):
    """Engine, jet and handlebar state, one column per vessel."""

    JET_SPEED = "m/s", "speed of the jet leaving the nozzle, relative to the hull"
    THRUST = "N", "jet thrust in the last step"
    HANDLEBAR = "rad", "true handlebar angle, + = starboard"
    PULSE_COUNT = "counts", "handlebar angle in IR pulses, signed, 0 = centre"
    IR_PULSES = "counts", "IR pulses since power-up: the sensor counts turns, not direction"
    MOTOR_DIR = "-", "handlebar motor: -1 port, 0 stopped, +1 starboard"
    ENGINE_ON = "0/1", "the engine runs"


@njit(cache=True)
def throttle_pct_to_pot_byte(throttle_pct):
    """potentiometerDefine.h's percToOhm then ohmToByte, truncated as in C: the byte the
    Arduino writes to the digital potentiometer (in 1e-4 ohm, as config.h gives it)."""
    pct = min(max(throttle_pct, 0.0), 100.0)
    return math.floor((POT_E4_OHM_PER_PCT * pct + POT_E4_OHM_IDLE - POT_E4_OHM_OFFSET)
                      / POT_E4_OHM_PER_BYTE)


@njit(cache=True)
def pot_byte_to_throttle_pct(pot_byte):
    """The commanded throttle a potentiometer byte stands for: the inverse mapping, clipped
    (throttle_pct_to_pot_byte gives the byte back exactly)."""
    pct = (POT_E4_OHM_PER_BYTE * pot_byte + POT_E4_OHM_OFFSET - POT_E4_OHM_IDLE) \
        / POT_E4_OHM_PER_PCT
    return min(max(pct, 0.0), 100.0)


POT_BYTE_IDLE = throttle_pct_to_pot_byte(0.0)  # 26
POT_BYTE_FULL = throttle_pct_to_pot_byte(100.0)  # 142
_PCT_PER_POT_BYTE = 100.0 / (POT_BYTE_FULL - POT_BYTE_IDLE)


@njit(cache=True)
def engine_throttle_pct(throttle_pct):
    """What the engine makes of a commanded throttle: its potentiometer byte, between the byte
    the Arduino writes at 0 % (idle) and at 100 % (full), in 116 steps. The top byte is full
    throttle: appendix B's mapping truncates 100 % to byte 142, which is 99.15 % of its ohms,
    and the engine is calibrated to the throttle's travel as the potentiometer gives it."""
    return (throttle_pct_to_pot_byte(throttle_pct) - POT_BYTE_IDLE) * _PCT_PER_POT_BYTE


@njit(cache=True)
def jet_forces(thrust, nozzle, jet_arm):
    """tau = (X, Y, N) of a jet of thrust T [N] at nozzle angle delta [rad], jet_arm metres aft.

    delta > 0 turns the boat to starboard: the jet pushes the stern to port, so
    X = T cos(delta), Y = -T sin(delta), N = jet_arm T sin(delta).
    The thesis's Eq. 3.33 prints F_y = F_T cos(psi_r), F_x = F_T sin(psi_r): sine and cosine
    are swapped there (straight ahead, delta = 0, would give pure sway force).
    """
    s = math.sin(nozzle)
    return thrust * math.cos(nozzle), -thrust * s, jet_arm * thrust * s


@njit(cache=True, inline="always")
def propulsion_step(p, s, i, dt, command, u_r):
    """Advance vessel i's engine and handlebar motor by dt under its column of command (an
    Actuation table), the hull at surge speed u_r through the water; returns its jet forces
    (X, Y, N)."""
    throttle_pct, handlebar_target = command[Actuation.THROTTLE_PCT, i], \
        command[Actuation.HELM_RAD, i]
    motor_cmd = command[Actuation.MOTOR, i]
    s[JetState.ENGINE_ON, i] = command[Actuation.ENGINE, i]
    jet_cmd = p[JetParam.JET_IDLE, i] \
        + p[JetParam.JET_SPAN, i] * engine_throttle_pct(throttle_pct) / 100.0
    if s[JetState.ENGINE_ON, i] == 0.0:
        jet_cmd = 0.0
    lag = min(dt / p[JetParam.ENGINE_TAU, i], 1.0)
    s[JetState.JET_SPEED, i] += (jet_cmd - s[JetState.JET_SPEED, i]) * lag
    s[JetState.THRUST, i] = jet_thrust(p[JetParam.RHO_AREA, i], s[JetState.JET_SPEED, i], u_r)

    # Bang-bang to the target within the deadband, as the firmware does: it knows the
    # handlebar only through the pulse count, never the true angle.
    bar_max = p[JetParam.BAR_MAX, i]
    target = min(max(handlebar_target, -bar_max), bar_max)
    err_counts = target * p[JetParam.COUNTS_PER_RAD, i] - s[JetState.PULSE_COUNT, i]
    direction = 0.0
    if not math.isnan(motor_cmd):
        direction = motor_cmd
    elif abs(err_counts) > p[JetParam.DEADBAND, i]:
        direction = 1.0 if err_counts > 0 else -1.0
    s[JetState.MOTOR_DIR, i] = direction
    bar0 = s[JetState.HANDLEBAR, i]
    bar = min(max(bar0 + direction * p[JetParam.BAR_RATE, i] * dt, -bar_max), bar_max)
    stop = command[Actuation.MOTOR_STOP, i]
    if direction != 0.0 and not math.isnan(motor_cmd) and stop >= 0:
        # The firmware stops the motor at the stop-th pulse; it coasts to that pulse's middle.
        edge = (s[JetState.PULSE_COUNT, i] + direction * stop) / p[JetParam.COUNTS_PER_RAD, i]
        bar = max(min(bar, edge), bar0) if direction > 0 else min(max(bar, edge), bar0)
    s[JetState.HANDLEBAR, i] = bar
    count = np.rint(bar * p[JetParam.COUNTS_PER_RAD, i])
    s[JetState.IR_PULSES, i] += abs(count - s[JetState.PULSE_COUNT, i])
    s[JetState.PULSE_COUNT, i] = count
    return jet_forces(s[JetState.THRUST, i], bar * p[JetParam.NOZZLE_RATIO, i],
                      p[JetParam.JET_ARM, i])


class Propulsion:
    """Parameter and state tables of N vessels' engines, jets and handlebar motors."""

    def __init__(self, params: np.ndarray):
        """params: a JetParam table (one column per vessel)."""
        self.params = np.asarray(params, dtype=np.float64)
        self.state = JetState.zeros(self.params.shape[1])
        self.state[JetState.ENGINE_ON] = 1.0

    def hold(self, types: list[VesselType], u: np.ndarray) -> None:
        """Set the running engines' jets to the speed that holds surge speed u (at least
        idle), as if they had been running so."""
        for i, (t, u_i) in enumerate(zip(types, u, strict=True)):
            if self.state[JetState.ENGINE_ON, i]:
                thrust = steady_thrust(*t.surge_damping, u_i)
                v_j = max(jet_speed_for(t.jet_rho_area, thrust, u_i), t.jet_speed_idle)
                self.state[JetState.JET_SPEED, i] = v_j
                self.state[JetState.THRUST, i] = jet_thrust(t.jet_rho_area, v_j, u_i)

    @classmethod
    def for_types(cls, types: list[VesselType]) -> Propulsion:
        """The propulsion of vessels of the given catalog types, engines running."""
        p = JetParam.zeros(len(types))
        for i, t in enumerate(types):
            p[:, i] = [t.jet_speed_idle, t.jet_speed_max - t.jet_speed_idle, t.jet_rho_area,
                       t.engine_tau, t.jet_arm,
                       np.radians(t.handlebar_max_deg), np.radians(t.handlebar_rate_deg_s),
                       np.degrees(1.0) / t.deg_per_count, t.deadband_counts, t.nozzle_ratio]
        return cls(p)

    def step(self, dt: float, command: np.ndarray, u_r: np.ndarray) -> np.ndarray:
        """Advance every vessel under command (an Actuation table), hulls at surge speeds u_r
        through the water (a Python-level loop, for tests and tools); returns tau (N, 3)."""
        return np.array([propulsion_step(self.params, self.state, i, dt, command, u_r[i])
                         for i in range(self.params.shape[1])])

    @property
    def thrust(self) -> np.ndarray:
        return self.state[JetState.THRUST]

    @property
    def handlebar(self) -> np.ndarray:
        return self.state[JetState.HANDLEBAR]

    @property
    def pulse_count(self) -> np.ndarray:
        return self.state[JetState.PULSE_COUNT]

    @property
    def ir_pulses(self) -> np.ndarray:
        return self.state[JetState.IR_PULSES]

    @property
    def motor_dir(self) -> np.ndarray:
        return self.state[JetState.MOTOR_DIR]

    @property
    def nozzle(self) -> np.ndarray:
        return self.state[JetState.HANDLEBAR] * self.params[JetParam.NOZZLE_RATIO]

    @property
    def engine_on(self) -> np.ndarray:
        return self.state[JetState.ENGINE_ON]
