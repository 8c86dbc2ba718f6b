"""Compiled right-hand side of the 22-DOF model (MODEL.md), numba ``cache=True``.

Everything here is a pure function of ``(t, y, P, U)``: the time, the state (dofs.py), the packed
parameters (layout.py) and the inputs ``U = [T_in, n_in, rho_1, rho_2]``.  No function is built at run
time, so numba's on-disk cache holds all of them.

Speed choices (the model is unchanged by them):
- each gear's 3x3 eccentric mass block (x, y, theta) is solved in closed form;
- the cage angle's cos/sin is computed once per bearing and the balls are placed by rotating it by the
  precomputed offsets; the ball loop has the fixed length NB_MAX (padding balls are masked to zero), so
  the compiler vectorises it;
- ``fastmath`` without the no-NaN/no-Inf assumptions, so a state that stops being finite is still seen;
- the helpers are inlined into the right-hand side (``JIT_INLINE``).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dofs import (N_DOF, PHI, TH_D, TH1, TH2, TH_L, X1, Y1, Z1, X2, Y2, Z2, BEARING_X, BEARING_GEAR_X,
                   N_OUTPUT, OUT_FB, OUT_MESH_F, OUT_MESH_DELTA, OUT_T_OUT, OUT_N_OUT,
                   U_T_IN, U_N_IN, U_RHO1, U_RHO2)
from .layout import (P_JD, P_J1, P_J2, P_JL, P_M1, P_M2, P_KT1, P_CT1, P_KT2, P_CT2, P_KM, P_CM,
                     P_RB1, P_RB2, P_CPSI, P_SPSI, P_TB, P_E0, P_ER, P_PHIE, P_Z1, P_RATIO, P_TR,
                     P_OMT, P_PHIT, P_G, P_IJD, P_IJ1, P_IJ2, P_IJL, P_IM1, P_IM2, P_B0, NBP, B_M, B_IM, B_C, B_KSX, B_KSY, B_KSZ, B_CSX, B_CSY,
                     B_CSZ, B_KC, B_ASA, B_ACA, B_OFF, B_SENSE, B_CAGE, B_COS, B_SIN, B_MASK)
from .params import NB_MAX

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}   # fastmath minus nnan/ninf
JIT = dict(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
# the helpers of the right-hand side are inlined at numba's IR level: left as calls, each bearing's ball
# loop is a latency-bound chain the CPU cannot overlap with the next (one evaluation 360 -> 250 ns)
JIT_INLINE = dict(JIT, inline="always")
RPM = math.pi / 30.0


@njit(**JIT)
def bearing_load(P, j, cage_phase, x, y, z):
    """Eq. 20: load (F_bx, F_by, F_bz) that bearing j carries to the housing at bearing-mass displacement
    (x, y, z) and cage angle ``cage_phase``."""
    return _bearing_load(P, j, math.cos(cage_phase), math.sin(cage_phase), x, y, z)


@njit(**JIT_INLINE)
def _bearing_load(P, j, c0, s0, x, y, z):
    """bearing_load with the cage angle given by its cosine c0 and sine s0."""
    o = P_B0 + j * NBP
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    aca = P[o + B_ACA]
    off = P[o + B_OFF]
    fx = 0.0
    fy = 0.0
    fz = 0.0
    for k in range(NB_MAX):
        ck = P[o + B_COS + k]
        sk = P[o + B_SIN + k]
        cphi = c0 * ck - s0 * sk
        sphi = s0 * ck + c0 * sk
        v = aca + x * cphi + y * sphi
        S = math.sqrt(u * u + v * v)
        d = S - off
        d = d if d > 0.0 else 0.0
        w = P[o + B_MASK + k] * d * math.sqrt(d) / S        # Q_k / (K_c S)
        fx += w * v * cphi
        fy += w * v * sphi
        fz += w
    kc = P[o + B_KC]
    return kc * fx, kc * fy, kc * P[o + B_SENSE] * u * fz


@njit(**JIT_INLINE)
def _forces(t, y, P, U, f, fb):
    """Generalised forces f (everything but the inertia terms) and bearing loads fb (4x3 flat).
    Returns (F, delta, T1, c1, s1, c2, s2): mesh force, mesh deflection, input torque and cos/sin of the
    two gears' rotation angles (reused by the mass solve)."""
    v0 = N_DOF
    w1 = U[U_N_IN] * RPM
    ratio = P[P_RATIO]
    w2 = w1 * ratio
    rho1 = U[U_RHO1]
    rho2 = U[U_RHO2]
    Phi = y[PHI]
    th1 = y[TH1]
    th2 = y[TH2]
    ph1 = Phi + th1
    ph2 = Phi * ratio + th2
    c1 = math.cos(ph1)
    s1 = math.sin(ph1)
    c2 = math.cos(ph2)
    s2 = math.sin(ph2)
    W1 = w1 + y[v0 + TH1]
    W2 = w2 + y[v0 + TH2]

    # mesh (Eqs. 2-6)
    cpsi = P[P_CPSI]
    spsi = P[P_SPSI]
    tb = P[P_TB]
    rb1 = P[P_RB1]
    rb2 = P[P_RB2]
    me = P[P_Z1] * Phi + P[P_PHIE]
    e = P[P_E0] + P[P_ER] * math.sin(me)
    edot = P[P_ER] * math.cos(me) * P[P_Z1] * w1
    delta = (rb1 * th1 - rb2 * th2
             + (y[X1] + rho1 * c1 - y[X2] - rho2 * c2) * cpsi
             + (y[Y1] + rho1 * s1 - y[Y2] + rho2 * s2) * spsi
             + (y[Z1] - y[Z2]) * tb - e)
    ddelta = (rb1 * y[v0 + TH1] - rb2 * y[v0 + TH2]
              + (y[v0 + X1] - rho1 * s1 * W1 - y[v0 + X2] + rho2 * s2 * W2) * cpsi
              + (y[v0 + Y1] + rho1 * c1 * W1 - y[v0 + Y2] + rho2 * c2 * W2) * spsi
              + (y[v0 + Z1] - y[v0 + Z2]) * tb - edot)
    F = P[P_KM] * delta + P[P_CM] * ddelta
    Fx = F * cpsi
    Fy = F * spsi
    Fz = F * tb

    # torques (Eqs. 7-8)
    T1 = U[U_T_IN] + P[P_TR] * math.sin(P[P_OMT] * t + P[P_PHIT])
    Tout = T1 / ratio

    g = P[P_G]
    m1 = P[P_M1]
    m2 = P[P_M2]
    for i in range(N_DOF):
        f[i] = 0.0
    # torsion
    tq1 = P[P_KT1] * (y[TH_D] - th1) + P[P_CT1] * (y[v0 + TH_D] - y[v0 + TH1])
    tq2 = P[P_KT2] * (th2 - y[TH_L]) + P[P_CT2] * (y[v0 + TH2] - y[v0 + TH_L])
    f[TH_D] = T1 - tq1
    f[TH1] = tq1 - F * rb1
    f[TH2] = -tq2 + F * rb2
    f[TH_L] = tq2 - Tout
    # gears: mesh, gravity, centrifugal terms of the eccentric centroids
    f[X1] = -Fx + m1 * rho1 * W1 * W1 * c1
    f[Y1] = -m1 * g - Fy + m1 * rho1 * W1 * W1 * s1
    f[Z1] = -Fz
    f[X2] = Fx + m2 * rho2 * W2 * W2 * c2
    f[Y2] = -m2 * g + Fy - m2 * rho2 * W2 * W2 * s2
    f[Z2] = Fz
    # bearings and shaft spans
    cage_prev = 0.0
    cc = 1.0
    sc = 0.0
    for j in range(4):
        o = P_B0 + j * NBP
        ib = BEARING_X[j]
        ig = BEARING_GEAR_X[j]
        cage = (Phi if j < 2 else Phi * ratio) * P[o + B_CAGE]
        if j == 0 or cage != cage_prev:     # the two bearings of a shaft usually share the cage angle
            cc = math.cos(cage)
            sc = math.sin(cage)
            cage_prev = cage
        bx, by, bz = _bearing_load(P, j, cc, sc, y[ib], y[ib + 1], y[ib + 2])
        fb[3 * j] = bx
        fb[3 * j + 1] = by
        fb[3 * j + 2] = bz
        sx = P[o + B_KSX] * (y[ib] - y[ig]) + P[o + B_CSX] * (y[v0 + ib] - y[v0 + ig])
        sy = P[o + B_KSY] * (y[ib + 1] - y[ig + 1]) + P[o + B_CSY] * (y[v0 + ib + 1] - y[v0 + ig + 1])
        sz = P[o + B_KSZ] * (y[ib + 2] - y[ig + 2]) + P[o + B_CSZ] * (y[v0 + ib + 2] - y[v0 + ig + 2])
        cb = P[o + B_C]
        f[ib] = -sx - cb * y[v0 + ib] - bx
        f[ib + 1] = -sy - cb * y[v0 + ib + 1] - by - P[o + B_M] * g
        f[ib + 2] = -sz - cb * y[v0 + ib + 2] - bz
        f[ig] += sx
        f[ig + 1] += sy
        f[ig + 2] += sz
    return F, delta, T1, c1, s1, c2, s2


@njit(**JIT_INLINE)
def _accelerations(P, U, f, a, c1, s1, c2, s2):
    """Solve M(q) a = f: diagonal except each gear's (x, y, theta) block, solved in closed form."""
    for j in range(4):
        o = P_B0 + j * NBP
        ib = BEARING_X[j]
        im = P[o + B_IM]
        a[ib] = f[ib] * im
        a[ib + 1] = f[ib + 1] * im
        a[ib + 2] = f[ib + 2] * im
    a[TH_D] = f[TH_D] * P[P_IJD]
    a[TH_L] = f[TH_L] * P[P_IJL]
    # gear 1: M = [[m, 0, -m ea], [0, m, m eb], [-m ea, m eb, J + m rho^2]], ea = rho sin(phi), eb = rho cos(phi)
    _gear_block(f, a, X1, TH1, P[P_IM1], P[P_IJ1], U[U_RHO1] * s1, U[U_RHO1] * c1)
    # gear 2: y_g2 = y2 - rho2 sin(phi2) flips the sign of eb
    _gear_block(f, a, X2, TH2, P[P_IM2], P[P_IJ2], U[U_RHO2] * s2, -U[U_RHO2] * c2)


@njit(**JIT_INLINE)
def _gear_block(f, a, ix, ith, im, ij, ea, eb):
    """Closed-form solve of one gear's (x, y, theta) eccentric mass block (z decoupled).  The Schur
    complement of the theta entry is J + m rho^2 - m rho^2 = J, so theta'' comes first."""
    r1 = f[ix]
    r2 = f[ix + 1]
    tdd = (f[ith] + ea * r1 - eb * r2) * ij
    a[ith] = tdd
    a[ix] = r1 * im + ea * tdd
    a[ix + 1] = r2 * im - eb * tdd
    a[ix + 2] = f[ix + 2] * im


@njit(**JIT)
def rhs_into(t, y, P, U, dy, f, fb):
    """dy = fun(t, y) with caller-provided scratch arrays f (22) and fb (12)."""
    F, delta, T1, c1, s1, c2, s2 = _forces(t, y, P, U, f, fb)
    a = dy[N_DOF:2 * N_DOF]
    _accelerations(P, U, f, a, c1, s1, c2, s2)
    for i in range(N_DOF):
        dy[i] = y[N_DOF + i]
    dy[PHI] = U[U_N_IN] * RPM


@njit(**JIT)
def rhs(t, y, P, U):
    """dy/dt = fun(t, y; P, U): the pure right-hand side (allocates its result)."""
    dy = np.empty_like(y)
    f = np.empty(N_DOF)
    fb = np.empty(12)
    rhs_into(t, y, P, U, dy, f, fb)
    return dy


@njit(**JIT)
def generalized_forces(t, y, P, U):
    """The 22 generalised forces (without inertia) at state y: zero at a static equilibrium."""
    f = np.empty(N_DOF)
    fb = np.empty(12)
    _forces(t, y, P, U, f, fb)
    return f


@njit(**JIT)
def outputs_into(t, y, P, U, out, f, fb):
    """Outputs in the order of dofs.OUTPUT_NAMES."""
    F, delta, T1, c1, s1, c2, s2 = _forces(t, y, P, U, f, fb)
    for i in range(N_DOF):
        out[i] = y[i]
    for i in range(12):
        out[OUT_FB + i] = fb[i]
    out[OUT_MESH_F] = F
    out[OUT_MESH_DELTA] = delta
    out[OUT_T_OUT] = T1 / P[P_RATIO]
    out[OUT_N_OUT] = (U[U_N_IN] * RPM * P[P_RATIO] + y[N_DOF + TH_L]) / RPM


@njit(**JIT)
def outputs(t, y, P, U):
    out = np.empty(N_OUTPUT)
    outputs_into(t, y, P, U, out, np.empty(N_DOF), np.empty(12))
    return out
