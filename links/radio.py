"""2.4 GHz Wi-Fi between small boats: which datagrams arrive, and when.

The model of notes/link-model.md, evaluated for every datagram sent in a step at once:
    two-ray path loss over sea water (antenna heights, vertical polarisation, roughness)
    -> link budget (power, gains, a lumped excess loss) + slow shadowing (AR(1) in dB)
       + a Gilbert-Elliott blockage state (bursts of a few dB more loss)
    -> fast Rician fading per 802.11 attempt, correlated in time (coherence time from the
       relative speed, so the attempts of one retry train are not independent draws)
    -> packet error per attempt from SNR (logistic fits of ns-3's error models, scaled to the
       frame length) -> up to `attempts` unicast attempts (broadcast: one)
    -> latency: host time plus the 802.11g DCF time of the attempts used.
Calibrated defaults reproduce the thesis's range test (6.2.2.2): no loss inside ~100 m,
~3.5 % on its course reaching 140 m, 6.4 ms mean response time. Two simpler models are
selectable per link for comparison: a range disc with i.i.d. drops (MOOS-IvP uFldNodeComms)
and fixed loss and latency.

Randomness: one numpy Generator per link (spawned by the caller from the run's SeedSequence),
drawn in fixed-size blocks, and every datagram takes the same number of draws from its own
link: a link's decisions do not depend on what other links do.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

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
    model: Literal["wifi", "disc", "fixed"] = "wifi"
    # wifi
    frequency_hz: float = Field(2.437e9, gt=0, description="channel 6")
    tx_power_dbm: float = 16.0
    tx_gain_dbi: float = 2.0
    rx_gain_dbi: float = 0.0
    antenna_height_a_m: float = Field(1.0, gt=0)
    antenna_height_b_m: float = Field(1.0, gt=0)
    wave_height_sigma_m: float = Field(0.0, ge=0, description="surface roughness, std dev")
    excess_loss_db: float = Field(
        21.8, description="antenna efficiency, hull and rider blockage, interference")
    noise_figure_db: float = 7.0
    bandwidth_hz: float = Field(20e6, gt=0)
    shadowing_sigma_db: float = Field(1.0, ge=0)
    shadowing_tau_s: float = Field(2.0, gt=0)
    rician_k_db: float = 15.0
    blockage_fraction: float = Field(0.04, ge=0, lt=1)
    blockage_mean_s: float = Field(1.5, gt=0)
    blockage_loss_db: float = Field(3.0, ge=0)
    per_model: Literal["erp_ofdm_6mbps", "dsss_1mbps"] = "erp_ofdm_6mbps"
    attempts: int = Field(7, ge=1, le=16, description="unicast attempts in all (ns-3: 7)")
    host_delay_ms: float = Field(2.365, ge=0, description="one-way host time, fixed part")
    host_jitter_mean_ms: float = Field(0.35, ge=0, description="one-way, Gamma(k=2) mean")
    # disc
    range_m: float = Field(100.0, gt=0)
    # disc and fixed
    drop_pct: float = Field(0.0, ge=0, le=100)
    latency_ms: float = Field(5.0, ge=0)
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


def two_ray_path_loss_db(d, h_a, h_b, frequency_hz=2.437e9, wave_sigma=0.0):
    """Two-ray path loss over sea water, vertical polarisation (notes/link-model.md)."""
    d = np.maximum(np.asarray(d, dtype=np.float64), 0.1)
    lam = C_LIGHT / frequency_hz
    d_direct = np.sqrt(d**2 + (h_a - h_b) ** 2)
    d_reflect = np.sqrt(d**2 + (h_a + h_b) ** 2)
    grazing = np.arctan((h_a + h_b) / d)
    s, c = np.sin(grazing), np.cos(grazing)
    root = np.sqrt(SEA_PERMITTIVITY - c**2)
    gamma = (SEA_PERMITTIVITY * s - root) / (SEA_PERMITTIVITY * s + root)
    roughness = np.exp(-2.0 * (2.0 * np.pi * wave_sigma * s / lam) ** 2)
    phase = np.exp(-2j * np.pi / lam * (d_reflect - d_direct))
    gain = (lam / (4 * np.pi * d_direct)) ** 2 * np.abs(
        1.0 + roughness * gamma * (d_direct / d_reflect) * phase) ** 2
    return -10.0 * np.log10(gain)


def packet_error_rate(snr_db, snr50_db, width_db, size_bytes=PER_REF_BYTES):
    """PER of one attempt: logistic in SNR (PER_FITS), scaled to the frame length L:
    PER_L = 1 - (1 - PER_ref)^(L / L_ref)."""
    z = np.clip((np.asarray(snr_db) - snr50_db) / width_db, -60.0, 60.0)
    per_ref = 1.0 / (1.0 + np.exp(z))
    return 1.0 - (1.0 - per_ref) ** (np.asarray(size_bytes) / PER_REF_BYTES)


def frame_time_us(size_bytes):
    """ERP-OFDM 6 Mb/s airtime: 20 us preamble, 24 bits per 4 us symbol, 6 us extension."""
    bits = 16 + 8 * np.asarray(size_bytes) + 6
    return 20.0 + 4.0 * np.ceil(bits / 24.0) + 6.0


# Draws per datagram: normals for the shadowing and the complex fading of each attempt;
# uniforms for the blockage, the host jitter (two) and each attempt's success and backoff.
def _n_normals(attempts: int) -> int:
    return 1 + 2 * attempts


def _n_uniforms(attempts: int) -> int:
    return 3 + 2 * attempts


BLOCK = 64  # datagrams' worth of draws fetched from a link's generator at a time


class _LinkDraws:
    """Fixed-size blocks of normal and uniform draws from one Generator per link."""

    def __init__(self, generators: list[np.random.Generator], n_normal: int, n_uniform: int):
        self.gens = generators
        n = len(generators)
        self.normal = np.zeros((n, BLOCK, n_normal))
        self.uniform = np.zeros((n, BLOCK, n_uniform))
        self.used = np.full(n, BLOCK)

    def take(self, links: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        for k in links[self.used[links] >= BLOCK]:
            g = self.gens[k]
            self.normal[k] = g.standard_normal(self.normal.shape[1:])
            self.uniform[k] = g.random(self.uniform.shape[1:])
            self.used[k] = 0
        rows = self.used[links]
        self.used[links] += 1
        return self.normal[links, rows], self.uniform[links, rows]


class RadioLinks:
    """The channels of L links (index 0..L-1) and their state between datagrams."""

    def __init__(self, params: list[LinkParams], generators: list[np.random.Generator]):
        if len(params) != len(generators):
            raise ValueError("one generator per link")
        self.params = params
        self.n = len(params)
        a = max(p.attempts for p in params) if params else 1
        self.max_attempts = a
        col = lambda name: np.array([getattr(p, name) for p in params], dtype=float)  # noqa: E731
        self.kind = np.array([("wifi", "disc", "fixed").index(p.model) for p in params])
        self.freq = col("frequency_hz")
        self.h_a, self.h_b = col("antenna_height_a_m"), col("antenna_height_b_m")
        self.wave = col("wave_height_sigma_m")
        self.budget = col("tx_power_dbm") + col("tx_gain_dbi") + col("rx_gain_dbi") \
            - col("excess_loss_db")
        self.noise_dbm = THERMAL_NOISE_DBM_HZ + 10 * np.log10(col("bandwidth_hz")) \
            + col("noise_figure_db")
        self.shadow_sigma, self.shadow_tau = col("shadowing_sigma_db"), col("shadowing_tau_s")
        k_lin = 10 ** (col("rician_k_db") / 10)
        self.los_amp, self.scatter_amp = np.sqrt(k_lin / (k_lin + 1)), np.sqrt(1 / (k_lin + 1))
        self.block_pi, self.block_mean = col("blockage_fraction"), col("blockage_mean_s")
        self.block_loss = col("blockage_loss_db")
        fits = np.array([PER_FITS[p.per_model] for p in params]).reshape(-1, 2)
        self.snr50, self.per_width = fits[:, 0], fits[:, 1]
        self.attempts = col("attempts").astype(int)
        self.host_ms, self.jitter_ms = col("host_delay_ms"), col("host_jitter_mean_ms")
        self.range_m, self.drop = col("range_m"), col("drop_pct") / 100.0
        self.fixed_latency_s = col("latency_ms") / 1000.0
        self.outages = [p.outages_s for p in params]
        # channel state
        self.last_t = np.full(self.n, -np.inf)
        self.shadow_db = np.zeros(self.n)
        self.blocked = np.zeros(self.n, dtype=bool)
        self.fading = np.zeros(self.n, dtype=complex)
        self.draws = _LinkDraws(generators, _n_normals(a), _n_uniforms(a))

    def transmit(self, links, t: float, distance_m, relative_speed_mps, payload_bytes,
                 broadcast=None) -> Delivery:
        """Decide the fate of UDP datagrams sent at time t on `links` (one per link per call;
        call again for a second datagram on the same link). payload_bytes is the UDP payload;
        the frame on the air adds MPDU_OVERHEAD_BYTES."""
        links = np.asarray(links, dtype=np.int64)
        if np.unique(links).size != links.size:
            raise ValueError("one datagram per link per transmit call")
        m = links.size
        per_datagram = lambda x, dtype=float: np.broadcast_to(np.asarray(x, dtype), (m,))  # noqa: E731
        d, v, payload = (per_datagram(x) for x in (distance_m, relative_speed_mps, payload_bytes))
        size = payload + MPDU_OVERHEAD_BYTES
        bcast = None if broadcast is None else per_datagram(broadcast, bool)
        normals, uniforms = self.draws.take(links)
        out = Delivery(np.zeros(m, bool), np.zeros(m), np.zeros(m, np.int64),
                       np.full(m, np.nan), np.full(m, np.nan))
        for kind, fn in ((0, self._wifi), (1, self._disc), (2, self._fixed)):
            sel = self.kind[links] == kind
            if sel.any():
                fn(sel, links[sel], t, d[sel], v[sel], size[sel], normals[sel], uniforms[sel],
                   None if bcast is None else bcast[sel], out)
        for j, k in enumerate(links):
            if any(a <= t <= b for a, b in self.outages[k]):
                out.delivered[j] = False
        self.last_t[links] = t
        return out

    # -- the models ---------------------------------------------------------------------------
    def _disc(self, sel, k, t, d, v, size, normals, uniforms, broadcast, out):
        ok = (d <= self.range_m[k]) & (uniforms[:, 0] >= self.drop[k])
        out.delivered[sel], out.latency_s[sel], out.attempts[sel] = ok, self.fixed_latency_s[k], 1

    def _fixed(self, sel, k, t, d, v, size, normals, uniforms, broadcast, out):
        ok = uniforms[:, 0] >= self.drop[k]
        out.delivered[sel], out.latency_s[sel], out.attempts[sel] = ok, self.fixed_latency_s[k], 1

    def _wifi(self, sel, k, t, d, v, size, normals, uniforms, broadcast, out):
        gap = t - self.last_t[k]  # inf for a link's first datagram
        # Slow shadowing, AR(1) in dB with correlation time shadow_tau.
        a = np.exp(-gap / self.shadow_tau[k])
        self.shadow_db[k] = a * self.shadow_db[k] + np.sqrt(1 - a * a) \
            * self.shadow_sigma[k] * normals[:, 0]
        # Blockage: a two-state Markov chain in continuous time (Gilbert-Elliott).
        leave = 1.0 / self.block_mean[k]
        rate = leave / np.maximum(1.0 - self.block_pi[k], 1e-12)
        decay = np.exp(-rate * gap)
        p_bad = np.where(self.blocked[k], self.block_pi[k] + (1 - self.block_pi[k]) * decay,
                         self.block_pi[k] * (1 - decay))
        self.blocked[k] = uniforms[:, 0] < p_bad
        mean_rx = (self.budget[k] - two_ray_path_loss_db(d, self.h_a[k], self.h_b[k],
                                                         self.freq[k], self.wave[k])
                   + self.shadow_db[k] - self.blocked[k] * self.block_loss[k])
        # Fast fading: the scattered part is complex Gaussian, AR(1) with the coherence time.
        coherence = coherence_time_s(v, self.freq[k])
        frame = frame_time_us(size)
        attempts = self.attempts[k] if broadcast is None else np.where(broadcast, 1,
                                                                       self.attempts[k])
        g = self.fading[k]
        rho = np.exp(-gap / coherence)
        delivered = np.zeros(k.size, bool)
        used = np.zeros(k.size, np.int64)
        dcf_us = np.zeros(k.size)
        first_snr = np.full(k.size, np.nan)
        for n in range(self.max_attempts):
            active = (~delivered) & (n < attempts)
            if not active.any():
                break
            w = (normals[:, 1 + 2 * n] + 1j * normals[:, 2 + 2 * n]) / np.sqrt(2.0)
            g = np.where(active, rho * g + np.sqrt(1 - rho * rho) * w, g)
            power = np.abs(self.los_amp[k] + self.scatter_amp[k] * g) ** 2
            snr = mean_rx + 10 * np.log10(np.maximum(power, 1e-12)) - self.noise_dbm[k]
            if n == 0:
                first_snr = snr
            per = packet_error_rate(snr, self.snr50[k], self.per_width[k], size)
            ok = active & (uniforms[:, 3 + 2 * n] >= per)
            cw = min(CW_MAX, (CW_MIN + 1) * 2**n - 1)
            backoff = np.floor(uniforms[:, 4 + 2 * n] * (cw + 1)) * SLOT_US
            dcf_us += np.where(active, DIFS_US + backoff + frame + SIFS_US + ACK_US, 0.0)
            used += active
            delivered |= ok
            rho = np.exp(-(DIFS_US + frame + SIFS_US + ACK_US) * 1e-6 / coherence)
        self.fading[k] = g
        # Host time: fixed part plus Gamma(k=2) jitter, as the sum of two exponentials.
        jitter_ms = -0.5 * self.jitter_ms[k] * (np.log1p(-uniforms[:, 1])
                                                + np.log1p(-uniforms[:, 2]))
        out.delivered[sel] = delivered
        out.attempts[sel] = used
        out.latency_s[sel] = (self.host_ms[k] + jitter_ms) / 1000.0 + dcf_us * 1e-6
        out.snr_db[sel] = first_snr
        out.rssi_dbm[sel] = first_snr + self.noise_dbm[k]


def link_generators(seed_sequence: np.random.SeedSequence, n: int) -> list[np.random.Generator]:
    """One independent Generator per link, from the run's SeedSequence."""
    return [np.random.default_rng(s) for s in seed_sequence.spawn(n)]


def coherence_time_s(speed_mps, frequency_hz=2.437e9):
    """Channel coherence time at a relative speed (Clarke): ~10 ms at 5 m/s."""
    return CLARKE * C_LIGHT / frequency_hz / np.maximum(np.abs(speed_mps), 0.1)
