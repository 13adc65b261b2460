"""The vessel types reproduce their documented speeds: top speed at full throttle, idle speed."""

import numpy as np
import pytest

from fleet.sim.world import actuation
from vessels.catalog import CATALOG, KNOT, RESCUERUNNER
from vessels.hull import hull_table, nu_dot
from vessels.waterjet import Actuation, Propulsion, propulsion_step


def steady_speed(vt, throttle_pct: float, seconds: float = 200.0) -> float:
    hull = hull_table([vt.model3])
    prop = Propulsion.for_types([vt])
    command = actuation(1, np.ones(1))
    command[Actuation.THROTTLE_PCT] = throttle_pct
    nu = np.zeros(3)
    for _ in range(int(seconds / 0.02)):
        tau = propulsion_step(prop.params, prop.state, 0, 0.02, command, nu[0])
        nu += np.array(nu_dot(hull, 0, *nu, 0.0, 0.0, *tau)) * 0.02
    return float(nu[0])


@pytest.mark.parametrize("name", sorted(CATALOG))
def test_full_throttle_reaches_top_speed(name):
    """All of it: the top potentiometer byte is full throttle (it was 99.15 %, 20.47 m/s of
    the Rescuerunner's 20.58)."""
    vt = CATALOG[name]
    assert steady_speed(vt, 100.0) == pytest.approx(vt.top_speed, rel=1e-4)


@pytest.mark.parametrize("name", sorted(CATALOG))
def test_idle_throttle_gives_idle_speed(name):
    vt = CATALOG[name]
    assert steady_speed(vt, 0.0) == pytest.approx(vt.idle_speed, rel=0.02)


def test_rescuerunner_figures_from_the_thesis():
    rr = RESCUERUNNER
    assert (rr.geometry.length, rr.geometry.beam, rr.geometry.draft) == (3.6, 1.5, 0.3)
    assert rr.top_speed == pytest.approx(40 * KNOT)
    assert rr.idle_speed == 2.1
    assert rr.deg_per_count == 0.66
    assert rr.sources


def test_hull_outline_is_convex_and_the_right_size():
    for vt in CATALOG.values():
        pts = np.array(vt.hull_outline())
        assert np.ptp(pts[:, 0]) == pytest.approx(vt.geometry.length)
        assert np.ptp(pts[:, 1]) == pytest.approx(vt.geometry.beam)
        edges = np.roll(pts, -1, axis=0) - pts
        cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(
            edges, -1, axis=0)[:, 0]
        assert np.all(cross > 0) or np.all(cross < 0)
