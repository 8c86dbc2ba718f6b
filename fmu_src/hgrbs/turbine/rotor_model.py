"""Compiled right-hand side of the turbine's rotor (turbine.rotor.Rotor): the rotor inertia, the compliant
low-speed shaft and the PI pitch controller, stepped by the package's one RK4 (integrators.py, model id ROTOR).
With ``shaft_coupling`` 2 the gear stage holds the rotor's inertia and the shaft (its ``rotor.inside``): the
rotor speed is then held at the stage's over a step and only the pitch (and the rotor angle) move here.
The gearbox side of the shaft is the gear stage's input terminal: its speed is an input (the stage's n_in
through the upstream ratio), the shaft torque an output (turbine.rotor.Rotor.outputs).

State ``x = [omega_r, theta, pitch, integral of the speed error, rotor angle]`` (the rotor angle, the integral
of omega_r, is counted from theta_0 + phi_in(0) / ratio_up, so that the shaft's twist is rotor angle - phi_in /
ratio_up with the gear stage's terminal angle phi_in: the angle coupling of turbine.rotor.Rotor), inputs
``U = [v, n_in]`` (n_in in rpm: the speed the gearbox side turns at over the step, ratio_up times it),
parameters packed by :func:`pack_rotor` (slots R_*), its Cp table (cp_model 1) read from
``rotor_performance.csv`` beside this module.  The one RK4 (integrators.py) dispatches on the model id ROTOR to
:func:`rotor_rhs_into`: numba caches no integrator that takes a compiled function as an argument (measured: a
cache miss at every start), so this right-hand side is what the integrators import of the turbine, nothing more.
"""
from __future__ import annotations

import math

from numba import njit

import numpy as np

from ..numerics import JIT

# ---- the rotor performance table (cp_model 1) ---------------------------------------------------------
ROTOR_TABLE = "rotor_performance.csv"     # beside this module, written by hgrbs_tools.turbine.definition (rosco's reader)
REFINE = 8                                # the compiled lookup is bilinear on the spline refined REFINE times


def read_table(path=None):
    """(pitch [rad], tsr, Cp[tsr, pitch]) of the packaged table (CSV: first row pitch, then tsr and a Cp row)."""
    from pathlib import Path
    path = Path(path) if path is not None else Path(__file__).with_name(ROTOR_TABLE)
    a = np.loadtxt(path, delimiter=",", comments="#")
    return a[0, 1:], a[1:, 0], a[1:, 1:]


def cp_grid(path=None):
    """The table on a uniform grid REFINE times finer, from scipy's bicubic ``RectBivariateSpline`` of the
    published points (what ``rosco.toolbox.turbine.RotorPerformance.interp_surface`` evaluates, so that the
    compiled bilinear lookup on it equals rosco's interpolation to ~1e-4 of Cp)."""
    from scipy.interpolate import RectBivariateSpline
    pitch, tsr, cp = read_table(path)
    fp = np.linspace(pitch[0], pitch[-1], (len(pitch) - 1) * REFINE + 1)
    ft = np.linspace(tsr[0], tsr[-1], (len(tsr) - 1) * REFINE + 1)
    spl = RectBivariateSpline(pitch, tsr, cp.T)
    return fp, ft, np.ascontiguousarray(spl(fp, ft).T)


# ---- the rotor's own packed vector (slots R_*) -----------------
(R_RADIUS, R_AR3, R_KSHAFT, R_CSHAFT, R_IJROT, R_RPM_LSS, R_ETA, R_RATIO_UP, R_WRATED, R_KP, R_KI, R_PITCHMAX,
 R_PITCHRATE, R_IPITCHTAU, R_CPMODE, R_PITCHSRC, R_TAB_NP, R_TAB_NT, R_TAB_P0, R_TAB_IDP, R_TAB_T0,
 R_TAB_IDT, R_IN_STAGE) = range(23)
N_R = 23            # the Cp table (cp_model 1: tsr-major, R_TAB_NT x R_TAB_NP on uniform axes) follows at P[N_R:]


def pack_rotor(r: dict) -> np.ndarray:
    """Packed parameters of the rotor model from its validated parameter dict (turbine.parameters.ROTOR_PARAMS
    names): the reciprocals of the rotor inertia and the pitch time constant (the compiled right-hand side
    multiplies), and the factor from the gear stage's n_in [rpm] to the gearbox-side low-speed shaft speed
    [rad/s] (pi/30 / ratio_up).  The rotor holds no inertia of the gearbox side: the gear stage does."""
    R = np.zeros(N_R)
    R[R_RADIUS] = r["R"]
    R[R_AR3] = 0.5 * r["rho_air"] * math.pi * r["R"] ** 3
    R[R_KSHAFT], R[R_CSHAFT] = r["k_shaft"], r["c_shaft"]
    R[R_IJROT] = 1.0 / r["J_rotor"]
    R[R_RPM_LSS] = math.pi / 30.0 / r["ratio_up"]
    R[R_ETA], R[R_RATIO_UP] = r["eta_up"], r["ratio_up"]
    R[R_WRATED] = r["n_rated"] * math.pi / 30.0
    R[R_KP], R[R_KI] = r["Kp"], r["Ki"]
    R[R_PITCHMAX], R[R_PITCHRATE], R[R_IPITCHTAU] = r["pitch_max"], r["pitch_rate"], 1.0 / r["pitch_tau"]
    R[R_CPMODE], R[R_PITCHSRC] = r["cp_model"], r["pitch_source"]
    R[R_IN_STAGE] = 1.0 if r["shaft_coupling"] == 2 else 0.0     # the stage holds the inertia and the shaft
    if r["cp_model"] == 1:
        pitch, tsr, cp = cp_grid()
        R[R_TAB_NP], R[R_TAB_NT] = len(pitch), len(tsr)
        R[R_TAB_P0], R[R_TAB_IDP] = pitch[0], 1.0 / (pitch[1] - pitch[0])
        R[R_TAB_T0], R[R_TAB_IDT] = tsr[0], 1.0 / (tsr[1] - tsr[0])
        R = np.concatenate([R, cp.ravel()])
    return R


# ---- the compiled right-hand side ------------------------------------------------------------------------
N_ROTOR_STATE = 5
X_ANGLE = 4
U_V, U_N_IN, U_PITCH = 0, 1, 2
X_PITCH = 2

# Heier's Cp(lambda, beta) coefficients (beta in degrees in the published formula)
CP_C = (0.5176, 116.0, 0.4, 5.0, 21.0, 0.0068)


@njit(cache=True)
def _cp(tsr, pitch):
    c1, c2, c3, c4, c5, c6 = CP_C       # a global tuple: a compile-time constant for numba
    b = pitch * (180.0 / math.pi)
    lam = max(tsr, 1e-3)
    inv = 1.0 / (lam + 0.08 * b) - 0.035 / (b * b * b + 1.0)
    if inv <= 0.0:
        return 0.0
    return max(0.0, c1 * (c2 * inv - c3 * b - c4) * math.exp(-c5 * inv) + c6 * lam)


# ---- the published rotor table (cp_model 1): the bilinear lookup of the refined grid (cp_grid above) ----------
@njit(cache=True)
def cp_table(tsr, pitch, P):
    """Bilinear lookup of the packed table.  The pitch is held at the table's edges; beyond the table's
    tip-speed ratios Cp is extrapolated linearly from the edge cell (a turbulent wind's lulls take the rotor
    past the table's largest ratio, where Cp falls on towards zero: the rotor idles), and Cp >= 0.  The rotor
    counts the time spent off the table (``t_off_table``) and its slave logs the first excursion."""
    n_p, n_t = int(P[R_TAB_NP]), int(P[R_TAB_NT])
    x = (pitch - P[R_TAB_P0]) * P[R_TAB_IDP]
    y = (tsr - P[R_TAB_T0]) * P[R_TAB_IDT]
    x = min(max(x, 0.0), n_p - 1.000000001)
    i = min(max(int(math.floor(y)), 0), n_t - 2)        # the edge cell beyond the table: fy < 0 or > 1
    j = int(x)
    fy, fx = y - i, x - j
    o = N_R + i * n_p + j
    c00, c01 = P[o], P[o + 1]
    c10, c11 = P[o + n_p], P[o + n_p + 1]
    return max(0.0, (1.0 - fy) * ((1.0 - fx) * c00 + fx * c01) + fy * ((1.0 - fx) * c10 + fx * c11))


@njit(cache=True)
def rotor_cp(tsr, pitch, P):
    if P[R_CPMODE] == 1.0:
        return cp_table(tsr, pitch, P)
    return _cp(tsr, pitch)


@njit(**JIT)
def rotor_rhs_into(t, x, P, U, dx):
    """dx = d/dt x at wind U[U_V] and the gear stage's input speed U[U_N_IN] [rpm] (held)."""
    wr, th, beta, integ = x[0], x[1], x[2], x[3]
    v = U[U_V]
    wg = U[U_N_IN] * P[R_RPM_LSS]          # gearbox-side speed of the low-speed shaft
    T_a = 0.0
    if v > 0.0:
        lam = wr * P[R_RADIUS] / v
        T_a = P[R_AR3] * v * v * rotor_cp(lam, beta, P) / max(lam, 1e-3)
    T_s = P[R_KSHAFT] * th + P[R_CSHAFT] * (wr - wg)
    inert = P[R_IN_STAGE] == 1.0       # shaft_coupling 2: omega_r is the stage's (held), no shaft here
    pmax = P[R_PITCHMAX]
    if P[R_PITCHSRC] == 1.0:           # the controller's demand (ROSCO): the actuator only
        cmd = min(max(U[U_PITCH], 0.0), pmax)
        dx[3] = 0.0
    else:                              # the rotor's own PI on the rotor speed
        e = wr - P[R_WRATED]
        raw = P[R_KP] * e + P[R_KI] * integ
        sat = (raw <= 0.0 and e < 0.0) or (raw >= pmax and e > 0.0)
        cmd = min(max(raw, 0.0), pmax)
        dx[3] = 0.0 if sat else e      # conditional integration (anti-windup)
    dx[0] = 0.0 if inert else (T_a - T_s) * P[R_IJROT]
    dx[1] = 0.0 if inert else wr - wg
    dx[2] = min(max((cmd - beta) * P[R_IPITCHTAU], -P[R_PITCHRATE]), P[R_PITCHRATE])
    dx[4] = wr                         # the rotor angle (the angle coupling's twist reference)


@njit(**JIT)
def rotor_after_step(x, P):
    """The pitch actuator's end stops, applied after each step."""
    x[X_PITCH] = min(max(x[X_PITCH], 0.0), P[R_PITCHMAX])
