"""The paper's studies and the turbine's checks, with their figures and report.

- ``sweep``: parameter sweeps of the library on Dask, one netCDF, resumable;
- ``report``: the runs and numbers of the reproduction report (``hgrbs figures``);
- ``claims``: the paper's claims as verdict rules (a table) and the report they fill;
- ``figures``: the paper's figures (waveforms, spectra, maps, waterfalls);
- ``campbell``: the Campbell diagram of the linearisation against speed;
- ``runup``: the run-up with order tracking;
- ``turbine_sim``: the turbine without FMI and in ``rosco.toolbox.sim.Sim``, the system's independent check;
- ``equivalence``: the fast turbine system (cut across the rotor's inertia) against the reference in the same wind.
"""
