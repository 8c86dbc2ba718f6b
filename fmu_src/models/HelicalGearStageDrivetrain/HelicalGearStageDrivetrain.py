"""pythonfmu slave of the helical gear stage as a torsional member of a drivetrain (MODEL.md, "The
drivetrain variant"): a thin FMI 2.0 Co-Simulation wrapper over ``hgrbs.model.GearStageDrivetrain``.  Torques
in at both terminals (``T_in``, ``T_load``), speeds out (``n_in``, ``n_out``), no direct feedthrough.  The
gear-stage slave logic is ``hgrbs_fmi.gear_stage.DrivetrainStage`` (shared with HelicalGearStage through
``GearStageSlave``), on the project's slave base ``hgrbs_fmi.slave.Slave``."""
from __future__ import annotations

import hgrbs_fmi

# the one start-up call, before anything imports hgrbs: this FMU's live resources (the hgrbs_fmi of the
# process may come from a deleted extraction folder), its committed value references, the physics
hgrbs_fmi.start(__file__)

from hgrbs_fmi.gear_stage import DrivetrainStage, module_variables  # noqa: E402

MODEL_ID = "HelicalGearStageDrivetrain"


class HelicalGearStageDrivetrain(DrivetrainStage):
    MODEL_ID = MODEL_ID
    description = ("22-DOF helical gear stage of a wind-turbine gearbox as a torsional member of the drivetrain: "
                   "torques in at both terminals, speeds out (no direct feedthrough)")


__getattr__ = module_variables(HelicalGearStageDrivetrain)
