"""pythonfmu slave: the rotor with its compliant low-speed shaft, upstream stages and pitch controller
(hgrbs.drivetrain.Rotor).  Inputs wind speed ``v`` and the gear stage's input speed ``n_in`` (the gearbox
side of the shaft, through the upstream ratio); outputs the gear stage's input torque ``T_in`` and the rotor's
own signals (speed, aerodynamic torque and power, shaft torque, losses, tip-speed ratio, Cp, pitch).  It holds
no gearbox-side inertia: the gear stage (HelicalGearStageDrivetrain) does."""
from pathlib import Path

import numpy as np

import hgrbs_fmi

# this FMU's live resources first (the hgrbs_fmi of the process may come from a deleted extraction folder)
hgrbs_fmi.attach(Path(__file__).resolve().parent)

from hgrbs_fmi.physics import load_hgrbs  # noqa: E402

# before anything imports hgrbs: this module is the first load of an FMU's script, from its resources
# folder (the script's own folder); later loads in the process reuse sys.modules (hgrbs_fmi.physics)
load_hgrbs(Path(__file__).resolve().parent)

from hgrbs.drivetrain import ROTOR_PARAMS, Rotor  # noqa: E402

from hgrbs_fmi.slave import DrivetrainSlave, committed_order, variables  # noqa: E402

_DESC = {
    "T_in": "Gear stage input torque: low-speed shaft torque times eta_up / ratio_up",
    "n_rotor": "Rotor speed",
    "T_aero": "Aerodynamic torque 0.5 rho pi R^3 v^2 Cp / lambda",
    "T_shaft": "Low-speed shaft torque",
    "P_aero": "Aerodynamic power T_aero * omega_rotor",
    "P_loss": "Power lost in the upstream stages (1 - eta_up) T_shaft omega_g (omega_g = n_in / ratio_up)",
    "P_damp": "Power dissipated by the low-speed shaft's damper c_shaft (omega_r - omega_g)^2",
    "E_shaft": "Strain energy of the low-speed shaft 0.5 k_shaft theta^2",
    "tsr": "Tip-speed ratio omega_rotor R / v",
    "Cp": "Power coefficient Cp(lambda, pitch): Heier's curve (cp_model 0) or the reference turbine's table (1)",
    "pitch": "Blade pitch angle",
}

VARIABLES = committed_order("DrivetrainRotor", variables(
    inputs=[("v", "m/s", 11.0, "Hub-height wind speed"),
            ("n_in", "rpm", 400.0, "Gear stage input speed (its output n_in); the gearbox side of the "
                                   "low-speed shaft turns at n_in / ratio_up"),
            ("pitch_demand", "rad", 0.0, "Collective pitch demand of the controller (pitch_source = 1), "
                                         "through the actuator (pitch_tau, pitch_rate, [0, pitch_max])")],
    outputs=[(n, Rotor.OUTPUT_UNITS[n], _DESC[n]) for n in Rotor.OUTPUTS],
    params=ROTOR_PARAMS))


class DrivetrainRotor(DrivetrainSlave):
    description = ("Rotor (Cp(lambda, pitch) aerodynamics, PI pitch control) with the compliant low-speed shaft "
                   "and the upstream stages: reads the gear stage's input speed, hands it the shaft torque")
    VARIABLES = VARIABLES
    PARAMS = ROTOR_PARAMS
    COMPONENT = "Rotor"

    def make(self, params):
        return Rotor(params)

    def start(self, obj, inputs):
        obj.initialize(inputs["v"])

    def step(self, obj, t, dt, inputs):
        obj.advance(t, dt, inputs["v"], inputs["n_in"], inputs["pitch_demand"])

    def outputs(self, obj, inputs):
        return obj.outputs(inputs["v"], inputs["n_in"])

    # the FMU state as JSON-able data: the 4 states; the rest of the object follows from the parameters
    def physics_state(self, obj):
        return {"x": obj.x.tolist()}

    def restore_physics(self, obj, data):
        obj.x = np.array(data["x"], dtype=float)
