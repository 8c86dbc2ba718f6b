"""Compiled right-hand side of the drivetrain rotor (drivetrain.Rotor): a 5-state two-mass rotor, low-speed
shaft and PI pitch controller, stepped by the package's one RK4 (integrators.py, model id ROTOR).

State ``x = [omega_r, omega_h, theta, pitch, integral of the speed error]``, inputs ``U = [v, T_gen]``,
parameters packed by ``layout.pack_rotor`` (slots R_*).
"""
from __future__ import annotations

import math

from numba import njit

from .layout import (R_AR3, R_CSHAFT, R_ETA, R_G, R_IJHS, R_IJROT, R_IPITCHTAU, R_KI, R_KP, R_KSHAFT,
                     R_PITCHMAX, R_PITCHRATE, R_RADIUS, R_WRATED)
from .numerics import JIT

N_ROTOR_STATE = 5
U_V, U_T_GEN = 0, 1
X_PITCH = 3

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


@njit(**JIT)
def rotor_rhs_into(t, x, P, U, dx):
    """dx = d/dt x at wind U[U_V] and generator torque U[U_T_GEN] (held)."""
    wr, wh, th, beta, integ = x[0], x[1], x[2], x[3], x[4]
    v = U[U_V]
    T_a = 0.0
    if v > 0.0:
        lam = wr * P[R_RADIUS] / v
        T_a = P[R_AR3] * v * v * _cp(lam, beta) / max(lam, 1e-3)
    T_s = P[R_KSHAFT] * th + P[R_CSHAFT] * (wr - wh)
    e = wh - P[R_WRATED]
    raw = P[R_KP] * e + P[R_KI] * integ
    pmax = P[R_PITCHMAX]
    sat = (raw <= 0.0 and e < 0.0) or (raw >= pmax and e > 0.0)
    cmd = min(max(raw, 0.0), pmax)
    dx[0] = (T_a - T_s) * P[R_IJROT]
    dx[1] = (P[R_ETA] * T_s - P[R_G] * U[U_T_GEN]) * P[R_IJHS]
    dx[2] = wr - wh
    dx[3] = min(max((cmd - beta) * P[R_IPITCHTAU], -P[R_PITCHRATE]), P[R_PITCHRATE])
    dx[4] = 0.0 if sat else e          # conditional integration (anti-windup)


@njit(**JIT)
def rotor_after_step(x, P):
    """The pitch actuator's end stops, applied after each step."""
    x[X_PITCH] = min(max(x[X_PITCH], 0.0), P[R_PITCHMAX])
