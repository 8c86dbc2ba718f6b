"""The one parser of the command line's NAME=VALUE items (``--set``, ``--param``, ``--select``)."""
from __future__ import annotations

from typing import Mapping

from hgrbs.params import ParameterError


def split_assignment(item: str, option: str = "--set", expected: str = "NAME=VALUE") -> tuple[str, str]:
    """``"n_in = 700"`` -> ("n_in", "700"); a ParameterError naming the option and the item otherwise."""
    name, eq, raw = str(item).partition("=")
    name, raw = name.strip(), raw.strip()
    if not eq or not name:
        raise ParameterError(option, item, expected, reason="not understood")
    return name, raw


def parse_number(item: str, option: str = "--set") -> tuple[str, float]:
    """A NAME=VALUE item whose value is a number."""
    name, raw = split_assignment(item, option)
    try:
        return name, float(raw)
    except ValueError:
        raise ParameterError(name, raw, "a number", reason=f"not a number (in {option} {item!r})") from None


def parse_set(items: list[str] | None, fmu_vars: Mapping | None = None) -> dict:
    """``["n_in=700", "solver.method=DP5"]`` -> {name: typed value}; names are checked against the FMU."""
    out = {}
    for item in items or []:
        name, raw = split_assignment(item)
        kind = None
        if fmu_vars is not None:
            if name not in fmu_vars:
                raise ParameterError(name, raw, "a variable of the FMU (inputs and parameters)",
                                     reason="not a variable of the FMU")
            kind = fmu_vars[name].type
        if kind == "String":
            out[name] = raw
        elif kind == "Integer":
            try:
                x = float(raw)
            except ValueError:
                raise ParameterError(name, raw, "an integer", reason="not a number") from None
            if x != int(x):
                raise ParameterError(name, raw, "an integer", reason="not an integer")
            out[name] = int(x)
        else:
            try:
                out[name] = float(raw)
            except ValueError:
                if kind is None:
                    out[name] = raw
                else:
                    raise ParameterError(name, raw, "a number", reason="not a number") from None
    return out
