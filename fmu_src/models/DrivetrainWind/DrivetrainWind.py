"""pythonfmu slave: the wind source of the drivetrain (hgrbs.turbine.Wind): the wind speed at the rotor,
mean plus pyconturb's seeded IEC 61400-1 Kaimal turbulence (normal turbulence model; the rotor-effective wind,
the disc average of a 24-point field, or with ``field`` 0 the hub point) plus an IEC extreme operating gust.
No inputs; output ``v`` [m/s]."""
import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs.turbine.parameters import WIND_PARAMS
from hgrbs.turbine.wind import Wind  # noqa: E402

from hgrbs_fmi.components import TurbineComponentSlave, variables  # noqa: E402
from hgrbs_fmi.value_references import committed_order  # noqa: E402

VARIABLES = committed_order("DrivetrainWind", variables(
    inputs=[],
    outputs=[("v", "m/s", "Wind speed at the rotor: the rotor-effective wind (field 1) or the hub point's (field 0)")],
    params=WIND_PARAMS))


class DrivetrainWind(TurbineComponentSlave):
    description = ("Wind source: mean speed + seeded IEC 61400-1 Kaimal turbulence (pyconturb, normal turbulence "
                   "model; the rotor-effective wind over the disc or the hub point) + IEC extreme operating gust")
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

    # the FMU state as JSON-able data: the time; the turbulence series follows from the parameters (seeded)
    def physics_state(self, obj):
        return {"t": float(obj.t)}

    def restore_physics(self, obj, data):
        obj.t = float(data["t"])
