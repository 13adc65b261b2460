"""Vessel types with documented, sourced parameters.

Each type states the facts it is built from (with the source) and derives the rest:
  - the 6-DOF matrices from the main dimensions (vessels.hull, thesis chapter 2);
  - the surge damping and the jet from the top speed at full throttle and the idle speed at
    0 % throttle, so that the model reproduces both by construction:
        T_max  = eta_p P / U_max                     (propulsive efficiency eta_p, power P)
        X_uu   = (T_max - X_u U_max) / U_max^2        (steady state at full throttle)
        T_idle = X_u U_idle + X_uu U_idle^2           (steady state at idle)
    where X_u, the linear surge damping, is chosen from the low-speed coast-down time constant
    (m + A11) / X_u. The jet's thrust falls with speed (vessels.waterjet.jet_thrust): its
    nozzle is sized so that the jet leaves at jet_speed_ratio x U_max at full throttle;
  - the sway and yaw lift from Clarke's derivatives of the main dimensions plus a stern fin,
    the cross-flow drag from Hoerner's section coefficient, both falling with the running
    draft as the hull planes (vessels.hull.Damping3DOF).
The turning circles, zig-zags, acceleration and coast-down that follow are measured on the
world by `fleet manoeuvre` (docs/vessels.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from links.board_config import HANDLEBAR_RATE_MDEG_S, MDEG_PER_PULSE, STEERING_LIMIT_DEG
from vessels.hull import (
    RHO_SEA,
    Damping3DOF,
    G,
    HullGeometry,
    Model3DOF,
    Model6DOF,
    clarke_lift_derivatives,
    fin_lift_derivatives,
    hoerner_cross_flow_cd,
    lift_coefficients,
    steady_thrust,
    vertical_column,
)
from vessels.momentum import jet_speed_for, jet_thrust, throttle_for_speed

KNOT = 0.514444  # m/s
HP = 745.7  # W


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
    damping_at_rest: tuple[float, float]  # Y_v [N s/m], N_r [N m s]
    stern_fin: tuple[float, float]  # area x lift slope [m^2/rad], metres aft of the CG
    jet_speed_ratio: float  # jet speed / hull speed at full throttle and top speed
    planing_draft: float  # running draft when planing / draft at rest
    jet_arm: float  # m, jet aft of the CG
    engine_tau: float  # s, engine and jet lag
    handlebar_max_deg: float
    handlebar_rate_deg_s: float
    deg_per_count: float  # steering sensor resolution
    deadband_counts: float
    nozzle_ratio: float  # nozzle angle per handlebar angle
    planing_speed: float  # m/s, operating point of the autopilot's planing gain set
    windage: tuple[float, float]  # m^2 above the water: frontal, lateral (rider included)
    # Wind coefficients c_x, c_y, c_n (Fossen 2011, 8.1: X = -q A_F c_x cos(gamma),
    # Y = q A_L c_y sin(gamma), N = q A_L L c_n sin(2 gamma), q = rho_a V_rw^2 / 2)
    wind_coefficients: tuple[float, float, float]
    bank: float  # share of the coordinated-turn heel atan(u r / g) it leans into a turn
    vertical_damping: tuple[float, float, float]  # damping ratios of heave, roll, pitch
    dynamics: str = "3dof"  # "6dof": heave, roll and pitch too
    ais_class: str = "A"  # its AIS transponder: "A" (SOLAS ships) or "B" (small craft)
    ais_ship_type: int = 0  # ITU-R M.1371 ship and cargo type (0: not available)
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
        """Jet thrust at full throttle and top speed."""
        return self.propulsive_efficiency * self.engine_power / self.top_speed

    @property
    def thrust_idle(self) -> float:
        """Jet thrust at 0 % throttle and idle speed."""
        return float(steady_thrust(*self.surge_damping, self.idle_speed))

    @property
    def jet_speed_max(self) -> float:
        """m/s: the jet's speed at full throttle."""
        return self.jet_speed_ratio * self.top_speed

    @property
    def jet_rho_area(self) -> float:
        """rho A_n [kg/m^3 m^2] of the nozzle that gives T_max at top speed."""
        v_j = self.jet_speed_max
        return self.thrust_max / (v_j * (v_j - self.top_speed))

    @property
    def jet_speed_idle(self) -> float:
        """m/s: the jet's speed at 0 % throttle (it holds the idle speed)."""
        return float(jet_speed_for(self.jet_rho_area, self.thrust_idle, self.idle_speed))

    def throttle_holding(self, u: float) -> float:
        """The throttle % (0..100) whose jet holds surge speed u in calm water."""
        pct = throttle_for_speed(*self.surge_damping, self.jet_rho_area, self.jet_speed_idle,
                                 self.jet_speed_max - self.jet_speed_idle, u)
        return min(max(float(pct), 0.0), 100.0)

    @property
    def bollard_pull(self) -> float:
        """N: full-throttle thrust at rest."""
        return float(jet_thrust(self.jet_rho_area, self.jet_speed_max, 0.0))

    @cached_property
    def model3(self) -> Model3DOF:
        g = self.geometry
        hull = clarke_lift_derivatives(g.length, g.beam, g.draft, g.block_coefficient)
        fin = fin_lift_derivatives(*self.stern_fin, g.length)
        damping = Damping3DOF(
            surge=self.surge_damping,
            at_rest=self.damping_at_rest,
            lift=tuple(lift_coefficients(hull, g.length)),
            fin=tuple(lift_coefficients(fin, g.length)),
            cross_flow=0.5 * RHO_SEA * g.draft * hoerner_cross_flow_cd(g.beam, g.draft),
            length=g.length,
            froude_per_speed=1.0 / math.sqrt(G * (g.mass / RHO_SEA) ** (1 / 3)),
            planing_draft=self.planing_draft,
        )
        return Model3DOF.from_6dof(self.model6, damping, added_coriolis=0.0)

    def vertical(self, six_dof: bool) -> np.ndarray:
        """The type's column of a vessels.hull.Vertical table."""
        return vertical_column(self.model6, self.vertical_damping, self.bank, six_dof)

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
        """Waterline polygon in the body frame (x forward, y starboard), CG at the origin."""
        return pointed_outline(self.geometry.length, self.geometry.beam)


def pointed_outline(length: float, beam: float) -> list[tuple[float, float]]:
    """A hull's waterline polygon (x forward, y starboard, about its middle): a pointed bow
    over the forward quarter, a square transom; convex, as pymunk needs."""
    half_l, half_b = length / 2.0, beam / 2.0
    shoulder = half_l - 0.25 * length
    return [(half_l, 0.0), (shoulder, half_b), (-half_l, half_b), (-half_l, -half_b),
            (shoulder, -half_b)]


RESCUERUNNER = VesselType(
    name="rescuerunner",
    description="Rescuerunner, the 3.6 m rescue jet ski of the Swedish Sea Rescue Society",
    geometry=HullGeometry(mass=350.0 + 85.0, length=3.6, beam=1.5, draft=0.3),
    top_speed=40 * KNOT,
    idle_speed=2.1,
    engine_power=140 * HP,
    propulsive_efficiency=0.5,
    coast_down_tau=8.0,
    damping_at_rest=(1500.0, 200.0),
    stern_fin=(0.04, 1.5),
    jet_speed_ratio=1.8,
    planing_draft=0.4,
    jet_arm=1.5,
    engine_tau=0.5,
    # The handlebar as its Arduino knows it (firmware/core/config.h, links.board_config).
    handlebar_max_deg=float(STEERING_LIMIT_DEG),
    handlebar_rate_deg_s=HANDLEBAR_RATE_MDEG_S / 1000.0,
    deg_per_count=MDEG_PER_PULSE / 1000.0,
    deadband_counts=1.0,
    nozzle_ratio=0.8,
    planing_speed=9.0,
    windage=(0.9, 1.6),
    wind_coefficients=(0.7, 0.8, 0.1),
    bank=0.7,
    vertical_damping=(0.3, 0.1, 0.3),
    ais_class="B",
    ais_ship_type=51,
    sources=(
        "the Rescuerunner's published specifications (Rescuerunner AB, Swedish Sea Rescue "
        "Society): length 3.6 m, beam 1.5 m, draft 0.3 m, about 350 kg, 140 hp, about 40 knots; "
        "a rider of 85 kg added here",
        "thesis 6.1: idle speed about 2.1 m/s (its v_min); thesis 6.2: the IR steering sensor "
        "resolves 0.66 degrees of handlebar per count",
        "Clarke, Gedling and Hine (1983): the sway-yaw lift derivatives; Hoerner (1965): the "
        "cross-flow drag coefficient (vessels.hull)",
        "chosen here: propulsive efficiency 0.5 (typical of small water jets at speed), the "
        "jet leaving at 1.8 x the hull's speed at full throttle (a 72 mm nozzle, 5.7 kN bollard "
        "pull), 8 s coast-down, sponsons and pump keel as a stern fin of 0.04 m^2/rad 1.5 m "
        "aft (it runs straight hands off at every speed), running draft 0.4 of the draft at "
        "rest when planing, damping at rest 1500 N s/m and 200 N m s, jet 1.5 m aft of the CG, "
        "handlebar +/-30 deg at 45 deg/s (firmware/core/config.h), nozzle 0.8 deg per "
        "handlebar deg, planing gains designed at 9 m/s",
        "chosen here: windage 0.9 m^2 frontal and 1.6 m^2 lateral with a seated rider, wind "
        "coefficients 0.7, 0.8, 0.1 (within Fossen 2011's ranges 0.5-0.9, 0.7-0.95, "
        "0.05-0.2); a 6-DOF jet ski leans 0.7 of the coordinated-turn heel into a turn (its "
        "rider); damping ratios 0.3, 0.1, 0.3 in heave, roll and pitch; metacentric heights "
        "GM_T 0.5 m and GM_L 3.0 m (vessels.hull.HullGeometry's defaults)",
        "ITU-R M.1371: AIS class B (a small craft's transponder), ship type 51 (search and "
        "rescue vessel)",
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
    damping_at_rest=(20000.0, 60000.0),
    stern_fin=(0.3, 5.0),
    jet_speed_ratio=1.8,
    planing_draft=0.5,
    jet_arm=5.5,
    engine_tau=1.5,
    handlebar_max_deg=30.0,
    handlebar_rate_deg_s=20.0,
    deg_per_count=0.1,
    deadband_counts=2.0,
    nozzle_ratio=1.0,
    planing_speed=10.0,
    windage=(9.0, 28.0),
    wind_coefficients=(0.7, 0.8, 0.1),
    bank=0.3,
    vertical_damping=(0.3, 0.1, 0.3),
    ais_ship_type=51,
    sources=(
        "chosen here, typical of 12 m twin water-jet rescue boats: 12 m, beam 4.2 m, "
        "draft 0.8 m, 12 t loaded, 2 x 330 kW, 35 knots, idles at 3 m/s; keel and skeg as a "
        "stern fin of 0.3 m^2/rad 5 m aft, running draft 0.5 when planing, damping at rest "
        "20 kN s/m and 60 kN m s",
        "Clarke, Gedling and Hine (1983): the sway-yaw lift derivatives; Hoerner (1965): the "
        "cross-flow drag coefficient (vessels.hull)",
        "its helm is a hydraulic nozzle servo: +/-30 deg at 20 deg/s, 0.1 deg resolution",
        "chosen here: windage 9 m^2 frontal, 28 m^2 lateral, wind coefficients 0.7, 0.8, 0.1; "
        "it leans 0.3 of the coordinated-turn heel into a turn (a deep-V hull); damping ratios "
        "0.3, 0.1, 0.3 in heave, roll and pitch; GM_T 1.2 m, GM_L 15 m",
        "ITU-R M.1371: AIS class A, ship type 51 (search and rescue vessel)",
    ),
)

CATALOG: dict[str, VesselType] = {t.name: t for t in (RESCUERUNNER, EGOBOAT)}
