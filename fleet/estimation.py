"""What the controller host knows of the boats it tracks: an estimate per row, from answers.

Each answer's heading is the IMU's or the GPS course, as the row's heading source says
(HEADING_SOURCES: the thesis compared the two in Figs. 6.33-6.34 and proposed the IMU at low
speed and the GPS above it).

Each row of the controller's autopilot (a controlled boat or a tracked leader) has a pose and
velocity estimate, replaced by each fix that arrives and dead-reckoned between fixes to the
moment of steering: position along the heading at the speed; for a controlled boat also the
heading and yaw rate, by the first-order Nomoto model under the handlebar last commanded
(r -> K delta with time constant T, Eq. 3.26). Without it an answer lost during a turn
leaves the heading 10-20 degrees stale and the loop overshoots; a leader's heading is held.
A controlled boat's yaw rate is never differenced from fixes (whole-degree headings, 1-2
degrees of compass error, at 3 Hz would give several deg/s of noise): each fix's heading
error against the prediction corrects it (an alpha-beta filter with gain YAW_RATE_GAIN).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from fleet.autopilot.tuning import nomoto
from fleet.geo import geodetic_to_ned
from links.table import Fields

YAW_RATE_GAIN = 0.3  # beta of the alpha-beta heading estimate
# Which heading a fix gives (thesis chapter 4 and 7.2.2): the IMU's (the GPS course when a
# board has none), the GPS course, or the IMU's below a speed and the course above it.
HEADING_SOURCES = ("imu", "gps", "switched")
HEADING_IMU, HEADING_GPS, HEADING_SWITCHED = range(3)


class EstimateField(Fields):
    """Per estimated row: its time and what its prediction needs."""

    T = "s", "the time the estimate is for"
    STEERED = "0/1", "a controlled boat: its heading is predicted under its handlebar"
    HANDLEBAR_RAD = "rad", "the handlebar last commanded (controlled boats)"
    LAST_FIX_T = "s", "when its last fix came (-inf: none yet)"
    HEADING_SOURCE = "-", "which heading a fix gives: HEADING_SOURCES by index"
    SWITCH_SPEED = "m/s", "switched: the GPS course at and above this speed, the IMU below"


class Estimates(NamedTuple):
    """The estimates of every row."""

    eta: np.ndarray  # (rows, 3): x, y, psi
    nu: np.ndarray  # (rows, 3): u, v, r
    f: np.ndarray  # EstimateField
    nomoto: np.ndarray  # (3 x NOMOTO_SPEEDS, rows): tuning.nomoto_params of a steered row


def estimates(start_eta: np.ndarray, nomoto_params: np.ndarray, steered: np.ndarray,
              heading_source: np.ndarray | None = None,
              switch_speed_mps: np.ndarray | None = None) -> Estimates:
    """Estimates starting at the rows' poses at rest; nomoto_params (3 x NOMOTO_SPEEDS, rows)
    and steered (rows,) for the controlled boats' rows; each row's heading source (an index
    of HEADING_SOURCES, default the IMU) and switching speed."""
    eta = np.array(start_eta, dtype=np.float64)
    f = EstimateField.zeros(eta.shape[0])
    f[EstimateField.STEERED] = steered
    f[EstimateField.LAST_FIX_T] = -np.inf
    if heading_source is not None:
        f[EstimateField.HEADING_SOURCE] = heading_source
    if switch_speed_mps is not None:
        f[EstimateField.SWITCH_SPEED] = switch_speed_mps
    return Estimates(eta, np.zeros_like(eta), f, np.ascontiguousarray(nomoto_params))


@njit(cache=True, inline="always")
def predict(est, t, row):
    """Move row's estimate to time t (see the module's docstring)."""
    eta, nu, f = est.eta, est.nu, est.f
    age = t - f[EstimateField.T, row]
    if age <= 0.0:
        return
    psi0 = eta[row, 2]
    if f[EstimateField.STEERED, row]:
        k, tau = nomoto(est.nomoto[:, row], max(nu[row, 0], 1.0))
        r_ss, r0 = k * f[EstimateField.HANDLEBAR_RAD, row], nu[row, 2]
        decay = math.exp(-age / tau)
        eta[row, 2] += r_ss * age + (r0 - r_ss) * tau * (1.0 - decay)
        nu[row, 2] = r_ss + (r0 - r_ss) * decay
    mid = 0.5 * (psi0 + eta[row, 2])
    eta[row, 0] += nu[row, 0] * math.cos(mid) * age
    eta[row, 1] += nu[row, 0] * math.sin(mid) * age
    f[EstimateField.T, row] = t


@njit(cache=True, inline="always")
def take_fix(est, plane, t, row, lon_e7, lat_e7, speed_cms, heading_deg, imu_deg):
    """A fix (an answer's position, speed, GPS course and IMU heading; imu_deg < 0: none)
    replaces position, heading (from the row's source) and speed; a steered row's yaw rate
    stays the prediction, corrected by the heading it missed by."""
    predict(est, t, row)
    eta, nu, f = est.eta, est.nu, est.f
    x, y = geodetic_to_ned(plane, lat_e7 / 1e7, lon_e7 / 1e7)
    source = f[EstimateField.HEADING_SOURCE, row]
    use_gps = imu_deg < 0 or source == HEADING_GPS or (
        source == HEADING_SWITCHED and speed_cms >= 100.0 * f[EstimateField.SWITCH_SPEED, row])
    heading = math.radians(heading_deg if use_gps else imu_deg)
    if f[EstimateField.STEERED, row]:
        miss = (heading - eta[row, 2] + math.pi) % (2 * math.pi) - math.pi
        since = t - f[EstimateField.LAST_FIX_T, row]
        if 0.0 < since < 2.0:
            nu[row, 2] += YAW_RATE_GAIN * miss / since
        f[EstimateField.LAST_FIX_T, row] = t
    eta[row, 0], eta[row, 1], eta[row, 2] = x, y, heading
    nu[row, 0] = speed_cms / 100.0
