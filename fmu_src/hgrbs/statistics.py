"""Interval statistics of a communication step: ONE table of them (the single source for the FMU variables)
and the divergence bounds of the guarded integration.

Each statistic is taken over the last communication interval (t_k, t_k + H], its end point included and
its start point excluded (that one belongs to the interval before), from the state at the end of every
internal step of the integrator (RK4: every step; DP5: every accepted step).  The rms is time-weighted,

    F_rms = sqrt( sum_i h_i F(t_i)^2 / H ),   H = sum_i h_i,

the value at each step's end t_i weighted by that step's length h_i (the mean is included).  ``F_r`` and
``n_loaded`` are values at the communication point t_k + H.  With H = 0 (and in initialization mode,
``GearStage.initial_statistics``) every statistic is the value at the point itself (rms = |value|).

The values come from the integrator at almost no cost: the forces at y_n are evaluated anyway in the first
stage of step n + 1 (DP5: in the last stage of step n, FSAL), so they are taken from there, plus one
evaluation at the interval's end for RK4.  The largest ball load needs no second ball loop of the Hertz law:
Q_k is monotone in |v_k| (MODEL.md Eqs. 13-18), so the most loaded ball is the one with the largest v_k^2,
and Q_max = K_c max(sqrt(u^2 + v_max^2) - A0 - gamma_0, 0)^1.5 -- exact, one short loop per bearing.

Layout of a statistics vector (``N_STAT`` floats, the order of ``STATISTICS``)::

    0 mesh.F_max   1 mesh.F_min   2 mesh.F_rms
    3 + 6 j + (0 F_r, 1 F_r_max, 2 F_r_rms, 3 F_z_max, 4 Q_max, 5 n_loaded)     for bearing j + 1 (j = 0..3)
    27 shaft1.T_max   28 shaft1.T_min
"""
from __future__ import annotations

from typing import NamedTuple


class Statistic(NamedTuple):
    name: str
    unit: str
    description: str
    type: str            # FMI type of the output variable: "Real" or "Integer"


_B = ("F_r", "F_r_max", "F_r_rms", "F_z_max", "Q_max", "n_loaded")

STATISTICS: tuple[Statistic, ...] = (
    Statistic("mesh.F_max", "N", "Largest mesh force (Eq. 4) over the last communication interval, at every "
                                 "internal step", "Real"),
    Statistic("mesh.F_min", "N", "Smallest mesh force (Eq. 4) over the last communication interval, at every "
                                 "internal step", "Real"),
    Statistic("mesh.F_rms", "N", "Time-weighted rms of the mesh force over the last communication interval "
                                 "(mean included)", "Real"),
    *(s for j in range(1, 5) for s in (
        Statistic(f"bearing{j}.F_r", "N", f"Radial load of bearing {j}, sqrt(F_x^2 + F_y^2) (Eq. 20), at the "
                                          "communication point", "Real"),
        Statistic(f"bearing{j}.F_r_max", "N", f"Largest radial load of bearing {j} over the last communication "
                                              "interval", "Real"),
        Statistic(f"bearing{j}.F_r_rms", "N", f"Time-weighted rms of the radial load of bearing {j} over the "
                                              "last communication interval", "Real"),
        Statistic(f"bearing{j}.F_z_max", "N", f"Largest axial load |F_z| of bearing {j} over the last "
                                              "communication interval", "Real"),
        Statistic(f"bearing{j}.Q_max", "N", f"Largest single-ball load Q_k (Eq. 18) of bearing {j} over the last "
                                            "communication interval", "Real"),
        Statistic(f"bearing{j}.n_loaded", "1", f"Balls of bearing {j} in contact (delta_k > 0) at the "
                                               "communication point", "Integer"),
    )),
    Statistic("shaft1.T_max", "N.m", "Largest input-shaft torque k_t1 (theta_d - theta_1) + c_t1 (theta_d' - "
                                     "theta_1') over the last communication interval", "Real"),
    Statistic("shaft1.T_min", "N.m", "Smallest input-shaft torque over the last communication interval", "Real"),
)
STAT_NAMES: tuple[str, ...] = tuple(s.name for s in STATISTICS)
STAT = {s.name: i for i, s in enumerate(STATISTICS)}
N_STAT = len(STATISTICS)

# index constants (module-level ints: compile-time constants in the compiled loops)
S_F_MAX, S_F_MIN, S_F_RMS = 0, 1, 2
S_B0 = 3                    # first bearing block
S_NB = 6                    # statistics per bearing
S_FR, S_FR_MAX, S_FR_RMS, S_FZ_MAX, S_Q_MAX, S_N_LOADED = range(6)    # offsets inside a bearing block
S_T_MAX, S_T_MIN = 27, 28
assert N_STAT == 29 and STAT_NAMES[S_T_MAX] == "shaft1.T_max"
assert all(STAT_NAMES[S_B0 + S_NB * j + k] == f"bearing{j + 1}.{b}" for j in range(4) for k, b in enumerate(_B))

# ---- the divergence guard's physical bounds ----------------------------------------------------------------
MAX_DISPLACEMENT = 2e-3
"""[m] Largest |q| of any translational DOF (bearing masses and gear centres, x, y, z) the guarded
integration accepts.  The static deflections are 49-282 um at the reference state (gear2.y the largest) and the
bearing clearance 60 um (MODEL.md); 2 mm is ~7x the largest static displacement and would mean a Hertz contact deflection of the order of millimetres,
far outside the model's validity.  A state beyond it ends the step with IntegrationError."""

MAX_CONTACT_DEFLECTION = 5e-4
"""[m] Largest ball contact deflection delta_k = S_k - A0 - gamma_0 (Eqs. 14-18) accepted when the statistics
are computed, i.e. a ball-load bound Q_k <= K_c (5e-4)^1.5 per bearing: ~5x the static contact deflection
of the most loaded ball (78-103 um at the reference state, bearings 1-4), hence a ball load ~11x the static
one.  A static state beyond either bound is refused at initialization (GearStage.check_static).  (Without statistics the
displacement bound holds the contact deflection below ~sqrt(3) MAX_DISPLACEMENT.)"""

# status codes of the guarded loops (integrators.py): what ended a step early
OK, NOT_FINITE, DISPLACEMENT_BOUND, BALL_LOAD_BOUND, STEP_COLLAPSED, TOO_MANY_STEPS = range(6)
