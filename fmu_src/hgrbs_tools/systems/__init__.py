"""The SSP systems: readable sources in ``ssp/`` and their packages.

- ``ssp``: SSD/SSV sources of GearStage and Drivetrain, case values, packing into ``build/*.ssp``.
"""
