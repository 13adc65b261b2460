"""Line-of-sight guidance of one vessel: LOS angle, its continuous unwrap, speed from the
turn angle (thesis 3.2.2-3.2.4 and appendix A). Compiled; callable from Python on floats."""

from __future__ import annotations

import math

from numba import njit

from links.compiled import hypot

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap_pi(angle):
    """Smallest signed angle, in [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


@njit(cache=True)
def los_angle(dx, dy):
    """Eq. 3.6: psi_d = atan2(dy, dx) toward a target dx north, dy east: heading from north,
    clockwise, in (-pi, pi]."""
    return math.atan2(dy, dx)


@njit(cache=True)
def unwrap(accumulation, previous, current):
    """The continuous angle after a new wrapped sample (thesis 3.2.3, appendix A).

    Appendix A tracks the quadrant of the previous and the current atan2 value and adds or
    removes 2 pi at the quadrant-2/3 crossing; its sixteen branches reduce to one rule:
    accumulate the smallest signed difference between consecutive samples.
    """
    return accumulation + wrap_pi(current - previous)


@njit(cache=True)
def orbit_course(x, y, cx, cy, radius, width):
    """The course that keeps a vessel on a clockwise circle of radius about (cx, cy): the
    tangent, turned toward the circle by atan((d - radius) / width) (a vector field, as in
    Nelson et al. 2007): inward from outside, outward from inside, and from the centre of a
    circle of radius 0 a loop as tight as the vessel turns."""
    gamma = math.atan2(y - cy, x - cx)  # bearing of the vessel from the centre
    return gamma + 0.5 * math.pi + math.atan((hypot(x - cx, y - cy) - radius) / width)


@njit(cache=True)
def turn_angle(ax, ay, bx, by):
    """alpha_k of Eq. 3.7: the angle between legs (ax, ay) and (bx, by), in [0, pi].

    Eq. 3.7 as printed takes z_k = [x_k, y_k], the absolute position of the waypoint, as the first
    vector; the angle the boat has to turn is the one between the incoming leg
    z_k = p_k - p_{k-1} and the outgoing leg z_{k+1} = p_{k+1} - p_k, which is used here.
    """
    return math.atan2(abs(ax * by - ay * bx), ax * bx + ay * by)


@njit(cache=True)
def gaussian_speed(alpha, v_min, v_max, sigma):
    """Eq. 3.12: v(alpha) = v_min + (v_max - v_min) exp(-alpha^2 / sigma^2)."""
    return v_min + (v_max - v_min) * math.exp(-(alpha * alpha) / (sigma * sigma))
