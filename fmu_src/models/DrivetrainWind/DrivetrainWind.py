"""pythonfmu slave: the wind source of the drivetrain (hgrbs.drivetrain.Wind): hub-height wind speed,
mean plus seeded turbulence plus an IEC extreme operating gust.  No inputs; output ``v`` [m/s]."""
from pathlib import Path

from hgrbs_fmi.physics import load_hgrbs

# before anything imports hgrbs: this module is the first load of an FMU's script, from its resources
# folder (the script's own folder); later loads in the process reuse sys.modules (hgrbs_fmi.physics)
load_hgrbs(Path(__file__).resolve().parent)

from hgrbs.drivetrain import WIND_PARAMS, Wind  # noqa: E402

from hgrbs_fmi.drivetrain_slave import DrivetrainSlave, variables  # noqa: E402

VARIABLES = variables(
    inputs=[],
    outputs=[("v", "m/s", "Hub-height wind speed")],
    params=WIND_PARAMS)


class DrivetrainWind(DrivetrainSlave):
    description = "Wind source: mean speed + seeded Ornstein-Uhlenbeck turbulence + IEC extreme operating gust"
    VARIABLES = VARIABLES
    COMPONENT = "Wind"

    def make(self, params):
        return Wind(params)

    def start(self, obj, inputs):
        obj.t = self._t          # the wind is a function of time: the object carries the current time

    def step(self, obj, t, dt, inputs):
        obj.t = t + dt

    def outputs(self, obj, inputs):
        return {"v": obj.speed(obj.t)}
