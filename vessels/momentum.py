"""A water jet's thrust by momentum theory, and what follows from it: the jet speed for a
thrust, the throttle that holds a speed (the catalog sizes its jets with these; the water jet
of vessels.waterjet runs on them)."""

from __future__ import annotations

import math

from numba import njit

from vessels.hull import steady_thrust


@njit(cache=True)
def jet_thrust(rho_area, jet_speed, u):
    """Momentum thrust of a water jet, T = rho A_n V_j (V_j - u): the flow rho A_n V_j leaves
    the nozzle at V_j and entered at the hull's speed through the water u. At rest it is the
    bollard pull; with the pump slower than the hull it is the intake's drag."""
    return rho_area * jet_speed * (jet_speed - u)


@njit(cache=True)
def jet_speed_for(rho_area, thrust, u):
    """The jet speed V_j > u whose thrust at hull speed u is `thrust` (jet_thrust's root)."""
    return 0.5 * (u + math.sqrt(u * u + 4.0 * thrust / rho_area))


@njit(cache=True)
def throttle_for_speed(x_u, x_uu, rho_area, jet_idle, jet_span, u):
    """The engine throttle % whose steady thrust holds surge speed u against the surge damping
    X_u, X_uu (outside 0..100 when u is beyond idle or top speed)."""
    return 100.0 * (jet_speed_for(rho_area, steady_thrust(x_u, x_uu, u), u) - jet_idle) \
        / jet_span
