"""Helpers every room shares, each in one place.

- ``paths``: the project's folders (ROOT, SRC, ssp/, build/), defined once;
- ``values``: the command line's NAME=VALUE items and value lists/ranges, one parser;
- ``cluster``: the Dask client of a study (LocalCluster or ``--scheduler``);
- ``plotting``: the journal figure style, its checks and the plots shared by the rooms.
"""
