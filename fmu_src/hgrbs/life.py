"""From loads to life: bearing rating life (ISO 281, and Lundberg-Palmgren from every ball's load in the
spirit of ISO/TS 16281) and gear tooth damage (ISO 6336 method B, root and flank), with Palmgren-Miner sums
over revolutions at the actual speed.  numpy only: every function takes arrays over time and is a pure
function of the stage's parameters and the history (docs/life.md states the method, every factor and what is
left out).

Sources (the values below are cited one by one where they are used):

- ISO 281:2007, *Rolling bearings - Dynamic load ratings and rating life*: clause 5 (radial ball bearings),
  Table 1 (b_m), Table 2 (f_c), Table 3 (X, Y, e), clause 6 (L10 = (C/P)^3), clause 9.3 (a_ISO, kappa, nu_1,
  Table 13 e_C), Annex B (C_u).
- ISO 76:2006, *Rolling bearings - Static load ratings*: clause 5.1 and Table 1 (C_0, f_0), clause 6.1 and
  Table 3 (P_0 = X_0 F_r + Y_0 F_a).  ASTM D341 (the oil's viscosity at a temperature, Ubbelohde-Walther).
- T. A. Harris, M. N. Kotzalas, *Rolling Bearing Analysis* (5th ed., CRC 2007), vol. 2 ch. 8 "Fatigue life:
  basic theory and rating standards": the Lundberg-Palmgren raceway capacities Q_c (eq. 8.56 and the
  D > 25.4 mm form), the equivalent ball loads of the rotating (cubic mean) and the stationary (10/3 mean)
  raceway, and their combination L = (L_i^-10/9 + L_o^-10/9)^-9/10; ISO/TS 16281:2008 uses the same idea
  from the calculated load distribution.
- ISO 6336-1/-2/-3:2019 (method B), ISO 6336-5:2016 (material MQ), ISO 6336-6:2019 (Miner, S-N exponents).

Conventions: SI in and out (N, m, s, rad, Pa) except where a standard's formula is written in its own units
(N, mm), which is converted inside the function that uses it and said there.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .units import RPM

# ================================================================================================
# ISO 281: basic dynamic load rating and basic rating life of a single-row angular contact ball bearing
# ================================================================================================
B_M_BALL = 1.3
"""ISO 281:2007 Table 1: rating factor b_m for contemporary, normally used material and manufacturing quality,
radial ball bearings (deep groove and angular contact): 1.3."""

# ISO 281:2007 Table 2, column "single-row radial contact groove ball bearings and single- and double-row
# angular contact ball bearings": f_c against D_w cos(alpha) / D_pw.  Linear interpolation between the rows
# is allowed by the table's note.
ISO281_FC_X = np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10, 0.12, 0.14, 0.16, 0.18,
                        0.20, 0.22, 0.24, 0.26, 0.28, 0.30, 0.32, 0.34, 0.36, 0.38, 0.40])
ISO281_FC = np.array([29.1, 35.8, 40.3, 43.8, 46.7, 49.1, 51.1, 52.8, 54.3, 55.5, 57.5, 58.8, 59.6, 59.9,
                      59.9, 59.6, 59.0, 58.2, 57.1, 56.0, 54.6, 53.2, 51.7, 50.0, 48.4])

# ISO 281:2007 Table 3, single-row angular contact ball bearings: nominal contact angle [deg] -> (e, X, Y)
# for F_a/F_r > e (X = 1, Y = 0 for F_a/F_r <= e).
ISO281_XY = {20: (0.57, 0.43, 1.00), 25: (0.68, 0.41, 0.87), 30: (0.80, 0.39, 0.76),
             35: (0.95, 0.37, 0.66), 40: (1.14, 0.35, 0.57)}

D_W_LARGE = 25.4e-3
"""[m] ISO 281 clause 5.1: ball diameters above 25.4 mm take C_r = 3.647 b_m f_c (i cos a)^0.7 Z^(2/3) D_w^1.4
(N, mm) instead of b_m f_c (i cos a)^0.7 Z^(2/3) D_w^1.8; at exactly 25.4 mm the two agree (25.4^0.4 =
3.647)."""


class LifeInputError(ValueError):
    """A history or a setting a life method cannot use; the message names it, its value and what is allowed."""

    def __init__(self, name: str, value, allowed: str, reason: str = ""):
        self.name, self.value, self.allowed = name, value, allowed
        text = f"{name} = {value!r} is not allowed: {allowed}"
        super().__init__(text + (f" ({reason})" if reason else ""))


def f_c_iso281(x: float) -> float:
    """f_c of ISO 281:2007 Table 2 at x = D_w cos(alpha)/D_pw (linear interpolation); outside the table
    (0.01..0.40) it is refused."""
    if not (ISO281_FC_X[0] <= x <= ISO281_FC_X[-1]):
        raise LifeInputError("D_w cos(alpha)/D_pw", x, "0.01..0.40 (ISO 281 Table 2)")
    return float(np.interp(x, ISO281_FC_X, ISO281_FC))


def dynamic_load_rating(D_w: float, D_pw: float, alpha: float, Z: int, i: int = 1) -> float:
    """Basic dynamic radial load rating C_r [N] of a radial (angular contact) ball bearing, ISO 281:2007
    clause 5.1: ball diameter D_w [m], pitch diameter D_pw [m], nominal contact angle alpha [rad], Z balls per
    row, i rows.  The formula is written in N and mm."""
    if not D_w > 0 or not D_pw > D_w:
        raise LifeInputError("D_w, D_pw", (D_w, D_pw), "0 < D_w < D_pw")
    fc = f_c_iso281(D_w * math.cos(alpha) / D_pw)
    d = D_w * 1e3
    base = B_M_BALL * fc * (i * math.cos(alpha)) ** 0.7 * Z ** (2.0 / 3.0)
    if D_w <= D_W_LARGE:
        return base * d ** 1.8
    return 3.647 * base * d ** 1.4


def xy_factors(alpha: float) -> tuple[float, float, float]:
    """(e, X, Y) of ISO 281 Table 3 for a single-row angular contact ball bearing of nominal contact angle
    alpha [rad]; the table's rows are 20, 25, 30, 35 and 40 deg, an angle between rows is interpolated
    linearly (as the table's footnote allows for intermediate angles), outside them refused."""
    return _angle_table(ISO281_XY, alpha, "ISO 281 Table 3")


def _angle_table(table: dict, alpha: float, source: str) -> tuple:
    """A standard's factors by nominal contact angle (table: deg -> row), linear between its rows, an angle
    outside them refused naming alpha_0 and the table's range (ISO 281 Table 3, ISO 76 Table 3)."""
    deg = math.degrees(alpha)
    keys = sorted(table)
    if not (keys[0] - 1e-9 <= deg <= keys[-1] + 1e-9):
        raise LifeInputError("alpha_0", f"{deg:.3g} deg", f"{keys[0]:g}..{keys[-1]:g} deg ({source})")
    rows = np.array([table[k] for k in keys])
    return tuple(float(np.interp(deg, keys, rows[:, c])) for c in range(rows.shape[1]))


def equivalent_load(F_r, F_a, alpha: float):
    """Dynamic equivalent radial load P = X F_r + Y F_a [N] (ISO 281 clause 5.2, Table 3), elementwise.

    alpha is the NOMINAL contact angle alpha_0: ISO 281's C and its X, Y are defined with it (the rating
    presumes the angle the bearing was designed to, and Table 3's e, X, Y encode how the contact angle
    changes with F_a/F_r).  The loaded angle of each ball, which the model knows, enters the ball-load
    life (``ring_lives``) instead."""
    F_r = np.abs(np.asarray(F_r, float))
    F_a = np.abs(np.asarray(F_a, float))
    e, X, Y = xy_factors(alpha)
    big = F_a > e * F_r
    return np.where(big, X * F_r + Y * F_a, F_r)


def l10(C: float, P):
    """Basic rating life L10 = (C/P)^3 [10^6 revolutions] (ISO 281 clause 6.2, ball bearings); inf at P = 0."""
    P = np.asarray(P, float)
    with np.errstate(divide="ignore"):
        return np.where(P > 0, (C / np.where(P > 0, P, 1.0)) ** 3, np.inf)


def _check_revolutions(revs, name="revolutions"):
    revs = np.asarray(revs, float)
    if np.any(~np.isfinite(revs)) or np.any(revs < 0):
        bad = revs[~(np.isfinite(revs) & (revs >= 0))][0]
        raise LifeInputError(name, float(bad), "finite and >= 0 (a negative speed is refused)")
    return revs


def miner_l10(C: float, P, revs) -> float:
    """Palmgren-Miner sum of the L10 consumed: sum_i revs_i / (10^6 (C/P_i)^3) = sum_i revs_i P_i^3 / (10^6 C^3),
    revs_i the revolutions (inner ring against outer) done at load P_i (variable load and speed)."""
    revs = _check_revolutions(revs)
    P = np.asarray(P, float)
    return float(np.sum(revs * P ** 3) / (1e6 * C ** 3))


def equivalent_of_history(P, revs, exponent: float = 3.0) -> float:
    """The constant load that consumes the same life over the same revolutions: (sum revs P^p / sum revs)^(1/p)."""
    revs = _check_revolutions(revs)
    n = revs.sum()
    return float((np.sum(revs * np.asarray(P, float) ** exponent) / n) ** (1.0 / exponent)) if n > 0 else 0.0


# ================================================================================================
# Ball loads of the model (MODEL.md Eqs. 12-18, as kernel.bearing_load) and the Lundberg-Palmgren ring lives
# ================================================================================================
def ball_loads(P, j: int, x, y, z, cage_angle):
    """Every ball's contact load Q_k [N] and loaded contact angle alpha_k [rad] of bearing j (0-based), from
    the packed parameters P (layout.pack), the bearing mass's displacement (x, y, z) [m] and the angle of
    ball 1 (sigma_j times the cage angle, kernel.cage_cs), each an array over time (shape (n,)).  The same
    geometry as ``bearing.bearing_load``: u = A sin a0 + s z, v_k = A cos a0 + x cos phi_k + y sin phi_k,
    S_k = sqrt(u^2 + v_k^2), delta_k = max(S_k - off, 0), Q_k = K_c delta_k^1.5, tan alpha_k = u / v_k.
    Returns (Q, alpha), shape (n, N_b)."""
    from .layout import B_ACA, B_ASA, B_COS, B_KC, B_MASK, B_OFF, B_SENSE, B_SIN, NBP, P_B0
    o = P_B0 + j * NBP
    nb = int(round(P[o + B_MASK:o + B_MASK + 16].sum()))
    x = np.atleast_1d(np.asarray(x, float))[:, None]
    y = np.atleast_1d(np.asarray(y, float))[:, None]
    z = np.atleast_1d(np.asarray(z, float))[:, None]
    a = np.atleast_1d(np.asarray(cage_angle, float))[:, None]
    ck = P[o + B_COS:o + B_COS + nb][None, :]
    sk = P[o + B_SIN:o + B_SIN + nb][None, :]
    c0, s0 = np.cos(a), np.sin(a)
    cphi = c0 * ck - s0 * sk
    sphi = s0 * ck + c0 * sk
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    v = P[o + B_ACA] + x * cphi + y * sphi
    S = np.sqrt(u * u + v * v)
    d = np.maximum(S - P[o + B_OFF], 0.0)
    Q = P[o + B_KC] * d * np.sqrt(d)
    alpha = np.arctan2(np.broadcast_to(u, v.shape), v)
    return Q, alpha


def raceway_capacity(D_w: float, D_pw: float, f: float, alpha, Z: int, inner: bool):
    """Lundberg-Palmgren basic dynamic capacity Q_c [N] of one raceway contact of a ball bearing (Harris and
    Kotzalas vol. 2, ch. 8, eq. 8.56; in N and mm):

        Q_c = 98.1 (2f/(2f - 1))^0.41 (1 -+ g)^1.39 / (1 +- g)^(1/3) (g / cos a)^0.3 D^1.8 Z^(-1/3),

    g = D cos(a)/d_m, upper signs the inner raceway, lower the outer, f = r/D the groove curvature factor;
    for D > 25.4 mm D^1.8 becomes 3.647 D^1.4 (the same step as ISO 281).  The result is multiplied by the
    ISO 281 material factor b_m = 1.3 (ISO/TS 16281 carries b_m into the raceway capacities in the same way),
    so a pure axial or radial load compares with ISO 281 on the same material basis.  alpha may be an array
    (the loaded angle of each ball)."""
    alpha = np.asarray(alpha, float)
    g = D_w * np.cos(alpha) / D_pw
    d = D_w * 1e3
    dpow = d ** 1.8 if D_w <= D_W_LARGE else 3.647 * d ** 1.4
    s = 1.0 if inner else -1.0
    return (B_M_BALL * 98.1 * (2 * f / (2 * f - 1)) ** 0.41 * (1 - s * g) ** 1.39 / (1 + s * g) ** (1 / 3)
            * (g / np.cos(alpha)) ** 0.3 * dpow * Z ** (-1 / 3))


@dataclass(frozen=True)
class BearingGeometry:
    """What the life methods need of one bearing (from Parameters): ball diameter D_w, pitch diameter D_pw,
    nominal contact angle, balls, groove curvature factors, and the ISO 281 rating derived from them."""
    j: int                  # 0-based
    D_w: float
    D_pw: float
    alpha_0: float
    Z: int
    f_i: float
    f_o: float
    C: float = field(init=False)
    e: float = field(init=False)
    X: float = field(init=False)
    Y: float = field(init=False)
    f_c: float = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "C", dynamic_load_rating(self.D_w, self.D_pw, self.alpha_0, self.Z))
        e, X, Y = xy_factors(self.alpha_0)
        object.__setattr__(self, "e", e)
        object.__setattr__(self, "X", X)
        object.__setattr__(self, "Y", Y)
        object.__setattr__(self, "f_c", f_c_iso281(self.D_w * math.cos(self.alpha_0) / self.D_pw))

    @classmethod
    def of(cls, p, j: int) -> "BearingGeometry":
        b = f"bearing{j + 1}."
        return cls(j, p[b + "d_b"], p[b + "d_m"], p[b + "alpha_0"], int(p[b + "N_b"]), p[b + "f_i"], p[b + "f_o"])


def ring_life_rates(geo: BearingGeometry, Q, alpha):
    """Life consumed per million revolutions, 1/L, from every ball's load Q (n, Z) [N] at its loaded contact
    angle alpha (n, Z) [rad] (Lundberg-Palmgren, Harris and Kotzalas vol. 2 ch. 8; ISO/TS 16281's idea):

        inner ring (rotates against the load):     (Q_ei / Q_ci)^3 = 1/Z sum_k (Q_k / Q_ci(alpha_k))^3
        outer ring (stationary against the load):  (Q_eo / Q_co)^(10/3) = 1/Z sum_k (Q_k / Q_co(alpha_k))^(10/3)
        L_i = (Q_ci/Q_ei)^3, L_o = (Q_co/Q_eo)^3,  L = (L_i^(-10/9) + L_o^(-10/9))^(-9/10)

    The capacity of each ball's contacts is taken at that ball's own loaded angle (the capacities move with
    the angle).  Returns (1/L, 1/L_i, 1/L_o), each shape (n,)."""
    Q = np.asarray(Q, float)
    Qci = raceway_capacity(geo.D_w, geo.D_pw, geo.f_i, alpha, geo.Z, True)
    Qco = raceway_capacity(geo.D_w, geo.D_pw, geo.f_o, alpha, geo.Z, False)
    ri = np.mean((Q / Qci) ** 3, axis=-1)                        # 1/L_i = (Q_ei/Q_ci)^3
    ro = np.mean((Q / Qco) ** (10.0 / 3.0), axis=-1) ** 0.9      # 1/L_o = ((Q_eo/Q_co)^(10/3))^(9/10)
    rate = (ri ** (10.0 / 9.0) + ro ** (10.0 / 9.0)) ** 0.9
    return rate, ri, ro


def miner_balls(rate, revs) -> float:
    """Miner sum of the ball-load life: sum_i revs_i * (1/L_i) / 10^6."""
    revs = _check_revolutions(revs)
    return float(np.sum(revs * np.asarray(rate, float)) / 1e6)


def pure_axial_life(geo: BearingGeometry, F_a: float) -> float:
    """Closed form of the ball-load life [10^6 rev] under a pure axial load F_a at the nominal angle: every
    ball carries Q = F_a / (Z sin a0), so Q_ei = Q_eo = Q and L = ((Q_ci/Q)^(-10/3) + (Q_co/Q)^(-10/3))^(-9/10)."""
    Q = F_a / (geo.Z * math.sin(geo.alpha_0))
    Qci = float(raceway_capacity(geo.D_w, geo.D_pw, geo.f_i, geo.alpha_0, geo.Z, True))
    Qco = float(raceway_capacity(geo.D_w, geo.D_pw, geo.f_o, geo.alpha_0, geo.Z, False))
    Li = (Qci / Q) ** 3
    Lo = (Qco / Q) ** 3
    return (Li ** (-10 / 9) + Lo ** (-10 / 9)) ** (-0.9)


# ================================================================================================
# ISO 6336 method B: contact (flank, -2) and root (-3) stress of the helical stage, S-N curves (-5, -6)
# ================================================================================================
@dataclass(frozen=True)
class GearMaterial:
    """Case-carburised 18CrNiMo7-6, quality MQ (ISO 6336-5:2016, Figs. 9 and 10 for case-hardened wrought
    steels: sigma_Hlim = 1500 MPa, sigma_Flim = 500 MPa at MQ), with the ISO 6336-2/-3 life factors' knee
    points and the ISO 6336-6:2019 Annex exponents of the S-N curve between them."""
    name: str = "18CrNiMo7-6 case-carburised, MQ (ISO 6336-5)"
    sigma_Hlim: float = 1500e6      # [Pa] ISO 6336-5, Eh MQ
    sigma_Flim: float = 500e6       # [Pa] ISO 6336-5, Eh MQ (nominal stress number, Y_ST = 2 below)
    Y_ST: float = 2.0               # ISO 6336-3: stress correction factor of the reference test gear
    N_H_ref: float = 5e7            # ISO 6336-2 Table (Z_NT): Eh, Z_NT = 1 from 5e7 cycles (no pitting allowed)
    Z_NT_static: float = 1.6        # ISO 6336-2: Z_NT = 1.6 at 1e5 cycles (static) for Eh
    N_H_static: float = 1e5
    N_F_ref: float = 3e6            # ISO 6336-3 Table (Y_NT): Eh, Y_NT = 1 from 3e6 cycles
    Y_NT_static: float = 2.5        # ISO 6336-3: Y_NT = 2.5 at 1e3 cycles (static) for Eh
    N_F_static: float = 1e3
    E: float = 206e9                # [Pa] steel (ISO 6336-2, Z_E = 189.8 sqrt(MPa))
    nu: float = 0.3

    @property
    def p_H(self) -> float:
        """S-N exponent of the flank, log(N_ref/N_static) / log(Z_NT_static) = 13.22 (ISO 6336-6:2019 Table,
        case-hardened, pitting)."""
        return math.log(self.N_H_ref / self.N_H_static) / math.log(self.Z_NT_static)

    @property
    def p_F(self) -> float:
        """S-N exponent of the root, log(3e6/1e3) / log(2.5) = 8.738 (ISO 6336-6:2019 Table, case-hardened,
        bending)."""
        return math.log(self.N_F_ref / self.N_F_static) / math.log(self.Y_NT_static)


def _inv(a):
    return math.tan(a) - a


@dataclass
class GearFactors:
    """Every ISO 6336 factor of the stage, from its geometry (``gear_factors``); index 0: gear 1 (the
    100-tooth wheel on the input shaft), 1: gear 2 (the 25-tooth pinion)."""
    values: dict

    def __getitem__(self, k):
        return self.values[k]


def _root_form(z: int, m_n: float, alpha_n: float, beta: float, beta_b: float, eps_alpha: float,
               d: float, d_a: float, x: float = 0.0, h_fP: float = 1.25, rho_fP: float = 0.38):
    """ISO 6336-3:2019 method B (6.2, Y_F; 7, Y_S) for an external gear cut by a rack without protuberance:
    basic rack dedendum h_fP = 1.25 m_n and root radius rho_fP = 0.38 m_n (ISO 53 profile A), profile
    shift x.  Returns a dict with z_n, theta (the 30-degree tangent angle, by the standard's iteration),
    s_Fn, rho_F, h_Fe, alpha_Fen, Y_F, Y_S (lengths in m)."""
    hf = h_fP * m_n
    rf = rho_fP * m_n
    z_n = z / (math.cos(beta_b) ** 2 * math.cos(beta))
    E = math.pi / 4 * m_n - hf * math.tan(alpha_n) - (1 - math.sin(alpha_n)) * rf / math.cos(alpha_n)
    G = rf / m_n - hf / m_n + x
    H = 2 / z_n * (math.pi / 2 - E / m_n) - math.pi / 3
    th = math.pi / 6
    for _ in range(100):
        new = 2 * G / z_n * math.tan(th) - H
        if abs(new - th) < 1e-14:
            th = new
            break
        th = new
    s_Fn = m_n * (z_n * math.sin(math.pi / 3 - th) + math.sqrt(3) * (G / math.cos(th) - rf / m_n))
    rho_F = m_n * (rf / m_n + 2 * G * G / (math.cos(th) * (z_n * math.cos(th) ** 2 - 2 * G)))
    # load at the outer point of single tooth contact of the virtual spur gear
    eps_an = eps_alpha / math.cos(beta_b) ** 2
    d_n = m_n * z_n
    d_bn = d_n * math.cos(alpha_n)
    d_an = d_n + d_a - d
    d_en = 2 * math.sqrt((math.sqrt((d_an / 2) ** 2 - (d_bn / 2) ** 2)
                          - math.pi * d * math.cos(beta) * math.cos(alpha_n) / z * (eps_an - 1)) ** 2
                         + (d_bn / 2) ** 2)
    alpha_en = math.acos(d_bn / d_en)
    gamma_e = (math.pi / 2 + 2 * x * math.tan(alpha_n)) / z_n + _inv(alpha_n) - _inv(alpha_en)
    alpha_Fen = alpha_en - gamma_e
    h_Fe = 0.5 * m_n * ((math.cos(gamma_e) - math.sin(gamma_e) * math.tan(alpha_Fen)) * d_en / m_n
                        - z_n * math.cos(math.pi / 3 - th) - G / math.cos(th) + rf / m_n)
    Y_F = (6 * h_Fe / m_n * math.cos(alpha_Fen)) / ((s_Fn / m_n) ** 2 * math.cos(alpha_n))
    L = s_Fn / h_Fe
    q_s = s_Fn / (2 * rho_F)
    Y_S = (1.2 + 0.13 * L) * q_s ** (1 / (1.21 + 2.3 / L))
    return dict(z_n=z_n, theta=th, s_Fn=s_Fn, rho_F=rho_F, h_Fe=h_Fe, d_en=d_en, alpha_Fen=alpha_Fen,
                Y_F=Y_F, Y_S=Y_S, eps_an=eps_an)


K_H_BETA = 1.15
"""Face load factor K_Hbeta assumed (the model has one line-of-action force and no load distribution across
the face): the lowest value a wind-turbine gear rating accepts (IEC 61400-4:2012 asks for K_Hbeta of at least
1.15 for parallel-axis stages; docs/life.md)."""


def gear_factors(p, K_Hbeta: float = K_H_BETA, material: GearMaterial | None = None) -> GearFactors:
    """The ISO 6336 factors of the stage (Parameters p), each shown in docs/life.md and checked by hand in
    tests/test_life.py.  Geometry: no profile shift (the model has none), tip diameter d + 2 m_n, centre
    distance (d_1 + d_2)/2.  K_A = 1 and K_v = 1: the model's dynamic mesh force (Eq. 4) at every step IS
    the tooth load with the drivetrain's torque history and the stage's own dynamics in it, so neither an
    application nor a dynamic factor is applied on top (doing so would count the dynamics twice)."""
    mat = material or GearMaterial()
    m_n, a_n, beta, b = p["mesh.m_n"], p["mesh.alpha_n"], p["mesh.beta"], p["mesh.b"]
    z = (int(p["gear1.teeth"]), int(p["gear2.teeth"]))
    a_t = math.atan(math.tan(a_n) / math.cos(beta))
    beta_b = math.atan(math.tan(beta) * math.cos(a_t))
    d = tuple(m_n * zi / math.cos(beta) for zi in z)
    d_b = tuple(di * math.cos(a_t) for di in d)
    d_a = tuple(di + 2 * m_n for di in d)
    a = 0.5 * (d[0] + d[1])
    a_wt = a_t                                   # no profile shift: working = transverse pressure angle
    p_bt = math.pi * m_n / math.cos(beta) * math.cos(a_t)
    g_alpha = (math.sqrt((d_a[0] / 2) ** 2 - (d_b[0] / 2) ** 2) + math.sqrt((d_a[1] / 2) ** 2 - (d_b[1] / 2) ** 2)
               - a * math.sin(a_wt))
    eps_alpha = g_alpha / p_bt
    eps_beta = b * math.sin(beta) / (math.pi * m_n)
    # pinion = the smaller gear (gear 2 here); u = z_wheel / z_pinion >= 1
    ip = 0 if z[0] < z[1] else 1
    u = max(z) / min(z)
    Z_H = math.sqrt(2 * math.cos(beta_b) * math.cos(a_wt) / (math.cos(a_t) ** 2 * math.sin(a_wt)))
    Z_E = math.sqrt(1 / (math.pi * 2 * (1 - mat.nu ** 2) / mat.E))
    Z_eps = math.sqrt(1 / eps_alpha) if eps_beta >= 1 else math.sqrt((4 - eps_alpha) / 3 * (1 - eps_beta)
                                                                       + eps_beta / eps_alpha)
    Z_beta = 1 / math.sqrt(math.cos(beta))       # ISO 6336-2:2019 (eq. 34)
    Z_B = Z_D = 1.0                              # eps_beta >= 1 (ISO 6336-2, 6.3)
    h = 2.25 * m_n
    bh = b / h
    N_F = bh ** 2 / (1 + bh + bh ** 2)
    K_Fbeta = K_Hbeta ** N_F                     # ISO 6336-3 (ISO 6336-1:2019 eq. for K_Fbeta)
    K_Halpha = K_Falpha = 1.0                    # ISO 6336-1 Table: hardened helical, accuracy grade <= 6
    Y_beta = 1 - min(eps_beta, 1.0) * math.degrees(beta) / 120      # ISO 6336-3, beta <= 30 deg
    forms = [_root_form(z[k], m_n, a_n, beta, beta_b, eps_alpha, d[k], d_a[k]) for k in range(2)]
    v = dict(m_n=m_n, alpha_n=a_n, beta=beta, b=b, z=z, d=d, d_b=d_b, d_a=d_a, a=a, alpha_t=a_t, beta_b=beta_b,
             eps_alpha=eps_alpha, eps_beta=eps_beta, u=u, pinion=ip, Z_H=Z_H, Z_E=Z_E, Z_eps=Z_eps,
             Z_beta=Z_beta, Z_B=Z_B, Z_D=Z_D, K_A=1.0, K_v=1.0, K_Hbeta=K_Hbeta, K_Halpha=K_Halpha,
             N_F=N_F, K_Fbeta=K_Fbeta, K_Falpha=K_Falpha, Y_beta=Y_beta, Y_B=1.0, Y_DT=1.0,
             Y_F=(forms[0]["Y_F"], forms[1]["Y_F"]), Y_S=(forms[0]["Y_S"], forms[1]["Y_S"]), forms=forms,
             Z_L=1.0, Z_v=1.0, Z_R=1.0, Z_W=1.0, Z_X=1.0, Y_deltarelT=1.0, Y_RrelT=1.0, Y_X=1.0, material=mat)
    return GearFactors(v)


def tangential_force(F_mesh, gf: GearFactors):
    """Transverse tangential force at the reference circle F_t = F_bt cos(alpha_t) [N] from the model's mesh
    force (Eq. 4: the force along the transverse line of action, whose static value is T_in / r_b1);
    a negative mesh force (the back flank, which the model does not have) counts as no load."""
    return np.maximum(np.asarray(F_mesh, float), 0.0) * math.cos(gf["alpha_t"])


def contact_stress(F_t, gf: GearFactors, k: int):
    """sigma_H [Pa] of gear k (0, 1) at tangential force F_t (ISO 6336-2 method B):
    sigma_H0 = Z_H Z_E Z_eps Z_beta sqrt(F_t/(d_pinion b) (u + 1)/u), sigma_H = Z_B|D sigma_H0
    sqrt(K_A K_v K_Hbeta K_Halpha)."""
    F_t = np.asarray(F_t, float)
    d1 = gf["d"][gf["pinion"]]
    u = gf["u"]
    s0 = gf["Z_H"] * gf["Z_E"] * gf["Z_eps"] * gf["Z_beta"] * np.sqrt(F_t / (d1 * gf["b"]) * (u + 1) / u)
    zbd = gf["Z_B"] if k == gf["pinion"] else gf["Z_D"]
    return zbd * s0 * math.sqrt(gf["K_A"] * gf["K_v"] * gf["K_Hbeta"] * gf["K_Halpha"])


def root_stress(F_t, gf: GearFactors, k: int):
    """sigma_F [Pa] of gear k at tangential force F_t (ISO 6336-3 method B):
    sigma_F = F_t/(b m_n) Y_F Y_S Y_beta Y_B Y_DT K_A K_v K_Fbeta K_Falpha."""
    F_t = np.asarray(F_t, float)
    return (F_t / (gf["b"] * gf["m_n"]) * gf["Y_F"][k] * gf["Y_S"][k] * gf["Y_beta"] * gf["Y_B"] * gf["Y_DT"]
            * gf["K_A"] * gf["K_v"] * gf["K_Fbeta"] * gf["K_Falpha"])


def flank_reference_stress(gf: GearFactors) -> float:
    """sigma_HP at N_ref with S_H = 1: sigma_Hlim Z_L Z_v Z_R Z_W Z_X [Pa] (Z_NT = 1 from 5e7 cycles)."""
    m = gf["material"]
    return m.sigma_Hlim * gf["Z_L"] * gf["Z_v"] * gf["Z_R"] * gf["Z_W"] * gf["Z_X"]


def root_reference_stress(gf: GearFactors) -> float:
    """sigma_FP at N_ref with S_F = 1: sigma_Flim Y_ST Y_deltarelT Y_RrelT Y_X [Pa] (Y_NT = 1 from 3e6)."""
    m = gf["material"]
    return m.sigma_Flim * m.Y_ST * gf["Y_deltarelT"] * gf["Y_RrelT"] * gf["Y_X"]


def sn_damage(sigma, cycles, sigma_ref: float, N_ref: float, p: float) -> float:
    """Miner sum over an S-N curve N(sigma) = N_ref (sigma_ref / sigma)^p: sum cycles_i (sigma_i/sigma_ref)^p /
    N_ref.  The curve is continued beyond the knee with the same slope (elementary Miner, ISO 6336-6:2019
    Annex A's conservative choice; no endurance limit), so a damage of D means a safety factor on stress of
    S = D^(-1/p)."""
    cycles = _check_revolutions(cycles, "cycles")
    s = np.maximum(np.asarray(sigma, float), 0.0)
    return float(np.sum(cycles * (s / sigma_ref) ** p) / N_ref)


def gear_damage(F_mesh, rev_gear1, gf: GearFactors) -> dict:
    """Root and flank Miner sums of one tooth of each gear from the mesh force history F_mesh [N] (one value
    per sample) and the revolutions of gear 1 in each sample's interval (gear 2 turns z1/z2 times as often).
    Each tooth meshes once a revolution of its gear (ISO 6336-6's load duration distribution, counted in
    revolutions at each load).  Returns {"damage_F": (D1, D2), "damage_H": (D1, D2), "S_F": (..),
    "S_H": (..), "sigma_F_eq", "sigma_H_eq", "cycles", "reversals"} -- the equivalent stresses at the
    cycles counted, the safety factors for that number of cycles."""
    m = gf["material"]
    rev1 = _check_revolutions(rev_gear1, "revolutions of gear 1")
    revs = (rev1, rev1 * gf["z"][0] / gf["z"][1])
    Ft = tangential_force(F_mesh, gf)
    sHr = flank_reference_stress(gf)
    sFr = root_reference_stress(gf)
    out = {"damage_F": [], "damage_H": [], "S_F": [], "S_H": [], "sigma_F_eq": [], "sigma_H_eq": [],
           "cycles": []}
    for k in range(2):
        sH = contact_stress(Ft, gf, k)
        sF = root_stress(Ft, gf, k)
        DH = sn_damage(sH, revs[k], sHr, m.N_H_ref, m.p_H)
        DF = sn_damage(sF, revs[k], sFr, m.N_F_ref, m.p_F)
        n = float(revs[k].sum())
        out["damage_H"].append(DH)
        out["damage_F"].append(DF)
        out["S_H"].append(DH ** (-1 / m.p_H) if DH > 0 else math.inf)
        out["S_F"].append(DF ** (-1 / m.p_F) if DF > 0 else math.inf)
        out["sigma_H_eq"].append((np.sum(revs[k] * sH ** m.p_H) / n) ** (1 / m.p_H) if n > 0 else 0.0)
        out["sigma_F_eq"].append((np.sum(revs[k] * sF ** m.p_F) / n) ** (1 / m.p_F) if n > 0 else 0.0)
        out["cycles"].append(n)
    out["reversals"] = int(np.count_nonzero(np.asarray(F_mesh) < 0))
    return {k: (tuple(v) if isinstance(v, list) else v) for k, v in out.items()}


def required_channels() -> tuple[str, ...]:
    """The channels ``history_damage`` needs (the FMU's output names): the bearing loads of Eq. 20 (ISO 281),
    the bearing-mass displacements (every ball's load), the mesh force (ISO 6336)."""
    return (*(f"bearing{j}.F_{c}" for j in range(1, 5) for c in "xyz"),
            *(f"bearing{j}.{c}" for j in range(1, 5) for c in "xyz"), "mesh.F")


def interval_weights(t) -> np.ndarray:
    """Length of the interval each sample closes, dt_i = t_i - t_(i-1), with dt_0 = 0: the value at the end of
    each interval stands for the interval (the interval statistics' rule, statistics.py); the first sample
    (the start point) belongs to no interval."""
    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 2:
        raise LifeInputError("time", f"{t.size} samples", "at least 2 samples, 1-D")
    dt = np.diff(t, prepend=t[0])
    if np.any(dt[1:] <= 0) or not np.all(np.isfinite(t)):
        raise LifeInputError("time", "not increasing", "strictly increasing, finite")
    return dt


def history_damage(p, t, signals, n_in, with_balls: bool = True) -> dict:
    """Damage of every component over one recorded history.

    p: Parameters; t: sample times [s]; signals: mapping name -> array over t (``required_channels``);
    n_in: input speed [rpm], a number or an array over t (the speed of each interval is its start sample's,
    the FMU's input held over a communication step); the driven shaft turns z1/z2 as fast.  Revolutions use
    the nominal speed: the torsional vibration adds a bounded angle, not revolutions.

    Returns a dict with, per bearing j (1..4): C, P_eq (the ISO 281 equivalent load of the history, cubic
    mean over revolutions), damage (ISO 281 Miner sum of L10), damage_balls (the same from the balls' loads),
    L10h (hours at P_eq), L10h_balls; per gear k (1, 2): damage_F, damage_H, S_F, S_H, sigma_*_eq; and the
    revolutions, the duration, the count of samples with a negative mesh deflection proxy (mesh force < 0)."""
    from .layout import B_CAGE, NBP, P_B0, pack
    need = [c for c in required_channels() if with_balls or c.split(".")[1] not in ("x", "y", "z")]
    missing = [c for c in need if c not in signals]
    if missing:
        raise LifeInputError("history channels", ", ".join(missing),
                             "the outputs " + ", ".join(required_channels()) + " (FMU output names)",
                             reason="missing")
    dt = interval_weights(t)
    t = np.asarray(t, float)
    n = np.broadcast_to(np.asarray(n_in, float), t.shape).astype(float)
    if np.any(~np.isfinite(n)) or np.any(n < 0):
        raise LifeInputError("n_in", float(n[~(np.isfinite(n) & (n >= 0))][0]), "finite and >= 0 rpm",
                             reason="a negative speed is refused: the rating lives count revolutions")
    n_held = np.concatenate([[n[0]], n[:-1]])            # speed of the interval closed by sample i
    ratio = p.ratio
    rev1 = n_held / 60.0 * dt                             # revolutions of shaft 1 in each interval
    out = {"duration": float(t[-1] - t[0]), "revolutions1": float(rev1.sum()),
           "revolutions2": float(rev1.sum() * ratio)}
    if with_balls:
        P = pack(p)
        phi = np.cumsum(n_held * RPM * dt)       # the integrated input angle Phi (0 at the start)
    for j in range(4):
        geo = BearingGeometry.of(p, j)
        b = f"bearing{j + 1}."
        Fr = np.hypot(signals[b + "F_x"], signals[b + "F_y"])
        Fa = np.abs(np.asarray(signals[b + "F_z"], float))
        Peq = equivalent_load(Fr, Fa, geo.alpha_0)
        revs = rev1 if j < 2 else rev1 * ratio
        nrev = revs.sum()
        D = miner_l10(geo.C, Peq, revs)
        P_eq = equivalent_of_history(Peq, revs)
        hours = out["duration"] / 3600.0
        r = {"C": geo.C, "P_eq": P_eq, "damage": D, "L10h": hours / D if D > 0 else math.inf,
             "revolutions": float(nrev)}
        if with_balls:
            cage = (phi if j < 2 else phi * ratio) * P[P_B0 + j * NBP + B_CAGE]
            Q, al = ball_loads(P, j, signals[b + "x"], signals[b + "y"], signals[b + "z"], cage)
            rate, ri, ro = ring_life_rates(geo, Q, al)
            Db = miner_balls(rate, revs)
            r.update(damage_balls=Db, L10h_balls=hours / Db if Db > 0 else math.inf,
                     damage_inner=miner_balls(ri, revs), damage_outer=miner_balls(ro, revs),
                     Q_max=float(Q.max()),
                     alpha_loaded=float(np.sum(revs[:, None] * Q * al) / max(float(np.sum(revs[:, None] * Q)),
                                                                              1e-300)))
        out[f"bearing{j + 1}"] = r
    gf = gear_factors(p)
    g = gear_damage(signals["mesh.F"], rev1, gf)
    for k in range(2):
        out[f"gear{k + 1}"] = {key: g[key][k] for key in ("damage_F", "damage_H", "S_F", "S_H", "sigma_F_eq",
                                                            "sigma_H_eq", "cycles")}
    out["mesh_reversals"] = g["reversals"]
    return out


# ================================================================================================
# ISO 76: basic static load rating C0 and static equivalent load P0; static safety S0 = C0 / P0
# ================================================================================================
# ISO 76:2006 Table 1, column "radial contact groove and angular contact ball bearings": f_0 against
# D_w cos(alpha) / D_pw, 0.00 .. 0.40 in steps of 0.01 (linear interpolation between rows is the table's note).
ISO76_F0_X = np.round(np.arange(41) * 0.01, 2)
ISO76_F0 = np.array([14.7, 14.9, 15.1, 15.3, 15.5, 15.7, 15.9, 16.1, 16.3, 16.5, 16.4, 16.1, 15.9, 15.6, 15.4,
                     15.2, 14.9, 14.7, 14.4, 14.2, 14.0, 13.7, 13.5, 13.2, 13.0, 12.8, 12.5, 12.3, 12.1, 11.8,
                     11.6, 11.4, 11.2, 10.9, 10.7, 10.5, 10.3, 10.0, 9.8, 9.6, 9.4])
# ISO 76:2006 Table 3 (clause 6.1), single-row angular contact ball bearings: nominal angle [deg] -> (X0, Y0);
# P0r = X0 F_r + Y0 F_a, and P0r = F_r when that is smaller.
ISO76_X0Y0 = {15: (0.5, 0.46), 20: (0.5, 0.42), 25: (0.5, 0.38), 30: (0.5, 0.33), 35: (0.5, 0.29),
              40: (0.5, 0.26), 45: (0.5, 0.22)}


def f_0_iso76(x: float) -> float:
    """f_0 of ISO 76 Table 1 at x = D_w cos(alpha)/D_pw (linear interpolation); outside 0..0.40 refused."""
    if not (0.0 <= x <= ISO76_F0_X[-1]):
        raise LifeInputError("D_w cos(alpha)/D_pw", x, "0..0.40 (ISO 76 Table 1)")
    return float(np.interp(x, ISO76_F0_X, ISO76_F0))


def static_load_rating(D_w: float, D_pw: float, alpha: float, Z: int, i: int = 1) -> float:
    """Basic static radial load rating C_0r = f_0 i Z D_w^2 cos(alpha) [N] of a radial ball bearing
    (ISO 76:2006 clause 5.1; the formula in N and mm, f_0 from Table 1): the load that gives 4200 MPa at the
    centre of the most heavily loaded ball contact."""
    if not D_w > 0 or not D_pw > D_w:
        raise LifeInputError("D_w, D_pw", (D_w, D_pw), "0 < D_w < D_pw")
    f0 = f_0_iso76(D_w * math.cos(alpha) / D_pw)
    return f0 * i * Z * (D_w * 1e3) ** 2 * math.cos(alpha)


def x0y0_factors(alpha: float) -> tuple[float, float]:
    """(X0, Y0) of ISO 76 Table 3 for a single-row angular contact ball bearing of nominal angle alpha [rad]
    (rows 15..45 deg, linear between them, outside refused)."""
    return _angle_table(ISO76_X0Y0, alpha, "ISO 76 Table 3")


def static_equivalent_load(F_r, F_a, alpha: float):
    """P_0r = max(X0 F_r + Y0 F_a, F_r) [N] (ISO 76 clause 6.1), elementwise, at the nominal angle."""
    F_r = np.abs(np.asarray(F_r, float))
    F_a = np.abs(np.asarray(F_a, float))
    X0, Y0 = x0y0_factors(alpha)
    return np.maximum(X0 * F_r + Y0 * F_a, F_r)


# ================================================================================================
# ISO 281:2007 clause 9.3: the modified rating life L_nm = a_1 a_ISO L10 (ball bearings)
# ================================================================================================
A_ISO_MAX = 50.0
"""ISO 281:2007 9.3.1: a_ISO is limited to 50 (and the bracket of eq. 16-18 <= 0 also gives the limit)."""

# ISO 281:2007 Table 13 (guideline values of the contamination factor e_C): level -> (range for D_pw < 100 mm,
# range for D_pw >= 100 mm).  ``contamination_factor`` takes the LOWER end of the range (the conservative one).
ISO281_EC = {
    "extreme": ((1.0, 1.0), (1.0, 1.0)),     # extreme cleanliness: particles about the film thickness, laboratory
    "high": ((0.6, 0.8), (0.8, 0.9)),        # oil filtered through an extremely fine filter; sealed, greased for life
    "normal": ((0.5, 0.6), (0.6, 0.8)),      # oil filtered through a fine filter; shielded, greased for life
    "slight": ((0.3, 0.5), (0.4, 0.6)),      # slight contamination of the lubricant
    "typical": ((0.1, 0.3), (0.2, 0.4)),     # typical contamination: no integral seals, coarse filter, wear particles
    "severe": ((0.0, 0.1), (0.0, 0.1)),      # severe contamination
    "very severe": ((0.0, 0.0), (0.0, 0.0)),
}


def contamination_factor(level: str, D_pw: float) -> float:
    """e_C of ISO 281:2007 Table 13 for a named cleanliness level and the pitch diameter D_pw [m]: the lower
    (conservative) end of the table's range for D_pw < 100 mm or >= 100 mm."""
    if level not in ISO281_EC:
        raise LifeInputError("cleanliness", level, ", ".join(ISO281_EC) + " (ISO 281 Table 13)")
    return ISO281_EC[level][0 if D_pw * 1e3 < 100.0 else 1][0]


def fatigue_load_limit(C0: float, D_pw: float) -> float:
    """C_u [N] of a ball bearing, ISO 281:2007 Annex B (B.3, the approximation from C_0):
    C_u = C_0 / 22 for D_pw <= 100 mm, C_u = C_0 / 22 (100 / D_pw)^0.5 for D_pw > 100 mm (D_pw in mm)."""
    d = D_pw * 1e3
    return C0 / 22.0 if d <= 100.0 else C0 / 22.0 * (100.0 / d) ** 0.5


def reference_viscosity(n, D_pw: float):
    """nu_1 [mm^2/s], the viscosity for adequate lubrication (ISO 281:2007 9.3.3, eq. 21/22; n in r/min, D_pw in
    mm): 45000 n^-0.83 D_pw^-0.5 for n < 1000 r/min, 4500 n^-0.5 D_pw^-0.5 for n >= 1000; inf at n = 0."""
    n = np.asarray(n, float)
    d = D_pw * 1e3
    with np.errstate(divide="ignore"):
        lo = 45000.0 * n ** -0.83 * d ** -0.5
        hi = 4500.0 * n ** -0.5 * d ** -0.5
    return np.where(n <= 0, np.inf, np.where(n < 1000.0, lo, hi))


def oil_viscosity(T_C: float, nu40: float, nu100: float) -> float:
    """Kinematic viscosity [mm^2/s] of an oil at T_C [deg C] from its viscosities at 40 and 100 deg C, by the
    Ubbelohde-Walther equation of ASTM D341: log10 log10(nu + 0.7) = A - B log10(T [K]), through both points."""
    if not (nu40 > nu100 > 0):
        raise LifeInputError("oil viscosities (40, 100 deg C)", (nu40, nu100), "nu40 > nu100 > 0 mm^2/s")
    w = lambda nu: math.log10(math.log10(nu + 0.7))
    T1, T2 = math.log10(313.15), math.log10(373.15)
    B = (w(nu40) - w(nu100)) / (T2 - T1)
    A = w(nu40) + B * T1
    return 10 ** (10 ** (A - B * math.log10(T_C + 273.15))) - 0.7


def a_iso_ball(kappa, e_C: float, C_u: float, P):
    """Life modification factor a_ISO of a radial ball bearing, ISO 281:2007 9.3.2 eq. (16)-(18):

        a_ISO = 0.1 [1 - (2.5671 - 2.2649 / kappa^0.054381)^0.83 (e_C C_u / P)^(1/3)]^(-9.3),  0.1 <= kappa < 0.4
        a_ISO = 0.1 [1 - (2.5671 - 1.9987 / kappa^0.19087)^0.83  (e_C C_u / P)^(1/3)]^(-9.3),  0.4 <= kappa < 1
        a_ISO = 0.1 [1 - (2.5671 - 1.9987 / kappa^0.071739)^0.83 (e_C C_u / P)^(1/3)]^(-9.3), 1 <= kappa <= 4

    kappa above 4 is taken as 4 and below 0.1 as 0.1 (outside the standard's range: the caller reports the
    revolutions concerned); a_ISO is limited to 50 (also where the bracket is <= 0).  Elementwise in kappa, P;
    P = 0 gives the limit."""
    k = np.clip(np.asarray(kappa, float), 0.1, 4.0)
    P = np.asarray(P, float)
    base = np.where(k < 0.4, 2.5671 - 2.2649 / k ** 0.054381,
                    np.where(k < 1.0, 2.5671 - 1.9987 / k ** 0.19087, 2.5671 - 1.9987 / k ** 0.071739))
    with np.errstate(divide="ignore", invalid="ignore"):
        x = e_C * C_u / np.where(P > 0, P, 1.0)
        bracket = 1.0 - base ** 0.83 * x ** (1.0 / 3.0)
        a = 0.1 * np.where(bracket > 0, bracket, 1.0) ** -9.3
    return np.where((P > 0) & (bracket > 0), np.minimum(a, A_ISO_MAX), A_ISO_MAX)


@dataclass(frozen=True)
class Lubrication:
    """The stated lubrication and cleanliness of the modified life (ISO 281 9.3): the oil by its ISO VG (its
    kinematic viscosity at 40 deg C, ISO 3448) and its viscosity at 100 deg C, the bearings' operating
    temperature, and the cleanliness as an ISO 281 Table 13 level (or e_C itself).  Defaults (docs/life.md):
    ISO VG 320 with 24 mm^2/s at 100 deg C (a mineral gear oil of viscosity index about 95-100, the
    conservative end: a synthetic PAO VG 320 of VI ~150-160 has 33-38), 70 deg C, 'normal' cleanliness (oil
    through a fine filter: e_C 0.6 at D_pw >= 100 mm)."""
    vg: float = 320.0
    nu100: float = 24.0
    temperature: float = 70.0       # [deg C]
    cleanliness: str = "normal"
    e_C: float | None = None        # overrides the level when given

    def viscosity(self) -> float:
        """nu [mm^2/s] at the operating temperature."""
        return oil_viscosity(self.temperature, self.vg, self.nu100)

    def e_c(self, D_pw: float) -> float:
        if self.e_C is not None:
            if not (0.0 <= self.e_C <= 1.0):
                raise LifeInputError("e_C", self.e_C, "0..1 (ISO 281 Table 13)")
            return float(self.e_C)
        return contamination_factor(self.cleanliness, D_pw)


def modified_life_damage(geo: BearingGeometry, P, revs, n, lub: Lubrication) -> dict:
    """Miner sum of the modified rating life L_nm = a_1 a_ISO L10 (a_1 = 1, 90 % reliability) over a history:
    sum_i revs_i / (10^6 a_ISO,i (C / P_i)^3), with kappa_i = nu / nu_1(n_i) at each sample's speed n_i [rpm]
    and a_ISO at each P_i (ISO 281 9.3 applied per load step, as for variable loads).  Returns damage, the
    stated e_C, C_0, C_u, nu, the revolution-weighted kappa and a_ISO (damage_L10 / damage), and the share of
    revolutions at kappa < 0.1 (outside the standard, taken at 0.1)."""
    revs = _check_revolutions(revs)
    P = np.asarray(P, float)
    C0 = static_load_rating(geo.D_w, geo.D_pw, geo.alpha_0, geo.Z)
    Cu = fatigue_load_limit(C0, geo.D_pw)
    nu = lub.viscosity()
    e_C = lub.e_c(geo.D_pw)
    kappa = nu / reference_viscosity(n, geo.D_pw)
    a = a_iso_ball(kappa, e_C, Cu, P)
    D = float(np.sum(revs * P ** 3 / a) / (1e6 * geo.C ** 3))
    D10 = miner_l10(geo.C, P, revs)
    nrev = float(revs.sum())
    return dict(damage=D, C0=C0, C_u=Cu, e_C=e_C, nu=nu,
                kappa=float(np.sum(revs * np.minimum(kappa, 4.0)) / nrev) if nrev > 0 else math.nan,
                a_ISO=D10 / D if D > 0 else A_ISO_MAX,
                share_kappa_below_0_1=float(revs[kappa < 0.1].sum() / nrev) if nrev > 0 else 0.0)


# ================================================================================================
# ISO 6336 per engagement: the mesh force's peak in every mesh period, one tooth load cycle each
# ================================================================================================
MIN_SAMPLES_PER_MESH_PERIOD = 4.0
"""A history must resolve the mesh period to give its peaks: at least this many samples a period at every
moving sample (an engagement peak sampled 4 times a period is within 1 - cos(pi/4) = 29 % of the mesh
ripple's amplitude, a small part of the peak itself; docs/life.md)."""
PHASE_TOL = 1e-9
"""[periods] A mesh phase within this of a whole number has reached it (the count here and online,
``life_online.life_add``)."""


def engagement_peaks(t, F, n_in, z1: int, min_samples: float = MIN_SAMPLES_PER_MESH_PERIOD) -> dict:
    """The mesh force's peak in every complete mesh period of a history: the mesh phase is z1 times the input
    shaft's angle Phi = integral of n_in (the speed of an interval its start sample's, as ``history_damage``),
    a period the interval between two whole mesh phases (one new tooth pair in mesh); samples are assigned to
    the period their phase lies in, the first and last incomplete periods are left out, and the first sample
    (the start point, which closes no interval: ``interval_weights``) belongs to none, as online
    (``life_online.life_add``, the FMU's count of the same peaks).  A hand-written count
    (rainflow would merge the peaks into ranges between them: a tooth unloads to zero between its
    engagements, so each peak is one load cycle from zero, which no counting library does).
    Refused when a moving interval is longer than 1/min_samples of the mesh period (the history does not
    resolve the engagements).  Returns peaks [N], periods, samples_per_period (the smallest)."""
    dt = interval_weights(t)
    t = np.asarray(t, float)
    F = np.asarray(F, float)
    n = np.broadcast_to(np.asarray(n_in, float), t.shape).astype(float)
    if np.any(~np.isfinite(n)) or np.any(n < 0):
        raise LifeInputError("n_in", float(n[~(np.isfinite(n) & (n >= 0))][0]), "finite and >= 0 rpm")
    n_held = np.concatenate([[n[0]], n[:-1]])
    f_mesh = n_held / 60.0 * z1                                   # [Hz] in each interval
    moving = f_mesh[1:] > 0
    spp = float(np.min(1.0 / (f_mesh[1:][moving] * dt[1:][moving]))) if np.any(moving) else math.inf
    if spp < min_samples * (1 - 1e-9):
        raise LifeInputError("history interval", f"{np.max(dt[1:]):.3g} s ({spp:.3g} samples a mesh period)",
                             f">= {min_samples:g} samples a mesh period (60 / (n_in z1) = "
                             f"{60.0 / (np.max(n_held) * z1):.3g} s at the top speed)",
                             reason="the history does not resolve the engagements")
    psi = np.cumsum(f_mesh * dt)                                   # mesh phase in periods, 0 at the first sample
    k = np.floor(psi + PHASE_TOL).astype(np.int64)
    first, last = int(math.ceil(psi[0] - PHASE_TOL)), int(np.floor(psi[-1] + PHASE_TOL)) - 1
    keep = (k >= first) & (k <= last)
    keep[0] = False                                                # the start point closes no interval
    if not np.any(keep):
        return dict(peaks=np.zeros(0), periods=0, samples_per_period=spp)
    kk, FF = k[keep], F[keep]
    starts = np.flatnonzero(np.diff(kk, prepend=kk[0] - 1))
    peaks = np.maximum.reduceat(FF, starts)
    if kk[starts].size != last - first + 1:                       # a period without a sample (cannot happen above)
        raise LifeInputError("history", "a mesh period without a sample", "every period sampled")
    return dict(peaks=peaks, periods=int(peaks.size), samples_per_period=spp)


def gear_damage_peaks(peaks, gf: GearFactors) -> dict:
    """Root and flank Miner sums of one tooth of each gear from the engagement peaks of the mesh force: every
    peak is one engagement, one load cycle of sigma(peak) from zero, shared by the z_k teeth of gear k, so
    D_k = (1 / z_k) sum_peaks (sigma_k(peak) / sigma_ref)^p / N_ref on the S-N curves of ``sn_damage``.
    Returns damage_F, damage_H (per gear), engagements, cycles per tooth, sigma_*_max."""
    m = gf["material"]
    peaks = np.asarray(peaks, float)
    Ft = tangential_force(peaks, gf)
    out = {"damage_F": [], "damage_H": [], "cycles": [], "sigma_H_max": [], "sigma_F_max": []}
    for k in range(2):
        z = gf["z"][k]
        ones = np.full(peaks.shape, 1.0 / z)
        sH, sF = contact_stress(Ft, gf, k), root_stress(Ft, gf, k)
        out["damage_H"].append(sn_damage(sH, ones, flank_reference_stress(gf), m.N_H_ref, m.p_H))
        out["damage_F"].append(sn_damage(sF, ones, root_reference_stress(gf), m.N_F_ref, m.p_F))
        out["cycles"].append(peaks.size / z)
        out["sigma_H_max"].append(float(sH.max()) if peaks.size else 0.0)
        out["sigma_F_max"].append(float(sF.max()) if peaks.size else 0.0)
    out = {k: tuple(v) for k, v in out.items()}
    out["engagements"] = int(peaks.size)
    return out


def required_capacity(C: float, damage: float) -> float:
    """The dynamic capacity C that would make a Miner sum of (C/P)^-3 lives equal 1: C damage^(1/3)
    (damage scales with C^-3 at the same loads; for the modified life a_ISO is held at the present
    bearing's, whose C_u a larger bearing would raise: conservative)."""
    return C * damage ** (1.0 / 3.0)


def bearing_extras(p, t, signals, n_in, lub: Lubrication | None = None) -> dict:
    """Per bearing j (1..4) of one history: the modified-life Miner sum (``modified_life_damage`` with the
    stated lubrication) and the largest static equivalent load P_0 (ISO 76) with the index of its sample.
    The speed and revolutions are ``history_damage``'s (an interval's speed its start sample's; bearings 3-4 on
    the driven shaft, z1/z2 as fast)."""
    lub = lub or Lubrication()
    dt = interval_weights(t)
    n = np.broadcast_to(np.asarray(n_in, float), np.shape(t)).astype(float)
    n_held = np.concatenate([[n[0]], n[:-1]])
    rev1 = _check_revolutions(n_held / 60.0 * dt, "revolutions (n_in)")
    out = {}
    for j in range(4):
        geo = BearingGeometry.of(p, j)
        b = f"bearing{j + 1}."
        Fr = np.hypot(signals[b + "F_x"], signals[b + "F_y"])
        Fa = np.abs(np.asarray(signals[b + "F_z"], float))
        scale = 1.0 if j < 2 else p.ratio
        r = modified_life_damage(geo, equivalent_load(Fr, Fa, geo.alpha_0), rev1 * scale, n_held * scale, lub)
        P0 = static_equivalent_load(Fr, Fa, geo.alpha_0)
        i = int(np.argmax(P0))
        r.update(P0_max=float(P0[i]), P0_index=i, F_r_at_P0=float(Fr[i]), F_a_at_P0=float(Fa[i]))
        out[f"bearing{j + 1}"] = r
    return out
