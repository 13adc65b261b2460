"""What the controller host knows of the boats it tracks: a Kalman filter per row, from answers.

Each row of the controller's autopilot (a controlled boat or a tracked leader) has a state
s = (x, y, psi, u, r) with its covariance P, an extended Kalman filter. Between fixes the
state is predicted to the moment of steering, and through gaps for as long as they last:
- a controlled boat by the models its controller was tuned on, under the commands it is
  believed to be obeying: the first-order Nomoto model for the yaw rate under the handlebar
  (r -> K delta with time constant T, Eq. 3.26) and the surge model linearised at its speed
  for the speed under the throttle (fleet.autopilot.tuning.surge). The commands believed are
  what was sent, weighted by the chance that it got through (a lost setNav leaves the board
  on the one before; `believe_command`), and idle and centred while the board says its
  failsafe holds. Without the speed model a stale speed winds the speed loop up: over a
  few seconds of lost answers at 50 % loss the follower was driven from 4 to 18 m/s.
- a leader by constant turn rate and velocity: its turn rate is learnt from its headings.
Each fix (an answer's GPS position, speed and heading) describes the boat `fix_age_s` before
it arrived (the GPS's lag and the time since its last fix): the estimate is taken back that
far along its motion, the innovation formed there, and the correction applied now. The
measurements update one at a time (their errors are independent), so no matrix is inverted;
nothing allocates (the controller's compiled functions run without reference counting), the
algebra works in the estimates' scratch rows.

Each answer's heading is the IMU's or the GPS course, as the row's heading source says
(HEADING_SOURCES: the thesis compared the two in Figs. 6.33-6.34 and proposed the IMU at low
speed and the GPS above it). The IMU's heading is expected as its board's sensor fusion
reads it while the boat speeds up or slows down: the accelerometer takes the surge
acceleration a for a pitch d_theta = atan(a / g), the complementary filter (Eqs. 4.16-4.17)
passes it on with a lag, and the tilt compensation (Eqs. 4.18-4.20), levelling the field by
that pitch, leaks the field's vertical part into its forward one. At the magnetic heading
psi_m the heading read is atan2(sin psi_m, cos psi_m cos d_theta + tan(dip) sin d_theta);
not its small-angle form -tan(dip) sin(psi_m) d_theta: tan(dip) d_theta reaches 0.5, and
that form made 8.4 degrees of a 4.6 degree error. The acceleration is the fixes' GPS speeds
differentiated and lagged as the filter lags: the boat's own, not the model's, so that it
holds through an outage.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from fleet.autopilot.tuning import nomoto, surge
from fleet.sim.geo import geodetic_to_ned
from links.board_config import IMU_COMPLEMENTARY_PERMILLE, IMU_PERIOD_MS
from links.table import Fields

# Which heading a fix gives (thesis chapter 4 and 7.2.2): the IMU's (the GPS course when a
# board has none), the GPS course, or the IMU's below a speed and the course above it.
HEADING_SOURCES = ("imu", "gps", "switched")
HEADING_IMU, HEADING_GPS, HEADING_SWITCHED = range(3)
X, Y, PSI, U, R = range(5)  # the filter's state
STATES = 5
PREDICT_STEP_S = 0.1  # a long gap is predicted in steps of at most this
# Measurement errors, 1 sigma, of what changes from one fix to the next: the GPS position's
# and the compass's errors wander slowly (a filter cannot average them away, and lagging
# behind them costs more: with 1 m and 4 degrees a follower's heading lagged its first turn
# and its cross-track error at 0 % loss doubled), the headings are whole degrees, the GPS
# speed has 2 decimals.
SIGMA_POSITION_M = 0.3
SIGMA_HEADING_IMU_RAD = math.radians(1.0)
SIGMA_HEADING_GPS_RAD = math.radians(1.0)
SIGMA_SPEED_MPS = 0.1
# In a turn the tilt-compensated compass is worse: the centripetal acceleration a tilts the
# gravity it levels by, by a / g: the fix's heading is trusted less, COMPASS_TILT_GAIN a / g
# (rad) added to its error. Measured on the follower's boards (loss_study.yaml at 0 and 50 %
# loss, six runs): 1-1.7 degrees rms below 0.02 g, 2.4-3.3 at 0.1-0.2 g, 3.6-5 at 0.2-0.3 g,
# 0.3-0.4 rad per g; 0.5 covers that. 3 (the field's dip, tan 71.5 degrees, on an untilted
# sensor) trusted the model so much that the estimate lagged the turns by 10-20 degrees.
COMPASS_TILT_GAIN = 0.5
G = 9.81
# The IMU's pitch follows the accelerometer's with the complementary filter's time constant,
# the IMU's period times beta / (1 - beta): 0.98 s. Setting off from rest at up to 0.2 g the
# follower's compass read 5.5 degrees off for 3 s; taken as it read, the controller's heading
# was 6 degrees off and the follower overshot its breadcrumbs' line by 6 m (loss_study.yaml,
# seed 11). With the compass expected so (the module's docstring), the heading's rms error
# over the catch-ups of seeds 11-30 fell from 1.51 to 0.62 degrees, its worst from 5.8 to 2.8.
COMPASS_LAG_S = IMU_PERIOD_MS / 1000.0 * IMU_COMPLEMENTARY_PERMILLE / (
    1000.0 - IMU_COMPLEMENTARY_PERMILLE)
MIN_HEADING_SLOPE = 0.2  # a compass that turns less than this with the boat tells little
ACCELERATION_SPACING_S = 0.25  # the GPS speed differentiated over at least this: the
# answers of one period can repeat a fix
# Process noise densities (variance per second): what the models leave out.
Q_POSITION = 0.05  # m^2/s
Q_HEADING = 1e-4  # rad^2/s
Q_SPEED_STEERED, Q_SPEED_LEADER = 0.3, 0.1  # (m/s)^2/s
Q_YAW_RATE_STEERED, Q_YAW_RATE_LEADER = 2e-3, 1e-3  # (rad/s)^2/s
START_SIGMA = (3.0, 3.0, 0.3, 1.0, 0.1)  # before the first fix: what the start pose is worth


class EstimateField(Fields):
    """Per estimated row: its time and what its prediction needs."""

    T = "s", "the time the estimate is for"
    STEERED = "0/1", "a controlled boat: predicted under the commands it is believed to obey"
    HANDLEBAR_RAD = "rad", "the handlebar the board is believed to hold (controlled boats)"
    THROTTLE_PCT = "%", "the throttle the board is believed to hold (controlled boats)"
    FAILSAFE = "0/1", "the board's last answer said its link-loss failsafe holds"
    ENGINE = "0/1", "the board's last answer said its engine runs (off: no thrust, no turn)"
    LAST_FIX_T = "s", "when its last fix came (-inf: none yet)"
    HEADING_SOURCE = "-", "which heading a fix gives: HEADING_SOURCES by index"
    SWITCH_SPEED = "m/s", "switched: the GPS course at and above this speed, the IMU below"
    FIX_AGE = "s", "how old a fix's position is when its answer arrives"
    TAN_DIP = "-", "tan of the Earth's field's dip where the boat is (its compass's error)"
    DECLINATION = "rad", "the Earth's field's declination where the boat is"
    SURGE_ACC = "m/s^2", "the surge acceleration from the fixes' speeds, lagged COMPASS_LAG_S"
    ACC_SPEED = "m/s", "the GPS speed SURGE_ACC was last differentiated from"
    ACC_T = "s", "when SURGE_ACC last moved on (-inf: no speed yet)"


class Estimates(NamedTuple):
    """The estimates of every row."""

    eta: np.ndarray  # (rows, 3): x, y, psi
    nu: np.ndarray  # (rows, 3): u, v (always 0), r
    cov: np.ndarray  # (rows, STATES, STATES): P of (x, y, psi, u, r)
    f: np.ndarray  # EstimateField
    nomoto: np.ndarray  # (3 x NOMOTO_SPEEDS, rows): tuning.nomoto_params of a steered row
    surge: np.ndarray  # (3 x NOMOTO_SPEEDS, rows): tuning.surge_params of a steered row
    scratch: np.ndarray  # (STATES + 2, STATES): a product, a gain and a row


def estimates(start_eta: np.ndarray, nomoto_params: np.ndarray, surge_params: np.ndarray,
              steered: np.ndarray, heading_source: np.ndarray | None = None,
              switch_speed_mps: np.ndarray | None = None, fix_age_s: float = 0.0,
              field_ned_nt: tuple[float, float, float] | None = None) -> Estimates:
    """Estimates starting at the rows' poses at rest; nomoto and surge params (3 x
    NOMOTO_SPEEDS, rows) and steered (rows,) for the controlled boats' rows; each row's
    heading source (an index of HEADING_SOURCES, default the IMU) and switching speed;
    field_ned_nt: the Earth's field where the boats are (None: the IMU's heading taken as it
    reads)."""
    eta = np.array(start_eta, dtype=np.float64)
    f = EstimateField.zeros(eta.shape[0])
    f[EstimateField.STEERED] = steered
    f[EstimateField.LAST_FIX_T] = f[EstimateField.ACC_T] = -np.inf
    if field_ned_nt is not None:
        north, east, down = field_ned_nt
        f[EstimateField.TAN_DIP] = down / math.hypot(north, east)
        f[EstimateField.DECLINATION] = math.atan2(east, north)
    f[EstimateField.FIX_AGE] = fix_age_s
    if heading_source is not None:
        f[EstimateField.HEADING_SOURCE] = heading_source
    if switch_speed_mps is not None:
        f[EstimateField.SWITCH_SPEED] = switch_speed_mps
    cov = np.zeros((eta.shape[0], STATES, STATES))
    cov[:] = np.diag(np.square(START_SIGMA))
    return Estimates(eta, np.zeros_like(eta), cov, f, np.ascontiguousarray(nomoto_params),
                     np.ascontiguousarray(surge_params), np.zeros((STATES + 2, STATES)))


@njit(cache=True, inline="always")
def _propagate_cov(est, row, u, psi, h, decay_u, decay_r, q_speed, q_rate):
    """P <- F P F' + Q h for one prediction step of length h; F, the step's Jacobian, is the
    identity but for x and y on psi and u, psi on r, and the decays of u and r."""
    c, s = math.cos(psi), math.sin(psi)
    xp, xu, yp, yu = -u * s * h, c * h, u * c * h, s * h
    cov, a = est.cov[row], est.scratch
    for k in range(STATES):  # a = F P, by rows
        a[X, k] = cov[X, k] + xp * cov[PSI, k] + xu * cov[U, k]
        a[Y, k] = cov[Y, k] + yp * cov[PSI, k] + yu * cov[U, k]
        a[PSI, k] = cov[PSI, k] + h * cov[R, k]
        a[U, k] = decay_u * cov[U, k]
        a[R, k] = decay_r * cov[R, k]
    for k in range(STATES):  # P = a F', by columns
        cov[k, X] = a[k, X] + xp * a[k, PSI] + xu * a[k, U]
        cov[k, Y] = a[k, Y] + yp * a[k, PSI] + yu * a[k, U]
        cov[k, PSI] = a[k, PSI] + h * a[k, R]
        cov[k, U] = decay_u * a[k, U]
        cov[k, R] = decay_r * a[k, R]
    cov[X, X] += Q_POSITION * h
    cov[Y, Y] += Q_POSITION * h
    cov[PSI, PSI] += Q_HEADING * h
    cov[U, U] += q_speed * h
    cov[R, R] += q_rate * h


@njit(cache=True, inline="always")
def predict(est, t, row):
    """Move row's estimate and its covariance to time t (see the module's docstring)."""
    eta, nu, f = est.eta, est.nu, est.f
    age = t - f[EstimateField.T, row]
    if age <= 0.0:
        return
    steps = math.ceil(age / PREDICT_STEP_S)
    h = age / steps
    steered = f[EstimateField.STEERED, row] != 0.0
    for _ in range(steps):
        psi0, u0 = eta[row, 2], nu[row, 0]
        decay_u = decay_r = 1.0
        if steered:
            k, tau = nomoto(est.nomoto[:, row], max(u0, 1.0))
            u_ss, tau_u = surge(est.surge[:, row], f[EstimateField.THROTTLE_PCT, row], u0)
            r_ss, r0 = k * f[EstimateField.HANDLEBAR_RAD, row], nu[row, 2]
            if not f[EstimateField.ENGINE, row]:
                u_ss = r_ss = 0.0
            decay_r = math.exp(-h / tau)
            eta[row, 2] += r_ss * h + (r0 - r_ss) * tau * (1.0 - decay_r)
            nu[row, 2] = r_ss + (r0 - r_ss) * decay_r
            decay_u = math.exp(-h / tau_u)
            nu[row, 0] = u_ss + (u0 - u_ss) * decay_u
            q_speed, q_rate = Q_SPEED_STEERED, Q_YAW_RATE_STEERED
        else:
            eta[row, 2] += nu[row, 2] * h
            q_speed, q_rate = Q_SPEED_LEADER, Q_YAW_RATE_LEADER
        mid, speed = 0.5 * (psi0 + eta[row, 2]), 0.5 * (u0 + nu[row, 0])
        eta[row, 0] += speed * math.cos(mid) * h
        eta[row, 1] += speed * math.sin(mid) * h
        _propagate_cov(est, row, speed, mid, h, decay_u, decay_r, q_speed, q_rate)
    f[EstimateField.T, row] = t


@njit(cache=True, inline="always")
def _update(est, row, k, innovation, variance):
    """One scalar measurement of state k: innovation z - h(s), its error variance."""
    p, gain, measured = est.cov[row], est.scratch[STATES], est.scratch[STATES + 1]
    denominator = p[k, k] + variance
    for a in range(STATES):
        gain[a] = p[a, k] / denominator
        measured[a] = p[k, a]
    est.eta[row, 0] += gain[X] * innovation
    est.eta[row, 1] += gain[Y] * innovation
    est.eta[row, 2] += gain[PSI] * innovation
    est.nu[row, 0] += gain[U] * innovation
    est.nu[row, 2] += gain[R] * innovation
    for a in range(STATES):
        for b in range(STATES):
            p[a, b] -= gain[a] * measured[b]


@njit(cache=True, inline="always")
def take_fix(est, plane, t, row, lon_e7, lat_e7, speed_cms, heading_deg, imu_deg):
    """A fix (an answer's position, speed, GPS course and IMU heading; imu_deg < 0: none)
    arriving at t, for the boat FIX_AGE earlier."""
    predict(est, t, row)
    eta, nu, f = est.eta, est.nu, est.f
    x, y = geodetic_to_ned(plane, lat_e7 / 1e7, lon_e7 / 1e7)
    source = f[EstimateField.HEADING_SOURCE, row]
    use_gps = imu_deg < 0 or source == HEADING_GPS or (
        source == HEADING_SWITCHED and speed_cms >= 100.0 * f[EstimateField.SWITCH_SPEED, row])
    heading = math.radians(heading_deg if use_gps else imu_deg)
    if use_gps:
        sigma_heading = SIGMA_HEADING_GPS_RAD
    else:
        tilt = COMPASS_TILT_GAIN * abs(nu[row, 0] * nu[row, 2]) / G
        sigma_heading = math.sqrt(SIGMA_HEADING_IMU_RAD * SIGMA_HEADING_IMU_RAD + tilt * tilt)
    # what the estimate says of the moment the fix describes, FIX_AGE ago
    a = f[EstimateField.FIX_AGE, row]
    psi_then = eta[row, 2] - nu[row, 2] * a
    mid = 0.5 * (psi_then + eta[row, 2])
    x_then = eta[row, 0] - nu[row, 0] * math.cos(mid) * a
    y_then = eta[row, 1] - nu[row, 0] * math.sin(mid) * a
    dx, dy, dpsi = eta[row, 0] - x_then, eta[row, 1] - y_then, eta[row, 2] - psi_then
    if f[EstimateField.LAST_FIX_T, row] == -np.inf:  # the first: the fix is the estimate
        eta[row, 0], eta[row, 1], eta[row, 2] = x + dx, y + dy, heading + dpsi
    var_pos = SIGMA_POSITION_M * SIGMA_POSITION_M
    _update(est, row, X, x - (eta[row, 0] - dx), var_pos)
    _update(est, row, Y, y - (eta[row, 1] - dy), var_pos)
    expected, slope = eta[row, 2] - dpsi, 1.0  # the heading read, and its slope in psi
    if not use_gps:  # as the board's fusion reads it (see the module's docstring)
        pitch_error = math.atan(f[EstimateField.SURGE_ACC, row] / G)
        c = math.cos(pitch_error)
        leak = f[EstimateField.TAN_DIP, row] * math.sin(pitch_error)
        declination = f[EstimateField.DECLINATION, row]
        sin_m, cos_m = math.sin(expected - declination), math.cos(expected - declination)
        forward = c * cos_m + leak
        expected = declination + math.atan2(sin_m, forward)
        slope = (c + leak * cos_m) / (forward * forward + sin_m * sin_m)
    miss = (heading - expected + math.pi) % (2 * math.pi) - math.pi
    if slope > MIN_HEADING_SLOPE:
        _update(est, row, PSI, miss / slope, (sigma_heading / slope) ** 2)
    speed = speed_cms / 100.0
    _update(est, row, U, speed - nu[row, 0], SIGMA_SPEED_MPS * SIGMA_SPEED_MPS)
    eta[row, 2] = (eta[row, 2] + math.pi) % (2 * math.pi) - math.pi
    f[EstimateField.LAST_FIX_T, row] = t
    _differentiate_speed(f, t, row, speed)


@njit(cache=True, inline="always")
def _differentiate_speed(f, t, row, speed):
    """SURGE_ACC moved on by a fix's GPS speed arriving at t."""
    since = t - f[EstimateField.ACC_T, row]
    if since < ACCELERATION_SPACING_S:
        return
    if since < np.inf:
        acc = (speed - f[EstimateField.ACC_SPEED, row]) / since
        f[EstimateField.SURGE_ACC, row] += (acc - f[EstimateField.SURGE_ACC, row]) * (
            1.0 - math.exp(-since / COMPASS_LAG_S))
    f[EstimateField.ACC_SPEED, row], f[EstimateField.ACC_T, row] = speed, t


@njit(cache=True, inline="always")
def believe_command(est, row, handlebar_rad, throttle_pct, delivered):
    """A setNav sent to row's board, reaching it with probability delivered: what the board
    is believed to hold from now (idle and centred while its failsafe was last said to hold,
    until a command is believed through)."""
    f = est.f
    if f[EstimateField.FAILSAFE, row]:
        f[EstimateField.HANDLEBAR_RAD, row] = f[EstimateField.THROTTLE_PCT, row] = 0.0
    f[EstimateField.HANDLEBAR_RAD, row] += delivered * (handlebar_rad
                                                        - f[EstimateField.HANDLEBAR_RAD, row])
    f[EstimateField.THROTTLE_PCT, row] += delivered * (throttle_pct
                                                       - f[EstimateField.THROTTLE_PCT, row])
