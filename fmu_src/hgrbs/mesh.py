"""Mesh element (Eqs. 2-6): deflection along the line of action of the two gears' rotating centroids, with the
transmission error, and the mesh force.  Inlined into the kernel's right-hand side."""
from __future__ import annotations

from numba import njit

from .dofs import N_DOF, TH1, TH2, X1, X2, Y1, Y2, Z1, Z2
from .layout import P_CM, P_CPSI, P_E0, P_ER, P_KM, P_RB1, P_RB2, P_SPSI, P_TB, P_Z1
from .numerics import JIT_INLINE


@njit(**JIT_INLINE)
def mesh_deflection(y, P, rho1, rho2, c1, s1, c2, s2, W1, W2, cme, sme, w1):
    """(delta, delta'): deflection along the line of action (Eq. 3) and its rate, for gear angles with
    cos/sin (c1, s1), (c2, s2), absolute speeds W1, W2, and the transmission-error phase's cos/sin (cme, sme)
    turning at w1 (the rate of the mesh phase is z1 w1: the base's nominal speed, the variant's absolute
    speed of gear 1)."""
    v0 = N_DOF
    cpsi = P[P_CPSI]
    spsi = P[P_SPSI]
    tb = P[P_TB]
    e = P[P_E0] + P[P_ER] * sme
    edot = P[P_ER] * cme * P[P_Z1] * w1
    delta = (P[P_RB1] * y[TH1] - P[P_RB2] * y[TH2]
             + (y[X1] + rho1 * c1 - y[X2] - rho2 * c2) * cpsi
             + (y[Y1] + rho1 * s1 - y[Y2] + rho2 * s2) * spsi
             + (y[Z1] - y[Z2]) * tb - e)
    ddelta = (P[P_RB1] * y[v0 + TH1] - P[P_RB2] * y[v0 + TH2]
              + (y[v0 + X1] - rho1 * s1 * W1 - y[v0 + X2] + rho2 * s2 * W2) * cpsi
              + (y[v0 + Y1] + rho1 * c1 * W1 - y[v0 + Y2] + rho2 * c2 * W2) * spsi
              + (y[v0 + Z1] - y[v0 + Z2]) * tb - edot)
    return delta, ddelta


@njit(**JIT_INLINE)
def mesh_force(y, P, rho1, rho2, c1, s1, c2, s2, W1, W2, cme, sme, w1):
    """(F, delta): mesh force F = k_m delta + c_m delta' (Eq. 4) and deflection delta (arguments as
    mesh_deflection)."""
    delta, ddelta = mesh_deflection(y, P, rho1, rho2, c1, s1, c2, s2, W1, W2, cme, sme, w1)
    return P[P_KM] * delta + P[P_CM] * ddelta, delta
