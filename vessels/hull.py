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


@dataclass(frozen=True)
class Damping3DOF:
    """Linear plus quadratic damping: D(nu_r) nu_r = d_lin * nu_r + d_quad * |nu_r| * nu_r."""

    d_lin: tuple[float, float, float]  # X_u [N s/m], Y_v [N s/m], N_r [N m s]
    d_quad: tuple[float, float, float]  # X_uu [N s^2/m^2], Y_vv, N_rr [N m s^2]


@dataclass(frozen=True)
class Model3DOF:
    """Coefficients of the surge-sway-yaw model, selected from a Model6DOF.

    mass_diag = diag of (M_RB + M_A) at DOFs (0, 1, 5); m_rb_diag and m_a_diag the two parts.
    munk_factor scales the yaw moment (A22 - A11) u v of C_A. Without the hull's lift terms
    (N_v, Y_r) that moment makes a slender hull directionally unstable; Fossen's Otter model
    (PythonVehicleSimulator) drops it for the same reason. The catalog sets it per type.
    """

    m_rb_diag: np.ndarray
    m_a_diag: np.ndarray
    damping: Damping3DOF
    munk_factor: float = 0.0

    @classmethod
    def from_6dof(cls, model: Model6DOF, damping: Damping3DOF,
                  munk_factor: float = 0.0) -> Model3DOF:
        idx = np.array(DOF3)
        return cls(
            m_rb_diag=np.diag(model.m_rb)[idx].copy(),
            m_a_diag=np.diag(model.m_a)[idx].copy(),
            damping=damping,
            munk_factor=munk_factor,
        )

    @property
    def mass_diag(self) -> np.ndarray:
        return self.m_rb_diag + self.m_a_diag


class Hull(Fields):
    """The 3-DOF hull coefficients the compiled step reads, one column per vessel."""

    M11 = "kg", "m + A11: surge mass"
    M22 = "kg", "m + A22: sway mass"
    M66 = "kg m^2", "I_zz + A66: yaw inertia"
    A11 = "kg", "surge added mass"
    A22 = "kg", "sway added mass"
    X_U = "N s/m", "linear surge damping"
    Y_V = "N s/m", "linear sway damping"
    N_R = "N m s", "linear yaw damping"
    X_UU = "N s^2/m^2", "quadratic surge damping"
    Y_VV = "N s^2/m^2", "quadratic sway damping"
    N_RR = "N m s^2", "quadratic yaw damping"
    MUNK = "-", "share of the Munk moment (A22 - A11) u v kept"


def hull_table(models: list[Model3DOF]) -> np.ndarray:
    """The Model3DOF coefficients of N vessels as a Hull table."""
    t = Hull.zeros(len(models))
    for i, m in enumerate(models):
        t[[Hull.M11, Hull.M22, Hull.M66], i] = m.mass_diag
        t[[Hull.A11, Hull.A22], i] = m.m_a_diag[:2]
        t[[Hull.X_U, Hull.Y_V, Hull.N_R], i] = m.damping.d_lin
        t[[Hull.X_UU, Hull.Y_VV, Hull.N_RR], i] = m.damping.d_quad
        t[Hull.MUNK, i] = m.munk_factor
    return t


@njit(cache=True, inline="always")
def nu_dot(h, i, u, v, r, u_c, v_c, tau_x, tau_y, tau_n):
    """Body-frame acceleration (u_dot, v_dot, r_dot) of vessel i of hull table h.

    (u_c, v_c) is the ocean current in the body frame. For an irrotational constant current
    the model holds in the relative velocity nu_r = nu - nu_c (Fossen 2011, Property 10.1):
    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r = tau, and nu_dot = nu_r_dot + d(nu_c)/dt, where
    the current turns in the body frame: d(nu_c)/dt = (r v_c, -r u_c, 0).
    C(nu) nu for diagonal M, restricted to (u, v, r), is
    [-(m + A22) v r, (m + A11) u r, (A22 - A11) u v] (Eqs. 2.18, 2.23, w = p = q = 0); the
    last term is scaled by the type's Munk factor.
    """
    u_r = u - u_c
    v_r = v - v_c
    fx = tau_x - h[Hull.X_U, i] * u_r - h[Hull.X_UU, i] * abs(u_r) * u_r + h[Hull.M22, i] * v_r * r
    fy = tau_y - h[Hull.Y_V, i] * v_r - h[Hull.Y_VV, i] * abs(v_r) * v_r - h[Hull.M11, i] * u_r * r
    fn = (tau_n - h[Hull.N_R, i] * r - h[Hull.N_RR, i] * abs(r) * r
          - h[Hull.MUNK, i] * (h[Hull.A22, i] - h[Hull.A11, i]) * u_r * v_r)
    return (fx / h[Hull.M11, i] + r * v_c, fy / h[Hull.M22, i] - r * u_c, fn / h[Hull.M66, i])
