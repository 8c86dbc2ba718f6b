"""Bearing element (Eqs. 9-20, 22-26): one angular contact ball bearing on its bearing mass, and the shaft span
that joins the mass to its gear.  Inlined into the kernel's right-hand side (numerics.JIT_INLINE)."""
from __future__ import annotations

import math

from numba import njit

from .dofs import N_DOF
from .layout import (B_ACA, B_ASA, B_C, B_COS, B_CSX, B_CSY, B_CSZ, B_KC, B_KSX, B_KSY, B_KSZ, B_M, B_MASK,
                     B_OFF, B_SENSE, B_SIN)
from .numerics import JIT_INLINE
from .params import NB_MAX


@njit(**JIT_INLINE)
def bearing_load(P, o, c0, s0, x, y, z):
    """Eq. 20: load (F_bx, F_by, F_bz) the bearing whose block starts at P[o] carries to the housing at
    bearing-mass displacement (x, y, z); (c0, s0) = cos/sin of its ball 1 angle (sigma * cage angle, Eq. 12).

    The ball loop has the fixed length NB_MAX (padding balls are masked to zero), so it vectorises; per ball
    it costs two square roots and one division, which share the divider and bound the loop."""
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    uu = u * u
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
        S = math.sqrt(uu + v * v)
        d = S - off
        d = d if d > 0.0 else 0.0
        w = P[o + B_MASK + k] * d * math.sqrt(d) / S        # Q_k / (K_c S)
        fx += w * v * cphi
        fy += w * v * sphi
        fz += w
    kc = P[o + B_KC]
    return kc * fx, kc * fy, kc * P[o + B_SENSE] * u * fz


@njit(**JIT_INLINE)
def bearing_element(y, P, o, ib, ig, c0, s0, g, f, fb, jb):
    """Bearing mass at DOF ib (x, y, z) on the gear at DOF ig: writes the mass's generalised forces (shaft span,
    bearing damping, -F_b, gravity), adds the span's reaction to the gear's, and stores F_b in fb[jb:jb+3]."""
    v0 = N_DOF
    bx, by, bz = bearing_load(P, o, c0, s0, y[ib], y[ib + 1], y[ib + 2])
    fb[jb] = bx
    fb[jb + 1] = by
    fb[jb + 2] = bz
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


# the max-reduction over the balls vectorises only with LLVM's no-NaN flag, so this one function (called on
# accepted, finite states only) is compiled with full fastmath and not inlined at numba's IR level (LLVM
# inlines it with its own flags)
JIT_MAXLOOP = dict(cache=True, fastmath=True, error_model="numpy", nogil=True)


@njit(**JIT_MAXLOOP)
def bearing_s2_max(P, o, c0, s0, x, y, z):
    """max_k S_k^2 = u^2 + max_k v_k^2 over the balls of the bearing whose block starts at P[o], at
    bearing-mass displacement (x, y, z): the most loaded ball's squared curvature-centre distance.

    Q_k = K_c max(S_k - A0 - gamma_0, 0)^1.5 (Eq. 18) grows with S_k, and S_k with |v_k| (u is the same for
    every ball), so the largest ball load is ``ball_load_of_s2(P, o, bearing_s2_max(...))``: exact, the max
    of the Q_k that ``bearing_load`` sums, from one short loop without square roots (padding balls are masked
    to 0, below any real ball's v_k^2); the max over the steps of an interval is taken on S^2 directly."""
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    aca = P[o + B_ACA]
    # the projection x cos(phi_k) + y sin(phi_k) with the ball offsets: a = x c0 + y s0, b = y c0 - x s0
    a = x * c0 + y * s0
    b = y * c0 - x * s0
    vmax2 = 0.0
    for k in range(NB_MAX):
        v = aca + a * P[o + B_COS + k] + b * P[o + B_SIN + k]
        vmax2 = max(vmax2, P[o + B_MASK + k] * v * v)
    return u * u + vmax2


@njit(**JIT_INLINE)
def ball_deflection_of_s2(P, o, s2):
    """Contact deflection delta = max(S - A0 - gamma_0, 0) of a ball at squared distance s2 (Eqs. 14-16)."""
    d = math.sqrt(s2) - P[o + B_OFF]
    return d if d > 0.0 else 0.0


@njit(**JIT_INLINE)
def ball_load_of_s2(P, o, s2):
    """Hertz ball load Q = K_c delta^1.5 (Eq. 18) of a ball at squared distance s2."""
    d = ball_deflection_of_s2(P, o, s2)
    return P[o + B_KC] * d * math.sqrt(d)


@njit(**JIT_INLINE)
def bearing_n_loaded(P, o, c0, s0, x, y, z):
    """Number of balls in contact (delta_k > 0, Eq. 18) of the bearing whose block starts at P[o]."""
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    uu = u * u
    aca = P[o + B_ACA]
    off = P[o + B_OFF]
    n = 0
    for k in range(NB_MAX):
        if P[o + B_MASK + k] != 0.0:
            ck = P[o + B_COS + k]
            sk = P[o + B_SIN + k]
            v = aca + x * (c0 * ck - s0 * sk) + y * (s0 * ck + c0 * sk)
            if math.sqrt(uu + v * v) - off > 0.0:
                n += 1
    return n
