"""hgrbs: the helical gear-rotor-bearing system of one wind-turbine gearbox stage (22 DOF, coupled
lateral-torsional-axial, Hertz angular contact ball bearings), as a Python package; the FMI layer lives
apart (fmu_src/hgrbs_fmi/ and the model scripts under fmu_src/models/) and this package never imports it."""
from ._jitcache import invalidate_stale as _invalidate_stale

_invalidate_stale()      # before the compiled modules load their on-disk caches (see _jitcache.py)

from .dofs import DOF_NAMES, INPUT_NAMES, OUTPUT_NAMES, N_STATE  # noqa: E402
from .params import Parameters, ParameterError, SPECS, NAMES  # noqa: E402
from .model import GearStage, SolverSettings, IntegrationError, check_inputs  # noqa: E402
from .variant import GearStageDrivetrain  # noqa: E402

__version__ = "0.1.0"
__all__ = ["GearStage", "GearStageDrivetrain", "Parameters", "ParameterError", "SolverSettings", "IntegrationError", "check_inputs",
           "DOF_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "N_STATE", "SPECS", "NAMES"]
