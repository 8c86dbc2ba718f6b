"""The one DOF index map: the kernel, the numpy reference, the FMU variables and the tests all read it.

State vector layout (length ``N_STATE``)::

    y[0:22]   q     the 22 displacements in the order of Eq. 21
    y[22:44]  qdot  their velocities
    y[44]     Phi   nominal input-shaft rotation angle, the integral of omega_1 dt

Every other nominal phase is a fixed multiple of ``Phi`` because the ratios between them are parameters that
cannot change during a run: driven shaft ``Phi * z1/z2``, mesh (transmission error) ``Phi * z1``, cages
``Phi_shaft * r/(R + r)``.  Integrating the one angle keeps all of them continuous when the speed input
changes, and exactly commensurate, which separately integrated phases would only be to round-off.
"""
from __future__ import annotations

from typing import NamedTuple

# Eq. 21, in order.  Names are the FMU output variable names.
DOF_NAMES: tuple[str, ...] = (
    "input.theta",
    "bearing1.x", "bearing1.y", "bearing1.z",
    "gear1.x", "gear1.y", "gear1.z", "gear1.theta",
    "bearing2.x", "bearing2.y", "bearing2.z",
    "bearing3.x", "bearing3.y", "bearing3.z",
    "gear2.x", "gear2.y", "gear2.z", "gear2.theta",
    "bearing4.x", "bearing4.y", "bearing4.z",
    "load.theta",
)
N_DOF = len(DOF_NAMES)
assert N_DOF == 22

DOF = {name: i for i, name in enumerate(DOF_NAMES)}

# Named indices (module-level ints: numba treats them as compile-time constants).
TH_D = DOF["input.theta"]
XB1, YB1, ZB1 = DOF["bearing1.x"], DOF["bearing1.y"], DOF["bearing1.z"]
X1, Y1, Z1, TH1 = DOF["gear1.x"], DOF["gear1.y"], DOF["gear1.z"], DOF["gear1.theta"]
XB2, YB2, ZB2 = DOF["bearing2.x"], DOF["bearing2.y"], DOF["bearing2.z"]
XB3, YB3, ZB3 = DOF["bearing3.x"], DOF["bearing3.y"], DOF["bearing3.z"]
X2, Y2, Z2, TH2 = DOF["gear2.x"], DOF["gear2.y"], DOF["gear2.z"], DOF["gear2.theta"]
XB4, YB4, ZB4 = DOF["bearing4.x"], DOF["bearing4.y"], DOF["bearing4.z"]
TH_L = DOF["load.theta"]

# Bearing j (0-based) -> index of its x DOF (y, z follow) and of the x DOF of the gear it carries.
BEARING_X = (XB1, XB2, XB3, XB4)
BEARING_GEAR_X = (X1, X1, X2, X2)
# Orbit sense sigma of each bearing's balls (Eq. 12, MODEL.md): phi_k = sigma * cage angle + 2 pi (k-1)/N_b.
# The balls orbit in their own shaft's sense; the driven shaft turns clockwise in the x-y frame (its centroid
# is y_g2 = y2 - rho2 sin phi2), so sigma = -1 for bearings 3-4.  layout.pack folds it into the cage ratio
# slot; the numpy reference reads it from here too.
BEARING_ORBIT = (1.0, 1.0, -1.0, -1.0)

PHI = 2 * N_DOF          # index of the integrated input-shaft phase in the state
N_STATE = 2 * N_DOF + 1

# Inputs that may change during a run, in the order of the input vector u.
INPUT_NAMES: tuple[str, ...] = ("T_in", "n_in", "rho_1", "rho_2")
U_T_IN, U_N_IN, U_RHO1, U_RHO2 = range(4)
assert len(INPUT_NAMES) == 4

# The outputs, in the order of the kernel's output vector: ONE table of (name, unit, description) rows.
# Adding an output is one row here plus the line in kernel.outputs_into that computes it.
class Output(NamedTuple):
    name: str
    unit: str
    description: str


OUTPUTS: tuple[Output, ...] = (
    *(Output(n, "rad" if n.endswith("theta") else "m", f"Displacement {n} (Eq. 21 DOF, from the nominal motion)")
      for n in DOF_NAMES),
    *(Output(f"bearing{j}.F_{c}", "N", f"Load bearing {j} carries to the housing (Eq. 20), {c} component")
      for j in range(1, 5) for c in ("x", "y", "z")),
    Output("mesh.F", "N", "Dynamic mesh force along the line of action (Eq. 4)"),
    Output("mesh.delta", "m", "Relative displacement along the line of action (mesh deflection, Eq. 3)"),
    Output("T_out", "N.m", "Load torque on the output terminal, the kinematic T1/i of Eq. 8 (torque fluctuation "
                           "included)"),
    Output("n_out", "rpm", "Speed of the output terminal (nominal driven speed plus torsional vibration)"),
    Output("shaft1.T", "N.m", "Torque in the driving shaft, k_t1 (theta_d - theta_1) + c_t1 (theta_d' - theta_1')"),
    Output("shaft2.T", "N.m", "Torque in the driven shaft, k_t2 (theta_2 - theta_l) + c_t2 (theta_2' - theta_l')"),
    Output("mesh.DTE", "m", "Dynamic transmission error along the line of action, r_b1 theta_1 - r_b2 theta_2"),
)
OUTPUT_NAMES: tuple[str, ...] = tuple(r[0] for r in OUTPUTS)
OUTPUT_UNITS: dict[str, str] = {r[0]: r[1] for r in OUTPUTS}
OUTPUT_DESCRIPTIONS: dict[str, str] = {r[0]: r[2] for r in OUTPUTS}
N_OUTPUT = len(OUTPUTS)
OUTPUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}
BEARING_LOAD_NAMES: tuple[str, ...] = tuple(n for n in OUTPUT_NAMES if n.startswith("bearing") and ".F_" in n)
# index constants (module-level ints: compile-time constants for the kernel)
OUT_FB = OUTPUT["bearing1.F_x"]     # first of the 12 bearing loads (bearing-major, x y z)
OUT_MESH_F = OUTPUT["mesh.F"]
OUT_MESH_DELTA = OUTPUT["mesh.delta"]
OUT_T_OUT = OUTPUT["T_out"]
OUT_N_OUT = OUTPUT["n_out"]
OUT_SHAFT1_T = OUTPUT["shaft1.T"]
OUT_SHAFT2_T = OUTPUT["shaft2.T"]
OUT_MESH_DTE = OUTPUT["mesh.DTE"]
assert OUTPUT_NAMES[:N_DOF] == DOF_NAMES and OUT_FB == N_DOF and len(BEARING_LOAD_NAMES) == 12


# ---- the drivetrain variant (model id integrators.GEAR_STAGE_DRIVETRAIN) ---------------------------------
# State: the base's [q (22), qdot (22), Phi] followed by the frame speed and three energy integrals::
#
#     y[44]  Phi     frame angle (the input shaft's nominal rotation), dPhi/dt = Omega
#     y[45]  Omega   frame speed [rad/s], constant within a step (dOmega/dt = 0); rebase moves it
#     y[46]  W_port  work of the two port torques, int (T_in phi_d' - T_load phi_l') dt  [J]
#     y[47]  E_diss  energy dissipated by every damper, int sum c v_rel^2 dt            [J]
#     y[48]  W_ball  work of ball passage, int sum_j sum_k dV_j/dphi_k phi_k' dt          [J]
#
# Absolute angles phi = r Phi + theta, absolute speeds r Omega + theta' (r = 1 for the input terminal and
# gear 1, r = i = z1/z2 for gear 2 and the output terminal).
#
# and the rotor side (MODEL.md's drivetrain variant with ``rotor.inside = 1``: the turbine cut across the rotor's
# inertia, the low-speed shaft and the upstream stages inside the stage; inert, derivatives 0, when it is 0)::
#
#     y[49]  omega_r  rotor speed [rad/s] (absolute)
#     y[50]  theta_s  twist of the low-speed shaft, rotor angle - input terminal angle / upstream.ratio [rad]
#     y[51]  W_aero   work of the aerodynamic torque on the rotor, int T_aero omega_r dt  [J]
#     y[52]  E_rloss  energy the rotor side loses: the shaft's damper and the upstream stages' loss  [J]
OMEGA = N_STATE
E_PORT = N_STATE + 1
E_DISS = N_STATE + 2
E_BALL = N_STATE + 3
RS_W = N_STATE + 4
RS_TW = N_STATE + 5
RS_WAERO = N_STATE + 6
RS_ELOSS = N_STATE + 7
N_STATE_DRIVETRAIN = N_STATE + 8

DRIVETRAIN_INPUT_NAMES: tuple[str, ...] = ("T_in", "T_load", "rho_1", "rho_2", "T_aero")
U_T_AERO = 4            # the aerodynamic torque on the rotor (rotor.inside = 1)
U_T_LOAD = 1            # the slot of n_in in the base's input vector
assert DRIVETRAIN_INPUT_NAMES[U_T_IN] == "T_in" and DRIVETRAIN_INPUT_NAMES[U_RHO1] == "rho_1"

_BASE_DT = {r.name: r for r in OUTPUTS if r.name != "T_out"}
_BASE_DT.update({n: Output(n, "rad" if n.endswith("theta") else "m",
                           f"Displacement {n} (Eq. 21 DOF; angles as vibration about the rotating frame)")
                 for n in DOF_NAMES})
_BASE_DT["n_out"] = Output("n_out", "rpm", "Absolute speed of the output terminal")
DRIVETRAIN_OUTPUTS: tuple[Output, ...] = (
    *_BASE_DT.values(),
    Output("n_in", "rpm", "Absolute speed of the input terminal"),
    Output("energy.port_work", "J", "Work of the two port torques since the start, "
                                    "int (T_in phi_d' - T_load phi_l') dt"),
    Output("energy.dissipated", "J", "Energy dissipated by all dampers since the start (mesh, torsional shafts, "
                                     "shaft spans, bearings to ground)"),
    Output("energy.ball_pass_work", "J", "Work of ball passage since the start, int sum dV_bearing/dphi_k phi_k' dt "
                                         "(port_work + ball_pass_work = change of kinetic and elastic energy + "
                                         "dissipated)"),
    # the ports a drivetrain host couples to (docs/coupling.md): speeds in SI, the terminals' absolute angles
    # (integrated by the model's own state, phi = r Phi + theta), and the interval-mean speeds, so that a host's
    # shaft spring twists by the angle difference and its damper takes the mean speed (energy-consistent)
    Output("omega_in", "rad/s", "Absolute speed of the input terminal (n_in in SI)"),
    Output("omega_out", "rad/s", "Absolute speed of the output terminal (n_out in SI)"),
    Output("phi_in", "rad", "Absolute angle of the input terminal, Phi + theta_d: the model's own integral of "
                            "omega_in (continuous, never wrapped; at the start -theta_1 of the static state)"),
    Output("phi_out", "rad", "Absolute angle of the output terminal, (z1/z2) Phi + theta_l: the model's own "
                             "integral of omega_out (continuous, never wrapped)"),
    Output("omega_in_mean", "rad/s", "Mean speed of the input terminal over the last communication interval, "
                                     "(phi_in(t) - phi_in(t - H)) / H; at the start and after H = 0 the "
                                     "speed at the point"),
    Output("omega_out_mean", "rad/s", "Mean speed of the output terminal over the last communication interval, "
                                      "(phi_out(t) - phi_out(t - H)) / H; at the start and after H = 0 the "
                                      "speed at the point"),
    # the rotor side (rotor.inside = 1; with 0 these read 0): what the rotor's FMU reads back (its speed for
    # the tip-speed ratio) and what the turbine's energy balance and loads take
    Output("n_rotor", "rpm", "Rotor speed (rotor.inside = 1: the rotor's inertia is in this model; else 0)"),
    Output("lss.T", "N.m", "Torque in the low-speed shaft, lss.k theta_s + lss.c (omega_r - omega_in / "
                           "upstream.ratio) (rotor.inside = 1; else 0)"),
    Output("lss.twist", "rad", "Twist of the low-speed shaft, rotor angle - phi_in / upstream.ratio "
                               "(rotor.inside = 1; else 0)"),
    Output("energy.aero_work", "J", "Work of the aerodynamic torque on the rotor since the start, int T_aero "
                                    "omega_r dt (rotor.inside = 1; else 0)"),
    Output("energy.rotor_side_loss", "J", "Energy the rotor side lost since the start: the low-speed shaft's "
                                          "damper and the upstream stages' (1 - upstream.eta) (rotor.inside = 1)"),
    Output("energy.rotor_side", "J", "Kinetic energy of the rotor and elastic energy of the low-speed shaft, "
                                     "J_r omega_r^2 / 2 + lss.k theta_s^2 / 2 (rotor.inside = 1; else 0)"),
)
del _BASE_DT
DRIVETRAIN_OUTPUT_NAMES: tuple[str, ...] = tuple(r[0] for r in DRIVETRAIN_OUTPUTS)
DRIVETRAIN_OUTPUT_UNITS: dict[str, str] = {r[0]: r[1] for r in DRIVETRAIN_OUTPUTS}
DRIVETRAIN_OUTPUT_DESCRIPTIONS: dict[str, str] = {r[0]: r[2] for r in DRIVETRAIN_OUTPUTS}
N_OUTPUT_DRIVETRAIN = len(DRIVETRAIN_OUTPUTS)
DRIVETRAIN_OUTPUT = {name: i for i, name in enumerate(DRIVETRAIN_OUTPUT_NAMES)}
DOUT_MESH_F = DRIVETRAIN_OUTPUT["mesh.F"]
DOUT_MESH_DELTA = DRIVETRAIN_OUTPUT["mesh.delta"]
DOUT_N_OUT = DRIVETRAIN_OUTPUT["n_out"]
DOUT_SHAFT1_T = DRIVETRAIN_OUTPUT["shaft1.T"]
DOUT_SHAFT2_T = DRIVETRAIN_OUTPUT["shaft2.T"]
DOUT_MESH_DTE = DRIVETRAIN_OUTPUT["mesh.DTE"]
DOUT_N_IN = DRIVETRAIN_OUTPUT["n_in"]
DOUT_E_PORT = DRIVETRAIN_OUTPUT["energy.port_work"]
DOUT_E_DISS = DRIVETRAIN_OUTPUT["energy.dissipated"]
DOUT_E_BALL = DRIVETRAIN_OUTPUT["energy.ball_pass_work"]
DOUT_OMEGA_IN = DRIVETRAIN_OUTPUT["omega_in"]
DOUT_OMEGA_OUT = DRIVETRAIN_OUTPUT["omega_out"]
DOUT_PHI_IN = DRIVETRAIN_OUTPUT["phi_in"]
DOUT_PHI_OUT = DRIVETRAIN_OUTPUT["phi_out"]
DOUT_OMEGA_IN_MEAN = DRIVETRAIN_OUTPUT["omega_in_mean"]
DOUT_OMEGA_OUT_MEAN = DRIVETRAIN_OUTPUT["omega_out_mean"]
DOUT_N_ROTOR = DRIVETRAIN_OUTPUT["n_rotor"]
DOUT_LSS_T = DRIVETRAIN_OUTPUT["lss.T"]
DOUT_LSS_TWIST = DRIVETRAIN_OUTPUT["lss.twist"]
DOUT_E_AERO = DRIVETRAIN_OUTPUT["energy.aero_work"]
DOUT_E_RLOSS = DRIVETRAIN_OUTPUT["energy.rotor_side_loss"]
DOUT_E_RS = DRIVETRAIN_OUTPUT["energy.rotor_side"]
assert DRIVETRAIN_OUTPUT_NAMES[:N_DOF + 12] == OUTPUT_NAMES[:N_DOF + 12]
assert (DOUT_N_ROTOR, DOUT_LSS_T, DOUT_LSS_TWIST, DOUT_E_AERO, DOUT_E_RLOSS, DOUT_E_RS) == tuple(
    range(DOUT_N_ROTOR, DOUT_N_ROTOR + 6)), "the rotor side's outputs are one contiguous block (kernel clears it)"
