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
GEAR_X = (X1, X2)
GEAR_TH = (TH1, TH2)
ANGLE_DOFS = (TH_D, TH1, TH2, TH_L)

PHI = 2 * N_DOF          # index of the integrated input-shaft phase in the state
N_STATE = 2 * N_DOF + 1

# Inputs that may change during a run, in the order of the input vector u.
INPUT_NAMES: tuple[str, ...] = ("T_in", "n_in", "rho_1", "rho_2")
U_T_IN, U_N_IN, U_RHO1, U_RHO2 = range(4)
N_INPUT = len(INPUT_NAMES)

# Derived outputs, in the order of the output vector returned by the kernel's ``outputs``.
BEARING_LOAD_NAMES: tuple[str, ...] = tuple(
    f"bearing{j}.F_{c}" for j in range(1, 5) for c in ("x", "y", "z")
)
OUTPUT_NAMES: tuple[str, ...] = DOF_NAMES + BEARING_LOAD_NAMES + ("mesh.F", "mesh.delta", "T_out", "n_out")
N_OUTPUT = len(OUTPUT_NAMES)
OUT_FB = N_DOF                      # first bearing load
OUT_MESH_F = N_DOF + 12
OUT_MESH_DELTA = OUT_MESH_F + 1
OUT_T_OUT = OUT_MESH_F + 2
OUT_N_OUT = OUT_MESH_F + 3
OUTPUT = {name: i for i, name in enumerate(OUTPUT_NAMES)}

OUTPUT_UNITS = {**{n: ("rad" if n.endswith("theta") else "m") for n in DOF_NAMES},
                **{n: "N" for n in BEARING_LOAD_NAMES},
                "mesh.F": "N", "mesh.delta": "m", "T_out": "N.m", "n_out": "rpm"}
