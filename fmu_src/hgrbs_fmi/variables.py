"""The metadata table every slave script declares at module level as ``VARIABLES``.

One row per FMU variable.  The slave registers the rows with pythonfmu in one loop in its ``__init__``
(``hgrbs_fmi.register_all``), and ``hgrbs_tools.build.fmus.build_fmu`` reads the same rows to write what
pythonfmu 0.7 cannot: units, min/max, descriptions and ``initial`` attributes in modelDescription.xml.
This module imports nothing from pythonfmu, so the table can be read without the FMU runtime.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

CAUSALITIES = ("parameter", "calculatedParameter", "input", "output", "local", "independent")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")
TYPES = ("Real", "Integer", "Boolean", "String")
INITIALS = (None, "exact", "approx", "calculated")


@dataclass(frozen=True)
class Var:
    """One FMU variable.

    ``variability`` and ``initial`` default by causality as FMI 2.0 (Table of allowed combinations):
    parameter -> fixed/exact, calculatedParameter -> fixed/calculated, input -> continuous (no initial),
    output -> continuous/calculated, local -> continuous/calculated.
    ``unit`` is a name from ``hgrbs.units.UNITS`` (Reals must have one; "1" for dimensionless).
    ``min``/``max`` are written when finite.  ``depends``/``initial_depends``: see the fields.
    """
    name: str
    causality: str = "local"
    variability: str | None = None
    type: str = "Real"
    start: Any = None
    unit: str | None = None
    min: float | None = None
    max: float | None = None
    description: str = ""
    initial: str | None = None
    # ModelStructure: the names an output depends on directly (``Outputs``) and at initialization
    # (``InitialUnknowns``); None leaves the list out (FMI 2.0: depends on all knowns), () is "no dependency"
    depends: tuple | None = None
    initial_depends: tuple | None = None

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"Var {self.name!r}: causality {self.causality!r} is not one of {CAUSALITIES}")
        if self.type not in TYPES:
            raise ValueError(f"Var {self.name!r}: type {self.type!r} is not one of {TYPES}")
        if self.variability is None:
            object.__setattr__(self, "variability", _DEFAULT_VARIABILITY[self.causality])
        if self.variability not in VARIABILITIES:
            raise ValueError(f"Var {self.name!r}: variability {self.variability!r} is not one of {VARIABILITIES}")
        if self.initial is None:
            object.__setattr__(self, "initial", _DEFAULT_INITIAL[self.causality])
        if self.initial not in INITIALS:
            raise ValueError(f"Var {self.name!r}: initial {self.initial!r} is not one of {INITIALS}")
        if self.needs_start and self.start is None:
            raise ValueError(f"Var {self.name!r}: a {self.causality} with initial={self.initial} needs a start value")
        if self.type in ("Real", "Integer") and self.start is not None:
            if not math.isfinite(float(self.start)):
                raise ValueError(f"Var {self.name!r}: start value {self.start!r} is not finite")

    @property
    def needs_start(self) -> bool:
        return self.causality == "input" or self.initial in ("exact", "approx")

    @property
    def has_range(self) -> bool:
        return self.type in ("Real", "Integer") and (self.min is not None or self.max is not None)


_DEFAULT_VARIABILITY = {"parameter": "fixed", "calculatedParameter": "fixed", "input": "continuous",
                        "output": "continuous", "local": "continuous", "independent": "continuous"}
_DEFAULT_INITIAL = {"parameter": "exact", "calculatedParameter": "calculated", "input": None,
                    "output": "calculated", "local": "calculated", "independent": None}
