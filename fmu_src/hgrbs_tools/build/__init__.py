"""Building FMUs: what turns a model folder into an FMU.

- ``fmus``: pythonfmu's build of every model folder, the modelDescription finished (units, ranges, experiment);
- ``native``: the C loader (``loader.c``) for hosts without Python, compiled into each FMU's binary.
"""
