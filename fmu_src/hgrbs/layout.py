"""Packed parameter vector ``P`` for the compiled kernel: one float64 array, fixed layout.

``pack(params)`` turns a validated :class:`~hgrbs.params.Parameters` into it once, with every derived
geometric quantity (base radii, line-of-action direction, bearing geometry, ball offsets) precomputed, so
the right-hand side does no trigonometry on constants.
"""
from __future__ import annotations

import math

import numpy as np

from .dofs import BEARING_ORBIT
from .params import NB_MAX, Parameters

# ---- scalar slots -------------------------------------------------------------------------------
(P_JD, P_J1, P_J2, P_JL, P_M1, P_M2, P_KT1, P_CT1, P_KT2, P_CT2, P_KM, P_CM, P_RB1, P_RB2,
 P_CPSI, P_SPSI, P_TB, P_E0, P_ER, P_PHIE, P_Z1, P_RATIO, P_TR, P_OMT, P_PHIT, P_G, P_IJD, P_IJ1, P_IJ2, P_IJL, P_IM1, P_IM2) = range(32)
P_B0 = 32   # first bearing block

# ---- per-bearing block (bearing j starts at P_B0 + j * NBP) ------------------------------------------
# B_CAGE: sigma_j r/(R + r), the ball orbit angle per radian of the shaft (sigma = dofs.BEARING_ORBIT)
(B_M, B_C, B_KSX, B_KSY, B_KSZ, B_CSX, B_CSY, B_CSZ, B_KC, B_ASA, B_ACA, B_OFF, B_SENSE, B_CAGE,
 B_IM) = range(15)
B_COS = 16                      # NB_MAX cosines of the ball offsets 2 pi k / N_b
B_SIN = B_COS + NB_MAX          # NB_MAX sines
B_MASK = B_SIN + NB_MAX         # NB_MAX: 1 for a real ball, 0 for padding
NBP = B_MASK + NB_MAX

# ---- the drivetrain variant's rotor side (rotor.inside = 1: the rotor's inertia, the low-speed shaft and the
# upstream stages in the stage; all 0 = off, as ``pack`` leaves them): pack_rotor_side sets them
P_RS0 = P_B0 + 4 * NBP
(P_RS_ON, P_RS_IJ, P_RS_K, P_RS_C, P_RS_IRATIO, P_RS_ETA) = range(P_RS0, P_RS0 + 6)
N_P = P_RS0 + 6
ROTOR_SIDE_NAMES = ("rotor.inside", "rotor.J", "lss.k", "lss.c", "upstream.ratio", "upstream.eta")


def pack_rotor_side(P: np.ndarray, rs: dict) -> None:
    """Write the rotor side's slots of P from its values (variant_parameters.csv's ROTOR_SIDE_NAMES, checked
    there): reciprocals of the rotor inertia and the upstream ratio, the kernel multiplies.  rotor.inside = 0
    clears them (the variant then takes T_in as an input, as without them)."""
    P[P_RS0:N_P] = 0.0
    if int(rs["rotor.inside"]) == 1:
        P[P_RS_ON] = 1.0
        P[P_RS_IJ] = 1.0 / rs["rotor.J"]
        P[P_RS_K], P[P_RS_C] = rs["lss.k"], rs["lss.c"]
        P[P_RS_IRATIO] = 1.0 / rs["upstream.ratio"]
        P[P_RS_ETA] = rs["upstream.eta"]


def pack(p: Parameters) -> np.ndarray:
    P = np.zeros(N_P)
    P[P_JD], P[P_J1], P[P_J2], P[P_JL] = p["input.J"], p["gear1.J"], p["gear2.J"], p["load.J"]
    P[P_M1], P[P_M2] = p["gear1.m"], p["gear2.m"]
    P[P_KT1], P[P_CT1], P[P_KT2], P[P_CT2] = p["shaft1.k_t"], p["shaft1.c_t"], p["shaft2.k_t"], p["shaft2.c_t"]
    P[P_KM], P[P_CM] = p["mesh.k"], p["mesh.c"]
    P[P_RB1], P[P_RB2] = p.base_radius(1), p.base_radius(2)
    psi = p["mesh.alpha_1"] - p.alpha_t
    P[P_CPSI], P[P_SPSI] = math.cos(psi), math.sin(psi)
    P[P_TB] = math.tan(p.beta_b) if p["mesh.base_helix"] == 1 else math.tan(p["mesh.beta"])
    P[P_E0], P[P_ER], P[P_PHIE] = p["mesh.e_0"], p["mesh.e_r"], p["mesh.phi_e"]
    P[P_Z1], P[P_RATIO] = p["gear1.teeth"], p.ratio
    P[P_TR], P[P_OMT], P[P_PHIT] = p["torque.T_r"], p["torque.omega"], p["torque.phi"]
    P[P_G] = p["g"]
    # reciprocals: the kernel multiplies instead of dividing (a division costs ~4x a multiplication)
    P[P_IJD], P[P_IJ1], P[P_IJ2], P[P_IJL] = 1 / P[P_JD], 1 / P[P_J1], 1 / P[P_J2], 1 / P[P_JL]
    P[P_IM1], P[P_IM2] = 1 / P[P_M1], 1 / P[P_M2]
    for j in range(4):
        b = f"bearing{j + 1}."
        o = P_B0 + j * NBP
        P[o + B_M], P[o + B_C] = p[b + "m"], p[b + "c"]
        P[o + B_IM] = 1.0 / p[b + "m"]
        P[o + B_KSX], P[o + B_KSY], P[o + B_KSZ] = p[b + "k_sx"], p[b + "k_sy"], p[b + "k_sz"]
        P[o + B_CSX], P[o + B_CSY], P[o + B_CSZ] = p[b + "c_sx"], p[b + "c_sy"], p[b + "c_sz"]
        P[o + B_KC] = p[b + "K_c"]
        d_b, a0, g0 = p[b + "d_b"], p[b + "alpha_0"], p[b + "gamma_0"]
        A0 = (p[b + "f_i"] + p[b + "f_o"] - 1.0) * d_b          # r_i + r_o - d_b
        if p["clearance_model"] == 0:   # physical: a radial gap, delta = S - A0 - gamma_0
            A, off = A0, A0 + g0
        else:                           # as printed: gamma_0 enlarges A, delta = S - A
            A, off = A0 + g0, A0 + g0
        P[o + B_ASA], P[o + B_ACA], P[o + B_OFF] = A * math.sin(a0), A * math.cos(a0), off
        P[o + B_SENSE] = p[b + "axial_sense"]
        P[o + B_CAGE] = BEARING_ORBIT[j] * p.cage_ratio(j + 1)
        nb = p[b + "N_b"]
        k = np.arange(NB_MAX)
        ang = 2.0 * np.pi * k / nb
        P[o + B_COS:o + B_COS + NB_MAX] = np.where(k < nb, np.cos(ang), 1.0)
        P[o + B_SIN:o + B_SIN + NB_MAX] = np.where(k < nb, np.sin(ang), 0.0)
        P[o + B_MASK:o + B_MASK + NB_MAX] = (k < nb).astype(float)
    return P
