"""hgrbs_tools: everything around the model that never ships inside an FMU.

- ``build`` (pythonfmu build, modelDescription finishing), ``systems`` (SSD/SSV sources, SSP packing);
- ``fmu_host`` (fmpy host helpers), ``ssp_runner`` (a fixed-step Jacobi SSP master);
- the studies: ``sweep`` (Dask), ``figures``, ``campbell``; ``plotting`` (shared plot helpers);
- the command line ``cli`` (``hgrbs``) and its subcommand modules ``cli_*``.

The physics package ``hgrbs`` and the slave glue ``hgrbs_fmi`` never import this package.
"""
