"""hgrbs: the helical gear-rotor-bearing system of one wind-turbine gearbox stage (22 DOF, coupled
lateral-torsional-axial, Hertz angular contact ball bearings), as a Python package; the FMI layer lives
apart (fmu_src/HelicalGearStage.py) and this package never imports it."""
from .dofs import DOF_NAMES, INPUT_NAMES, OUTPUT_NAMES, N_STATE
from .params import Parameters, ParameterError, SPECS, NAMES
from .model import GearStage, SolverSettings, IntegrationError, check_inputs

__version__ = "0.1.0"
__all__ = ["GearStage", "Parameters", "ParameterError", "SolverSettings", "IntegrationError", "check_inputs",
           "DOF_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "N_STATE", "SPECS", "NAMES"]
