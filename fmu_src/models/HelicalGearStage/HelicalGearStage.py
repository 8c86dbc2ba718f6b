"""pythonfmu slave of the 22-DOF helical gear stage: a thin FMI 2.0 Co-Simulation wrapper over
``hgrbs.GearStage`` (input speed and torque prescribed, T_out = T_in / i).  The gear-stage slave logic is
``hgrbs_fmi.gear_stage.KinematicStage`` (shared with HelicalGearStageDrivetrain through
``GearStageSlave``), on the project's slave base ``hgrbs_fmi.slave.Slave``.  ``VARIABLES`` is built on
first access (PEP 562) after the physics package is loaded, in the committed value-reference order
(``hgrbs_fmi/value_references/HelicalGearStage.csv``)."""
from __future__ import annotations

from pathlib import Path

import hgrbs_fmi

# this FMU's live resources first (the hgrbs_fmi of the process may come from a deleted extraction folder)
hgrbs_fmi.attach(Path(__file__).resolve().parent)

from hgrbs_fmi.gear_stage import KinematicStage, module_variables  # noqa: E402

MODEL_ID = "HelicalGearStage"


class HelicalGearStage(KinematicStage):
    MODEL_ID = MODEL_ID
    description = ("22-DOF helical gear-rotor-bearing model of one wind-turbine gearbox stage (coupled "
                   "lateral-torsional-axial, Hertz angular contact ball bearings)")


__getattr__ = module_variables(HelicalGearStage)
