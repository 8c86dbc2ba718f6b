"""The errors the physics package raises for bad input (one place, imported by params and ssv alike)."""
from __future__ import annotations


class ParameterError(ValueError):
    """A parameter or input value outside its valid range; names the variable, its value and the range."""

    def __init__(self, name: str, value, allowed: str, reason: str = "out of range"):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"parameter '{name}' = {value!r} is {reason}; allowed: {allowed}")
