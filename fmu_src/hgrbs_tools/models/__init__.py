"""What each model folder holds that is generated from the code.

- ``references``: the committed reference results (``reference.csv``) each built FMU is gated against;
- ``readmes``: the generated part of each model's README (variables, experiment, reference case).
"""
