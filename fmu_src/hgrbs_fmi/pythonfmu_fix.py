"""A workaround of pythonfmu 0.7's binary that every slave of the project needs (the slave base calls it).

pythonfmu 0.7's C++ side (findClass, at every fmi2Instantiate) releases one reference of the slave script's
module dict that it does not own (PyModule_GetDict returns a borrowed one).  A script whose module-level
functions hold its globals (many references) hides that for a while; a thin script (its class from
hgrbs_fmi) has only the module's own reference, so the second instantiation in a process finds the dict
freed ("module has no attribute ''", then a crash).  Every class of the base holds one reference of its
module's dict when it is defined (the cushion findClass takes first), and every instance gives the one
findClass took back, for good (one list slot an instantiation).
"""
from __future__ import annotations

_PINNED: list = []


def pin(module) -> None:
    """Hold one more reference of ``module``'s dict for the life of the process."""
    _PINNED.append(module.__dict__)
