"""Hull dynamics after thesis chapter 2 and Fossen (2011).

Symbols (thesis Tables 2.1-2.3): eta = [x, y, z, phi, theta, psi] pose in NED,
nu = [u, v, w, p, q, r] body-frame velocity, tau = [X, Y, Z, K, M, N] forces and moments.

    M nu_dot + C(nu) nu + D(nu) nu + g(eta) = tau        (Eq. 2.10)
    M = M_RB + M_A,  C = C_RB + C_A

The 6-DOF matrices are built here once per vessel type. The 3-DOF model that the world steps
(surge, sway, yaw; thesis Table 2.5) takes its coefficients from them by selecting the DOFs
(0, 1, 5), and evaluates the same Coriolis terms in closed form for many vessels at once; a
test checks the closed form against the 6-DOF matrices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from links.table import Fields

RHO_SEA = 1025.0  # sea water density, kg/m^3
G = 9.81  # m/s^2
DOF3 = (0, 1, 5)  # surge, sway, yaw within the 6-DOF vectors


def skew(a: np.ndarray) -> np.ndarray:
    """S(a) of Eq. 2.17: S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def rigid_body_inertia(m: float, length: float, beam: float) -> np.ndarray:
    """Diagonal inertia tensor I_0 about the CG (Eqs. 2.12-2.15), products of inertia zero.

    The thesis treats the hull as a half cylinder of radius r = beam/2 and length L. Its printed
    Eqs. 2.13-2.14 are garbled (I_xx reads (1/2 - 1/2 - 16/(9 pi^2)) m r^2, which is negative),
    so roll and pitch use the half-cylinder values about the CG they were taken from:
    I_xx = (1/2 - 16/(9 pi^2)) m r^2, I_yy = (1/4 - 16/(9 pi^2)) m r^2 + m L^2/12;
    I_zz = m r^2/4 + m L^2/12 as printed (Eq. 2.15).
    """
    r = beam / 2.0
    k = 16.0 / (9.0 * np.pi**2)
    i_xx = (0.5 - k) * m * r**2
    i_yy = (0.25 - k) * m * r**2 + m * length**2 / 12.0
    i_zz = 0.25 * m * r**2 + m * length**2 / 12.0
    return np.diag([i_xx, i_yy, i_zz])


def rigid_body_mass(m: float, inertia: np.ndarray) -> np.ndarray:
    """M_RB of Eq. 2.11 with the body origin at the CG (r_G = 0)."""
    out = np.zeros((6, 6))
    out[:3, :3] = m * np.eye(3)
    out[3:, 3:] = inertia
    return out


def added_mass_strip_theory(m: float, length: float, draft: float, half_beam: float,
                            rho: float = RHO_SEA) -> np.ndarray:
    """M_A = diag(A11 ... A66) from strip theory, thesis Eqs. 2.25-2.34.

    a = draft (submerged depth of the half-ellipse section), b = half the beam at the waterline.
    Every term is the integral over the length L of the 2-D section coefficients of
    Eqs. 2.25-2.27. Where the printed result lost the factor pi of those integrands
    (Eqs. 2.29, 2.32, 2.33 print L rho a^2 / 2 and L^3 rho a^2 / 24) the integral itself is used:
    A22 = pi rho a^2 L / 2 and the x^2-weighted integrals pi rho (.)^2 L^3 / 24. A55 weighs the
    heave section A33^2D (b) as Eq. 2.32 states. The small end-strip terms a^3 m / 30 and
    b^3 m / 30 are kept as printed.
    """
    a, b = draft, half_beam
    a11 = 0.05 * m  # Eq. 2.28
    a22 = 0.5 * np.pi * rho * a**2 * length  # Eq. 2.29
    a33 = 0.5 * np.pi * rho * b**2 * length  # Eq. 2.30
    a44 = np.pi * rho * (b**2 - a**2) ** 2 * length / 16.0  # Eq. 2.31
    a55 = a**3 * m / 30.0 + np.pi * rho * b**2 * length**3 / 24.0  # Eq. 2.32
    a66 = b**3 * m / 30.0 + np.pi * rho * a**2 * length**3 / 24.0  # Eq. 2.33
    return np.diag([a11, a22, a33, a44, a55, a66])


def coriolis_rigid_body(m: float, inertia: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_RB(nu) of Eq. 2.16 with r_G = 0 (Fossen's velocity-independent parametrisation)."""
    nu2 = nu[3:]
    out = np.zeros((6, 6))
    out[:3, :3] = m * skew(nu2)
    out[3:, 3:] = -skew(inertia @ nu2)
    return out


def coriolis_added_mass(m_a: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_A(nu) of Eq. 2.21 for a general added-mass matrix M_A = [[A11, A12], [A21, A22]]."""
    a11, a12 = m_a[:3, :3], m_a[:3, 3:]
    a21, a22 = m_a[3:, :3], m_a[3:, 3:]
    nu1, nu2 = nu[:3], nu[3:]
    s1 = skew(a11 @ nu1 + a12 @ nu2)
    s2 = skew(a21 @ nu1 + a22 @ nu2)
    out = np.zeros((6, 6))
    out[:3, 3:] = -s1
    out[3:, :3] = -s1
    out[3:, 3:] = -s2
    return out


def restoring_matrix(m: float, waterplane_area: float, gm_t: float, gm_l: float,
                     rho: float = RHO_SEA) -> np.ndarray:
    """G of Eq. 2.43: diag(0, 0, rho g A_wp, rho g V GM_T, rho g V GM_L, 0), with V = m / rho."""
    volume = m / rho
    return np.diag([0.0, 0.0, rho * G * waterplane_area, rho * G * volume * gm_t,
                    rho * G * volume * gm_l, 0.0])


@dataclass(frozen=True)
class HullGeometry:
    """The main dimensions the 6-DOF matrices are built from (SI units)."""

    mass: float  # kg, hull plus payload
    length: float  # m, waterline length
    beam: float  # m
    draft: float  # m
    gm_t: float = 0.5  # transverse metacentric height, m
    gm_l: float = 3.0  # longitudinal metacentric height, m

    @property
    def block_coefficient(self) -> float:
        """C_B = displaced volume / (L B T), the volume from the mass."""
        return self.mass / RHO_SEA / (self.length * self.beam * self.draft)


@dataclass(frozen=True)
class Model6DOF:
    """The chapter-2 matrices of one vessel type."""

    m: float
    inertia: np.ndarray
    m_rb: np.ndarray
    m_a: np.ndarray
    g: np.ndarray

    @classmethod
    def from_geometry(cls, geo: HullGeometry) -> Model6DOF:
        inertia = rigid_body_inertia(geo.mass, geo.length, geo.beam)
        waterplane_area = 0.25 * np.pi * geo.length * geo.beam  # elliptic waterplane
        return cls(
            m=geo.mass,
            inertia=inertia,
            m_rb=rigid_body_mass(geo.mass, inertia),
            m_a=added_mass_strip_theory(geo.mass, geo.length, geo.draft, geo.beam / 2.0),
            g=restoring_matrix(geo.mass, waterplane_area, geo.gm_t, geo.gm_l),
        )

    @property
    def mass_matrix(self) -> np.ndarray:
        return self.m_rb + self.m_a

    def coriolis(self, nu: np.ndarray) -> np.ndarray:
        """C(nu) = C_RB(nu) + C_A(nu), Eq. 2.24."""
        return coriolis_rigid_body(self.m, self.inertia, nu) + coriolis_added_mass(self.m_a, nu)


# Hoerner's 2-D cross-flow drag coefficient of a ship section against half-beam over draft,
# B/(2T) (Hoerner 1965, as digitised by Leite et al. 1998, Applied Ocean Research 20).
HOERNER_B_2T = (0.0109, 0.1766, 0.3530, 0.4519, 0.4728, 0.4929, 0.4933, 0.5585, 0.6464, 0.8336,
                0.9880, 1.3081, 1.6392, 1.8600, 2.3129, 2.6000, 3.0088, 3.4508, 3.7379, 4.0031)
HOERNER_CD = (1.9661, 1.9657, 1.8976, 1.7872, 1.5837, 1.2786, 1.2108, 1.0836, 0.9986, 0.8796,
              0.8284, 0.7599, 0.6914, 0.6571, 0.6307, 0.5962, 0.5868, 0.5859, 0.5599, 0.5593)


def hoerner_cross_flow_cd(beam: float, draft: float) -> float:
    """The section drag coefficient of the cross-flow drag integral (flat beyond the data)."""
    return float(np.interp(beam / (2.0 * draft), HOERNER_B_2T, HOERNER_CD))


def clarke_lift_derivatives(length: float, beam: float, draft: float,
                            block_coefficient: float) -> np.ndarray:
    """Linear sway-yaw derivatives (Y_v', Y_r', N_v', N_r') of Clarke, Gedling and Hine (1983,
    Trans. RINA 125), the regression of rotating-arm and PMM tests quoted in Fossen (2011, 7.1).

    Prime system: Y_v' = Y_v / (rho/2 L^2 U), Y_r' and N_v' over rho/2 L^3 U,
    N_r' over rho/2 L^4 U. They are total hydrodynamic derivatives measured on towed models:
    they hold the linearised added-mass Coriolis and Munk terms, so a model that uses them cuts
    C_A's coupling (Model3DOF.added_coriolis = 0).
    """
    s = np.pi * (draft / length) ** 2
    b_t, b_l = beam / draft, beam / length
    return -s * np.array([1.0 + 0.4 * block_coefficient * b_t,
                          -0.5 + 2.2 * b_l - 0.08 * b_t,
                          0.5 + 2.4 * draft / length,
                          0.25 + 0.039 * b_t - 0.56 * b_l])


def fin_lift_derivatives(area_lift_slope: float, arm: float, length: float) -> np.ndarray:
    """(Y_v', Y_r', N_v', N_r') of a fin of area A and lift slope C_L_alpha (their product in
    m^2 per radian) `arm` metres aft of the CG: it meets the flow at -(v - arm r) / U, so
    Y = -rho/2 A C_L_alpha U (v - arm r) and N = -arm Y."""
    k = area_lift_slope
    return np.array([-k / length**2, k * arm / length**3, k * arm / length**3,
                     -k * arm**2 / length**4])


def lift_coefficients(primes: np.ndarray, length: float, rho: float = RHO_SEA) -> np.ndarray:
    """Dimensional (Y_uv [kg/m], Y_ur [kg], N_uv [kg], N_ur [kg m]) of prime derivatives: the
    force and moment per unit speed, Y = |u| (Y_uv v + Y_ur r), N = |u| (N_uv v + N_ur r)."""
    q = 0.5 * rho
    return primes * np.array([q * length**2, q * length**3, q * length**3, q * length**4])


@dataclass(frozen=True)
class Damping3DOF:
    """Surge resistance, sway-yaw damping and lift (relative velocities u_r, v_r, r):
        X = -X_u u_r - X_uu |u_r| u_r
        Y = -Y_v v_r + |u_r| (Y_uv v_r + Y_ur r) + Y_fin - (rho/2 T C_d) int |g| g dx
        N = -N_r r + |u_r| (N_uv v_r + N_ur r) + N_fin - (rho/2 T C_d) int x |g| g dx
    with g = v_r + x r the cross-flow at x along the length, and the fin's lift of the same
    form as the hull's.
    The lift terms grow with speed (Clarke's derivatives, a stern fin); the integrals over the
    length are Fossen's cross-flow drag (2011, 6.4), evaluated in closed form for a uniform
    section; Y_v and N_r are what damps the hull at rest. A planing hull rises as it speeds
    up: between the volumetric Froude numbers 1 (displacement) and 3 (planing) its running
    draft falls linearly to planing_draft of the draft at rest, and with it the hull's lift
    (as the draft squared, Clarke's pi (T/L)^2) and its cross-flow drag (as the draft); the
    stern fin stays wetted."""

    surge: tuple[float, float]  # X_u [N s/m], X_uu [N s^2/m^2]
    at_rest: tuple[float, float]  # Y_v [N s/m], N_r [N m s]
    lift: tuple[float, float, float, float]  # Y_uv [kg/m], Y_ur [kg], N_uv [kg], N_ur [kg m]
    fin: tuple[float, float, float, float]  # the stern fin's, the same four
    cross_flow: float  # rho/2 T C_d [kg/m^2]
    length: float  # m, of the cross-flow integral
    froude_per_speed: float  # s/m: 1 / sqrt(g V^(1/3))
    planing_draft: float = 1.0  # running draft planing / draft at rest


@dataclass(frozen=True)
class Model3DOF:
    """Coefficients of the surge-sway-yaw model, selected from a Model6DOF.

    mass_diag = diag of (M_RB + M_A) at DOFs (0, 1, 5); m_rb_diag and m_a_diag the two parts.
    added_coriolis is the share of C_A(nu_r) nu_r kept: 1 all of it, 0 none. It scales all
    four of C_A's surge/sway-yaw entries together, so C(nu) stays skew-symmetric and the
    Coriolis forces do no work. Damping3DOF's lift derivatives, measured on towed models, hold
    the linearised added-mass terms already: the catalog cuts C_A (0), as Fossen's Otter model
    (PythonVehicleSimulator) does.
    """

    m_rb_diag: np.ndarray
    m_a_diag: np.ndarray
    damping: Damping3DOF
    added_coriolis: float = 0.0

    @classmethod
    def from_6dof(cls, model: Model6DOF, damping: Damping3DOF,
                  added_coriolis: float = 0.0) -> Model3DOF:
        idx = np.array(DOF3)
        return cls(
            m_rb_diag=np.diag(model.m_rb)[idx].copy(),
            m_a_diag=np.diag(model.m_a)[idx].copy(),
            damping=damping,
            added_coriolis=added_coriolis,
        )

    @property
    def mass_diag(self) -> np.ndarray:
        return self.m_rb_diag + self.m_a_diag


class Hull(Fields):
    """The 3-DOF hull coefficients the compiled step reads, one column per vessel."""

    M11 = "kg", "m + A11: surge mass"
    M22 = "kg", "m + A22: sway mass"
    M66 = "kg m^2", "I_zz + A66: yaw inertia"
    COR_X = "kg", "m + f A22: the Coriolis surge force per v_r r (f: the share of C_A kept)"
    COR_Y = "kg", "m + f A11: the centripetal sway force per u_r r"
    COR_N = "kg", "f (A22 - A11): the Munk moment per u_r v_r"
    X_U = "N s/m", "linear surge damping"
    X_UU = "N s^2/m^2", "quadratic surge damping"
    Y_V = "N s/m", "sway damping at rest"
    N_R = "N m s", "yaw damping at rest"
    Y_UV = "kg/m", "sway lift per speed and sway velocity (Clarke, stern fin)"
    Y_UR = "kg", "sway lift per speed and yaw rate"
    N_UV = "kg", "yaw moment per speed and sway velocity"
    N_UR = "kg m", "yaw moment per speed and yaw rate"
    FIN_Y_UV = "kg/m", "the stern fin's sway lift per speed and sway velocity"
    FIN_Y_UR = "kg", "the stern fin's sway lift per speed and yaw rate"
    FIN_N_UV = "kg", "the stern fin's yaw moment per speed and sway velocity"
    FIN_N_UR = "kg m", "the stern fin's yaw moment per speed and yaw rate"
    CROSS_FLOW = "kg/m^2", "rho/2 T C_d: the cross-flow drag's section factor"
    LENGTH = "m", "length of the cross-flow integral"
    FROUDE_PER_SPEED = "s/m", "1 / sqrt(g V^(1/3)): the volumetric Froude number per m/s"
    PLANING_DRAFT = "-", "running draft when planing, as a share of the draft at rest"


def hull_table(models: list[Model3DOF]) -> np.ndarray:
    """The Model3DOF coefficients of N vessels as a Hull table."""
    t = Hull.zeros(len(models))
    for i, m in enumerate(models):
        d = m.damping
        t[[Hull.M11, Hull.M22, Hull.M66], i] = m.mass_diag
        (m_rb, _, _), (a11, a22, _), f = m.m_rb_diag, m.m_a_diag, m.added_coriolis
        t[[Hull.COR_X, Hull.COR_Y, Hull.COR_N], i] = m_rb + f * a22, m_rb + f * a11, \
            f * (a22 - a11)
        t[[Hull.X_U, Hull.X_UU], i] = d.surge
        t[[Hull.Y_V, Hull.N_R], i] = d.at_rest
        t[[Hull.Y_UV, Hull.Y_UR, Hull.N_UV, Hull.N_UR], i] = d.lift
        t[[Hull.FIN_Y_UV, Hull.FIN_Y_UR, Hull.FIN_N_UV, Hull.FIN_N_UR], i] = d.fin
        t[[Hull.CROSS_FLOW, Hull.LENGTH], i] = d.cross_flow, d.length
        t[[Hull.FROUDE_PER_SPEED, Hull.PLANING_DRAFT], i] = d.froude_per_speed, d.planing_draft
    return t


@njit(cache=True)
def steady_thrust(x_u, x_uu, u):
    """Thrust that holds surge speed u against the surge damping: X_u u + X_uu u |u|."""
    return x_u * u + x_uu * u * abs(u)


_SIXTH, _TWELFTH, _THIRD = 1.0 / 6.0, 1.0 / 12.0, 1.0 / 3.0  # products, not divisions


@njit(cache=True, inline="always")
def cross_flow_integrals(v, r, length):
    """int |g| g dx and int x |g| g dx over x in [-L/2, L/2], g = v + x r, in closed form.

    Where g keeps its sign along the hull, |g| g = +-g^2 is a polynomial; where it changes sign
    the integral splits at g = 0, and |r| L / 2 > |v| keeps 1/r bounded there."""
    h = 0.5 * length
    bow, stern = v + r * h, v - r * h
    if bow * stern >= 0.0:  # v carries the sign
        l3 = length * length * length
        return (math.copysign(v * v * length + r * r * l3 * _TWELFTH, v),
                abs(v) * r * l3 * _SIXTH)
    s = math.copysign(1.0, bow)
    inv_r = 1.0 / r
    cubes = bow * bow * bow + stern * stern * stern
    quartics = bow * bow * bow * bow + stern * stern * stern * stern
    return s * cubes * _THIRD * inv_r, s * (0.25 * quartics - v * cubes * _THIRD) * inv_r * inv_r


@njit(cache=True, inline="always")
def nu_dot(h, i, u, v, r, u_c, v_c, tau_x, tau_y, tau_n):
    """Body-frame acceleration (u_dot, v_dot, r_dot) of vessel i of hull table h.

    (u_c, v_c) is the ocean current in the body frame. For an irrotational constant current
    the model holds in the relative velocity nu_r = nu - nu_c (Fossen 2011, Property 10.1):
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau, and nu_dot = nu_r_dot + d(nu_c)/dt, where
    the current turns in the body frame: d(nu_c)/dt = (r v_c, -r u_c, 0).
    C(nu) nu for diagonal M, restricted to (u, v, r), is
    [-(m + f A22) v r, (m + f A11) u r, f (A22 - A11) u v] (Eqs. 2.18, 2.23, w = p = q = 0),
    f the share of C_A kept; damping and lift as Damping3DOF says.
    """
    u_r = u - u_c
    v_r = v - v_c
    speed = abs(u_r)
    y_cf, n_cf = cross_flow_integrals(v_r, r, h[Hull.LENGTH, i])
    rise = min(max(0.5 * (speed * h[Hull.FROUDE_PER_SPEED, i] - 1.0), 0.0), 1.0)
    wet = 1.0 - (1.0 - h[Hull.PLANING_DRAFT, i]) * rise  # running draft / draft at rest
    cf = h[Hull.CROSS_FLOW, i] * wet
    hull_lift = speed * wet * wet
    fx = (tau_x - h[Hull.X_U, i] * u_r - h[Hull.X_UU, i] * speed * u_r
          + h[Hull.COR_X, i] * v_r * r)
    fy = (tau_y - h[Hull.COR_Y, i] * u_r * r - h[Hull.Y_V, i] * v_r
          + hull_lift * (h[Hull.Y_UV, i] * v_r + h[Hull.Y_UR, i] * r)
          + speed * (h[Hull.FIN_Y_UV, i] * v_r + h[Hull.FIN_Y_UR, i] * r) - cf * y_cf)
    fn = (tau_n - h[Hull.COR_N, i] * u_r * v_r - h[Hull.N_R, i] * r
          + hull_lift * (h[Hull.N_UV, i] * v_r + h[Hull.N_UR, i] * r)
          + speed * (h[Hull.FIN_N_UV, i] * v_r + h[Hull.FIN_N_UR, i] * r) - cf * n_cf)
    return (fx / h[Hull.M11, i] + r * v_c, fy / h[Hull.M22, i] - r * u_c, fn / h[Hull.M66, i])


class Vertical(Fields):
    """Heave, roll and pitch of the 6-DOF vessels (thesis Eq. 2.10 in DOFs 3-5, uncoupled, with
    the restoring matrix of Eq. 2.43), one column per vessel. The restoring acts toward the
    local wave surface (a long-wave approximation: the hull follows the surface's height and
    slope at its CG), and the boat leans into a turn."""

    SIX_DOF = "0/1", "the vessel moves in heave, roll and pitch"
    M33 = "kg", "m + A33: heave mass"
    M44 = "kg m^2", "I_xx + A44: roll inertia"
    M55 = "kg m^2", "I_yy + A55: pitch inertia"
    C33 = "N/m", "rho g A_wp: heave restoring"
    C44 = "N m/rad", "rho g V GM_T: roll restoring"
    C55 = "N m/rad", "rho g V GM_L: pitch restoring"
    B33 = "N s/m", "heave damping"
    B44 = "N m s/rad", "roll damping"
    B55 = "N m s/rad", "pitch damping"
    BANK = "-", "share of the coordinated-turn heel atan(u r / g) it leans into a turn"


def vertical_column(model: Model6DOF, damping_ratios: tuple[float, float, float],
                    bank: float, six_dof: bool) -> np.ndarray:
    """A Vertical column: masses and restoring from the 6-DOF matrices, damping
    B = 2 zeta sqrt(M C) from the damping ratios of heave, roll and pitch."""
    col = np.zeros(len(Vertical))
    m = np.diag(model.mass_matrix)[2:5]
    c = np.diag(model.g)[2:5]
    col[Vertical.SIX_DOF] = float(six_dof)
    col[[Vertical.M33, Vertical.M44, Vertical.M55]] = m
    col[[Vertical.C33, Vertical.C44, Vertical.C55]] = c
    col[[Vertical.B33, Vertical.B44, Vertical.B55]] = 2 * np.array(damping_ratios) \
        * np.sqrt(m * c)
    col[Vertical.BANK] = bank
    return col


@njit(cache=True, inline="always")
def vertical_step(vp, i, s, dt, zeta, slope_forward, slope_starboard, u, r):
    """Advance vessel i's heave, roll and pitch state s[i] = (z, phi, theta, w, p, q) by dt
    (semi-implicit Euler: it keeps an undamped oscillator's energy). z is down, phi starboard
    down, theta bow up: the surface zeta above the CG pulls the hull up to -zeta, a surface
    rising to starboard rolls it to port, one rising ahead lifts the bow."""
    heel = vp[Vertical.BANK, i] * math.atan(u * r / G)
    targets = (-zeta, heel - slope_starboard, slope_forward)
    for d in range(3):
        m = vp[Vertical.M33 + d, i]
        acc = (vp[Vertical.C33 + d, i] * (targets[d] - s[i, d])
               - vp[Vertical.B33 + d, i] * s[i, 3 + d]) / m
        s[i, 3 + d] += acc * dt
        s[i, d] += s[i, 3 + d] * dt
