"""pythonfmu slave of the 22-DOF helical gear stage: a thin FMI 2.0 Co-Simulation wrapper over
``hgrbs.GearStage`` (input speed and torque prescribed, T_out = T_in / i).  The gear-stage slave logic is
``hgrbs_fmi.gear_stage.KinematicStage`` (shared with HelicalGearStageDrivetrain through
``GearStageSlave``), on the project's slave base ``hgrbs_fmi.slave.Slave``.  ``VARIABLES`` is built on
first access (PEP 562) after the physics package is loaded, in the committed value-reference order
(``value_references.csv`` beside this script)."""
from __future__ import annotations

import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs_fmi.gear_stage import KinematicStage, module_variables  # noqa: E402

MODEL_ID = "HelicalGearStage"


class HelicalGearStage(KinematicStage):
    MODEL_ID = MODEL_ID
    description = ("22-DOF helical gear-rotor-bearing model of one wind-turbine gearbox stage (coupled "
                   "lateral-torsional-axial, Hertz angular contact ball bearings)")


__getattr__ = module_variables(HelicalGearStage)
