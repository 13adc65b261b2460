"""The thesis's calibration of the IMU stick (4.3), simulated on a board's own chips and fitted.

The procedure, as on land with the engine off: the accelerometer held still on each of its six
faces (offsets from the mean of each axis's +1 g and -1 g readings: a scale error cannot leak
into them), the gyroscope at rest (its offsets are the mean counts), the magnetometer turned
through all orientations. The magnetometer's fit is either the thesis's (Eqs. 4.7-4.12: the
hard-iron offset from each axis's extremes, a per-axis scale to the mean radius) or an
ellipsoid's least-squares fit, which finds the soft-iron matrix's cross terms too (the
default). The declination comes from the World Magnetic Model at the scenario's origin.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from vessels.compass import G_PER_COUNT, Calibration
from vessels.imu import RAW, Imu, ImuParam, ImuState, imu_read, still

FACE_SAMPLES = 250  # 5 s on each face at 50 Hz
GYRO_SAMPLES = 500  # 10 s at rest
MAG_SAMPLES = 1500  # 30 s of turning the stick through all orientations
FACES = ((0.0, -math.pi / 2), (0.0, math.pi / 2), (-math.pi / 2, 0.0), (math.pi / 2, 0.0),
         (0.0, 0.0), (math.pi, 0.0))  # (roll, pitch): x down, x up, y down, y up, z down, z up


@njit(cache=True)
def _hold(it, k, phi, theta, psi, samples, t0, out):
    """The stick held still at (phi, theta, psi) for `samples` reads from t0: counts into
    out (samples, 9)."""
    truth = np.zeros(9)  # a Truth row
    still(phi, theta, psi, truth)
    t = t0
    for j in range(samples):
        imu_read(it, k, t, truth)
        for a in range(9):
            out[j, a] = it.s[k, ImuState.AX + a]
        t += 0.02
    return t


def _readings(imu: Imu, k: int, phi: float, theta: float, psi: float, samples: int,
              t: float) -> tuple[np.ndarray, float]:
    out = np.zeros((samples, 9))
    done = 0
    while done < samples:  # a refill between blocks: the ring holds NOISE_BLOCK ahead
        n = min(32, samples - done)
        t = _hold(imu.tables, k, phi, theta, psi, n, t, out[done:done + n])
        imu.refill()
        done += n
    return out, t


def mag_fit_thesis(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 4.7-4.12 (hard iron at each axis's mid-range, Eq. 4.7 read as (max + min) / 2;
    each axis scaled to the mean of the three half-ranges): (b, W) with W diagonal."""
    hi, lo = m.max(axis=0), m.min(axis=0)
    b = 0.5 * (hi + lo)
    half = 0.5 * (hi - lo)
    return b, np.diag(half.mean() / half)


def mag_fit_ellipsoid(m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares ellipsoid (x - b)^T A (x - b) = 1 through the readings: (b, W) with W the
    symmetric square root of A scaled to keep the readings' mean radius, so that W (m - b)
    lies on a sphere."""
    x, y, z = m.T
    design = np.column_stack([x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z,
                              2 * x, 2 * y, 2 * z])
    coef = np.linalg.lstsq(design, np.ones(len(m)), rcond=None)[0]
    a, bb, c, d, e, f, g, h, i = coef
    quad = np.array([[a, d, e], [d, bb, f], [e, f, c]])
    b = -np.linalg.solve(quad, [g, h, i])
    scale = 1.0 + b @ quad @ b
    shape = quad / scale
    values, vectors = np.linalg.eigh(shape)
    w = vectors @ np.diag(np.sqrt(values)) @ vectors.T
    radius = np.linalg.norm(m - b, axis=1).mean()
    return b, w * radius


def calibrate(board_imu: Imu, k: int, declination_rad: float, method: str = "ellipsoid",
              seed: int | list[int] = 0) -> tuple[Calibration, dict[str, np.ndarray]]:
    """Board k's stick through the procedure (its own chips, on the bench: noise and the
    orientations the magnetometer is turned through drawn from seed; the board's stick is
    left as it was): the fitted constants and the raw readings of each step ('faces',
    'gyro', 'mag') for the pictures."""
    rng = np.random.default_rng(seed)
    imu, k, t = Imu.bench_copy(board_imu, k, rng), 0, 0.0
    faces = []
    for phi, theta in FACES:
        r, t = _readings(imu, k, phi, theta, 0.0, FACE_SAMPLES, t)
        faces.append(r[:, 0:3].mean(axis=0))
    f = np.array(faces) * G_PER_COUNT  # counts to g (Eq. 4.1)
    acc_offset = np.array([0.5 * (f[0, 0] + f[1, 0]), 0.5 * (f[2, 1] + f[3, 1]),
                           0.5 * (f[4, 2] + f[5, 2])])
    gyro, t = _readings(imu, k, 0.0, 0.0, 0.0, GYRO_SAMPLES, t)
    gyro_offset = gyro[:, 3:6].mean(axis=0)
    mag = np.zeros((MAG_SAMPLES, 3))
    for j in range(MAG_SAMPLES):  # uniform orientations (a unit quaternion's Euler angles)
        qw, qx, qy, qz = rng.standard_normal(4)
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        phi = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
        theta = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
        psi = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
        r, t = _readings(imu, k, phi, theta, psi, 1, t)
        mag[j] = r[0, 6:9]
    b, w = (mag_fit_thesis if method == "thesis" else mag_fit_ellipsoid)(mag)
    cal = Calibration(tuple(acc_offset.tolist()), tuple(gyro_offset.tolist()),
                      tuple(b.tolist()), tuple(w.ravel().tolist()), declination_rad,
                      extra={"method": method})
    return cal, {"faces": np.array(faces), "gyro": gyro[:, 3:6], "mag": mag}


def true_constants(imu: Imu, k: int) -> dict[str, np.ndarray]:
    """What the fit should find on board k: its chips' offsets and iron (for tests)."""
    p = imu.tables.p[k]
    soft = p[ImuParam.MAG_SOFT_XX:ImuParam.MAG_SOFT_ZZ + 1].reshape(3, 3)
    return {"hard_iron": p[ImuParam.MAG_HARD_X:ImuParam.MAG_HARD_Z + 1].copy(),
            "soft_iron": soft, "gyro_bias": imu.tables.s[k, ImuState.GYRO_BIAS_X:
                                                         ImuState.GYRO_BIAS_Z + 1].copy(),
            "raw": imu.tables.s[k, RAW].copy()}


def fitted(imu: Imu, boards: list[int], method: str, declination_rad: float,
           seed: int) -> dict[int, Calibration]:
    """The procedure run on each of these boards' sticks (each on its own bench stream,
    drawn from seed and the board's index)."""
    return {k: calibrate(imu, k, declination_rad, method, seed=[seed, k])[0]
            for k in boards}
