"""Loads to life: design load cases and the life of a set of cases.

- ``dlc``: IEC 61400-1 DLC 1.2 + the EOG as a resumable Dask sweep of the turbine system (``hgrbs dlc``);
- ``lifetime``: a set of recorded cases to bearing and gear life, DELs, load duration (``hgrbs life``).
"""
