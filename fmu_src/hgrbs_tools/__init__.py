"""hgrbs_tools: everything around the model that never ships inside an FMU, in rooms by capability.

Each room is a package whose docstring lists its modules; a room imports only the rooms below it
(``tests/test_layout.py`` holds the order, lowest first):

- ``common``: paths, value parsing, the Dask client, the plot style (shared by all);
- ``build``: FMUs from the model folders, the C loader;
- ``hosts``: fmpy helpers and the SSP runner;
- ``models``: the model folders' generated parts (reference results, README tables);
- ``turbine``: the reference turbine's definition and ROSCO tuning;
- ``systems``: the SSP systems' sources and packages;
- ``loads``: design load cases and life; ``studies``: sweeps, the paper's figures and report, the turbine's checks;
- ``cli``: the ``hgrbs`` command line.

The physics package ``hgrbs`` and the slave glue ``hgrbs_fmi`` never import this package.
"""
