"""Hosting FMUs and SSP packages: the masters that run them.

- ``fmpy_host``: the gear stage FMU through fmpy (``simulate``), fmpy's logger proxy kept safe;
- ``ssp_runner``: a fixed-step Jacobi master of SSP 1.0 packages (``hgrbs ssp run``).
"""
