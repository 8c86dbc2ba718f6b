"""The one parser of the command line's values: NAME=VALUE items (``--set``, ``--param``, ``--select``) and value
lists and ranges (``300,500``, ``300:900:20``, ``0:1e-4:11j``)."""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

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


def parse_values(text: str) -> list[float]:
    """'300,500,700' (a list) or '300:900:20' (start:stop:step, stop included) or '0:1e-4:11j'
    (start:stop:count, numpy's linspace notation)."""
    text = text.strip()
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, c = parts
            a, b = float(a), float(b)
            if c.endswith("j"):
                n = int(c[:-1])
                if n < 1:
                    raise ValueError
                return [float(v) for v in np.linspace(a, b, n)]
            step = float(c)
            if step <= 0 or b < a:
                raise ValueError
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            return [float(a + k * step) for k in range(n)]
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ParameterError("values", text, "a list 'v1,v2,...', a range 'start:stop:step' (stop included, "
                             "step > 0) or 'start:stop:Nj' (N points)", reason="not understood") from None
