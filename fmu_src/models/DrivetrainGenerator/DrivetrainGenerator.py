"""pythonfmu slave: the generator with its torque controller (hgrbs.drivetrain.Generator): k omega^2 below
rated speed, constant power above, on the low-pass filtered speed.  Input ``n_gen`` [rpm] (the gear
stage's n_out); outputs ``T_gen`` [N.m], ``P_gen`` [W], ``n_filt`` [rpm]."""
import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs.drivetrain import GENERATOR_PARAMS, Generator  # noqa: E402

from hgrbs_fmi.components import DrivetrainSlave, variables  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402

VARIABLES = committed_order("DrivetrainGenerator", variables(
    inputs=[("n_gen", "rpm", 1600.0, "Generator shaft speed (the gear stage's output speed n_out)")],
    outputs=[("T_gen", "N.m", "Generator torque (air-gap torque set by the controller)"),
             ("P_gen", "W", "Generator power T_gen * omega_gen"),
             ("n_filt", "rpm", "Low-pass filtered generator speed the controller uses")],
    params=GENERATOR_PARAMS))


class DrivetrainGenerator(DrivetrainSlave):
    description = "Generator torque controller: k*omega^2 below rated speed, constant power P_rated above"
    VARIABLES = VARIABLES
    PARAMS = GENERATOR_PARAMS
    COMPONENT = "Generator"

    def make(self, params):
        return Generator(params)

    def step(self, obj, t, dt, inputs):
        obj.advance(dt, inputs["n_gen"])

    def outputs(self, obj, inputs):
        return obj.outputs(inputs["n_gen"])

    # the FMU state as JSON-able data: the filter state; the rest follows from the parameters
    def physics_state(self, obj):
        return {"w_f": float(obj.w_f)}

    def restore_physics(self, obj, data):
        obj.w_f = float(data["w_f"])
