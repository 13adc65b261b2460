"""Water jet, handlebar steering motor and digital throttle of one vessel, compiled.

The chain a Rescuerunner's autopilot drives (thesis 3.5, 6.2.1, appendix B):
    throttle % -> digital potentiometer byte -> engine (first-order lag) -> jet thrust
    handlebar target -> bang-bang motor with IR pulse counter -> handlebar -> nozzle angle
    thrust and nozzle angle -> surge and sway force and yaw moment about the CG.
Parameters and states of N vessels live in field-major tables, table[FIELD, vessel].
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vessels.catalog import VesselType

# Appendix B, potentiometerDefine.h: percToOhm and ohmToByte.
POT_OHM_PER_PCT = 0.036
POT_OHM_IDLE = 0.9  # the idle resistance at which the engine can start
POT_OHM_OFFSET = 0.0957
POT_OHM_PER_BYTE = 0.0308

# Parameter table: thrust at 0 % and 100 % throttle [N], engine lag [s], jet arm aft of the
# CG [m], handlebar stop [rad], motor slew rate [rad/s], IR counts per radian of handlebar,
# motor deadband [counts], nozzle angle per handlebar angle.
T_IDLE, T_SPAN, ENGINE_TAU, JET_ARM, BAR_MAX, BAR_RATE, COUNTS_PER_RAD, DEADBAND, \
    NOZZLE_RATIO = range(9)
PARAM_FIELDS = 9
# State table: jet thrust [N], true handlebar angle [rad] (+ = starboard), IR pulse count
# (0 = centre), motor direction (-1 port, 0 stopped, +1 starboard), engine running (0/1).
THRUST, HANDLEBAR, PULSE_COUNT, MOTOR_DIR, ENGINE_ON = range(5)
STATE_FIELDS = 5


@njit(cache=True)
def throttle_pct_to_pot_byte(throttle_pct):
    """The byte the Arduino writes to the digital potentiometer (int truncation as in C)."""
    pct = min(max(throttle_pct, 0.0), 100.0)
    ohm = POT_OHM_PER_PCT * pct + POT_OHM_IDLE
    return math.floor((ohm - POT_OHM_OFFSET) / POT_OHM_PER_BYTE)


@njit(cache=True)
def pot_byte_to_throttle_pct(pot_byte):
    """The throttle the engine sees for a potentiometer byte: the inverse mapping, clipped."""
    ohm = pot_byte * POT_OHM_PER_BYTE + POT_OHM_OFFSET
    return min(max((ohm - POT_OHM_IDLE) / POT_OHM_PER_PCT, 0.0), 100.0)


@njit(cache=True)
def quantise_throttle_pct(throttle_pct):
    """What reaches the engine of a commanded throttle: ~117 steps between idle and full."""
    return pot_byte_to_throttle_pct(throttle_pct_to_pot_byte(throttle_pct))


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
def propulsion_step(p, s, i, dt, throttle_pct, handlebar_target, motor_cmd=np.nan):
    """Advance vessel i's engine and handlebar motor by dt; returns its jet forces (X, Y, N).
    motor_cmd, when not NaN, is the motor direction a board drives (the real firmware chases
    its target itself); NaN: the motor chases handlebar_target here."""
    thrust_cmd = p[T_IDLE, i] + p[T_SPAN, i] * quantise_throttle_pct(throttle_pct) / 100.0
    if s[ENGINE_ON, i] == 0.0:
        thrust_cmd = 0.0
    s[THRUST, i] += (thrust_cmd - s[THRUST, i]) * min(dt / p[ENGINE_TAU, i], 1.0)

    # Bang-bang to the target within the deadband, as the firmware does: it knows the
    # handlebar only through the pulse count, never the true angle.
    bar_max = p[BAR_MAX, i]
    target = min(max(handlebar_target, -bar_max), bar_max)
    err_counts = target * p[COUNTS_PER_RAD, i] - s[PULSE_COUNT, i]
    direction = 0.0
    if not math.isnan(motor_cmd):
        direction = motor_cmd
    elif abs(err_counts) > p[DEADBAND, i]:
        direction = 1.0 if err_counts > 0 else -1.0
    s[MOTOR_DIR, i] = direction
    bar = s[HANDLEBAR, i] + direction * p[BAR_RATE, i] * dt
    bar = min(max(bar, -bar_max), bar_max)
    s[HANDLEBAR, i] = bar
    s[PULSE_COUNT, i] = np.rint(bar * p[COUNTS_PER_RAD, i])
    return jet_forces(s[THRUST, i], bar * p[NOZZLE_RATIO, i], p[JET_ARM, i])


class Propulsion:
    """Parameter and state tables of N vessels' engines, jets and handlebar motors."""

    def __init__(self, thrust_idle, thrust_max, engine_tau, jet_arm, handlebar_max,
                 handlebar_rate, counts_per_rad, deadband_counts, nozzle_ratio):
        cols = (thrust_idle, np.subtract(thrust_max, thrust_idle), engine_tau, jet_arm,
                handlebar_max, handlebar_rate, counts_per_rad, deadband_counts, nozzle_ratio)
        self.params = np.array([np.asarray(c, dtype=np.float64) for c in cols])
        n = self.params.shape[1]
        self.state = np.zeros((STATE_FIELDS, n))
        self.state[ENGINE_ON] = 1.0

    @classmethod
    def for_types(cls, types: list[VesselType]) -> Propulsion:
        """The propulsion of vessels of the given catalog types, engines running."""
        return cls(
            thrust_idle=[t.thrust_idle for t in types],
            thrust_max=[t.thrust_max for t in types],
            engine_tau=[t.engine_tau for t in types],
            jet_arm=[t.jet_arm for t in types],
            handlebar_max=np.radians([t.handlebar_max_deg for t in types]),
            handlebar_rate=np.radians([t.handlebar_rate_deg_s for t in types]),
            counts_per_rad=[np.degrees(1.0) / t.deg_per_count for t in types],
            deadband_counts=[t.deadband_counts for t in types],
            nozzle_ratio=[t.nozzle_ratio for t in types],
        )

    def step(self, dt: float, throttle_pct, handlebar_target) -> np.ndarray:
        """Advance every vessel (Python-level loop, for tests and tools); returns tau (N, 3)."""
        return np.array([propulsion_step(self.params, self.state, i, dt, throttle_pct[i],
                                         handlebar_target[i])
                         for i in range(self.params.shape[1])])

    @property
    def thrust(self) -> np.ndarray:
        return self.state[THRUST]

    @property
    def handlebar(self) -> np.ndarray:
        return self.state[HANDLEBAR]

    @property
    def pulse_count(self) -> np.ndarray:
        return self.state[PULSE_COUNT]

    @property
    def motor_dir(self) -> np.ndarray:
        return self.state[MOTOR_DIR]

    @property
    def nozzle(self) -> np.ndarray:
        return self.state[HANDLEBAR] * self.params[NOZZLE_RATIO]

    @property
    def engine_on(self) -> np.ndarray:
        return self.state[ENGINE_ON]
