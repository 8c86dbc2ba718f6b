"""The generator and its torque law (the converter's first-order torque lag, a constant efficiency)."""
from __future__ import annotations

import math

from ..units import RPM
from .parameters import GENERATOR_PARAMS, check_params


class Generator:
    """The generator: its air-gap torque follows a demand through a first-order lag (the converter's torque
    loop, time constant ``tau_T``; 0: none), and its electrical power is the air-gap power times a constant
    efficiency ``eta_gen``.  Its rotor inertia is the gear stage's ``load.J`` (on the stage's output shaft).

    The demand is the input ``T_demand`` (``torque_source`` 1: the controller, ROSCO) or, with
    ``torque_source`` 0, the generator's own law on the low-pass filtered speed: k omega^2 below rated speed
    omega_rated = (P_rated / k)^(1/3), P_rated / omega above (the two meet there, so T is continuous)."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(GENERATOR_PARAMS, params, "Generator")
        self.k = p["k_opt"]
        self.w_rated = (p["P_rated"] / self.k) ** (1.0 / 3.0)
        self.w_f = p["n_gen0"] * RPM
        self.T_e = None          # the lagged air-gap torque: set by the first demand (start)

    def torque(self, w: float) -> float:
        w = max(w, 0.0)
        return self.k * w * w if w <= self.w_rated else self.p["P_rated"] / w

    def demand(self, T_demand: float = 0.0) -> float:
        return float(T_demand) if self.p["torque_source"] == 1 else self.torque(self.w_f)

    def start(self, T_demand: float = 0.0) -> None:
        """The lag starts at the demand (no step at t = 0)."""
        self.T_e = self.demand(T_demand)

    def reset(self) -> None:
        """The start: with torque_source 1 and T_gen0 > 0 the lag starts at T_gen0 (reported from
        initialization mode on); otherwise the torque is the demand itself until the first step, and the lag
        starts at the demand that step is given."""
        p = self.p
        self.T_e = float(p["T_gen0"]) if p["torque_source"] == 1 and p["T_gen0"] > 0.0 else None

    def advance(self, dt: float, n_gen: float, T_demand: float = 0.0):
        """Exact first-order updates (filter and torque lag) for the inputs held over dt."""
        if self.T_e is None:
            self.start(T_demand)
        Td = self.demand(T_demand)                # the demand held over the step (the law on the filter's start)
        tau = self.p["tau_T"]
        self.T_e = Td if tau == 0.0 else Td + (self.T_e - Td) * math.exp(-dt / tau)
        a = math.exp(-dt / self.p["tau_filt"])
        self.w_f = a * self.w_f + (1.0 - a) * n_gen * RPM

    OUTPUTS = ("T_gen", "P_gen", "n_filt", "P_el", "eta")
    OUTPUT_UNITS = {"T_gen": "N.m", "P_gen": "W", "n_filt": "rpm", "P_el": "W", "eta": "1"}

    def outputs(self, n_gen: float, T_demand: float = 0.0) -> dict[str, float]:
        T = self.T_e if self.p["tau_T"] > 0.0 and self.T_e is not None else self.demand(T_demand)
        P = T * n_gen * RPM
        return {"T_gen": T, "P_gen": P, "n_filt": self.w_f / RPM, "P_el": self.p["eta_gen"] * P,
                "eta": self.p["eta_gen"]}
