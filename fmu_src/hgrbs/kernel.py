"""Compiled right-hand side of the 22-DOF model (MODEL.md), numba ``cache=True``.

Everything here is a pure function of ``(t, y, P, U)``: the time, the state (dofs.py), the packed
parameters (layout.py) and the inputs ``U = [T_in, n_in, rho_1, rho_2]``.  No function is built at run
time, so numba's on-disk cache holds all of them.  The elements live in their own modules and are inlined
here (numerics.JIT_INLINE): ``mesh.mesh_force``, ``bearing.bearing_element``, ``gear.gear_block``.

Speed choices (the model is unchanged by them):
- the eight angles (two gears, the mesh, the torque fluctuation, four cages) go through the inlined
  ``numerics.sincos`` rather than sixteen opaque libm calls;
- each gear's 3x3 eccentric mass block (x, y, theta) is solved in closed form;
- the balls are placed by rotating ball 1's cos/sin by the precomputed offsets; the ball loop has the fixed
  length NB_MAX (padding balls are masked to zero), so the compiler vectorises it;
- ``fastmath`` without the no-NaN/no-Inf assumptions, so a state that stops being finite is still seen.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .bearing import (ball_deflection_of_s2, ball_load_of_s2, bearing_element, bearing_n_loaded, bearing_potential,
                      bearing_s2_max)
from .dofs import (BEARING_GEAR_X, BEARING_X, DOUT_E_BALL, DOUT_E_DISS, DOUT_E_PORT, DOUT_MESH_DELTA,
                   DOUT_MESH_DTE, DOUT_MESH_F, DOUT_N_IN, DOUT_N_OUT, DOUT_OMEGA_IN, DOUT_OMEGA_IN_MEAN,
                   DOUT_OMEGA_OUT, DOUT_OMEGA_OUT_MEAN, DOUT_PHI_IN, DOUT_PHI_OUT, DOUT_SHAFT1_T, DOUT_SHAFT2_T, E_BALL,
                   DOUT_E_AERO, DOUT_E_RLOSS, DOUT_E_RS, DOUT_LSS_T, DOUT_LSS_TWIST, DOUT_N_ROTOR, RS_ELOSS, RS_TW,
                   RS_W, RS_WAERO, U_T_AERO,
                   E_DISS, E_PORT, N_DOF, N_OUTPUT, N_OUTPUT_DRIVETRAIN, OMEGA, OUT_FB, OUT_MESH_DELTA,
                   OUT_MESH_DTE, OUT_MESH_F, OUT_N_OUT, OUT_SHAFT1_T, OUT_SHAFT2_T, OUT_T_OUT, PHI, TH1, TH2,
                   TH_D, TH_L, U_N_IN, U_RHO1, U_RHO2, U_T_IN, U_T_LOAD, X1, X2, Y1, Y2, Z1, Z2)
from .gear import gear_block
from .layout import (B_C, B_CAGE, B_CSX, B_CSY, B_CSZ, B_IM, B_KSX, B_KSY, B_KSZ, B_M, NBP, P_CM, P_KM, P_B0, P_CT1, P_CT2, P_ER, P_G, P_IJ1,
                     P_IJ2, P_IJD, P_IJL, P_IM1, P_IM2, P_KT1, P_KT2, P_M1, P_M2, P_OMT, P_PHIE, P_PHIT, P_RATIO,
                     P_RB1, P_RB2, P_SPSI, P_CPSI, P_TB, P_TR, P_Z1, P_RS_C, P_RS_ETA, P_RS_IJ, P_RS_IRATIO,
                     P_RS_K, P_RS_ON)
from .mesh import mesh_deflection
from .statistics import (S_B0, S_F_MAX, S_F_MIN, S_F_RMS, S_FR, S_FR_MAX, S_FR_RMS, S_FZ_MAX,
                         S_N_LOADED, S_NB, S_Q_MAX, S_T_MAX, S_T_MIN)
from .numerics import FASTMATH, JIT, JIT_INLINE, sincos  # noqa: F401  (JIT, FASTMATH: the package's options)

from .units import RPM


# the excitation switch of the shared element code (a compile-time constant at every call site below: after
# inlining, the compiler folds the branches, so the base model pays nothing for the variant)
KINEMATIC = 0         # the base model: phases from the frame, n_in an input, T_out = T1/i
DRIVETRAIN = 1        # the drivetrain variant: phases from absolute angles, frame speed a state, T_load an input


@njit(**JIT_INLINE)
def lss_torque(y, P):
    """The drivetrain variant's low-speed shaft torque (rotor.inside = 1), k theta_s + c (omega_r - omega_g),
    omega_g = (Omega + theta_d') / upstream.ratio the shaft's gearbox side."""
    wg = (y[OMEGA] + y[N_DOF + TH_D]) * P[P_RS_IRATIO]
    return P[P_RS_K] * y[RS_TW] + P[P_RS_C] * (y[RS_W] - wg)


@njit(**JIT_INLINE)
def _forces_model(t, y, P, U, f, fb, variant):
    """Generalised forces f (everything but the inertia terms) and bearing loads fb (4x3 flat) of the base
    model (variant KINEMATIC) or of the drivetrain variant (DRIVETRAIN: frame speed y[OMEGA], input torque
    U[0] without fluctuation, load torque U[1], transmission-error and cage phases from the absolute angles).
    Returns (F, delta, ddelta, T1, Tout, c1, s1, c2, s2, W1, W2, tq1, tq2): mesh force, deflection and its
    rate, the two end torques, cos/sin of the two gears' absolute angles (reused by the mass solve), their
    absolute speeds and the two shaft torques."""
    v0 = N_DOF
    ratio = P[P_RATIO]
    if variant == DRIVETRAIN:
        w1 = y[OMEGA]
    else:
        w1 = U[U_N_IN] * RPM
    w2 = w1 * ratio
    rho1 = U[U_RHO1]
    rho2 = U[U_RHO2]
    Phi = y[PHI]
    Phi2 = Phi * ratio
    ph1 = Phi + y[TH1]
    ph2 = Phi2 + y[TH2]
    c1, s1 = sincos(ph1)
    c2, s2 = sincos(ph2)
    W1 = w1 + y[v0 + TH1]
    W2 = w2 + y[v0 + TH2]
    if variant == DRIVETRAIN:
        # absolute angles drive the excitation: mesh phase z1 phi1 at the rate z1 W1, cages of phi1, phi2
        cme, sme = sincos(P[P_Z1] * ph1 + P[P_PHIE])
        wme = W1
        cage1 = ph1
        cage2 = ph2
        if P[P_RS_ON] != 0.0:        # the rotor side inside: the low-speed shaft's torque through the upstream stages
            T1 = P[P_RS_ETA] * P[P_RS_IRATIO] * lss_torque(y, P)
        else:
            T1 = U[U_T_IN]
        Tout = U[U_T_LOAD]
    else:
        cme, sme = sincos(P[P_Z1] * Phi + P[P_PHIE])
        wme = w1
        cage1 = Phi
        cage2 = Phi2
        _, sT = sincos(P[P_OMT] * t + P[P_PHIT])
        T1 = U[U_T_IN] + P[P_TR] * sT          # Eq. 7
        Tout = T1 / ratio                       # Eq. 8

    # mesh (Eqs. 2-6)
    delta, ddelta = mesh_deflection(y, P, rho1, rho2, c1, s1, c2, s2, W1, W2, cme, sme, wme)
    F = P[P_KM] * delta + P[P_CM] * ddelta
    Fx = F * P[P_CPSI]
    Fy = F * P[P_SPSI]
    Fz = F * P[P_TB]

    g = P[P_G]
    m1 = P[P_M1]
    m2 = P[P_M2]
    # torsion
    tq1 = P[P_KT1] * (y[TH_D] - y[TH1]) + P[P_CT1] * (y[v0 + TH_D] - y[v0 + TH1])
    tq2 = P[P_KT2] * (y[TH2] - y[TH_L]) + P[P_CT2] * (y[v0 + TH2] - y[v0 + TH_L])
    f[TH_D] = T1 - tq1
    f[TH1] = tq1 - F * P[P_RB1]
    f[TH2] = -tq2 + F * P[P_RB2]
    f[TH_L] = tq2 - Tout
    # gears: mesh, gravity, centrifugal terms of the eccentric centroids (the spans are added below)
    f[X1] = -Fx + m1 * rho1 * W1 * W1 * c1
    f[Y1] = -m1 * g - Fy + m1 * rho1 * W1 * W1 * s1
    f[Z1] = -Fz
    f[X2] = Fx + m2 * rho2 * W2 * W2 * c2
    f[Y2] = -m2 * g + Fy - m2 * rho2 * W2 * W2 * s2
    f[Z2] = Fz
    # bearings and shaft spans; ball 1 of bearing j at sigma_j r/(R + r) times its shaft's angle (B_CAGE)
    for j in range(4):
        o = P_B0 + j * NBP
        cc, sc = sincos((cage1 if j < 2 else cage2) * P[o + B_CAGE])
        bearing_element(y, P, o, BEARING_X[j], BEARING_GEAR_X[j], cc, sc, g, f, fb, 3 * j)
    return F, delta, ddelta, T1, Tout, c1, s1, c2, s2, W1, W2, tq1, tq2


@njit(**JIT_INLINE)
def _forces(t, y, P, U, f, fb):
    """The base model's generalised forces and bearing loads (``_forces_model`` with KINEMATIC).
    Returns (F, delta, T1, c1, s1, c2, s2)."""
    F, delta, _dd, T1, _to, c1, s1, c2, s2, _w1, _w2, _q1, _q2 = _forces_model(t, y, P, U, f, fb, KINEMATIC)
    return F, delta, T1, c1, s1, c2, s2


@njit(**JIT_INLINE)
def _accelerations(P, U, f, a, c1, s1, c2, s2):
    """Solve M(q) a = f: diagonal except each gear's (x, y, theta) block, solved in closed form."""
    for j in range(4):
        ib = BEARING_X[j]
        im = P[P_B0 + j * NBP + B_IM]
        a[ib] = f[ib] * im
        a[ib + 1] = f[ib + 1] * im
        a[ib + 2] = f[ib + 2] * im
    a[TH_D] = f[TH_D] * P[P_IJD]
    a[TH_L] = f[TH_L] * P[P_IJL]
    # gear 1: ea = rho sin(phi), eb = rho cos(phi); gear 2: y_g2 = y2 - rho2 sin(phi2) flips the sign of eb
    gear_block(f, a, X1, TH1, P[P_IM1], P[P_IJ1], U[U_RHO1] * s1, U[U_RHO1] * c1)
    gear_block(f, a, X2, TH2, P[P_IM2], P[P_IJ2], U[U_RHO2] * s2, -U[U_RHO2] * c2)


@njit(**JIT_INLINE)
def _rhs_body(t, y, P, U, dy, f, fb):
    """The base model's dy = fun(t, y) into dy; returns the mesh force F of the evaluation."""
    F, delta, T1, c1, s1, c2, s2 = _forces(t, y, P, U, f, fb)
    a = dy[N_DOF:2 * N_DOF]
    _accelerations(P, U, f, a, c1, s1, c2, s2)
    for i in range(N_DOF):
        dy[i] = y[N_DOF + i]
    dy[PHI] = U[U_N_IN] * RPM
    return F


@njit(**JIT)
def rhs_into(t, y, P, U, dy, f, fb):
    """dy = fun(t, y) with caller-provided scratch arrays f (22) and fb (12)."""
    _rhs_body(t, y, P, U, dy, f, fb)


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
    """Outputs in the order of dofs.OUTPUTS (one line per output below)."""
    F, delta, T1, c1, s1, c2, s2 = _forces(t, y, P, U, f, fb)
    for i in range(N_DOF):
        out[i] = y[i]
    for i in range(12):
        out[OUT_FB + i] = fb[i]
    out[OUT_MESH_F] = F
    out[OUT_MESH_DELTA] = delta
    out[OUT_T_OUT] = T1 / P[P_RATIO]
    out[OUT_N_OUT] = (U[U_N_IN] * RPM * P[P_RATIO] + y[N_DOF + TH_L]) / RPM
    out[OUT_SHAFT1_T] = P[P_KT1] * (y[TH_D] - y[TH1]) + P[P_CT1] * (y[N_DOF + TH_D] - y[N_DOF + TH1])
    out[OUT_SHAFT2_T] = P[P_KT2] * (y[TH2] - y[TH_L]) + P[P_CT2] * (y[N_DOF + TH2] - y[N_DOF + TH_L])
    out[OUT_MESH_DTE] = P[P_RB1] * y[TH1] - P[P_RB2] * y[TH2]


@njit(**JIT)
def outputs(t, y, P, U):
    out = np.empty(N_OUTPUT)
    outputs_into(t, y, P, U, out, np.empty(N_DOF), np.empty(12))
    return out


# ---- the drivetrain variant (MODEL.md "The drivetrain variant"; state layout in dofs.py) ----------------
@njit(**JIT_INLINE)
def _dissipation(y, P, ddelta):
    """Power dissipated by every damper, sum c v_rel^2: mesh c_m delta'^2, the two torsional shafts, the
    twelve shaft-span dampers and the twelve bearing dampers to ground."""
    v0 = N_DOF
    d1 = y[v0 + TH_D] - y[v0 + TH1]
    d2 = y[v0 + TH2] - y[v0 + TH_L]
    p = P[P_CM] * ddelta * ddelta + P[P_CT1] * d1 * d1 + P[P_CT2] * d2 * d2
    for j in range(4):
        o = P_B0 + j * NBP
        ib = v0 + BEARING_X[j]
        ig = v0 + BEARING_GEAR_X[j]
        dx = y[ib] - y[ig]
        dyy = y[ib + 1] - y[ig + 1]
        dz = y[ib + 2] - y[ig + 2]
        p += P[o + B_CSX] * dx * dx + P[o + B_CSY] * dyy * dyy + P[o + B_CSZ] * dz * dz
        p += P[o + B_C] * (y[ib] * y[ib] + y[ib + 1] * y[ib + 1] + y[ib + 2] * y[ib + 2])
    return p


@njit(**JIT_INLINE)
def _ball_pass_power(y, P, fb, W1, W2):
    """sum_j sum_k (dV_j/dphi_k) phi_k': the explicit rate of change of the bearings' potential with the ball
    angles at fixed displacements.  dV/dphi_k = Q_k (v_k/S_k)(-x sin phi_k + y cos phi_k), so the sum over the
    balls of bearing j is y F_bx - x F_by (its load's moment about the ideal centre, sign flipped), and every
    ball of it moves at sigma_j c_j times its shaft's absolute speed (B_CAGE)."""
    p = 0.0
    for j in range(4):
        o = P_B0 + j * NBP
        ib = BEARING_X[j]
        w = (W1 if j < 2 else W2) * P[o + B_CAGE]
        p += (y[ib + 1] * fb[3 * j] - y[ib] * fb[3 * j + 1]) * w
    return p


@njit(**JIT)
def rhs_drivetrain_into(t, y, P, U, dy, f, fb):
    """dy = fun(t, y) of the drivetrain variant, U = [T_in, T_load, rho_1, rho_2], y of length
    dofs.N_STATE_DRIVETRAIN; scratch f (22) and fb (12) as rhs_into."""
    F, delta, ddelta, T1, Tout, c1, s1, c2, s2, W1, W2, tq1, tq2 = _forces_model(t, y, P, U, f, fb, DRIVETRAIN)
    a = dy[N_DOF:2 * N_DOF]
    _accelerations(P, U, f, a, c1, s1, c2, s2)
    for i in range(N_DOF):
        dy[i] = y[N_DOF + i]
    Om = y[OMEGA]
    dy[PHI] = Om
    dy[OMEGA] = 0.0
    ratio = P[P_RATIO]
    dy[E_PORT] = T1 * (Om + y[N_DOF + TH_D]) - Tout * (ratio * Om + y[N_DOF + TH_L])
    dy[E_DISS] = _dissipation(y, P, ddelta)
    dy[E_BALL] = _ball_pass_power(y, P, fb, W1, W2)
    if P[P_RS_ON] != 0.0:
        # the rotor side: J_r omega_r' = T_aero - T_s, theta_s' = omega_r - omega_g; the aerodynamic work and
        # the shaft damper's and the upstream stages' losses (T_s omega_g = T1 omega_in + (1 - eta) T_s omega_g)
        wg = (Om + y[N_DOF + TH_D]) * P[P_RS_IRATIO]
        Ts = P[P_RS_K] * y[RS_TW] + P[P_RS_C] * (y[RS_W] - wg)
        dw = y[RS_W] - wg
        dy[RS_W] = (U[U_T_AERO] - Ts) * P[P_RS_IJ]
        dy[RS_TW] = dw
        dy[RS_WAERO] = U[U_T_AERO] * y[RS_W]
        dy[RS_ELOSS] = P[P_RS_C] * dw * dw + (1.0 - P[P_RS_ETA]) * Ts * wg
    else:
        dy[RS_W] = 0.0
        dy[RS_TW] = 0.0
        dy[RS_WAERO] = 0.0
        dy[RS_ELOSS] = 0.0


@njit(**JIT)
def rhs_drivetrain(t, y, P, U):
    dy = np.empty_like(y)
    rhs_drivetrain_into(t, y, P, U, dy, np.empty(N_DOF), np.empty(12))
    return dy


@njit(**JIT)
def generalized_forces_drivetrain(t, y, P, U):
    """The 22 generalised forces (without inertia) of the variant at state y."""
    f = np.empty(N_DOF)
    fb = np.empty(12)
    _forces_model(t, y, P, U, f, fb, DRIVETRAIN)
    return f


@njit(**JIT)
def outputs_drivetrain_into(t, y, P, U, out, f, fb):
    """Outputs of the variant in the order of dofs.DRIVETRAIN_OUTPUTS."""
    F, delta, ddelta, T1, Tout, c1, s1, c2, s2, W1, W2, tq1, tq2 = _forces_model(t, y, P, U, f, fb, DRIVETRAIN)
    for i in range(N_DOF):
        out[i] = y[i]
    for i in range(12):
        out[OUT_FB + i] = fb[i]
    out[DOUT_MESH_F] = F
    out[DOUT_MESH_DELTA] = delta
    out[DOUT_N_OUT] = (P[P_RATIO] * y[OMEGA] + y[N_DOF + TH_L]) / RPM
    out[DOUT_SHAFT1_T] = tq1
    out[DOUT_SHAFT2_T] = tq2
    out[DOUT_MESH_DTE] = P[P_RB1] * y[TH1] - P[P_RB2] * y[TH2]
    out[DOUT_N_IN] = (y[OMEGA] + y[N_DOF + TH_D]) / RPM
    out[DOUT_E_PORT] = y[E_PORT]
    out[DOUT_E_DISS] = y[E_DISS]
    out[DOUT_E_BALL] = y[E_BALL]
    w_in = y[OMEGA] + y[N_DOF + TH_D]
    w_out = P[P_RATIO] * y[OMEGA] + y[N_DOF + TH_L]
    out[DOUT_OMEGA_IN] = w_in
    out[DOUT_OMEGA_OUT] = w_out
    out[DOUT_PHI_IN] = terminal_angle_in(y)
    out[DOUT_PHI_OUT] = terminal_angle_out(y, P[P_RATIO])
    out[DOUT_OMEGA_IN_MEAN] = w_in          # the value at the point (H = 0); interval_means_into after a step
    out[DOUT_OMEGA_OUT_MEAN] = w_out
    if P[P_RS_ON] != 0.0:
        out[DOUT_N_ROTOR] = y[RS_W] / RPM
        out[DOUT_LSS_T] = lss_torque(y, P)
        out[DOUT_LSS_TWIST] = y[RS_TW]
        out[DOUT_E_AERO] = y[RS_WAERO]
        out[DOUT_E_RLOSS] = y[RS_ELOSS]
        out[DOUT_E_RS] = 0.5 * y[RS_W] * y[RS_W] / P[P_RS_IJ] + 0.5 * P[P_RS_K] * y[RS_TW] * y[RS_TW]
    else:
        for k in range(DOUT_N_ROTOR, DOUT_E_RS + 1):
            out[k] = 0.0


@njit(**JIT_INLINE)
def terminal_angle_in(y):
    """Absolute angle of the variant's input terminal, Phi + theta_d [rad]."""
    return y[PHI] + y[TH_D]


@njit(**JIT_INLINE)
def terminal_angle_out(y, ratio):
    """Absolute angle of the variant's output terminal, (z1/z2) Phi + theta_l [rad]."""
    return ratio * y[PHI] + y[TH_L]


@njit(**JIT)
def interval_means_into(phi_in0, phi_out0, y1, H, ratio, out):
    """The interval-mean terminal speeds of a communication step of length H > 0 that started at the terminal
    angles phi_in0, phi_out0 and ended at state y1 (the same angle expressions as the outputs phi_in, phi_out:
    mean * H is their increment to rounding) into out (DRIVETRAIN_OUTPUTS order); H <= 0 leaves the point
    values that outputs_drivetrain_into wrote."""
    if H > 0.0:
        out[DOUT_OMEGA_IN_MEAN] = (terminal_angle_in(y1) - phi_in0) / H
        out[DOUT_OMEGA_OUT_MEAN] = (terminal_angle_out(y1, ratio) - phi_out0) / H


@njit(**JIT)
def outputs_drivetrain(t, y, P, U):
    out = np.empty(N_OUTPUT_DRIVETRAIN)
    outputs_drivetrain_into(t, y, P, U, out, np.empty(N_DOF), np.empty(12))
    return out


@njit(**JIT)
def rebase(y, ratio):
    """Move the variant's frame speed to the input terminal's absolute speed, in place: Omega += theta_d',
    and each torsional DOF's theta' -= its ratio (1 or i) times the change.  Absolute angles (Phi, theta
    unchanged) and absolute speeds stay the same."""
    d = y[N_DOF + TH_D]
    y[OMEGA] += d
    y[N_DOF + TH_D] -= d
    y[N_DOF + TH1] -= d
    y[N_DOF + TH2] -= ratio * d
    y[N_DOF + TH_L] -= ratio * d


# ---- interval statistics and clean starts: NEW entries (``_forces`` is left as it is) ----------------------
# Generic over the 22-DOF stage models: a sample is a function of the state y, the packed P, the mesh force F
# and the bearing loads fb of one right-hand-side evaluation, plus the cage angles of the model
# (integrators.model_cage_cs).  Layout of a point vector pt (N_PT): the values at one instant,
#     pt[0] mesh.F   pt[1] shaft1.T   pt[2 + j] F_r^2   pt[6 + j] |F_z|   pt[10 + j] max_k S_k^2 (bearing.py)
# (squares: no square root per step; the max over the interval is taken on them and rooted once at its end)
N_PT = 14


@njit(**JIT)
def rhs_mesh_into(t, y, P, U, dy, f, fb):
    """``rhs_into`` that also returns the mesh force F of the evaluation (for the interval statistics)."""
    return _rhs_body(t, y, P, U, dy, f, fb)


@njit(**JIT_INLINE)
def cage_cs(y, P, j):
    """cos/sin of ball 1's angle of bearing j (0-based) in the base model: sigma_j c_j times its shaft's
    nominal angle (Phi for bearings 1-2, i Phi for 3-4), as ``_forces`` places it."""
    a = y[PHI] if j < 2 else y[PHI] * P[P_RATIO]
    return sincos(a * P[P_B0 + j * NBP + B_CAGE])


@njit(**JIT_INLINE)
def cage_cs_drivetrain(y, P, j):
    """The same in the drivetrain variant, whose cages follow their gears' absolute angles (Phi + theta_1,
    i Phi + theta_2), as ``_forces_model`` places them."""
    a = y[PHI] + y[TH1] if j < 2 else y[PHI] * P[P_RATIO] + y[TH2]
    return sincos(a * P[P_B0 + j * NBP + B_CAGE])


@njit(**JIT_INLINE)
def shaft1_torque(y, P):
    """T_s1 = k_t1 (theta_d - theta_1) + c_t1 (theta_d' - theta_1'), the input-shaft torque (MODEL.md §5)."""
    return P[P_KT1] * (y[TH_D] - y[TH1]) + P[P_CT1] * (y[N_DOF + TH_D] - y[N_DOF + TH1])


@njit(**JIT_INLINE)
def sample_point(y, P, F, fb, cs, pt):
    """The values of one instant into pt (layout above), from the state y, the mesh force F and the bearing
    loads fb of the evaluation at y, and the cage cos/sin of the four bearings cs (8: c, s per bearing)."""
    pt[0] = F
    pt[1] = shaft1_torque(y, P)
    for j in range(4):
        bx = fb[3 * j]
        by = fb[3 * j + 1]
        pt[2 + j] = bx * bx + by * by
        pt[6 + j] = abs(fb[3 * j + 2])
        ib = BEARING_X[j]
        pt[10 + j] = bearing_s2_max(P, P_B0 + j * NBP, cs[2 * j], cs[2 * j + 1], y[ib], y[ib + 1], y[ib + 2])


@njit(**JIT_INLINE)
def sample_deflection(P, pt, j):
    """Contact deflection [m] of the most loaded ball of bearing j (0-based) in the point pt."""
    return ball_deflection_of_s2(P, P_B0 + j * NBP, pt[10 + j])


@njit(**JIT_INLINE)
def stats_reset(acc):
    for i in range(acc.shape[0]):
        acc[i] = 0.0
    acc[S_F_MAX] = -math.inf
    acc[S_F_MIN] = math.inf
    acc[S_T_MAX] = -math.inf
    acc[S_T_MIN] = math.inf


@njit(**JIT_INLINE)
def stats_add(acc, pt, w):
    """Fold the point pt, weighted by the internal step length w, into the running statistics acc (until
    ``stats_finish``: sums of w F^2 in the rms slots, the max of F_r^2 and of S^2 in the F_r_max and Q_max
    slots)."""
    F = pt[0]
    acc[S_F_MAX] = max(acc[S_F_MAX], F)
    acc[S_F_MIN] = min(acc[S_F_MIN], F)
    acc[S_F_RMS] += w * F * F
    T = pt[1]
    acc[S_T_MAX] = max(acc[S_T_MAX], T)
    acc[S_T_MIN] = min(acc[S_T_MIN], T)
    for j in range(4):
        o = S_B0 + S_NB * j
        fr2 = pt[2 + j]
        acc[o + S_FR_MAX] = max(acc[o + S_FR_MAX], fr2)
        acc[o + S_FR_RMS] += w * fr2
        acc[o + S_FZ_MAX] = max(acc[o + S_FZ_MAX], pt[6 + j])
        acc[o + S_Q_MAX] = max(acc[o + S_Q_MAX], pt[10 + j])


@njit(**JIT_INLINE)
def stats_finish(acc, wsum, pt_end, y_end, P, cs):
    """Turn the running values into the statistics: rms over wsum = H, roots of the squared maxima, the ball
    load of the largest S^2, and the values at the communication point (F_r from the point pt_end at y_end,
    n_loaded from the ball loop at y_end with cage cos/sin cs)."""
    acc[S_F_RMS] = math.sqrt(acc[S_F_RMS] / wsum)
    for j in range(4):
        o = S_B0 + S_NB * j
        acc[o + S_FR_RMS] = math.sqrt(acc[o + S_FR_RMS] / wsum)
        acc[o + S_FR_MAX] = math.sqrt(acc[o + S_FR_MAX])
        acc[o + S_Q_MAX] = ball_load_of_s2(P, P_B0 + j * NBP, acc[o + S_Q_MAX])
        acc[o + S_FR] = math.sqrt(pt_end[2 + j])
        ib = BEARING_X[j]
        acc[o + S_N_LOADED] = bearing_n_loaded(P, P_B0 + j * NBP, cs[2 * j], cs[2 * j + 1],
                                               y_end[ib], y_end[ib + 1], y_end[ib + 2])


@njit(**JIT_INLINE)
def ramp_into(r, P, U, Pr, Ur):
    """Clean start (solver.ramp): Pr, Ur = P, U with the excitations scaled by the factor r in [0, 1] -- the
    transmission-error ripple e_r, the torque fluctuation T_r and the eccentricities rho_1, rho_2.  The mean
    loads (T_in, e_0, gravity) are those of the static start and are not ramped."""
    Pr[P_ER] = r * P[P_ER]
    Pr[P_TR] = r * P[P_TR]
    Ur[U_RHO1] = r * U[U_RHO1]
    Ur[U_RHO2] = r * U[U_RHO2]


# ---- linearisation by central differences, compiled (the 88 + 44 evaluations of a linearisation cost ~4 ms
# as calls from Python, one FMU start's largest share after the static solve) --------------------------------
@njit(**JIT)
def force_jacobian_fd(y0, P, U, variant, steps, offset):
    """-df/dy for the N_DOF state entries from ``offset`` (0: the displacements, K = -df/dq; N_DOF: the
    velocities, C = -df/dq') at state y0 by central differences of the generalised forces of the base
    (variant KINEMATIC) or of the drivetrain variant (DRIVETRAIN): column k from f(y0 +- steps[k] e_(offset +
    k)), t = 0."""
    J = np.empty((N_DOF, N_DOF))
    for k in range(N_DOF):
        i = offset + k
        d = steps[k]
        yp = y0.copy()
        ym = y0.copy()
        yp[i] += d
        ym[i] -= d
        if variant == DRIVETRAIN:
            fp = generalized_forces_drivetrain(0.0, yp, P, U)
            fm = generalized_forces_drivetrain(0.0, ym, P, U)
        else:
            fp = generalized_forces(0.0, yp, P, U)
            fm = generalized_forces(0.0, ym, P, U)
        for r in range(N_DOF):
            J[r, k] = -(fp[r] - fm[r]) / (2 * d)
    return J


@njit(**JIT)
def mesh_deflection_gradient(y0, P, U, d):
    """d delta / dq (N_DOF) of the base model at y0 by central differences of step d."""
    g = np.empty(N_DOF)
    for k in range(N_DOF):
        yp = y0.copy()
        ym = y0.copy()
        yp[k] += d
        ym[k] -= d
        g[k] = (outputs(0.0, yp, P, U)[OUT_MESH_DELTA] - outputs(0.0, ym, P, U)[OUT_MESH_DELTA]) / (2 * d)
    return g


@njit(**JIT)
def static_energy(t, y, P, U):
    """Potential energy of the base model at state y, the velocities left out: mesh 1/2 k_m delta^2, the
    torsional and shaft-span springs, the Hertz contacts 2/5 K_c delta^(5/2), the weights and the potential
    of the end torques, -T_1 theta_d + T_1/i theta_L (reference.energy_ref at rest).  Its gradient is minus
    the generalised forces of the springs and loads (``generalized_forces`` at zero velocity): the static
    solve minimises it."""
    f = np.empty(N_DOF)
    fb = np.empty(12)
    F, delta, T1, c1, s1, c2, s2 = _forces(t, y, P, U, f, fb)
    ratio = P[P_RATIO]
    g = P[P_G]
    V = 0.5 * P[P_KM] * delta * delta
    V += 0.5 * P[P_KT1] * (y[TH_D] - y[TH1]) ** 2 + 0.5 * P[P_KT2] * (y[TH2] - y[TH_L]) ** 2
    V += P[P_M1] * g * y[Y1] + P[P_M2] * g * y[Y2]
    for j in range(4):
        o = P_B0 + j * NBP
        ib = BEARING_X[j]
        ig = BEARING_GEAR_X[j]
        V += 0.5 * (P[o + B_KSX] * (y[ib] - y[ig]) ** 2 + P[o + B_KSY] * (y[ib + 1] - y[ig + 1]) ** 2
                    + P[o + B_KSZ] * (y[ib + 2] - y[ig + 2]) ** 2)
        V += P[o + B_M] * g * y[ib + 1]
        cc, sc = cage_cs(y, P, j)
        V += bearing_potential(P, o, cc, sc, y[ib], y[ib + 1], y[ib + 2])
    return V - T1 * y[TH_D] + T1 / ratio * y[TH_L]
