"""The sea the vessels move in: wind with gusts and irregular waves, from the scenario's
`environment:` and its seed (the current is a constant, fleet.config.scenario.current_ned).

Waves: a JONSWAP spectrum (gamma = 1 is Pierson-Moskowitz) from the significant height H_s and
the peak period T_p,
    S(w) = alpha g^2 w^-5 exp(-5/4 (w_p / w)^4) gamma^exp(-(w - w_p)^2 / (2 sigma^2 w_p^2)),
sigma 0.07 below w_p and 0.09 above, summed as N components between 0.5 and 3.5 w_p (one
frequency drawn within each band, so the sea does not repeat), each running in one direction
drawn from the cos-2s spreading law D(theta) ~ cos^2s((theta - theta_0) / 2) about the mean
direction (s = none: long-crested), with a random phase; deep water, k = w^2 / g. The
amplitudes are scaled so that the components' variance is exactly (H_s / 4)^2: over a long
run the elevation's significant height 4 sigma is the one asked for.
    zeta(x, y, t) = sum a_j cos(w_j t - k_j (x cos theta_j + y sin theta_j) + phi_j)
Wind: the mean speed at 10 m from its direction, and gusts along it from the NPD (Froya)
spectrum of ISO 19901-1 / NORSOK N-003 at 10 m,
    S(f) = 320 (U/10)^2 / (1 + f~^n)^(5 / 3n),  f~ = 172 f (U/10)^-3/4,  n = 0.468,
summed as components between 1/600 and 1/2 Hz with random phases (spatially uniform).
Everything is drawn from the scenario's seed: the same seed, the same sea.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from links.table import Fields
from vessels.hull import RHO_SEA, G

if TYPE_CHECKING:  # the catalog's types are only read here
    from vessels.catalog import VesselType

RHO_AIR = 1.225  # kg/m^3
WAVE_BAND = (0.5, 3.5)  # component frequencies, in units of the peak frequency
GUST_BAND_HZ = (1 / 600, 0.5)
NPD_N = 0.468
WAVE_STREAM, WIND_STREAM = 0x5EA, 0x817D  # the seed's streams for the waves and the wind


class WaveComponent(Fields):
    """One column per wave component."""

    AMP = "m", "amplitude a_j"
    OMEGA = "rad/s", "frequency w_j"
    K_X = "rad/m", "wave number k_j cos(theta_j): north component"
    K_Y = "rad/m", "wave number k_j sin(theta_j): east component"
    PHASE = "rad", "phase phi_j"


class GustComponent(Fields):
    """One column per gust component of the wind speed along its mean direction."""

    AMP = "m/s", "amplitude"
    OMEGA = "rad/s", "frequency"
    PHASE = "rad", "phase"


def jonswap(omega: np.ndarray, tp: float, gamma: float) -> np.ndarray:
    """S(w) [m^2 s] up to its level alpha (the caller scales the variance to H_s)."""
    wp = 2 * math.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    peak = gamma ** np.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))
    return G**2 * omega**-5.0 * np.exp(-1.25 * (wp / omega) ** 4) * peak


def npd(f_hz: np.ndarray, u10: float) -> np.ndarray:
    """The NPD (Froya) gust spectrum at 10 m [m^2/s^2 per Hz]."""
    ft = 172.0 * f_hz * (u10 / 10.0) ** -0.75
    return 320.0 * (u10 / 10.0) ** 2 / (1.0 + ft**NPD_N) ** (5.0 / (3.0 * NPD_N))


def _spread(rng: np.random.Generator, n: int, s: float | None) -> np.ndarray:
    """n directions about 0 from the cos-2s law (by its inverse CDF on a fine grid)."""
    if s is None:
        return np.zeros(n)
    grid = np.linspace(-math.pi, math.pi, 4001)
    cdf = np.cumsum(np.cos(grid / 2) ** (2 * s))
    cdf /= cdf[-1]
    return np.interp(rng.random(n), cdf, grid)


@dataclass
class Sea:
    """Wind and waves of one run; waves.shape[1] == 0 means calm water."""

    waves: np.ndarray  # WaveComponent table
    wave_from: float  # rad, where the waves come from
    wind_speed: float  # m/s, mean
    wind_from: float  # rad, where the wind comes from
    gusts: np.ndarray  # GustComponent table
    significant_height: float

    @property
    def calm(self) -> bool:
        return self.waves.shape[1] == 0 and self.wind_speed == 0.0

    @property
    def wave_heading(self) -> tuple[float, float]:
        """(north, east) unit vector the waves run toward."""
        return -math.cos(self.wave_from), -math.sin(self.wave_from)

    def wind_ned(self, t: float) -> tuple[float, float]:
        """The air's velocity (north, east) at time t, gusts included."""
        speed = self.wind_speed + gust(self.gusts, t)
        return -speed * math.cos(self.wind_from), -speed * math.sin(self.wind_from)


def calm_sea() -> Sea:
    return Sea(WaveComponent.zeros(0), 0.0, 0.0, 0.0, GustComponent.zeros(0), 0.0)


def build_sea(env, seed: int) -> Sea:
    """The Sea of a scenario's environment (fleet.config.scenario.Environment) and seed."""
    waves, wind = env.waves, env.wind
    table = WaveComponent.zeros(0)
    if waves.significant_height_m > 0:
        rng = np.random.default_rng([seed, WAVE_STREAM])
        n = waves.components
        wp = 2 * math.pi / waves.peak_period_s
        edges = wp * np.linspace(*WAVE_BAND, n + 1)
        omega = edges[:-1] + rng.random(n) * np.diff(edges)
        gamma = 1.0 if waves.spectrum == "pierson_moskowitz" else waves.gamma
        amp = np.sqrt(2 * jonswap(omega, waves.peak_period_s, gamma) * np.diff(edges))
        amp *= waves.significant_height_m / 4 / math.sqrt(0.5 * np.sum(amp**2))
        theta = math.radians(waves.direction_deg) + math.pi \
            + _spread(rng, n, waves.spreading_s)
        k = omega**2 / G
        table = WaveComponent.zeros(n)
        table[WaveComponent.AMP], table[WaveComponent.OMEGA] = amp, omega
        table[WaveComponent.K_X], table[WaveComponent.K_Y] = k * np.cos(theta), k * np.sin(theta)
        table[WaveComponent.PHASE] = rng.uniform(0, 2 * math.pi, n)
    gusts = GustComponent.zeros(0)
    if wind.speed_mps > 0 and wind.gusts == "npd":
        rng = np.random.default_rng([seed, WIND_STREAM])
        n = wind.components
        edges = np.geomspace(*GUST_BAND_HZ, n + 1)
        f = edges[:-1] + rng.random(n) * np.diff(edges)
        gusts = GustComponent.zeros(n)
        gusts[GustComponent.AMP] = np.sqrt(2 * npd(f, wind.speed_mps) * np.diff(edges))
        gusts[GustComponent.OMEGA] = 2 * math.pi * f
        gusts[GustComponent.PHASE] = rng.uniform(0, 2 * math.pi, n)
    return Sea(table, math.radians(waves.direction_deg), wind.speed_mps,
               math.radians(wind.direction_deg), gusts, waves.significant_height_m)


@njit(cache=True)
def gust(g, t):
    """The gusts' part of the wind speed at time t."""
    out = 0.0
    for j in range(g.shape[1]):
        out += g[GustComponent.AMP, j] * math.cos(g[GustComponent.OMEGA, j] * t
                                                   + g[GustComponent.PHASE, j])
    return out


@njit(cache=True, inline="always")
def wave_at(w, x, y, t):
    """(zeta [m, up], d zeta / dx, d zeta / dy) of the wave table w at (x north, y east, t)."""
    zeta = sx = sy = 0.0
    for j in range(w.shape[1]):
        arg = (w[WaveComponent.OMEGA, j] * t - w[WaveComponent.K_X, j] * x
               - w[WaveComponent.K_Y, j] * y + w[WaveComponent.PHASE, j])
        a = w[WaveComponent.AMP, j]
        s = a * math.sin(arg)
        zeta += a * math.cos(arg)
        sx += w[WaveComponent.K_X, j] * s  # d/dx of a cos(... - k_x x ...)
        sy += w[WaveComponent.K_Y, j] * s
    return zeta, sx, sy


RESYNC_STEPS = 256  # a vessel's phasors are computed afresh this often (and on a long jump)
_C6, _C12, _C20, _C30, _C42, _C56, _C72 = (1 / 6, 1 / 12, 1 / 20, 1 / 30, 1 / 42, 1 / 56,
                                           1 / 72)


@njit(cache=True, inline="always")
def _rotated(c, s, d):
    """(cos, sin) of a + d from those of a, for |d| <= 1: Taylor to d^9, whose error (below
    3e-7 at 1 rad) is below double precision under 0.1 rad, a step's usual turn."""
    d2 = d * d  # the Horner factors are 1/(2*1), 1/(4*3), ... as products, not divisions
    cd = 1.0 - d2 * 0.5 * (1.0 - d2 * _C12 * (1.0 - d2 * _C30 * (1.0 - d2 * _C56)))
    sd = d * (1.0 - d2 * _C6 * (1.0 - d2 * _C20 * (1.0 - d2 * _C42 * (1.0 - d2 * _C72))))
    return c * cd - s * sd, s * cd + c * sd


@njit(cache=True, inline="always")
def wave_following(w, phasor, last, i, x, y, t):
    """wave_at for vessel i, which moves with the world: the cosine and sine of each
    component's phase at its last (x, y, t) are kept (phasor[0 and 1, i, j], last[i] =
    x, y, t, steps since computed afresh) and turned by the phase change since, a rotation
    five times cheaper than a sine and a cosine; afresh every RESYNC_STEPS steps and at the
    first call (last[i, 3] < 0), and a component that would turn by more than 1 rad."""
    dx, dy, dt = x - last[i, 0], y - last[i, 1], t - last[i, 2]
    afresh = last[i, 3] < 0.0 or last[i, 3] >= RESYNC_STEPS
    zeta = sx = sy = 0.0
    for j in range(w.shape[1]):
        turn = (w[WaveComponent.OMEGA, j] * dt - w[WaveComponent.K_X, j] * dx
                - w[WaveComponent.K_Y, j] * dy)
        if afresh or abs(turn) > 1.0:
            arg = (w[WaveComponent.OMEGA, j] * t - w[WaveComponent.K_X, j] * x
                   - w[WaveComponent.K_Y, j] * y + w[WaveComponent.PHASE, j])
            c, s = math.cos(arg), math.sin(arg)
        else:
            c, s = _rotated(phasor[0, i, j], phasor[1, i, j], turn)
        phasor[0, i, j], phasor[1, i, j] = c, s
        a = w[WaveComponent.AMP, j]
        zeta += a * c
        sx += w[WaveComponent.K_X, j] * a * s
        sy += w[WaveComponent.K_Y, j] * a * s
    last[i, 0], last[i, 1], last[i, 2] = x, y, t
    last[i, 3] = 0.0 if afresh else last[i, 3] + 1.0
    return zeta, sx, sy


@njit(cache=True)
def elevations(w, eta, t, out):
    """The surface elevation at every vessel's position (the tracks' wave_elevation)."""
    for i in range(eta.shape[0]):
        out[i] = wave_at(w, eta[i, 0], eta[i, 1], t)[0]


def mean_drift_per_width(sea: Sea, draft: float) -> float:
    """N/m: the second-order mean drift force per metre of a hull's width across the waves,
    sum 1/2 rho g a_j^2 (1 - exp(-2 k_j T))^2: each component reflected in the share of its
    energy flux that runs within the draft T (a wave's energy decays as exp(-2 k z)), as a
    wall reflects it whole (a coarse estimate: long waves pass under a small hull)."""
    w = sea.waves
    if w.shape[1] == 0:
        return 0.0
    k = np.hypot(w[WaveComponent.K_X], w[WaveComponent.K_Y])
    share = (1.0 - np.exp(-2.0 * k * draft)) ** 2
    return float(np.sum(0.5 * RHO_SEA * G * w[WaveComponent.AMP] ** 2 * share))


class SeaParam(Fields):
    """What wind and waves do to each vessel's hull in the horizontal plane."""

    WIND_X = "kg/m", "rho_a/2 c_x A_F: X = -WIND_X V_rw u_rw"
    WIND_Y = "kg/m", "rho_a/2 c_y A_L: Y = -WIND_Y V_rw v_rw"
    WIND_N = "kg", "rho_a c_n A_L L: N = -WIND_N u_rw v_rw"
    DRIFT = "N/m", "the waves' mean drift force per metre of width across them"
    LENGTH = "m", "the width across waves from abeam"
    BEAM = "m", "the width across waves from ahead"


class SeaNow(Fields):
    """The sea of this step, the same for every vessel (one column)."""

    ON = "0/1", "wind or waves"
    WIND_X = "m/s", "the air's velocity, north"
    WIND_Y = "m/s", "the air's velocity, east"
    DRIFT_X = "-", "the waves' run, north component of the unit vector"
    DRIFT_Y = "-", "the waves' run, east component"


def sea_params(types: list[VesselType], sea: Sea) -> np.ndarray:
    t = SeaParam.zeros(len(types))
    for i, vt in enumerate(types):
        (front, side), (c_x, c_y, c_n) = vt.windage, vt.wind_coefficients
        g = vt.geometry
        t[:, i] = [0.5 * RHO_AIR * c_x * front, 0.5 * RHO_AIR * c_y * side,
                   RHO_AIR * c_n * side * g.length, mean_drift_per_width(sea, g.draft),
                   g.length, g.beam]
    return t
