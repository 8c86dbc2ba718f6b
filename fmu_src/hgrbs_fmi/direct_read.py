"""The C loader's direct read (hgrbs_tools/build/native/loader.c): pythonfmu reads every Real through a Python call;
the loader reads the Reals that are up to date straight from the slave's arrays instead.

A slave offers its arrays here under the constructing thread (:func:`offer`); the loader takes them right
after pythonfmu's fmi2Instantiate (or fmi2Reset, which constructs a new slave) returned in that thread
(:func:`take`), and keeps a reference to the tuple of the arrays for as long as it reads their addresses:
they cannot be freed under it.  That they are the arrays the slave writes is a rule of the slave base,
checked by tests/test_native_host.py (no rebinding of ``_values``, ``_is_real``, ``_needs``, ``_stale_word``
outside ``Slave.__init__``; direct reads after fmi2SetFMUstate, fmi2Reset and a re-initialisation equal the
slave's own).  A construction starts by forgetting what an earlier one in the thread offered and nobody took
(an FMU without the loader, a failed construction), so the loader never takes another slave's arrays.
"""
from __future__ import annotations

import threading

_PENDING: dict[int, tuple] = {}


def forget() -> None:
    _PENDING.pop(threading.get_ident(), None)


def offer(values, is_real, needs, stale) -> None:
    """The float64 values, the uint8 Real flags and the int64 refresh bits per value reference, and the int64
    stale word of the slave being constructed in this thread."""
    arrays = (values, is_real, needs, stale)
    _PENDING[threading.get_ident()] = (values.ctypes.data, is_real.ctypes.data, needs.ctypes.data,
                                       stale.ctypes.data, len(values), arrays)


def take():
    """(values, is_real, needs, stale, n, arrays) of the slave last constructed in this thread, or None:
    four addresses, the number of value references and the tuple of the arrays (the loader's reference)."""
    return _PENDING.pop(threading.get_ident(), None)
