"""The reference turbine around the stage, defined once in ``ssp/Drivetrain/turbine.yaml``.

- ``definition``: reading turbine.yaml, the parts' values, the steady start, ROSCO's tuning (``python -m``);
- ``bem``: the rotor's table past NREL's edges by WISDEM's CCBlade (run in its own environment, ``python -m``).
"""
