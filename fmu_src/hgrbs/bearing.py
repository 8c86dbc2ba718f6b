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


@njit(**JIT_INLINE)
def ball_gap(P, o, k, c0, s0, x, y, uu):
    """S_k - A0 - gamma_0 of ball k of the bearing whose block starts at P[o] (positive: the contact
    deflection delta_k, Eqs. 14-16), uu = u^2 of ``bearing_load``; the cold paths' per-ball geometry (the
    kernel's loop keeps its own, written for the vectoriser)."""
    ck = P[o + B_COS + k]
    sk = P[o + B_SIN + k]
    v = P[o + B_ACA] + x * (c0 * ck - s0 * sk) + y * (s0 * ck + c0 * sk)
    return math.sqrt(uu + v * v) - P[o + B_OFF]


@njit(**JIT_INLINE)
def bearing_potential(P, o, c0, s0, x, y, z):
    """Hertz potential 2/5 K_c sum_k delta_k^(5/2) of the bearing whose block starts at P[o] (Eq. 18
    integrated: its gradient is -F_b of ``bearing_load``), arguments as ``bearing_load``."""
    u = P[o + B_ASA] + P[o + B_SENSE] * z
    V = 0.0
    for k in range(NB_MAX):
        d = ball_gap(P, o, k, c0, s0, x, y, u * u)
        d = d if d > 0.0 else 0.0
        V += P[o + B_MASK + k] * d * d * math.sqrt(d)
    return 0.4 * P[o + B_KC] * V


# the most loaded ball's search runs in groups of four balls with four running maxima, one per lane: each
# lane is a reduction of its own, so the compiler packs the four into one vector without reordering a
# reduction (which LLVM does for a max only under the no-NaN assumption the kernel does not make).  Written
# as one loop with one running max and compiled apart with full fastmath, it stayed scalar (a negative-index
# check per ball, and a call per bearing): 85-100 ns for the four bearings, against 12.5 ns so
assert NB_MAX % 4 == 0, "bearing_s2_max takes the balls four at a time"


@njit(**JIT_INLINE)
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
    m0 = 0.0
    m1 = 0.0
    m2 = 0.0
    m3 = 0.0
    for g in range(NB_MAX // 4):
        k = o + 4 * g
        v0 = aca + a * P[k + B_COS] + b * P[k + B_SIN]
        v1 = aca + a * P[k + 1 + B_COS] + b * P[k + 1 + B_SIN]
        v2 = aca + a * P[k + 2 + B_COS] + b * P[k + 2 + B_SIN]
        v3 = aca + a * P[k + 3 + B_COS] + b * P[k + 3 + B_SIN]
        x0 = P[k + B_MASK] * v0 * v0
        x1 = P[k + 1 + B_MASK] * v1 * v1
        x2 = P[k + 2 + B_MASK] * v2 * v2
        x3 = P[k + 3 + B_MASK] * v3 * v3
        m0 = x0 if x0 > m0 else m0
        m1 = x1 if x1 > m1 else m1
        m2 = x2 if x2 > m2 else m2
        m3 = x3 if x3 > m3 else m3
    m01 = m0 if m0 > m1 else m1
    m23 = m2 if m2 > m3 else m3
    return u * u + (m01 if m01 > m23 else m23)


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
    n = 0
    for k in range(NB_MAX):
        if P[o + B_MASK + k] != 0.0 and ball_gap(P, o, k, c0, s0, x, y, u * u) > 0.0:
            n += 1
    return n
