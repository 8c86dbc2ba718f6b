"""The units this project uses, as FMI 2.0 / SSP 1.0 BaseUnit definitions (one table for the model
description, the SSV files and the SSV reader).

Each unit is ``value_SI = factor * value + offset`` in the SI base units with the integer exponents given.
``N/m1.5`` (the Hertz constant) has a half-integer exponent of m, which the FMI and SSP schemas cannot
express (their exponents are xs:int): it is declared by name only, without a BaseUnit, and matched by name.
"""
from __future__ import annotations

import math

RPM = math.pi / 30.0          # [rad/s] per rpm: the one conversion of the project (speed connectors are in rpm)

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# name -> (exponents, factor, offset); None for a unit declared without BaseUnit.
UNITS: dict[str, tuple[dict[str, int], float, float] | None] = {
    "1": ({}, 1.0, 0.0),
    "m": ({"m": 1}, 1.0, 0.0),
    "kg": ({"kg": 1}, 1.0, 0.0),
    "s": ({"s": 1}, 1.0, 0.0),
    "h": ({"s": 1}, 3600.0, 0.0),
    "rad": ({"rad": 1}, 1.0, 0.0),
    "rad/s": ({"rad": 1, "s": -1}, 1.0, 0.0),
    "rpm": ({"rad": 1, "s": -1}, math.pi / 30.0, 0.0),
    "Hz": ({"s": -1}, 1.0, 0.0),
    "N": ({"kg": 1, "m": 1, "s": -2}, 1.0, 0.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0, 0.0),
    "W": ({"kg": 1, "m": 2, "s": -3}, 1.0, 0.0),
    "J": ({"kg": 1, "m": 2, "s": -2}, 1.0, 0.0),
    "kg.m2": ({"kg": 1, "m": 2}, 1.0, 0.0),
    "kg/m3": ({"kg": 1, "m": -3}, 1.0, 0.0),
    "m/s": ({"m": 1, "s": -1}, 1.0, 0.0),
    "m/s2": ({"m": 1, "s": -2}, 1.0, 0.0),
    "N/m": ({"kg": 1, "s": -2}, 1.0, 0.0),
    "N.s/m": ({"kg": 1, "s": -1}, 1.0, 0.0),
    "N.m/rad": ({"kg": 1, "m": 2, "s": -2, "rad": -1}, 1.0, 0.0),
    "N.m.s/rad": ({"kg": 1, "m": 2, "s": -1, "rad": -1}, 1.0, 0.0),
    "N.m.s2/rad2": ({"kg": 1, "m": 2, "rad": -2}, 1.0, 0.0),
    "N/m1.5": None,
}


def base_attributes(unit: str) -> dict[str, str] | None:
    """Attributes of the BaseUnit element for ``unit`` (None: declare the unit without a BaseUnit)."""
    spec = UNITS[unit]
    if spec is None:
        return None
    exps, factor, offset = spec
    attrs = {k: str(v) for k, v in exps.items() if v}
    if factor != 1.0:
        attrs["factor"] = repr(factor)
    if offset != 0.0:
        attrs["offset"] = repr(offset)
    return attrs


def same_dimension(a: dict[str, int], b: dict[str, int]) -> bool:
    return all(int(a.get(k, 0)) == int(b.get(k, 0)) for k in BASE)
