"""The errors the physics package raises for bad input (one place, imported by params and ssv alike)."""
from __future__ import annotations


class ParameterError(ValueError):
    """A parameter, input or setting value outside its valid range; the message names the variable, its
    value with its unit and the allowed range (``allowed``; ``note`` gives the values a bound refers to)."""

    def __init__(self, name: str, value, allowed: str, reason: str = "out of range", *, unit: str = "",
                 causality: str = "parameter", note: str = ""):
        self.name, self.value, self.allowed = name, value, allowed
        self.unit, self.causality, self.reason, self.note = unit, causality, reason, note
        shown = repr(value) + (f" {unit}" if unit and unit != "1" else "")
        super().__init__(f"{causality} '{name}' = {shown} is {reason}; allowed: {allowed}"
                         + (f" {note}" if note else ""))
