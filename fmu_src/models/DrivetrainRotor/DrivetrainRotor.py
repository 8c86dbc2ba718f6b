"""pythonfmu slave: the rotor with its upstream stages and pitch controller (hgrbs.drivetrain.Rotor).
Inputs wind speed ``v`` and generator torque ``T_gen``; outputs the gear stage's inputs ``n_in`` and
``T_in`` and the rotor's own signals (speed, aerodynamic torque and power, tip-speed ratio, Cp, pitch)."""
from pathlib import Path

import numpy as np

from hgrbs_fmi.physics import load_hgrbs

# before anything imports hgrbs: this module is the first load of an FMU's script, from its resources
# folder (the script's own folder); later loads in the process reuse sys.modules (hgrbs_fmi.physics)
load_hgrbs(Path(__file__).resolve().parent)

from hgrbs.drivetrain import ROTOR_PARAMS, Rotor  # noqa: E402

from hgrbs_fmi.slave import DrivetrainSlave, committed_order, variables  # noqa: E402

_DESC = {
    "n_in": "Gear stage input speed: gearbox-side low-speed shaft speed times ratio_up",
    "T_in": "Gear stage input torque: low-speed shaft torque times eta_up / ratio_up",
    "n_rotor": "Rotor speed",
    "T_aero": "Aerodynamic torque 0.5 rho pi R^3 v^2 Cp / lambda",
    "T_shaft": "Low-speed shaft torque",
    "P_aero": "Aerodynamic power T_aero * omega_rotor",
    "P_loss": "Power lost in the upstream stages (1 - eta_up) T_shaft omega",
    "tsr": "Tip-speed ratio omega_rotor R / v",
    "Cp": "Power coefficient Cp(lambda, pitch)",
    "pitch": "Blade pitch angle",
}

VARIABLES = committed_order("DrivetrainRotor", variables(
    inputs=[("v", "m/s", 11.0, "Hub-height wind speed"),
            ("T_gen", "N.m", 0.0, "Generator torque (on the generator shaft)")],
    outputs=[(n, Rotor.OUTPUT_UNITS[n], _DESC[n]) for n in Rotor.OUTPUTS],
    params=ROTOR_PARAMS))


class DrivetrainRotor(DrivetrainSlave):
    description = ("Rotor (Cp(lambda, pitch) aerodynamics, PI pitch control) with the low-speed shaft and the "
                   "upstream stages: two-mass rigid-body dynamics of the drivetrain")
    VARIABLES = VARIABLES
    PARAMS = ROTOR_PARAMS
    COMPONENT = "Rotor"

    def make(self, params):
        return Rotor(params)

    def start(self, obj, inputs):
        obj.initialize(inputs["v"])

    def step(self, obj, t, dt, inputs):
        obj.advance(t, dt, inputs["v"], inputs["T_gen"])

    def outputs(self, obj, inputs):
        return obj.outputs(inputs["v"])

    # the FMU state as JSON-able data: the 5 states; the rest of the object follows from the parameters
    def physics_state(self, obj):
        return {"x": obj.x.tolist()}

    def restore_physics(self, obj, data):
        obj.x = np.array(data["x"], dtype=float)
