"""pythonfmu slave: the wind source of the drivetrain (hgrbs.drivetrain.Wind): hub-height wind speed,
mean plus seeded turbulence plus an IEC extreme operating gust.  No inputs; output ``v`` [m/s]."""
import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs.drivetrain import WIND_PARAMS, Wind  # noqa: E402

from hgrbs_fmi.components import DrivetrainSlave, variables  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402

VARIABLES = committed_order("DrivetrainWind", variables(
    inputs=[],
    outputs=[("v", "m/s", "Hub-height wind speed")],
    params=WIND_PARAMS))


class DrivetrainWind(DrivetrainSlave):
    description = "Wind source: mean speed + seeded Ornstein-Uhlenbeck turbulence + IEC extreme operating gust"
    VARIABLES = VARIABLES
    PARAMS = WIND_PARAMS
    COMPONENT = "Wind"

    def make(self, params):
        return Wind(params)

    def start(self, obj, inputs):
        obj.t = self._t          # the wind is a function of time: the object carries the current time

    def step(self, obj, t, dt, inputs):
        obj.t = t + dt

    def outputs(self, obj, inputs):
        return {"v": obj.speed(obj.t)}

    # the FMU state as JSON-able data: the time, the turbulence samples drawn so far and the generator's
    # PCG64 state (a dict of ints); the rest of the object follows from the parameters
    def physics_state(self, obj):
        return {"t": float(obj.t), "samples": list(obj._samples), "rng": obj._rng.bit_generator.state}

    def restore_physics(self, obj, data):
        obj.t = float(data["t"])
        obj._samples = [float(x) for x in data["samples"]]
        obj._rng.bit_generator.state = data["rng"]
