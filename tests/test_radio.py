"""The Wi-Fi link model (links/radio.py) against notes/link-model.md."""

import sys
from itertools import pairwise

import numpy as np
import pytest
from conftest import ROOT

from links.radio import (
    LinkParams,
    RadioLinks,
    coherence_time_s,
    frame_time_us,
    link_generators,
    packet_error_rate,
    two_ray_path_loss_db,
)

sys.path.insert(0, str(ROOT / "bench"))
from radio_calibration import run as range_test

pytestmark = pytest.mark.boundscheck  # also run with NUMBA_BOUNDSCHECK=1


def links(params, n=1, seed=0):
    return RadioLinks([params] * n, link_generators(np.random.SeedSequence(seed), n))


def test_two_ray_path_loss_matches_the_hand_computed_table():
    # notes/link-model.md: V pol., 1 m / 1 m antennas over sea water
    d = np.array([100, 120, 140, 200, 300])
    assert two_ray_path_loss_db(d, 1.0, 1.0) == pytest.approx([81.9, 84.7, 87.1, 92.9, 99.7],
                                                             abs=0.05)


def test_beyond_the_crossover_loss_grows_40_db_per_decade():
    pl = two_ray_path_loss_db(np.array([300.0, 3000.0]), 1.0, 1.0)
    assert pl[1] - pl[0] == pytest.approx(40.0, abs=1.0)


def test_packet_error_rate_logistic_and_length_scaling():
    assert packet_error_rate(2.65, 2.65, 0.26) == pytest.approx(0.5)
    assert packet_error_rate(2.65 + 0.26 * np.log(9), 2.65, 0.26) == pytest.approx(0.1)
    # PER_L = 1 - (1 - PER_ref)^(L / L_ref)
    assert packet_error_rate(2.65, 2.65, 0.26, 200) == pytest.approx(0.75)
    assert packet_error_rate(-5.34, -5.34, 0.46) == pytest.approx(0.5)  # DSSS 1 Mb/s fit


def test_timing_figures():
    assert frame_time_us(100) == pytest.approx(166.0)  # ~166 us for 100 B at 6 Mb/s
    assert coherence_time_s(5.0) == pytest.approx(0.0104, rel=0.02)  # ~10 ms at 5 m/s


def loss_at(distance, n=300, n_links=10, seed=0, params=None):
    """Loss rate of n datagrams a link, 3 a second, on n_links independent links."""
    r = links(params or LinkParams(), n=n_links, seed=seed)
    every = np.arange(n_links)
    lost = [~r.transmit(every, k / 3.0, distance, 5.0, 36).delivered for k in range(n)]
    return float(np.mean(lost))


def test_loss_rises_with_range():
    losses = [loss_at(d) for d in (60, 100, 120, 140, 170)]
    assert losses[0] == 0.0 and losses[1] < 0.005
    assert all(a <= b for a, b in pairwise(losses))
    assert losses[-1] > 0.5  # well past the cliff


def test_blockage_bursts_have_the_configured_fraction_and_length():
    """Gilbert-Elliott blockage: 4 % of the time, 1.5 s mean, seen at 3 datagrams a second."""
    r = links(LinkParams(blockage_fraction=0.04, blockage_mean_s=1.5), n=40)
    every = np.arange(40)
    state = []
    for k in range(1500):
        r.transmit(every, k / 3.0, 50.0, 5.0, 36)
        state.append(r.blocked.copy())
    state = np.array(state)  # (time, link)
    assert state.mean() == pytest.approx(0.04, abs=0.01)
    padded = np.concatenate([np.zeros((1, 40)), state, np.zeros((1, 40))]).T.ravel()
    edges = np.diff(padded.astype(int))
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    # a 1.5 s mean sojourn sampled every 1/3 s: geometric with p = 1 - exp(-1/(3 * 1.5))
    expected = 1.0 / (1.0 - np.exp(-1.0 / 4.5))
    assert runs.mean() == pytest.approx(expected, rel=0.15)


def test_link_decisions_are_deterministic_and_independent_of_other_links():
    def decisions(n_links):
        r = links(LinkParams(), n=n_links, seed=42)
        return np.array([r.transmit(np.arange(n_links), k / 3.0, 135.0, 5.0, 36).delivered
                         for k in range(600)])

    a, b, wide = decisions(2), decisions(2), decisions(5)
    assert (a == b).all()
    assert (a == wide[:, :2]).all()  # adding links leaves the first two untouched
    assert not (a[:, 0] == a[:, 1]).all()  # but links are not copies of each other


def test_a_link_takes_its_draws_in_stream_order_across_refills():
    """The fixed model decides on a datagram's first uniform; its datagrams take three each
    (blockage, host jitter twice), so datagram i is decided by the link's uniform 3 i, through
    many refills and wraps of the link's ring."""
    r = links(LinkParams(model="fixed", drop_pct=50), seed=7)
    got = np.array([r.transmit([0], k * 0.3, 50.0, 0.0, 36).delivered[0] for k in range(2000)])
    uniforms = link_generators(np.random.SeedSequence(7), 1)[0].spawn(2)[1].random(6000)
    assert (got == (uniforms[::3] >= 0.5)).all()


def test_disc_and_fixed_models():
    disc = LinkParams(model="disc", range_m=100, drop_pct=10, latency_ms=3)
    assert loss_at(150, params=disc) == 1.0
    assert loss_at(50, params=disc) == pytest.approx(0.10, abs=0.02)
    r = links(disc)
    assert r.transmit([0], 0.0, 50.0, 0.0, 36).latency_s[0] == pytest.approx(0.003)
    fixed = LinkParams(model="fixed", drop_pct=25)
    assert loss_at(5000, params=fixed) == pytest.approx(0.25, abs=0.03)


def test_retries_turn_loss_into_latency():
    one = LinkParams(attempts=1)
    assert loss_at(128, params=one) > loss_at(128) + 0.02
    r = links(LinkParams(), n=10)
    out = [r.transmit(np.arange(10), k / 3.0, 130.0, 5.0, 36) for k in range(300)]
    tries = np.concatenate([o.attempts for o in out])
    lat = np.concatenate([o.latency_s for o in out])
    assert lat[tries > 1].mean() > lat[tries == 1].mean()


def test_the_range_test_lands_near_the_field_figures():
    """20 seeded laps of the thesis's range test course (6.2.2.2)."""
    result = range_test(laps=20, seed=3, command_bytes=13)  # setNav025/050
    assert 2.0 <= result["loss_pct_mean"] <= 6.0  # field: 3.5 %
    assert result["loss_pct_by_range"]["70-80"] == 0.0
    assert result["loss_pct_inside_120m"] < 0.6
    assert result["rtt_ms_mean"] == pytest.approx(6.41, abs=0.6)  # field: 6.41 ms
