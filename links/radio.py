"""2.4 GHz Wi-Fi between small boats: which datagrams arrive, and when.

The model of notes/link-model.md, evaluated for each datagram when it is sent:
    two-ray path loss over sea water (antenna heights, vertical polarisation, roughness)
    -> link budget (power, gains, a lumped excess loss) + slow shadowing (AR(1) in dB)
       + a Gilbert-Elliott blockage state (bursts of a few dB more loss)
    -> fast Rician fading per 802.11 attempt, correlated in time (coherence time from the
       relative speed, so the attempts of one retry train are not independent draws)
    -> packet error per attempt from SNR (logistic fits of ns-3's error models, scaled to the
       frame length) -> up to `attempts` unicast attempts
    -> latency: host time plus the 802.11g DCF time of the attempts used.
Calibrated defaults reproduce the thesis's range test (6.2.2.2): no loss inside ~100 m,
~3.5 % on its course reaching 140 m, 6.4 ms mean response time. Two simpler models are
selectable per link for comparison: a range disc with i.i.d. drops (MOOS-IvP uFldNodeComms)
and fixed loss and latency.

Randomness: one numpy Generator per link (spawned by the caller from the run's SeedSequence),
split in two (normals, uniforms), each drawn in blocks; a datagram takes the draws of the
802.11 attempts it makes, from its own link only: a link's decisions do not depend on what
other links do.

One datagram is decided by the compiled `transmit_one` over the links' tables (the networked
loop decides a step's datagrams in compiled code); `RadioLinks.transmit` is its Python face
for a batch, one datagram per link.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np
from numba import njit
from pydantic import BaseModel, ConfigDict, Field

from links.table import Fields

C_LIGHT = 299_792_458.0
SEA_PERMITTIVITY = complex(70.0, -29.5)  # sea water at 2.4 GHz, sigma ~ 4 S/m
THERMAL_NOISE_DBM_HZ = -174.0
# Logistic fits of ns-3's NistErrorRateModel for a 100-byte MPDU: (SNR50 dB, width dB).
PER_FITS = {"erp_ofdm_6mbps": (2.65, 0.26), "dsss_1mbps": (-5.34, 0.46)}
PER_REF_BYTES = 100
# What a UDP payload becomes on the air: 802.11 MAC header 24, LLC/SNAP 8, IPv4 20, UDP 8, FCS 4.
MPDU_OVERHEAD_BYTES = 64
# 802.11g DCF timing (us): DIFS, slot, SIFS, ACK, and the contention window bounds.
DIFS_US, SLOT_US, SIFS_US, ACK_US = 28.0, 9.0, 10.0, 50.0
CW_MIN, CW_MAX = 15, 1023
CLARKE = 0.423  # coherence time ~ 0.423 wavelength / speed (Clarke's model)


class LinkParams(BaseModel):
    """One link's radio; defaults are the calibration of notes/link-model.md."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    model: Literal["wifi", "disc", "fixed"] = Field(
        "wifi", description="wifi: two-ray over sea water, fading and 802.11 retries; disc: every "
        "datagram within range_m; fixed: drop_pct and latency_ms")
    # wifi
    frequency_hz: float = Field(2.437e9, gt=0, description="channel 6")
    tx_power_dbm: float = Field(16.0, description="wifi: transmit power")
    tx_gain_dbi: float = Field(2.0, description="wifi: transmit antenna gain")
    rx_gain_dbi: float = Field(0.0, description="wifi: receive antenna gain")
    antenna_height_a_m: float = Field(
        1.0, gt=0, description="wifi: one end's antenna above the sea")
    antenna_height_b_m: float = Field(1.0, gt=0, description="wifi: the other end's")
    wave_height_sigma_m: float = Field(0.0, ge=0, description="surface roughness, std dev")
    excess_loss_db: float = Field(
        21.8, description="antenna efficiency, hull and rider blockage, interference")
    noise_figure_db: float = Field(7.0, description="wifi: the receiver's noise figure")
    bandwidth_hz: float = Field(
        20e6, gt=0, description="wifi: the channel's width (its thermal noise)")
    shadowing_sigma_db: float = Field(1.0, ge=0, description="wifi: slow fading, 1 sigma")
    shadowing_tau_s: float = Field(2.0, gt=0, description="wifi: its correlation time")
    rician_k_db: float = Field(15.0, description="wifi: fast fading's Rician K factor")
    blockage_fraction: float = Field(
        0.04, ge=0, lt=1, description="wifi: share of the time the line of sight is blocked (a "
        "wave, the rider)")
    blockage_mean_s: float = Field(1.5, gt=0, description="wifi: a blockage's mean length")
    blockage_loss_db: float = Field(3.0, ge=0, description="wifi: extra loss while blocked")
    per_model: Literal["erp_ofdm_6mbps", "dsss_1mbps"] = Field(
        "erp_ofdm_6mbps", description="wifi: packet errors of 802.11g ERP-OFDM at 6 Mb/s or "
        "802.11b DSSS at 1 Mb/s")
    attempts: int = Field(7, ge=1, le=16, description="unicast attempts in all (ns-3: 7)")
    host_delay_ms: float = Field(2.365, ge=0, description="one-way host time, fixed part")
    host_jitter_mean_ms: float = Field(0.35, ge=0, description="one-way, Gamma(k=2) mean")
    # disc
    range_m: float = Field(
        100.0, gt=0, description="disc: every datagram within this range is delivered")
    # disc and fixed
    drop_pct: float = Field(
        0.0, ge=0, le=100, description="disc and fixed: this share of the datagrams is lost")
    latency_ms: float = Field(5.0, ge=0, description="disc and fixed: one-way latency")
    # any model
    outages_s: list[tuple[float, float]] = Field(
        [], description="[start, end] windows of simulated time in which nothing gets through")


@dataclass
class Delivery:
    """What happened to each datagram of one transmit call (arrays of the same length)."""

    delivered: np.ndarray  # bool
    latency_s: np.ndarray  # one-way, meaningful where delivered
    attempts: np.ndarray  # 802.11 attempts made
    rssi_dbm: np.ndarray  # received power of the first attempt (nan for disc/fixed)
    snr_db: np.ndarray


# -- one datagram, compiled -------------------------------------------------------------------
@njit(cache=True)
def two_ray_db(d, h_a, h_b, frequency_hz, wave_sigma):
    """Two-ray path loss over sea water, vertical polarisation (notes/link-model.md)."""
    d = max(d, 0.1)
    lam = C_LIGHT / frequency_hz
    # Squares as products throughout: x ** 2 compiles to x * x, but is pow() in Python.
    d_direct = math.sqrt(d * d + (h_a - h_b) * (h_a - h_b))
    d_reflect = math.sqrt(d * d + (h_a + h_b) * (h_a + h_b))
    grazing = math.atan((h_a + h_b) / d)
    s, c = math.sin(grazing), math.cos(grazing)
    root = np.sqrt(SEA_PERMITTIVITY - c * c)
    # gamma = (eps s - root) / (eps s + root), divided out by hand: numba's complex division
    # differs from CPython's in the last bit (links.compiled: the same results either way)
    num, den = SEA_PERMITTIVITY * s - root, SEA_PERMITTIVITY * s + root
    den2 = den.real * den.real + den.imag * den.imag
    gamma = complex((num.real * den.real + num.imag * den.imag) / den2,
                    (num.imag * den.real - num.real * den.imag) / den2)
    rough = 2.0 * math.pi * wave_sigma * s / lam
    roughness = math.exp(-2.0 * rough * rough)
    phase = np.exp(-2j * math.pi / lam * (d_reflect - d_direct))
    spread = lam / (4 * math.pi * d_direct)
    field = abs(1.0 + roughness * gamma * (d_direct / d_reflect) * phase)
    gain = spread * spread * field * field
    return -10.0 * math.log10(gain)


@njit(cache=True)
def per_of_attempt(snr_db, snr50_db, width_db, size_bytes):
    """PER of one attempt: logistic in SNR (PER_FITS), scaled to the frame length L:
    PER_L = 1 - (1 - PER_ref)^(L / L_ref)."""
    z = min(max((snr_db - snr50_db) / width_db, -60.0), 60.0)
    per_ref = 1.0 / (1.0 + math.exp(z))
    return 1.0 - (1.0 - per_ref) ** (size_bytes / PER_REF_BYTES)


@njit(cache=True)
def frame_us(size_bytes):
    """ERP-OFDM 6 Mb/s airtime: 20 us preamble, 24 bits per 4 us symbol, 6 us extension."""
    bits = 16 + 8 * size_bytes + 6
    return 20.0 + 4.0 * math.ceil(bits / 24.0) + 6.0


@njit(cache=True)
def coherence_s(speed_mps, frequency_hz):
    """Channel coherence time at a relative speed (Clarke): ~10 ms at 5 m/s."""
    return CLARKE * C_LIGHT / frequency_hz / max(abs(speed_mps), 0.1)


def _elementwise(fn, *args):
    out = np.vectorize(fn, otypes=[float])(*args)
    return out[()] if out.ndim == 0 else out


def two_ray_path_loss_db(d, h_a, h_b, frequency_hz=2.437e9, wave_sigma=0.0):
    """two_ray_db elementwise."""
    return _elementwise(two_ray_db, d, h_a, h_b, frequency_hz, wave_sigma)


def packet_error_rate(snr_db, snr50_db, width_db, size_bytes=PER_REF_BYTES):
    """per_of_attempt elementwise."""
    return _elementwise(per_of_attempt, snr_db, snr50_db, width_db, size_bytes)


def frame_time_us(size_bytes):
    return _elementwise(frame_us, size_bytes)


def coherence_time_s(speed_mps, frequency_hz=2.437e9):
    return _elementwise(coherence_s, speed_mps, frequency_hz)


# Loss against range is counted in bins of RANGE_BIN_M (metrics' loss_pct_by_range, the links
# plot, the calibration bench), RANGE_BINS of them to start with (a longer range adds bins).
RANGE_BIN_M = 10
RANGE_BINS = 32


def range_bin_label(b: int) -> str:
    """Bin b's name in loss_pct_by_range: its range in metres, "40-50"."""
    return f"{b * RANGE_BIN_M}-{(b + 1) * RANGE_BIN_M}"


# Draws: a datagram takes a normal (shadowing) and three uniforms (blockage, host jitter x2),
# and each 802.11 attempt made two normals (its complex fading) and two uniforms (success,
# backoff). Normals and uniforms come from two generators of the link's own, each into a ring
# of draws kept a block ahead: a link's decisions depend on its own traffic only.
DATAGRAMS_AHEAD = 32  # a link's datagrams in one step never exhaust its rings
BASE_NORMALS, BASE_UNIFORMS = 1, 3
NORMALS_PER_ATTEMPT = UNIFORMS_PER_ATTEMPT = 2


class LinkParam(Fields):
    """A link's radio, derived from its LinkParams, one column per link."""

    KIND = "-", "WIFI, DISC or FIXED"
    FREQ = "Hz", "carrier frequency"
    H_A = "m", "antenna height at one end"
    H_B = "m", "antenna height at the other end"
    WAVE = "m", "sea surface roughness, std dev"
    BUDGET = "dBm", "tx power + gains - excess loss"
    NOISE_DBM = "dBm", "noise floor: thermal + bandwidth + noise figure"
    SHADOW_SIGMA = "dB", "shadowing std dev"
    SHADOW_TAU = "s", "shadowing correlation time"
    LOS_AMP = "-", "Rician line-of-sight amplitude, sqrt(K / (K + 1))"
    SCATTER_AMP = "-", "Rician scattered amplitude, sqrt(1 / (K + 1))"
    BLOCK_PI = "-", "fraction of time blocked (Gilbert-Elliott)"
    BLOCK_MEAN = "s", "mean blockage duration"
    BLOCK_LOSS = "dB", "extra loss while blocked"
    SNR50 = "dB", "SNR of 50 % packet error (logistic fit)"
    PER_WIDTH = "dB", "width of the logistic packet-error fit"
    ATTEMPTS = "-", "unicast 802.11 attempts in all"
    HOST_MS = "ms", "one-way host time, fixed part"
    JITTER_MS = "ms", "one-way host jitter, Gamma(k=2) mean"
    RANGE_M = "m", "disc model: range"
    DROP = "-", "disc and fixed models: drop probability"
    FIXED_LATENCY_S = "s", "disc and fixed models: one-way latency"


class LinkState(Fields):
    """A link's channel between datagrams, one column per link."""

    LAST_T = "s", "when the link last carried a datagram (-inf: never)"
    SHADOW_DB = "dB", "slow shadowing, AR(1)"
    BLOCKED = "0/1", "the blockage state"
    FADING_RE = "-", "fast fading, real part of the scattered component"
    FADING_IM = "-", "fast fading, imaginary part"


class Ring(Fields):
    """Where each link's rings of draws are read, and how many draws are left."""

    NORMAL_HEAD = "-", "next normal to read"
    NORMAL_LEFT = "-", "normals left"
    UNIFORM_HEAD = "-", "next uniform to read"
    UNIFORM_LEFT = "-", "uniforms left"


class RadioTables(NamedTuple):
    """What transmit_one takes (RadioLinks.tables)."""

    p: np.ndarray  # LinkParam
    s: np.ndarray  # LinkState
    ring: np.ndarray  # Ring
    normals: np.ndarray  # (links, ring size): each link's normals
    uniforms: np.ndarray  # (links, ring size): each link's uniforms
    outages: np.ndarray  # (links, windows, 2): [start, end] s of each outage, NaN: none


WIFI, DISC, FIXED = 0, 1, 2


@njit(cache=True, inline="always")
def _wifi(radio, k, t, d, v, size, attempts, n0, u0, u_block):
    """The Wi-Fi model's fate of one datagram on link k (see transmit_one): shadowing,
    blockage, two-ray path loss, then 802.11 attempts on fast fading until one gets through;
    (delivered, latency s, attempts used, RSSI dBm, SNR dB of the first attempt)."""
    n_ring, u_ring = radio.normals.shape[1], radio.uniforms.shape[1]
    delivered = False
    gap = t - radio.s[LinkState.LAST_T, k]  # inf for a link's first datagram
    # Slow shadowing, AR(1) in dB with correlation time shadow_tau.
    a = math.exp(-gap / radio.p[LinkParam.SHADOW_TAU, k])
    shadow = a * radio.s[LinkState.SHADOW_DB, k] + math.sqrt(1 - a * a) \
        * radio.p[LinkParam.SHADOW_SIGMA, k] * radio.normals[k, n0]
    radio.s[LinkState.SHADOW_DB, k] = shadow
    # Blockage: a two-state Markov chain in continuous time (Gilbert-Elliott).
    pi = radio.p[LinkParam.BLOCK_PI, k]
    rate = (1.0 / radio.p[LinkParam.BLOCK_MEAN, k]) / max(1.0 - pi, 1e-12)
    decay = math.exp(-rate * gap)
    p_bad = pi + (1 - pi) * decay if radio.s[LinkState.BLOCKED, k] else pi * (1 - decay)
    blocked = u_block < p_bad
    radio.s[LinkState.BLOCKED, k] = blocked
    freq = radio.p[LinkParam.FREQ, k]
    path_loss = two_ray_db(d, radio.p[LinkParam.H_A, k], radio.p[LinkParam.H_B, k], freq,
                           radio.p[LinkParam.WAVE, k])
    mean_rx = radio.p[LinkParam.BUDGET, k] - path_loss + shadow \
        - blocked * radio.p[LinkParam.BLOCK_LOSS, k]
    # Fast fading: the scattered part is complex Gaussian, AR(1) with the coherence time.
    coherence = coherence_s(v, freq)
    frame = frame_us(size)
    los, scatter = radio.p[LinkParam.LOS_AMP, k], radio.p[LinkParam.SCATTER_AMP, k]
    noise = radio.p[LinkParam.NOISE_DBM, k]
    snr50, width = radio.p[LinkParam.SNR50, k], radio.p[LinkParam.PER_WIDTH, k]
    g = complex(radio.s[LinkState.FADING_RE, k], radio.s[LinkState.FADING_IM, k])
    rho = math.exp(-gap / coherence)
    dcf_us = 0.0
    used = 0
    for n in range(attempts):
        na = n0 + BASE_NORMALS + NORMALS_PER_ATTEMPT * n
        ua = u0 + BASE_UNIFORMS + UNIFORMS_PER_ATTEMPT * n
        w = complex(radio.normals[k, na % n_ring],
                    radio.normals[k, (na + 1) % n_ring]) / math.sqrt(2.0)
        g = rho * g + math.sqrt(1 - rho * rho) * w
        amplitude = abs(los + scatter * g)
        power = amplitude * amplitude
        snr = mean_rx + 10 * math.log10(max(power, 1e-12)) - noise
        if n == 0:
            snr0 = snr
        per = per_of_attempt(snr, snr50, width, size)
        cw = min(CW_MAX, (CW_MIN + 1) * 2 ** n - 1)
        backoff = math.floor(radio.uniforms[k, (ua + 1) % u_ring] * (cw + 1)) * SLOT_US
        dcf_us += DIFS_US + backoff + frame + SIFS_US + ACK_US
        used += 1
        if radio.uniforms[k, ua % u_ring] >= per:
            delivered = True
            break
        rho = math.exp(-(DIFS_US + frame + SIFS_US + ACK_US) * 1e-6 / coherence)
    radio.s[LinkState.FADING_RE, k], radio.s[LinkState.FADING_IM, k] = g.real, g.imag
    # Host time: fixed part plus Gamma(k=2) jitter, as the sum of two exponentials.
    jitter_ms = -0.5 * radio.p[LinkParam.JITTER_MS, k] * (
        math.log1p(-radio.uniforms[k, (u0 + 1) % u_ring])
        + math.log1p(-radio.uniforms[k, (u0 + 2) % u_ring]))
    latency = (radio.p[LinkParam.HOST_MS, k] + jitter_ms) / 1000.0 + dcf_us * 1e-6
    rssi = snr0 + noise
    return delivered, latency, used, rssi, snr0


@njit(cache=True, inline="always")
def transmit_one(radio, k, t, d, v, payload_bytes):
    """Decide the fate of one UDP datagram sent at t on link k, d m apart at relative speed v:
    (delivered, one-way latency s, attempts, RSSI dBm, SNR dB). radio: RadioLinks.tables.
    The frame on the air adds MPDU_OVERHEAD_BYTES to the payload. delivered is -1 when the
    link's draws ran out (RadioLinks.refill was not called).

    The tables are read through their tuple (radio.p[LinkParam.FIELD, k]) into scalars, not
    bound to names: see links.compiled on reference counting.
    """
    attempts = int(radio.p[LinkParam.ATTEMPTS, k])
    if radio.ring[Ring.NORMAL_LEFT, k] < BASE_NORMALS + NORMALS_PER_ATTEMPT * attempts or \
            radio.ring[Ring.UNIFORM_LEFT, k] < BASE_UNIFORMS + UNIFORMS_PER_ATTEMPT * attempts:
        return -1, 0.0, 0, np.nan, np.nan
    n0, u0 = radio.ring[Ring.NORMAL_HEAD, k], radio.ring[Ring.UNIFORM_HEAD, k]
    n_ring, u_ring = radio.normals.shape[1], radio.uniforms.shape[1]
    size = payload_bytes + MPDU_OVERHEAD_BYTES
    kind = int(radio.p[LinkParam.KIND, k])
    u_block = radio.uniforms[k, u0]
    delivered, latency, used = False, radio.p[LinkParam.FIXED_LATENCY_S, k], 1
    rssi = snr0 = np.nan
    if kind == DISC:
        delivered = d <= radio.p[LinkParam.RANGE_M, k] and u_block >= radio.p[LinkParam.DROP, k]
    elif kind == FIXED:
        delivered = u_block >= radio.p[LinkParam.DROP, k]
    else:
        delivered, latency, used, rssi, snr0 = _wifi(radio, k, t, d, v, size, attempts, n0, u0,
                                                     u_block)
    # The draws this datagram took: its own, and those of the attempts the Wi-Fi model made.
    tried = used if kind == WIFI else 0
    taken_n = BASE_NORMALS + NORMALS_PER_ATTEMPT * tried
    taken_u = BASE_UNIFORMS + UNIFORMS_PER_ATTEMPT * tried
    radio.ring[Ring.NORMAL_HEAD, k] = (n0 + taken_n) % n_ring
    radio.ring[Ring.NORMAL_LEFT, k] -= taken_n
    radio.ring[Ring.UNIFORM_HEAD, k] = (u0 + taken_u) % u_ring
    radio.ring[Ring.UNIFORM_LEFT, k] -= taken_u
    for j in range(radio.outages.shape[1]):
        if radio.outages[k, j, 0] <= t <= radio.outages[k, j, 1]:
            delivered = False
    radio.s[LinkState.LAST_T, k] = t
    return int(delivered), latency, used, rssi, snr0


@njit(cache=True)
def _transmit_batch(radio, links, t, d, v, size, delivered, latency, attempts, rssi, snr):
    for j in range(links.size):
        delivered[j], latency[j], attempts[j], rssi[j], snr[j] = transmit_one(
            radio, links[j], t, d[j], v[j], size[j])


class RadioLinks:
    """The channels of L links (index 0..L-1) and their state between datagrams."""

    def __init__(self, params: list[LinkParams], generators: list[np.random.Generator]):
        if len(params) != len(generators):
            raise ValueError("one generator per link")
        self.params = params
        self.n = len(params)
        a = max(p.attempts for p in params) if params else 1
        col = lambda name: np.array([getattr(p, name) for p in params], dtype=float)  # noqa: E731
        p = self.p = LinkParam.zeros(self.n)
        p[LinkParam.KIND] = [("wifi", "disc", "fixed").index(x.model) for x in params]
        p[LinkParam.FREQ], p[LinkParam.WAVE] = col("frequency_hz"), col("wave_height_sigma_m")
        p[LinkParam.H_A], p[LinkParam.H_B] = col("antenna_height_a_m"), col("antenna_height_b_m")
        p[LinkParam.BUDGET] = col("tx_power_dbm") + col("tx_gain_dbi") + col("rx_gain_dbi") \
            - col("excess_loss_db")
        p[LinkParam.NOISE_DBM] = THERMAL_NOISE_DBM_HZ + 10 * np.log10(col("bandwidth_hz")) \
            + col("noise_figure_db")
        p[LinkParam.SHADOW_SIGMA] = col("shadowing_sigma_db")
        p[LinkParam.SHADOW_TAU] = col("shadowing_tau_s")
        k_lin = 10 ** (col("rician_k_db") / 10)
        p[LinkParam.LOS_AMP] = np.sqrt(k_lin / (k_lin + 1))
        p[LinkParam.SCATTER_AMP] = np.sqrt(1 / (k_lin + 1))
        p[LinkParam.BLOCK_PI] = col("blockage_fraction")
        p[LinkParam.BLOCK_MEAN] = col("blockage_mean_s")
        p[LinkParam.BLOCK_LOSS] = col("blockage_loss_db")
        fits = np.array([PER_FITS[x.per_model] for x in params]).reshape(-1, 2)
        p[LinkParam.SNR50], p[LinkParam.PER_WIDTH] = fits[:, 0], fits[:, 1]
        p[LinkParam.ATTEMPTS] = col("attempts")
        p[LinkParam.HOST_MS] = col("host_delay_ms")
        p[LinkParam.JITTER_MS] = col("host_jitter_mean_ms")
        p[LinkParam.RANGE_M], p[LinkParam.DROP] = col("range_m"), col("drop_pct") / 100.0
        p[LinkParam.FIXED_LATENCY_S] = col("latency_ms") / 1000.0
        windows = max([len(x.outages_s) for x in params], default=0)
        self.outages = np.full((self.n, windows, 2), np.nan)
        for k, x in enumerate(params):
            if x.outages_s:
                self.outages[k, :len(x.outages_s)] = x.outages_s
        self.s = LinkState.zeros(self.n)
        self.s[LinkState.LAST_T] = -np.inf
        # Each link's generator gives two: one for its normals, one for its uniforms.
        self.gens = [g.spawn(2) for g in generators]
        # Each ring is two blocks; a block is DATAGRAMS_AHEAD datagrams of `a` attempts.
        self.normal_block = DATAGRAMS_AHEAD * (BASE_NORMALS + NORMALS_PER_ATTEMPT * a)
        self.uniform_block = DATAGRAMS_AHEAD * (BASE_UNIFORMS + UNIFORMS_PER_ATTEMPT * a)
        self.normals = np.zeros((self.n, 2 * self.normal_block))
        self.uniforms = np.zeros((self.n, 2 * self.uniform_block))
        self.ring = Ring.zeros(self.n, dtype=np.int64)
        self.tables = RadioTables(self.p, self.s, self.ring, self.normals, self.uniforms,
                                  self.outages)  # what transmit_one takes
        # refill's work list: each ring's draws, its head and left (views), block, generator
        self._rings = ((self.normals, self.ring[Ring.NORMAL_HEAD], self.ring[Ring.NORMAL_LEFT],
                        self.normal_block, 0, np.random.Generator.standard_normal),
                       (self.uniforms, self.ring[Ring.UNIFORM_HEAD],
                        self.ring[Ring.UNIFORM_LEFT], self.uniform_block, 1,
                        np.random.Generator.random))
        self.refill()

    @property
    def blocked(self) -> np.ndarray:
        return self.s[LinkState.BLOCKED].astype(bool)

    def refill(self) -> None:
        """Draw a block ahead into every ring with a block or less left. A ring's write
        position (head + left) moves a whole block at a time: a block never wraps."""
        for rows, head, left, block, which, draw in self._rings:
            for k in np.flatnonzero(left <= block).tolist():
                start = int(head[k] + left[k]) % rows.shape[1]
                draw(self.gens[k][which], out=rows[k, start:start + block])
                left[k] += block

    def transmit(self, links, t: float, distance_m, relative_speed_mps,
                 payload_bytes) -> Delivery:
        """Decide the fate of UDP datagrams sent at time t on `links` (one per link per call;
        call again for a second datagram on the same link). payload_bytes is the UDP payload;
        the frame on the air adds MPDU_OVERHEAD_BYTES."""
        links = np.asarray(links, dtype=np.int64)
        if np.unique(links).size != links.size:
            raise ValueError("one datagram per link per transmit call")
        m = links.size
        each = lambda x, dtype=float: np.ascontiguousarray(  # noqa: E731
            np.broadcast_to(np.asarray(x, dtype), (m,)))
        self.refill()
        out = Delivery(np.zeros(m, np.int64), np.zeros(m), np.zeros(m, np.int64),
                       np.zeros(m), np.zeros(m))
        _transmit_batch(self.tables, links, float(t), each(distance_m),
                        each(relative_speed_mps), each(payload_bytes, np.int64),
                        out.delivered, out.latency_s, out.attempts, out.rssi_dbm, out.snr_db)
        out.delivered = out.delivered.astype(bool)
        return out


def link_generators(seed_sequence: np.random.SeedSequence, n: int) -> list[np.random.Generator]:
    """One independent Generator per link, from the run's SeedSequence."""
    return [np.random.default_rng(s) for s in seed_sequence.spawn(n)]

