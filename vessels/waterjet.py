"""Water jet, handlebar steering motor and digital throttle of N vessels, vectorised.

The chain a Rescuerunner's autopilot drives (thesis 3.5, 6.2.1, appendix B):
    throttle % -> digital potentiometer byte -> engine (first-order lag) -> jet thrust
    handlebar target -> bang-bang motor with IR pulse counter -> handlebar -> nozzle angle
    thrust and nozzle angle -> surge and sway force and yaw moment about the CG.
"""

from __future__ import annotations

import numpy as np

# Appendix B, potentiometerDefine.h: percToOhm and ohmToByte.
POT_OHM_PER_PCT = 0.036
POT_OHM_IDLE = 0.9  # the idle resistance at which the engine can start
POT_OHM_OFFSET = 0.0957
POT_OHM_PER_BYTE = 0.0308


def throttle_pct_to_pot_byte(throttle_pct: np.ndarray | float) -> np.ndarray:
    """The byte the Arduino writes to the digital potentiometer (int truncation as in C)."""
    pct = np.clip(throttle_pct, 0.0, 100.0)
    ohm = POT_OHM_PER_PCT * pct + POT_OHM_IDLE
    return np.floor((ohm - POT_OHM_OFFSET) / POT_OHM_PER_BYTE).astype(np.int64)


def pot_byte_to_throttle_pct(pot_byte: np.ndarray | int) -> np.ndarray:
    """The throttle the engine sees for a potentiometer byte: the inverse mapping, clipped."""
    ohm = np.asarray(pot_byte) * POT_OHM_PER_BYTE + POT_OHM_OFFSET
    return np.clip((ohm - POT_OHM_IDLE) / POT_OHM_PER_PCT, 0.0, 100.0)


def quantise_throttle_pct(throttle_pct: np.ndarray) -> np.ndarray:
    """What reaches the engine of a commanded throttle: ~117 steps between idle and full."""
    return pot_byte_to_throttle_pct(throttle_pct_to_pot_byte(throttle_pct))


def jet_forces(thrust: np.ndarray, nozzle: np.ndarray, jet_arm: np.ndarray) -> np.ndarray:
    """tau = (X, Y, N) of a jet of thrust T [N] at nozzle angle delta [rad], jet_arm metres aft.

    delta > 0 turns the boat to starboard: the jet pushes the stern to port, so
    X = T cos(delta), Y = -T sin(delta), N = jet_arm T sin(delta).
    The thesis's Eq. 3.33 prints F_y = F_T cos(psi_r), F_x = F_T sin(psi_r): sine and cosine
    are swapped there (straight ahead, delta = 0, would give pure sway force).
    """
    s, c = np.sin(nozzle), np.cos(nozzle)
    return np.stack((thrust * c, -thrust * s, jet_arm * thrust * s), axis=1)


class Propulsion:
    """Engines, jets and handlebar motors of N vessels (structure of arrays).

    Parameters are (N,) arrays taken from each vessel's catalog type:
      thrust_idle, thrust_max [N]   jet thrust at 0 % and 100 % throttle (engine running)
      engine_tau [s]                first-order engine and jet lag
      jet_arm [m]                   jet position aft of the CG
      handlebar_max [rad]           mechanical handlebar stop
      handlebar_rate [rad/s]        steering motor slew rate
      counts_per_rad                IR pulse counts per radian of handlebar (0.66 deg/count)
      deadband_counts               the motor stops when the count is this close to target
      nozzle_ratio                  nozzle angle per handlebar angle
    """

    def __init__(self, thrust_idle, thrust_max, engine_tau, jet_arm, handlebar_max,
                 handlebar_rate, counts_per_rad, deadband_counts, nozzle_ratio):
        as_f = lambda a: np.asarray(a, dtype=np.float64)  # noqa: E731
        self.thrust_idle = as_f(thrust_idle)
        self.thrust_span = as_f(thrust_max) - self.thrust_idle
        self.engine_tau = as_f(engine_tau)
        self.jet_arm = as_f(jet_arm)
        self.handlebar_max = as_f(handlebar_max)
        self.handlebar_rate = as_f(handlebar_rate)
        self.counts_per_rad = as_f(counts_per_rad)
        self.deadband_counts = as_f(deadband_counts)
        self.nozzle_ratio = as_f(nozzle_ratio)
        n = self.thrust_idle.shape[0]
        self.engine_on = np.ones(n, dtype=bool)
        self.thrust = np.zeros(n)  # N, actual jet thrust
        self.handlebar = np.zeros(n)  # rad, true handlebar angle, + = starboard
        self.pulse_count = np.zeros(n, dtype=np.int64)  # IR counter, 0 = centre
        self.motor_dir = np.zeros(n, dtype=np.int64)  # -1 port, 0 stopped, +1 starboard

    def step(self, dt: float, throttle_pct: np.ndarray, handlebar_target: np.ndarray) -> None:
        """Advance engines and handlebar motors by dt for commanded throttle and handlebar."""
        thrust_cmd = self.thrust_idle + self.thrust_span * quantise_throttle_pct(throttle_pct) / 100
        thrust_cmd = np.where(self.engine_on, thrust_cmd, 0.0)
        self.thrust += (thrust_cmd - self.thrust) * np.minimum(dt / self.engine_tau, 1.0)

        # Bang-bang to the target within the deadband, as the firmware does: it knows the
        # handlebar only through the pulse count, never the true angle.
        target_counts = np.clip(handlebar_target, -self.handlebar_max, self.handlebar_max)
        err_counts = target_counts * self.counts_per_rad - self.pulse_count
        self.motor_dir = np.where(np.abs(err_counts) > self.deadband_counts,
                                  np.sign(err_counts), 0).astype(np.int64)
        self.handlebar = np.clip(self.handlebar + self.motor_dir * self.handlebar_rate * dt,
                                 -self.handlebar_max, self.handlebar_max)
        self.pulse_count = np.rint(self.handlebar * self.counts_per_rad).astype(np.int64)

    @property
    def nozzle(self) -> np.ndarray:
        return self.handlebar * self.nozzle_ratio

    def forces(self) -> np.ndarray:
        return jet_forces(self.thrust, self.nozzle, self.jet_arm)
