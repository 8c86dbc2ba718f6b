"""pythonfmu slave: the generator (hgrbs.turbine.Generator): its air-gap torque follows a demand through a
first-order lag ``tau_T``; the demand is the input ``T_demand`` (``torque_source`` 1: the controller) or its own
law (k omega^2 below rated speed, constant power above, on the low-pass filtered speed).  Inputs ``n_gen``
[rpm] (the gear stage's n_out) and ``T_demand`` [N.m]; outputs ``T_gen`` [N.m], ``P_gen`` [W] (air-gap power),
``n_filt`` [rpm], ``P_el`` [W] (electrical power eta_gen P_gen), ``eta`` [1]."""
import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs.turbine.generator import Generator
from hgrbs.turbine.parameters import GENERATOR_PARAMS  # noqa: E402

from hgrbs_fmi.components import TurbineComponentSlave, variables  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402

VARIABLES = committed_order("DrivetrainGenerator", variables(
    inputs=[("n_gen", "rpm", 1600.0, "Generator shaft speed (the gear stage's output speed n_out)"),
            ("T_demand", "N.m", 0.0, "Torque demand of the controller (used with torque_source = 1)")],
    outputs=[("T_gen", "N.m", "Generator torque (air-gap torque, lagged behind its demand by tau_T)"),
             ("P_gen", "W", "Air-gap power T_gen * omega_gen"),
             ("n_filt", "rpm", "Low-pass filtered generator speed the generator's own law uses"),
             ("P_el", "W", "Electrical power eta_gen * P_gen"),
             ("eta", "1", "Generator efficiency P_el / P_gen")],
    params=GENERATOR_PARAMS))


class DrivetrainGenerator(TurbineComponentSlave):
    description = ("Generator: air-gap torque through a first-order lag behind the controller's demand (or its own "
                   "k*omega^2 / constant-power law), electrical power at a constant efficiency")
    VARIABLES = VARIABLES
    PARAMS = GENERATOR_PARAMS
    COMPONENT = "Generator"

    def make(self, params):
        return Generator(params)

    def start(self, obj, inputs):
        obj.reset()             # the lag starts at the first step's demand (the controller's, set after its init)

    def step(self, obj, t, dt, inputs):
        obj.advance(dt, inputs["n_gen"], inputs["T_demand"])

    def outputs(self, obj, inputs):
        return obj.outputs(inputs["n_gen"], inputs["T_demand"])

    # the FMU state as JSON-able data: the filter state and the lagged torque; the rest follows from the parameters
    def physics_state(self, obj):
        return {"w_f": float(obj.w_f), "T_e": None if obj.T_e is None else float(obj.T_e)}

    def restore_physics(self, obj, data):
        obj.w_f = float(data["w_f"])
        obj.T_e = None if data.get("T_e") is None else float(data["T_e"])
