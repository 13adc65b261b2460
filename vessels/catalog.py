"""Vessel types with documented, sourced parameters.

Each type states the facts it is built from (with the source) and derives the rest:
  - the 6-DOF matrices from the main dimensions (vessels.hull, thesis chapter 2);
  - the surge damping and the jet thrust from the top speed at full throttle and the idle speed
    at 0 % throttle, so that the model reproduces both by construction:
        T_max  = eta_p P / U_max                     (propulsive efficiency eta_p, power P)
        X_uu   = (T_max - X_u U_max) / U_max^2        (steady state at full throttle)
        T_idle = X_u U_idle + X_uu U_idle^2           (steady state at idle)
    where X_u, the linear surge damping, is chosen from the low-speed coast-down time constant
    (m + A11) / X_u.
Sway and yaw damping are chosen per type (stated below) and give the turning circles listed in
docs/vessels.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

from links.board_config import HANDLEBAR_RATE_MDEG_S, MDEG_PER_PULSE, STEERING_LIMIT_DEG
from vessels.hull import Damping3DOF, HullGeometry, Model3DOF, Model6DOF

KNOT = 0.514444  # m/s
HP = 745.7  # W


@njit(cache=True)
def steady_thrust(x_u, x_uu, u):
    """Thrust that holds surge speed u against the surge damping: X_u u + X_uu u |u|."""
    return x_u * u + x_uu * u * abs(u)


@dataclass(frozen=True)
class VesselType:
    name: str
    description: str
    geometry: HullGeometry
    top_speed: float  # m/s at full throttle
    idle_speed: float  # m/s at 0 % throttle, engine running
    engine_power: float  # W
    propulsive_efficiency: float  # jet thrust x speed / shaft power at top speed
    coast_down_tau: float  # s, (m + A11) / X_u
    sway_damping: tuple[float, float]  # Y_v [N s/m], Y_vv [N s^2/m^2]
    yaw_damping: tuple[float, float]  # N_r [N m s], N_rr [N m s^2]
    jet_arm: float  # m, jet aft of the CG
    engine_tau: float  # s, engine and jet lag
    handlebar_max_deg: float
    handlebar_rate_deg_s: float
    deg_per_count: float  # steering sensor resolution
    deadband_counts: float
    nozzle_ratio: float  # nozzle angle per handlebar angle
    planing_speed: float  # m/s, operating point of the autopilot's planing gain set
    sources: tuple[str, ...] = field(default=())

    @cached_property
    def model6(self) -> Model6DOF:
        return Model6DOF.from_geometry(self.geometry)

    @cached_property
    def surge_damping(self) -> tuple[float, float]:
        m11 = self.model6.mass_matrix[0, 0]
        x_u = m11 / self.coast_down_tau
        x_uu = (self.thrust_max - x_u * self.top_speed) / self.top_speed**2
        return x_u, x_uu

    @property
    def thrust_max(self) -> float:
        return self.propulsive_efficiency * self.engine_power / self.top_speed

    @property
    def thrust_idle(self) -> float:
        return float(steady_thrust(*self.surge_damping, self.idle_speed))

    @cached_property
    def model3(self) -> Model3DOF:
        x_u, x_uu = self.surge_damping
        damping = Damping3DOF(
            d_lin=(x_u, self.sway_damping[0], self.yaw_damping[0]),
            d_quad=(x_uu, self.sway_damping[1], self.yaw_damping[1]),
        )
        return Model3DOF.from_6dof(self.model6, damping, munk_factor=0.0)

    @property
    def contact_mass(self) -> float:
        """Mass pymunk uses in hull contacts: rigid body plus the mean surge/sway added mass."""
        m_a = np.diag(self.model6.m_a)
        return self.geometry.mass + 0.5 * (m_a[0] + m_a[1])

    @property
    def contact_moment(self) -> float:
        """Yaw inertia pymunk uses in contacts: I_zz + A66."""
        return float(self.model6.mass_matrix[5, 5])

    def hull_outline(self) -> list[tuple[float, float]]:
        """Waterline polygon in the body frame (x forward, y starboard), CG at the origin.

        A pointed bow over the forward quarter, a square transom: convex, as pymunk needs.
        """
        half_l, half_b = self.geometry.length / 2.0, self.geometry.beam / 2.0
        shoulder = half_l - 0.25 * self.geometry.length
        return [(half_l, 0.0), (shoulder, half_b), (-half_l, half_b),
                (-half_l, -half_b), (shoulder, -half_b)]


RESCUERUNNER = VesselType(
    name="rescuerunner",
    description="Rescuerunner, the 3.6 m rescue jet ski of the Swedish Sea Rescue Society",
    geometry=HullGeometry(mass=350.0 + 85.0, length=3.6, beam=1.5, draft=0.3),
    top_speed=40 * KNOT,
    idle_speed=2.1,
    engine_power=140 * HP,
    propulsive_efficiency=0.5,
    coast_down_tau=8.0,
    sway_damping=(1500.0, 500.0),
    yaw_damping=(500.0, 400.0),
    jet_arm=1.5,
    engine_tau=0.5,
    # The handlebar as its Arduino knows it (firmware/core/config.h, links.board_config).
    handlebar_max_deg=float(STEERING_LIMIT_DEG),
    handlebar_rate_deg_s=HANDLEBAR_RATE_MDEG_S / 1000.0,
    deg_per_count=MDEG_PER_PULSE / 1000.0,
    deadband_counts=1.0,
    nozzle_ratio=0.8,
    planing_speed=9.0,
    sources=(
        "thesis 6.1: length 3.6 m, beam 1.5 m, draft 0.3 m, about 350 kg, 140 hp, "
        "top speed about 40 knots, idle speed about 2.1 m/s; rider 85 kg added here",
        "thesis 6.2.1: the IR steering sensor resolves 0.66 degrees of handlebar per count",
        "chosen here: propulsive efficiency 0.5 (typical of small water jets at speed), "
        "8 s coast-down, jet 1.5 m aft of the CG, handlebar +/-30 deg at 45 deg/s, "
        "nozzle 0.8 deg per handlebar deg, planing gains designed at 9 m/s",
    ),
)

EGOBOAT = VesselType(
    name="egoboat",
    description="A 12 m water-jet rescue boat of the kind that carries a Rescuerunner",
    geometry=HullGeometry(mass=12000.0, length=12.0, beam=4.2, draft=0.8, gm_t=1.2, gm_l=15.0),
    top_speed=35 * KNOT,
    idle_speed=3.0,
    engine_power=2 * 330e3,
    propulsive_efficiency=0.5,
    coast_down_tau=20.0,
    sway_damping=(20000.0, 8000.0),
    yaw_damping=(120000.0, 80000.0),
    jet_arm=5.5,
    engine_tau=1.5,
    handlebar_max_deg=30.0,
    handlebar_rate_deg_s=20.0,
    deg_per_count=0.1,
    deadband_counts=2.0,
    nozzle_ratio=1.0,
    planing_speed=10.0,
    sources=(
        "chosen here, typical of 12 m twin water-jet rescue boats: 12 m, beam 4.2 m, "
        "draft 0.8 m, 12 t loaded, 2 x 330 kW, 35 knots, idles at 3 m/s",
        "its helm is a hydraulic nozzle servo: +/-30 deg at 20 deg/s, 0.1 deg resolution",
    ),
)

CATALOG: dict[str, VesselType] = {t.name: t for t in (RESCUERUNNER, EGOBOAT)}
