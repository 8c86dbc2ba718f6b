"""pythonfmu slave: the rotor with its compliant low-speed shaft, upstream stages and pitch controller
(hgrbs.turbine.Rotor).  Inputs wind speed ``v`` and the gear stage's input speed ``n_in`` (the gearbox
side of the shaft, through the upstream ratio); outputs the gear stage's input torque ``T_in`` and the rotor's
own signals (speed, aerodynamic torque and power, shaft torque, losses, tip-speed ratio, Cp, pitch).  It holds
no gearbox-side inertia: the gear stage (HelicalGearStageDrivetrain) does."""
import numpy as np

import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs.turbine.parameters import ROTOR_PARAMS
from hgrbs.turbine.rotor import Rotor  # noqa: E402

from hgrbs_fmi.components import TurbineComponentSlave, variables  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402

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
    "t_off_table": "Time spent off the rotor table (cp_model 1; tip-speed ratio or pitch outside it, judged at each "
                   "communication step's start): there Cp is extrapolated linearly in the tip-speed ratio, the "
                   "pitch held at the table's edge; the first excursion is logged as a warning",
}

VARIABLES = committed_order("DrivetrainRotor", variables(
    inputs=[("v", "m/s", 11.0, "Hub-height wind speed"),
            ("n_in", "rpm", 400.0, "Gear stage input speed (its output n_in); the gearbox side of the "
                                   "low-speed shaft turns at n_in / ratio_up (shaft_coupling 0)"),
            ("phi_in", "rad", 0.0, "Gear stage input terminal angle (its output phi_in): the shaft twists by "
                                   "rotor angle - phi_in / ratio_up (shaft_coupling 1)"),
            ("omega_in_mean", "rad/s", 400.0 * 3.141592653589793 / 30.0,
             "Gear stage input terminal's mean speed over the last communication interval (its output "
             "omega_in_mean): the shaft damper's gearbox-side speed times ratio_up (shaft_coupling 1)"),
            ("pitch_demand", "rad", 0.0, "Collective pitch demand of the controller (pitch_source = 1), "
                                         "through the actuator (pitch_tau, pitch_rate, [0, pitch_max])"),
            ("n_rotor_in", "rpm", 0.0, "Rotor speed from the gear stage when it holds the rotor's inertia "
                                       "(shaft_coupling 2: its n_rotor output), held over the step")],
    outputs=[(n, Rotor.OUTPUT_UNITS[n], _DESC[n]) for n in Rotor.OUTPUTS],
    params=ROTOR_PARAMS))


class DrivetrainRotor(TurbineComponentSlave):
    description = ("Rotor (Cp(lambda, pitch) aerodynamics; pitch by its own PI loop or, pitch_source 1, by the controller's demand: ROSCO in Drivetrain.ssp) with the compliant low-speed shaft "
                   "and the upstream stages: reads the gear stage's input speed, hands it the shaft torque")
    VARIABLES = VARIABLES
    PARAMS = ROTOR_PARAMS
    COMPONENT = "Rotor"

    def make(self, params):
        return Rotor(params)

    def start(self, obj, inputs):
        obj.initialize(inputs["v"], inputs["phi_in"])
        self._start_checked = False

    def step(self, obj, t, dt, inputs):
        self._check_start(obj, inputs)
        obj.advance(t, dt, inputs["v"], inputs["n_in"], inputs["phi_in"], inputs["omega_in_mean"],
                    inputs["pitch_demand"], inputs["n_rotor_in"])
        msg = obj.take_table_warning()
        if msg is not None:
            self._warn(msg)

    def _check_start(self, obj, inputs):
        """At the first doStep: the stage's input speed against n_rotor0 * ratio_up (n_in_tol), a warning
        when they differ (the stage's n_0 forgotten).  A speed of exactly 0 is a host that starts every
        connector at 0 (fmpy's simulate_ssp) and propagates nothing: the check waits for the next step."""
        if getattr(self, "_start_checked", True):
            return
        if obj.coupling == 2:             # the stage holds the rotor: its n_rotor is the rotor's speed itself
            self._start_checked = True
            return
        n = obj.gearbox_speed(inputs["n_in"], inputs["omega_in_mean"])
        if n == 0.0 and obj.n_in0() != 0.0:
            return
        self._start_checked = True
        msg = obj.start_speed_mismatch(n)
        if msg is not None:
            self._warn(msg)

    def outputs(self, obj, inputs):
        return obj.outputs(inputs["v"], inputs["n_in"], inputs["phi_in"], inputs["omega_in_mean"])

    # the FMU state as JSON-able data: the 5 states, the angle the last step started from and whether the
    # start was checked; the rest of the object follows from the parameters
    def physics_state(self, obj):
        return {"x": obj.x.tolist(), "stepped_phi": obj._stepped_phi,
                "start_checked": bool(getattr(self, "_start_checked", True)), "t_off_table": obj.t_off_table}

    def restore_physics(self, obj, data):
        x = np.array(data["x"], dtype=float)
        if x.shape != obj.x.shape:          # the compiled step indexes all 5 states: never a shorter vector
            raise ValueError(f"the rotor state has {x.size} entries, this FMU's has {obj.x.size} (a state of "
                             "another version)")
        obj.x = x
        obj._stepped_phi = float(data.get("stepped_phi", float("nan")))
        self._start_checked = bool(data.get("start_checked", True))
        obj.t_off_table = float(data.get("t_off_table", 0.0))
